//! Fig. 9: bootstrapping the Affetto skill memory (paper §III-B): the
//! [`bootstrap`](super::bootstrap) protocol with the Affetto skill
//! ([`crate::skills::affetto`]): test set shapes #1, #50, #100 × durations
//! 1.6, 8, 20 s; training tasks shape #i, i uniform in 1..100, duration
//! uniform in [1.6, 26.6] s; MSE in %² of the joint ranges.

use super::bootstrap::Figure;
use crate::skills::affetto::AFFETTO;

/// The figure: `fig9.csv`, `fig9_tasks.csv`, `fig9.md`.
pub const FIG9: Figure = Figure {
    name: "fig9",
    title: "Fig. 9 — Affetto bootstrapping",
    skill: &AFFETTO,
    samples: 30,
    quick: (2, 6),
};
