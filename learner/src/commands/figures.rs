//! `skillmem-learner experiment fig5|fig6|fig8ck|fig8b`: the paper's
//! single-task figures ([`skillmem_lab::experiment`]).

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Instant;

use skillmem_lab::experiment::fig8b;
use skillmem_robots::kind::PlantKind;
use skillmem_robots::robot::arm2::config::Arm2Config;
use skillmem_shared::task::Task;

use super::{check_load, check_plant, given_or};

/// Fig. 5c–k: the arm2 tip's path on shapes #1, #50, #100 at one load:
/// target, zero feed-forward, and PS(τ) after 2 and after 10 samples.
///
/// Writes DIR/fig5.csv (shape,samples,kind,t,x,y; x, y in m) and DIR/fig5.md.
#[derive(clap::Args, Clone)]
pub struct Fig5Args {
    /// Plant model (arm2).
    #[arg(long)]
    plant: Option<PlantKind>,
    /// Tip load, kg (0–2).
    #[arg(long, default_value_t = 1.0)]
    load: f64,
    /// Seed of the memory and of the training tasks (11: not used to choose any setting).
    #[arg(long, default_value_t = 11)]
    seed: u64,
    /// What the PID's D term differentiates (measurement or error) [default: measurement].
    #[arg(long)]
    derivative: Option<skillmem_edge::cli::DerivativeArg>,
    /// Output directory.
    #[arg(long, default_value = "out/fig5")]
    out: PathBuf,
    /// Accepted for symmetry: the figure is small already (10 samples).
    #[arg(long)]
    quick: bool,
}

impl Fig5Args {
    /// Runs the figure and writes its files.
    pub fn run(self) -> anyhow::Result<()> {
        let Fig5Args {
            plant,
            load,
            seed,
            derivative,
            out,
            quick: _,
        } = self;
        check_plant("fig5", PlantKind::Arm2, plant)?;
        check_load(load)?;
        let robot = skillmem_robots::robot::arm2::Arm2Robot {
            derivative: derivative.map_or_else(Default::default, Into::into),
            ..Default::default()
        };
        let panels = skillmem_lab::experiment::fig5::run(robot, load, seed)?;
        let summary = skillmem_lab::experiment::fig5::write(&panels, load, seed, &out)?;
        println!("{summary}");
        eprintln!("wrote {}", out.join("fig5.csv").display());
        Ok(())
    }
}

/// Fig. 8c–k: Affetto's hand path on shapes #1, #50, #100: target, zero
/// feed-forward, and PS(τ) after 2 and after 20 samples.
///
/// Writes DIR/fig8ck.csv (shape,samples,kind,t,x,y,z; m) and DIR/fig8ck.md.
#[derive(clap::Args, Clone)]
pub struct Fig8ckArgs {
    /// Plant model (affetto).
    #[arg(long)]
    plant: Option<PlantKind>,
    /// Motion duration T of the shown tasks, s (1.6–26.6).
    #[arg(long, default_value_t = 5.0)]
    duration: f64,
    /// Seed of the memory and of the training tasks (11: not used to choose any setting).
    #[arg(long, default_value_t = 11)]
    seed: u64,
    /// Output directory.
    #[arg(long, default_value = "out/fig8ck")]
    out: PathBuf,
    /// Accepted for symmetry: the figure is small already (20 samples).
    #[arg(long)]
    quick: bool,
}

impl Fig8ckArgs {
    /// Runs the figure and writes its files.
    pub fn run(self) -> anyhow::Result<()> {
        let Fig8ckArgs {
            plant,
            duration,
            seed,
            out,
            quick: _,
        } = self;
        check_plant("fig8ck", PlantKind::Affetto, plant)?;
        anyhow::ensure!(
            (1.6..=26.6).contains(&duration),
            "--duration {duration} s is outside 1.6–26.6 s"
        );
        let panels = skillmem_lab::experiment::fig8ck::run(duration, seed)?;
        let summary = skillmem_lab::experiment::fig8ck::write(&panels, duration, seed, &out)?;
        println!("{summary}");
        eprintln!("wrote {}", out.join("fig8ck.csv").display());
        Ok(())
    }
}

/// Fig. 6: ILC-optimised feed-forward for shapes #1, #50, #100 at one
/// load, each played on all 100 shapes, beside zero feed-forward.
///
/// Writes DIR/fig6.csv (optimized_for,shape,mse; optimized_for = none
/// for zero feed-forward) and DIR/fig6.md.
#[derive(clap::Args, Clone)]
pub struct Fig6Args {
    /// Plant model (arm2).
    #[arg(long)]
    plant: Option<PlantKind>,
    /// Tip load, kg (0–2).
    #[arg(long, default_value_t = 1.0)]
    load: f64,
    /// What the PID's D term differentiates (measurement or error) [default: measurement].
    #[arg(long)]
    derivative: Option<skillmem_edge::cli::DerivativeArg>,
    /// Accepted for symmetry: the figure is small already.
    #[arg(long)]
    quick: bool,
    /// Output directory.
    #[arg(long, default_value = "out/fig6")]
    out: PathBuf,
}

