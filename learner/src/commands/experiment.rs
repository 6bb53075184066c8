//! `skillmem-learner experiment …`: the experiments' command group.

use std::path::PathBuf;

use clap::Subcommand;
use skillmem_lab::experiment::fig7::FIG7;
use skillmem_lab::experiment::fig9::FIG9;

/// An experiment.
#[derive(Subcommand)]
pub enum Experiment {
    /// How hard a plant is on its skill's test set: feedback-only MSE,
    /// rollout-to-rollout scatter (repeat_mse), oscillation, and the delay
    /// probe's two readings (pulse delay, correlation lag).
    ///
    /// Writes DIR/plant.csv (shape,duration_s,pidf_mse,repeat_mse) and DIR/plant.md.
    Plant(super::plant::PlantArgs),
    /// The memory's representation by cross-validation on converged samples
    /// of tuning seeds.
    ///
    /// Writes DIR/memory.csv, DIR/memory.md and the cache DIR/dataset.json.
    Memory(super::memory::MemoryArgs),
    /// ILC alone on one task from zero feed-forward: the MSE of every
    /// rollout, with the skill's stop rule or for exactly --rollouts.
    ///
    /// Writes DIR/ilc.csv (rollout,mse,ratio_to_first) and DIR/ilc.md.
    Ilc(super::ilc::IlcArgs),
    /// Fig. 7: test error with θ = PS(τ) and ILC rollouts per training task,
    /// as samples are consolidated into the skill memory.
    ///
    /// Writes DIR/fig7.csv (rep,n,test_mse,zero_ffwd_mse,rollouts,oracle_mse),
    /// DIR/fig7_tasks.csv and DIR/fig7.md.
    Fig7(super::bootstrap::BootstrapArgs),
    /// Fig. 9: the same protocol on the simulated Affetto arm (6 joints,
    /// PIDF, τ = shape × duration; MSE in %² of the joint ranges).
    ///
    /// Writes DIR/fig9.csv (rep,n,test_mse,zero_ffwd_mse,rollouts,oracle_mse),
    /// DIR/fig9_tasks.csv (with the delay used per task) and DIR/fig9.md.
    Fig9(super::bootstrap::BootstrapArgs),
    /// Every figure (fig5, fig6, fig7, fig8b, fig8ck, fig9) at the paper's
    /// protocol into DIR/<figure>/, and DIR/index.md linking them.
    Paper {
        /// Small sizes: a smoke run of every figure (about a minute here in a dev build).
        #[arg(long)]
        quick: bool,
        /// Output directory.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
    },
    /// Fig. 5c–k: the arm2 tip's path on shapes #1, #50, #100 at one load:
    /// target, zero feed-forward, and PS(τ) after 2 and after 10 samples.
    ///
    /// Writes DIR/fig5.csv (shape,samples,kind,t,x,y; x, y in m) and DIR/fig5.md.
    Fig5(super::figures::Fig5Args),
    /// Fig. 6: ILC-optimised feed-forward for shapes #1, #50, #100 at one
    /// load, each played on all 100 shapes, beside zero feed-forward.
    ///
    /// Writes DIR/fig6.csv (optimized_for,shape,mse; optimized_for = none
    /// for zero feed-forward) and DIR/fig6.md.
    Fig6(super::figures::Fig6Args),
    /// Fig. 8c–k: Affetto's hand path on shapes #1, #50, #100: target, zero
    /// feed-forward, and PS(τ) after 2 and after 20 samples.
    ///
    /// Writes DIR/fig8ck.csv (shape,samples,kind,t,x,y,z; m) and DIR/fig8ck.md.
    Fig8ck(super::figures::Fig8ckArgs),
    /// Fig. 8b: ILC alone on one Affetto task for every Gaussian window ×
    /// gain factor of a grid (k_P = factor × 8 kPa/%).
    ///
    /// Writes DIR/fig8b.csv (window,gain_factor,final_mse,rollouts,diverged)
    /// and DIR/fig8b.md.
    Fig8b(super::figures::Fig8bArgs),
}

impl Experiment {
    /// Runs the experiment.
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            Experiment::Paper { quick, out } => super::paper::run(&out, quick),
            Experiment::Plant(args) => args.run(),
            Experiment::Memory(args) => args.run(),
            Experiment::Ilc(args) => args.run(),
            Experiment::Fig7(args) => args.run(&FIG7),
            Experiment::Fig9(args) => args.run(&FIG9),
            Experiment::Fig5(args) => args.run(),
            Experiment::Fig6(args) => args.run(),
            Experiment::Fig8ck(args) => args.run(),
            Experiment::Fig8b(args) => args.run(),
        }
    }
}
