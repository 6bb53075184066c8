//! Fig. 7: bootstrapping the arm2 skill memory (paper §III-A): the
//! [`bootstrap`](super::bootstrap) protocol with the arm2 skill
//! ([`crate::skills::arm2`]): test set shapes #1, #25, #50, #75, #100 ×
//! loads 0, 1, 2 kg; training tasks shape #i, i uniform in 1..100, load
//! uniform in [0, 2] kg; MSE in rad².

use super::bootstrap::Figure;
use crate::skills::arm2::ARM2;

/// The figure: `fig7.csv`, `fig7_tasks.csv`, `fig7.md`.
pub const FIG7: Figure = Figure {
    name: "fig7",
    title: "Fig. 7 — arm2 bootstrapping",
    skill: &ARM2,
    samples: 15,
    quick: (2, 10),
};
