//! `skillmem-learner experiment fig7|fig9`: a bootstrapping figure, in
//! process or over spawned edges ([`skillmem_lab::experiment::bootstrap`]).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::ValueEnum;
use skillmem_lab::experiment::bootstrap::{self, Figure, RunnerFactory};
use skillmem_lab::service::edges::{EdgeLink, EdgePool, PooledRunner};
use skillmem_lab::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_robots::kind::{PlantConfig, PlantKind};
use skillmem_shared::msg::NodeId;
use skillmem_transport::{Node, ZenohConfig};

use super::check_plant;

/// The flags of a bootstrapping experiment (fig7).
#[derive(clap::Args, Clone)]
pub struct BootstrapArgs {
    /// Plant model (fig7: arm2; fig9: affetto).
    #[arg(long)]
    plant: Option<PlantKind>,
    /// arm2: what the PID's D term differentiates (measurement or error)
    /// [default: measurement].
    #[arg(long)]
    derivative: Option<skillmem_edge::cli::DerivativeArg>,
    /// Repetitions (each with its own seed for task order and hidden
    /// weights) [default: 10, the paper's; 2 with --quick].
    #[arg(long)]
    reps: Option<usize>,
    /// Training samples consolidated per repetition [default: the paper's,
    /// fig7 15, fig9 30; with --quick 10 and 6].
    #[arg(long)]
    samples: Option<usize>,
    /// Master seed (11: never used to choose a setting).
    #[arg(long, default_value_t = 11)]
    seed: u64,
    /// A small run (tests, CI, a first look): fewer repetitions and
    /// samples, one oracle run per test task.
    #[arg(long)]
    quick: bool,
    /// Output directory [default: out/<figure>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// ILC stop tolerance, absolute joint MSE in the skill's unit (default: the skill's).
    #[arg(long)]
    tolerance: Option<f64>,
    /// The ILC update law: pd (the paper's eq. 3) or lifted [default: the skill's, pd].
    #[arg(long)]
    law: Option<super::ilc::LawArg>,
    /// The stop rule's stall rule: stop after this many rollouts without
    /// --min-gain progress of the best MSE [default: the skill's, 2].
    #[arg(long)]
    patience: Option<usize>,
    /// The stall rule's relative progress that counts [default: the skill's, arm2 0.1, Affetto 0.03].
    #[arg(long)]
    min_gain: Option<f64>,
    /// The paper's memory: every task axis scaled linearly into [−1, 1],
    /// H = 50, λ = 1e-3, no lead (Affetto's default takes ln T and 1/T as
    /// inputs, λ = 0.3, a lead of 333 ms; arm2's makes the load a factor, θ
    /// affine in it).
    #[arg(long)]
    linear_input: bool,
    /// fig9: the duration's memory input, linear, log or log-reciprocal (ln T
    /// and 1/T, two inputs) [default: the skill's, log-reciprocal]; after --linear-input.
    #[arg(long)]
    duration_input: Option<skillmem_shared::task::AxisScale>,
    /// The memory's hidden units H [default: the skill's].
    #[arg(long)]
    hidden: Option<usize>,
    /// The memory's ridge λ [default: the skill's].
    #[arg(long)]
    ridge: Option<f64>,
    /// The memory's lead, ms: θ kept in the reference's time, delayed by it
    /// (0: none, θ as played, the paper's) [default: the skill's, Affetto
    /// 333, arm2 0].
    #[arg(long, value_name = "MS")]
    lead_ms: Option<f64>,
    /// Scales the skill's ILC gains k_P, k_D (training and oracle) [default: 1].
    #[arg(long)]
    ilc_gain_scale: Option<f64>,
    /// The DMP's basis functions per DOF, 2–256 (θ has B + 2 per DOF;
    /// training, oracle and the rollouts alike) [default: the skill's, 20,
    /// the paper's].
    #[arg(long, value_name = "B", value_parser = clap::value_parser!(u16).range(2..=256))]
    basis: Option<u16>,
    /// The stop rule's floor rule: stop a training task once its best MSE is
    /// within (1 + M) × the least MSE ILC reached on its 3 nearest
    /// consolidated tasks [default: the skill's, arm2 0.25, Affetto 0.5].
    #[arg(long, value_name = "M")]
    floor_margin: Option<f64>,
    /// The ILC's delay method.
    #[command(flatten)]
    delay: super::DelayArgs,
    /// The stop rule before issue 15: 3 rollouts without 1 % progress, no
    /// floor rule (the skills' defaults: 2 without 10 % and a floor margin
    /// of 0.25 on arm2, 2 without 3 % and 0.5 on Affetto);
    /// --patience, --min-gain and --floor-margin apply after it.
    #[arg(long)]
    legacy_stop: bool,
    /// Independent ILC runs from zero feed-forward per test task in the
    /// oracle; the run whose best θ replays lowest (3 rollouts) is the
    /// task's oracle, replayed 10 times afresh (N = 1: its θ replayed 10
    /// times, no choice) [default: 3; 1 with --quick].
    #[arg(long, value_name = "N",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100))]
    oracle_runs: Option<usize>,
    /// fig9: the simulated Affetto's settings (in this process; spawned
    /// edges run their own default plant).
    #[command(flatten)]
    arm: super::ArmArgs,
    /// Edge processes to run the rollouts on (0: in this process).
    #[arg(long, default_value_t = 0)]
    edges: usize,
    /// Learner port on 127.0.0.1 when --edges > 0; the edges use the next ones.
    #[arg(long, default_value_t = 7460)]
    port: u16,
    /// Edge program (e.g. target/release/skillmem-edge); default: this binary's edge-worker.
    #[arg(long)]
    edge_bin: Option<PathBuf>,
    /// Record every rollout and task into DIR/<figure>.mcap (JSON messages with schemas).
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    /// Keep each repetition's memory as a `--memory` directory, DIR/rep<r>
    /// (absent or empty; `memory inspect`, `memory predict` and Python's
    /// `skillmem.Memory.open` read it).
    #[arg(long, value_name = "DIR")]
    save_memory: Option<PathBuf>,
}

