//! The paper's experiments (README.md, "Reproducing the paper").
//!
//! * [`bootstrap`] — the bootstrapping protocol of Fig. 7 and Fig. 9, for any
//!   skill; [`fig7`] is its arm2 configuration, [`fig9`] its Affetto one;
//! * [`fig5`] — arm2 tip paths with zero feed-forward and PS(τ) after 2 and 10 samples;
//! * [`fig6`] — one optimised arm2 feed-forward played on all 100 shapes;
//! * [`fig8ck`] — Affetto hand paths with zero feed-forward and PS(τ) after 2 and 20 samples;
//! * [`fig8b`] — the ILC grid search on one Affetto task (window × gain);
//! * [`ilc`] — ILC alone on one task from zero feed-forward, with its stop rule or for a fixed count;
//! * [`memory_cv`] — the memory's representation chosen by cross-validation on converged samples;
//! * [`plant`] — how hard a plant is: feedback-only MSE, rollout-to-rollout scatter, oscillation and the delay probe's two readings on the test set;
//! * [`paths`] — the protocol of the path figures (fig5, fig8ck), for any robot;
//! * [`replay`] — the replay distribution of one θ and the expected least of k draws from it;
//! * [`pool`] — independent jobs on a few threads, results in order;
//! * [`local`] — the in-process runner: the one place where the learner runs
//!   robot models itself (through `skillmem-robots`: plants, controllers and
//!   the job builder, no processes), so experiments need no edges. The
//!   learner service stays robot-agnostic.

pub mod bootstrap;
pub mod fig5;
pub mod fig6;
pub mod fig7;
pub mod fig8b;
pub mod fig8ck;
pub mod fig9;
pub mod ilc;
pub mod local;
pub mod memory_cv;
pub mod paths;
pub mod plant;
pub mod pool;
pub mod replay;

use skillmem_shared::task::Task;

use crate::delay::DelayMethod;
use crate::skill::SkillSpec;

/// Sets `spec`'s ILC delay method, refused (naming `--delay-method`) for a
/// skill that cannot use it ([`SkillSpec::set_delay_method`]).
pub fn set_delay_method(spec: &mut SkillSpec, method: DelayMethod) -> anyhow::Result<()> {
    spec.set_delay_method(method)
        .map_err(|e| anyhow::anyhow!("--delay-method: {e}"))
}

/// τ as `(0.495, 1.6)`: three decimals, trailing zeros dropped.
#[must_use]
pub fn task_text(task: &Task) -> String {
    let axes: Vec<String> = task
        .0
        .iter()
        .map(|x| {
            let s = format!("{x:.3}");
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        })
        .collect();
    format!("({})", axes.join(", "))
}
