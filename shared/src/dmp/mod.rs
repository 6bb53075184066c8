//! Dynamic movement primitive (DMP) that encodes a feed-forward signal (paper eq. 1–2).
//!
//! One DMP per DOF acts on the feed-forward signal `u` itself:
//!
//! ```text
//! ü = k_s (g − u) − k_d u̇ + f(x, θ),      k_d = 2 √k_s   (critically damped)
//! x(t) = 1 − t / T                         (linear phase, paper §II-A)
//! f(x, θ) = Σₖ ψₖ(x) wₖ / Σₖ ψₖ(x),       ψₖ(x) = exp(−V (x − Cₖ)²)
//! ```
//!
//! with K basis functions whose centres `Cₖ = k / (K − 1)` are evenly spaced on
//! [0, 1] and whose width `V = 1 / (2 (σ_rel · h)²)` follows the spacing
//! `h = 1 / (K − 1)`. The paper's "ẋ = −αx" is a typo for the linear decay it
//! cites, and its eq. 2 lacks the square in the exponent.
//!
//! θ per DOF is `[w₀ … w_{K−1}, u₀, g]` ([`Theta`]): K forcing weights (units of
//! u / s²), the start value `u₀` and the goal `g` (units of u). The DMP starts
//! at rest: `u(0) = u₀`, `u̇(0) = 0`.
//!
//! **Decoding** integrates the DMP at the control period with semi-implicit
//! Euler ([`integrate`]). Because the DMP is linear in θ, the whole decode is a
//! matrix `D` (len × (K + 2)) with `u = D θ`; [`DmpMap`] precomputes it for one
//! (length, period), together with the regularised pseudo-inverse used by
//! **encoding**, the least-squares fit `θ = argmin ‖D θ − u‖² + λ ‖S θ‖²` (S the
//! column norms of D: columns are normalised and the ridge λ is tiny, because
//! a ridge scaled to the matrix trace shrank the weights and cost ~100× in
//! converged ILC error on the prototype). Re-encoding after an ILC update is
//! the ILC's Q-filter: it projects the update onto smooth signals.
//!
//! Stability of the decode needs `√k_s · period < 1` (checked by
//! [`DmpConfig::validate`]).

mod basis;
mod cache;
mod config;
mod integrate;
mod lead;
mod map;
mod theta;

pub use basis::Basis;
pub use cache::MapCache;
pub use config::{DmpConfig, DmpConfigError};
pub use integrate::integrate;
pub use lead::{shift, Lead};
pub use map::DmpMap;
pub use theta::{Theta, ThetaError};