impl BootstrapArgs {
    /// Runs `figure` in process or over spawned edges and writes its reports.
    pub fn run(self, figure: &Figure) -> anyhow::Result<()> {
        let args = self;
        let BootstrapArgs {
            plant,
            derivative,
            reps,
            samples,
            seed,
            quick,
            out,
            threads,
            tolerance,
            law,
            patience,
            min_gain,
            linear_input,
            duration_input,
            hidden,
            ridge,
            lead_ms,
            ilc_gain_scale,
            basis,
            floor_margin,
            delay,
            legacy_stop,
            oracle_runs,
            arm,
            edges,
            port,
            edge_bin,
            record,
            save_memory,
        } = args;
        let skill = figure.skill;
        check_plant(figure.name, skill.plant, plant)?;
        let (reps, samples) = if quick {
            (
                reps.unwrap_or(figure.quick.0),
                samples.unwrap_or(figure.quick.1),
            )
        } else {
            (reps.unwrap_or(10), samples.unwrap_or(figure.samples))
        };
        anyhow::ensure!(reps > 0, "--reps must be at least 1");
        if let Some(f) = ilc_gain_scale {
            anyhow::ensure!(
                f > 0.0 && f.is_finite(),
                "--ilc-gain-scale must be positive, not {f}"
            );
        }
        if let Some(m) = floor_margin {
            anyhow::ensure!(
                m >= 0.0 && m.is_finite(),
                "--floor-margin must be ≥ 0, not {m}"
            );
        }
        if let Some(ms) = lead_ms {
            anyhow::ensure!(
                (0.0..=skillmem_shared::model_check::MAX_LEAD_S * 1e3).contains(&ms),
                "--lead-ms must lie in 0..={} ms, not {ms}",
                skillmem_shared::model_check::MAX_LEAD_S * 1e3
            );
        }
        anyhow::ensure!(
            derivative.is_none() || skill.plant == PlantKind::Arm2,
            "--derivative sets arm2's PID; {} runs on {}",
            figure.name,
            skill.plant
        );
        let recorder = match &record {
            Some(dir) => Some(skillmem_lab::record::Recorder::create(
                &dir.join(format!("{}.mcap", figure.name)),
                skill.name,
            )?),
            None => None,
        };
        arm.check(skill.plant)?;
        delay.check(&(skill.spec)(0))?;
        anyhow::ensure!(
            edges == 0 || !arm.any(),
            "--model, --plant-seed, --start-integrator and --friction-scale run in this process; spawned edges (--edges) run their own default plant"
        );
        let mut plant_config = PlantConfig::of(skill.plant);
        if let (Some(d), PlantConfig::Arm2(arm)) = (derivative, &mut plant_config) {
            arm.derivative = d.into();
        }
        arm.apply(&mut plant_config);
        let out = out.unwrap_or_else(|| PathBuf::from("out").join(figure.name));
        let threads = threads
            .unwrap_or_else(|| {
                if edges > 0 {
                    edges
                } else {
                    std::thread::available_parallelism().map_or(1, usize::from)
                }
            })
            .min(reps);
        let config = bootstrap::BootstrapConfig {
            reps,
            samples,
            seed,
            tolerance_mse: tolerance,
            law: law.map(super::ilc::LawArg::law),
            stall: match (patience, min_gain) {
                (None, None) => None,
                (p, g) => {
                    let spec = (skill.spec)(0).ilc.stop;
                    Some((p.unwrap_or(spec.patience), g.unwrap_or(spec.min_gain)))
                }
            },
            linear_input,
            duration_scale: duration_input,
            hidden,
            ridge,
            lead_s: lead_ms.map(|ms| ms / 1e3),
            ilc_gain_scale,
            basis: basis.map(usize::from),
            floor_margin,
            delay_method: delay.delay_method,
            legacy_stop,
            memory_dir: save_memory,
            oracle_runs: oracle_runs.unwrap_or(if quick { 1 } else { bootstrap::ORACLE_RUNS }),
        };
        let start = Instant::now();
        eprintln!(
        "{}: {reps} repetitions × {samples} samples on {threads} threads, {edges} edge processes",
        figure.name
    );
        // With edges: a learner node, K edge processes, a pool of idle edges.
        let remote = if edges > 0 {
            let node = Arc::new(Node::open(&ZenohConfig::loopback(port, &[]))?);
            let link = EdgeLink::new(node, NodeId::new(skill.name)?, Duration::from_secs(60))?;
            let program = match edge_bin.clone() {
                Some(p) => EdgeProgram::skillmem_edge(p),
                None => EdgeProgram::this_executable()?,
            }
            .with_plant(skill.plant);
            let program = match derivative {
                Some(d) => {
                    let name = d
                        .to_possible_value()
                        .map_or_else(|| "measurement".to_string(), |v| v.get_name().to_string());
                    program.with_args(&["--derivative", &name])
                }
                None => program,
            };
            let procs = EdgeProcesses::spawn(&program, "edge-", edges, port + 1, port, "max")?;
            let live = link.wait_for_edges(edges, Duration::from_secs(60));
            anyhow::ensure!(
                live.len() >= edges,
                "only {} of {edges} edges came up",
                live.len()
            );
            Some((link, EdgePool::new(live), procs))
        } else {
            None
        };
        let dmp = skill.dmp(config.basis);
        let factory: Box<RunnerFactory<'_>> = match &remote {
            Some((link, pool, _)) => Box::new(move || {
                Box::new(PooledRunner {
                    link: link.clone(),
                    pool: pool.clone(),
                    dmp: dmp.clone(),
                })
            }),
            None => bootstrap::in_process(figure, &plant_config, config.basis)?,
        };
        // The oracle: cached in the output folder for these settings.
        // The key names every setting the oracle runs with: the skill's whole
        // oracle spec (law, gains, window, DMP, delay method, probe), the plant's
        // model and PID law, the edges and this build's version; v4 since the
        // probe's bump doubled (a setting of the code, not of the spec), v5 since
        // an oracle takes several runs per task, v6 since it records its chosen
        // one, v7 since the chosen θ is replayed ten times.
        let oracle_key = format!(
            "{} oracle v7, {} runs, {} + {} replays ({}): {:?}; Affetto {:?}, derivative {:?}, {edges} edges{}",
            figure.name,
            config.oracle_runs,
            bootstrap::ORACLE_REPLAYS,
            bootstrap::ORACLE_FRESH_REPLAYS,
            env!("CARGO_PKG_VERSION"),
            bootstrap::oracle_spec(
                figure,
                config.law,
                config.ilc_gain_scale,
                config.basis,
                config.delay_method
            ),
            plant_config.affetto_arm(),
            match plant_config {
                PlantConfig::Arm2(arm) => arm.derivative,
                _ => Default::default(),
            },
            edge_bin
                .as_ref()
                .map_or(String::new(), |p| format!(" ({})", p.display())),
        );
        let oracle = bootstrap::oracle_cached(
            figure,
            &config,
            &(skill.test_set)(),
            factory.as_ref(),
            &out.join("oracle.json"),
            &oracle_key,
            &|m| eprintln!("{}: {m}", figure.name),
        )?;
        let bar = task_bar((reps * samples) as u64, "training tasks");
        let result = bootstrap::run_with(
            figure,
            &config,
            threads,
            factory.as_ref(),
            &|r| {
                let rollouts: usize = r.tasks.iter().map(|t| t.rollouts).sum();
                // `suspend` prints whether or not the bar is shown (a hidden
                // bar's `println` prints nothing).
                bar.suspend(|| {
                    eprintln!(
                        "  rep {} done after {:.1} s: {} ILC rollouts, final test_mse {:.3e}",
                        r.rep,
                        start.elapsed().as_secs_f64(),
                        rollouts,
                        r.test_mse.last().copied().unwrap_or(f64::NAN)
                    );
                });
            },
            &|| bar.inc(1),
            bootstrap::RunWith {
                recorder: recorder.as_ref(),
                oracle: Some(oracle),
            },
        )?;
        bar.finish_and_clear();
        if let Some(r) = recorder {
            r.finish_and_report()?;
        }
        let summary = bootstrap::write(&result, &out)?;
        println!("{summary}");
        eprintln!(
            "wrote {} in {:.1} s",
            out.join(format!("{}.csv", figure.name)).display(),
            start.elapsed().as_secs_f64()
        );
        Ok(())
    }
}

/// A progress bar with ETA on stderr (plain lines when it is not a terminal).
fn task_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {what}, ETA {{eta}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}
