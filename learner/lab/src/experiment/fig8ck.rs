//! Fig. 8c–k: Affetto's hand path for three shapes with zero feed-forward,
//! and with θ = PS(τ) after 2 and after 20 training samples (paper §III-B):
//! the [`paths`] protocol with the Affetto skill.
//!
//! The memory learns fig9's random training tasks (seeded by `--seed`);
//! shapes #1, #50, #100 at the duration `--duration` are shown. The hand's
//! path is the kinematic chain applied to the joint angles the PIDF saw
//! (after the sensor filter). Outputs in `--out`:
//!
//! * `fig8ck.csv` — `shape,samples,kind,t,x,y,z`, one row per control sample
//!   (`kind` ∈ `target`, `zero`, `learned`; `samples` 0 for target and zero;
//!   the hand in m, base frame: x forward, y left, z up; the paths lie in the
//!   plane x = 0.20 m);
//! * `fig8ck.md` — the hand's RMS distance from the target per panel, in mm;
//! * `fig8ck.svg`, `fig8ck.png` — the 3 × 3 panel in the paths' plane (y
//!   left, z up, seen from the front): rows zero feed-forward, 2 and 20
//!   samples; columns the shapes.

use std::path::Path;

use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::task::Task;

use super::bootstrap::splitmix64;
use super::paths::{self, PathSpec};
pub use super::paths::{Panel, SHAPES};
use crate::skills::affetto::{affetto_spec, sample};

/// The sample counts of the panel's learned rows.
pub const SAMPLES: [usize; 2] = [2, 20];

/// Runs the figure: the memory seeded by `seed`, tasks of `duration_s`.
pub fn run(duration_s: f64, seed: u64) -> anyhow::Result<Vec<Panel>> {
    let robot = AffettoRobot::default();
    let hand = robot.clone();
    paths::run(PathSpec {
        spec: affetto_spec(splitmix64(seed)),
        robot,
        sample,
        task: &|i| Task(vec![ShapeFamily::shape_of_index(i), duration_s]),
        point: &|q| hand.hand_of_percent(q).to_vec(),
        samples: &SAMPLES,
        seed,
    })
}

/// Writes `fig8ck.csv`, `fig8ck.md` and the plot into `dir`; returns the summary.
pub fn write(panels: &[Panel], duration_s: f64, seed: u64, dir: &Path) -> anyhow::Result<String> {
    paths::write(
        panels,
        "fig8ck",
        &["x", "y", "z"],
        [1, 2],
        &format!("Fig. 8c–k — Affetto hand paths, T = {duration_s} s (memory seed {seed})"),
        &SAMPLES,
        dir,
    )
}
