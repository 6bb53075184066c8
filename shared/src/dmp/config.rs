//! DMP hyper-parameters (see the module doc of [`crate::dmp`]).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// DMP hyper-parameters shared by every DOF of a skill.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DmpConfig {
    /// Number of basis functions K per DOF (paper: 20).
    pub basis: usize,
    /// Spring constant `k_s` in 1/s² (typical 100; the damping is `2 √k_s`).
    pub k_s: f64,
    /// Basis width σ as a multiple of the centre spacing (typical 1.0).
    pub width_per_spacing: f64,
    /// Ridge λ of the encoding fit on the normalised columns (typical 1e-10;
    /// keep it tiny, see the module doc).
    pub fit_ridge: f64,
}

impl Default for DmpConfig {
    fn default() -> Self {
        Self {
            basis: 20,
            k_s: 100.0,
            width_per_spacing: 1.0,
            fit_ridge: 1e-10,
        }
    }
}

/// Why a DMP configuration was rejected.
#[derive(Debug, Error, PartialEq)]
pub enum DmpConfigError {
    /// Fewer than 2 basis functions.
    #[error("dmp.basis = {0}: at least 2 basis functions are needed")]
    TooFewBasis(usize),
    /// A parameter is not finite or not positive.
    #[error("dmp.{field} = {value}: must be finite and > 0")]
    NotPositive {
        /// Field name.
        field: &'static str,
        /// Value given.
        value: f64,
    },
    /// The semi-implicit Euler decode would be (nearly) unstable.
    #[error("dmp.k_s = {k_s} with a period of {period_s} s: √k_s·period = {product:.3} must be < 1 for a stable decode")]
    Unstable {
        /// Spring constant.
        k_s: f64,
        /// Control period.
        period_s: f64,
        /// √k_s · period.
        product: f64,
    },
}

impl DmpConfig {
    /// Damping `k_d = 2 √k_s` (critical damping), in 1/s.
    #[must_use]
    pub fn k_d(&self) -> f64 {
        2.0 * self.k_s.sqrt()
    }

    /// Number of parameters per DOF: K weights, `u₀`, `g`.
    #[must_use]
    pub fn params_per_dof(&self) -> usize {
        self.basis + 2
    }

    /// Checks the configuration for decoding at `period_s`.
    pub fn validate(&self, period_s: f64) -> Result<(), DmpConfigError> {
        if self.basis < 2 {
            return Err(DmpConfigError::TooFewBasis(self.basis));
        }
        for (field, value) in [
            ("k_s", self.k_s),
            ("width_per_spacing", self.width_per_spacing),
            ("period_s", period_s),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DmpConfigError::NotPositive { field, value });
            }
        }
        if !(self.fit_ridge.is_finite() && self.fit_ridge >= 0.0) {
            return Err(DmpConfigError::NotPositive {
                field: "fit_ridge",
                value: self.fit_ridge,
            });
        }
        let product = self.k_s.sqrt() * period_s;
        if product >= 1.0 {
            return Err(DmpConfigError::Unstable {
                k_s: self.k_s,
                period_s,
                product,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_at_50_and_30_hz_and_rejects_unstable() {
        let c = DmpConfig::default();
        assert!(c.validate(0.02).is_ok());
        assert!(c.validate(1.0 / 30.0).is_ok());
        assert!(matches!(
            c.validate(0.2),
            Err(DmpConfigError::Unstable { .. })
        ));
        let nan = DmpConfig {
            k_s: f64::NAN,
            ..DmpConfig::default()
        };
        assert!(nan.validate(0.02).is_err());
    }
}