impl Fig6Args {
    /// Runs the figure and writes its files.
    pub fn run(self) -> anyhow::Result<()> {
        let Fig6Args {
            plant,
            load,
            derivative,
            out,
            quick: _,
        } = self;
        check_plant("fig6", PlantKind::Arm2, plant)?;
        check_load(load)?;
        let arm = Arm2Config {
            derivative: derivative.map_or_else(Default::default, Into::into),
        };
        let start = Instant::now();
        eprintln!("fig6: ILC on shapes #1, #50, #100 at {load} kg, each played on 100 shapes");
        let result = skillmem_lab::experiment::fig6::run(load, &arm)?;
        let summary = skillmem_lab::experiment::fig6::write(&result, &out)?;
        println!("{summary}");
        eprintln!(
            "wrote {} in {:.1} s",
            out.join("fig6.csv").display(),
            start.elapsed().as_secs_f64()
        );
        Ok(())
    }
}

/// Fig. 8b: ILC alone on one Affetto task for every Gaussian window ×
/// gain factor of a grid (k_P = factor × 8 kPa/%).
///
/// Writes DIR/fig8b.csv (window,gain_factor,final_mse,rollouts,diverged)
/// and DIR/fig8b.md.
#[derive(clap::Args, Clone)]
pub struct Fig8bArgs {
    /// Plant model (affetto).
    #[arg(long)]
    plant: Option<PlantKind>,
    /// Shape index #1..#100.
    #[arg(long, default_value_t = 50)]
    shape: usize,
    /// Motion duration T, s (1.6–26.6).
    #[arg(long, default_value_t = 5.0)]
    duration: f64,
    /// Gaussian windows, control steps (comma-separated) [default: 5,10,20,40,80; --quick 10,20].
    #[arg(long, value_delimiter = ',')]
    windows: Vec<usize>,
    /// Gain factors (comma-separated) [default: 0.25,0.5,0.75,1,1.5,2; --quick 0.75,1.5].
    #[arg(long, value_delimiter = ',')]
    factors: Vec<f64>,
    /// Output directory.
    #[arg(long, default_value = "out/fig8b")]
    out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// A 2 × 2 grid instead of 5 × 6.
    #[arg(long)]
    quick: bool,
    /// The simulated arm's pneumatics, flow or smooth [default: flow].
    #[arg(long)]
    model: Option<skillmem_robots::plant::affetto::AffettoModel>,
    /// The ILC's delay method.
    #[command(flatten)]
    delay: super::DelayArgs,
}

impl Fig8bArgs {
    /// Runs the figure and writes its files.
    pub fn run(self) -> anyhow::Result<()> {
        let Fig8bArgs {
            plant,
            shape,
            duration,
            windows,
            factors,
            out,
            threads,
            quick,
            model,
            delay,
        } = self;
        check_plant("fig8b", PlantKind::Affetto, plant)?;
        let windows = given_or(windows, quick, &[5, 10, 20, 40, 80], &[10, 20]);
        let factors = given_or(
            factors,
            quick,
            &[0.25, 0.5, 0.75, 1.0, 1.5, 2.0],
            &[0.75, 1.5],
        );
        anyhow::ensure!(
            (1..=100).contains(&shape),
            "--shape must be 1..100, not {shape}"
        );
        let config = fig8b::Fig8bConfig {
            task: Task(vec![(shape - 1) as f64 / 99.0, duration]),
            windows,
            factors,
            model: model.unwrap_or_default(),
            delay_method: delay.delay_method,
        };
        let threads =
            threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
        let start = Instant::now();
        let total = config.windows.len() * config.factors.len();
        eprintln!("fig8b: {total} cells on {threads} threads");
        let done = std::sync::atomic::AtomicUsize::new(0);
        let (delay, cells) = fig8b::run(&config, threads, &|c| {
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            eprintln!(
                "  [{n}/{total}] window {}, factor {}: {:.4} × PIDF-only in {} rollouts{} ({:.1} s)",
                c.window,
                c.factor,
                c.final_mse / c.zero_mse,
                c.rollouts,
                if c.diverged { ", diverged" } else { "" },
                start.elapsed().as_secs_f64()
            );
        })?;
        let summary = fig8b::write(&config, delay, &cells, &out)?;
        println!("{summary}");
        eprintln!("wrote {}", out.join("fig8b.csv").display());
        Ok(())
    }
}
