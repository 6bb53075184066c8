//! θ: the DMP parameters of every DOF of a feed-forward signal.
//!
//! Layout: DOF-major, `params_per_dof = K + 2` values per DOF,
//! `[w₀ … w_{K−1}, u₀, g]` (see [`crate::dmp`]). This is also the output vector
//! of the skill memory (N = DOF × (K + 2): 44 for arm2, 132 for Affetto).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// DMP parameters of all DOF, DOF-major.
///
/// Invariant: `values.len() == dof × per_dof`. Decoding checks it (a
/// message from the network with a short `values` is an error, not a θ
/// whose [`Theta::of_dof`] panics); finiteness is the receiver's check, so
/// that it can count and report it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ThetaParts")]
pub struct Theta {
    dof: usize,
    per_dof: usize,
    values: Vec<f64>,
}

/// Why a θ vector was rejected.
#[derive(Debug, Error, PartialEq)]
pub enum ThetaError {
    /// The vector length is not `dof × per_dof`.
    #[error("θ has {got} values, expected {dof} DOF × {per_dof} = {}", .dof.saturating_mul(*.per_dof))]
    Length {
        /// Values given.
        got: usize,
        /// DOF.
        dof: usize,
        /// Parameters per DOF.
        per_dof: usize,
    },
    /// A value is NaN or infinite.
    #[error("θ[{index}] = {value} is not finite")]
    NotFinite {
        /// Index of the value.
        index: usize,
        /// The value.
        value: f64,
    },
}

/// Theta as decoded, before its length is checked.
#[derive(Deserialize)]
struct ThetaParts {
    dof: usize,
    per_dof: usize,
    values: Vec<f64>,
}

impl TryFrom<ThetaParts> for Theta {
    type Error = ThetaError;

    fn try_from(p: ThetaParts) -> Result<Self, ThetaError> {
        if p.dof.checked_mul(p.per_dof) != Some(p.values.len()) {
            return Err(ThetaError::Length {
                got: p.values.len(),
                dof: p.dof,
                per_dof: p.per_dof,
            });
        }
        Ok(Self {
            dof: p.dof,
            per_dof: p.per_dof,
            values: p.values,
        })
    }
}

impl Theta {
    /// All-zero θ: decodes to a zero feed-forward signal.
    #[must_use]
    pub fn zeros(dof: usize, per_dof: usize) -> Self {
        Self {
            dof,
            per_dof,
            values: vec![0.0; dof * per_dof],
        }
    }

    /// θ from its flat DOF-major values; checks the length and finiteness.
    pub fn from_values(dof: usize, per_dof: usize, values: Vec<f64>) -> Result<Self, ThetaError> {
        if dof.checked_mul(per_dof) != Some(values.len()) {
            return Err(ThetaError::Length {
                got: values.len(),
                dof,
                per_dof,
            });
        }
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ThetaError::NotFinite { index, value });
        }
        Ok(Self {
            dof,
            per_dof,
            values,
        })
    }

    /// Number of DOF.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Parameters per DOF (K + 2).
    #[must_use]
    pub fn per_dof(&self) -> usize {
        self.per_dof
    }

    /// The parameters of DOF `j`.
    #[must_use]
    pub fn of_dof(&self, j: usize) -> &[f64] {
        &self.values[j * self.per_dof..(j + 1) * self.per_dof]
    }

    /// The parameters of DOF `j`, mutable.
    pub fn of_dof_mut(&mut self, j: usize) -> &mut [f64] {
        &mut self.values[j * self.per_dof..(j + 1) * self.per_dof]
    }

    /// All values, DOF-major.
    #[must_use]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// True when every value is zero (the untrained skill memory's output).
    #[must_use]
    pub fn is_zero(&self) -> bool {
        self.values.iter().all(|v| *v == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validates_length_and_finiteness() {
        assert!(Theta::from_values(2, 22, vec![0.0; 44]).is_ok());
        assert!(matches!(
            Theta::from_values(2, 22, vec![0.0; 43]),
            Err(ThetaError::Length { got: 43, .. })
        ));
        let mut v = vec![0.0; 44];
        v[7] = f64::INFINITY;
        assert!(matches!(
            Theta::from_values(2, 22, v),
            Err(ThetaError::NotFinite { index: 7, .. })
        ));
    }

    /// The layout of `Theta` with nothing checked, to forge bad ones.
    #[derive(Serialize)]
    struct Forged {
        dof: usize,
        per_dof: usize,
        values: Vec<f64>,
    }

    #[test]
    fn decoding_refuses_a_length_that_is_not_dof_times_per_dof() {
        let json = |f: &Forged| serde_json::to_vec(f).expect("json");
        let good = Forged {
            dof: 2,
            per_dof: 3,
            values: vec![1.0; 6],
        };
        let t: Theta = serde_json::from_slice(&json(&good)).expect("a consistent θ decodes");
        assert_eq!(t.of_dof(1), &[1.0; 3]);
        for (dof, per_dof, n) in [(2, 22, 0), (2, 22, 43), (1, 3, 4), (usize::MAX, 2, 2)] {
            let bad = Forged {
                dof,
                per_dof,
                values: vec![0.0; n],
            };
            let err = serde_json::from_slice::<Theta>(&json(&bad)).expect_err("refused");
            assert!(
                err.to_string().contains(&format!("θ has {n} values")),
                "{err}"
            );
        }
    }
}
