//! Fig. 5c–k: the arm2 tip's path for three shapes with zero feed-forward,
//! and with θ = PS(τ) after 2 and after 10 training samples (paper §III-A):
//! the [`paths`] protocol with the arm2 skill.
//!
//! The memory learns fig7's random training tasks (seeded by `--seed`);
//! shapes #1, #50 and #100 at the load `--load` are shown. Outputs in `--out`:
//!
//! * `fig5.csv` — `shape,samples,kind,t,x,y`, one row per control sample:
//!   `kind` ∈ `target` (the reference's tip), `zero` (zero feed-forward),
//!   `learned` (PS(τ) after `samples` samples; `samples` is 0 for the other
//!   two), `t` in s, `x`, `y` the tip in m (shoulder at the origin, y up);
//! * `fig5.md` — the tip's RMS distance from the target per panel, in mm;
//! * `fig5.svg`, `fig5.png` — the 3 × 3 panel: rows zero feed-forward, 2 and
//!   10 samples; columns the shapes; target dashed, played solid.

use std::path::Path;

use skillmem_robots::plant::arm2::forward;
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::task::Task;

use super::bootstrap::splitmix64;
use super::paths::{self, PathSpec};
pub use super::paths::{Panel, SHAPES};
use crate::skills::arm2::{arm2_spec, sample};

/// The sample counts of the panel's learned rows.
pub const SAMPLES: [usize; 2] = [2, 10];

/// Runs the figure: the memory seeded by `seed`, the load `load_kg`, with `robot`.
pub fn run(robot: Arm2Robot, load_kg: f64, seed: u64) -> anyhow::Result<Vec<Panel>> {
    let l = robot.link_lengths();
    paths::run(PathSpec {
        spec: arm2_spec(splitmix64(seed)),
        robot,
        sample,
        task: &|i| Task(vec![ShapeFamily::shape_of_index(i), load_kg]),
        point: &|q| forward([q[0], q[1]], l).to_vec(),
        samples: &SAMPLES,
        seed,
    })
}

/// Writes `fig5.csv`, `fig5.md` and the plot into `dir`; returns the summary.
pub fn write(panels: &[Panel], load_kg: f64, seed: u64, dir: &Path) -> anyhow::Result<String> {
    paths::write(
        panels,
        "fig5",
        &["x", "y"],
        [0, 1],
        &format!("Fig. 5c–k — arm2 tip paths at {load_kg} kg (memory seed {seed})"),
        &SAMPLES,
        dir,
    )
}
