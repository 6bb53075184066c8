//! What an edge checks of a model version before it uses it.
//!
//! A model arrives from the network; an edge computes PS(τ) from it and
//! plays the result on a robot. [`ElmModel::check`] accepts it only if it
//! is a model *of this edge's skill* that decodes to θ of the robot's
//! shape: the skill name, θ's DOF and values per DOF against the robot and
//! the model's own DMP, the DMP within bounds, the task space the robot's,
//! every array of the size it must have, the input weights exactly those of
//! their recorded seed (they are not learnt, so any other value is
//! corruption or forgery), every value finite and β within
//! [`MAX_ABS_BETA`]. Which versions and sessions to follow is the edge's
//! business (`edge/src/follow.rs`).

use thiserror::Error;

use crate::dmp::DmpConfig;
use crate::model::{ElmInput, ElmModel};
use crate::task::TaskSpace;

/// Largest |β| accepted: far above what a memory learns (|θ| of a few
/// thousand at most for kPa-scaled Affetto weights), far below what
/// overflows a readout.
pub const MAX_ABS_BETA: f64 = 1e9;
/// Most hidden units accepted (the paper: 50).
pub const MAX_HIDDEN: usize = 4096;

/// Most lead a model may carry, s (a delay far beyond any loop's).
pub const MAX_LEAD_S: f64 = 2.0;
/// Shortest control period a model's lead may assume, s (10 kHz).
pub const MIN_LEAD_PERIOD_S: f64 = 1e-4;
/// Most samples of the rollouts a model's lead shifts (Affetto's longest
/// task has 828 at 30 Hz, arm2's 200).
pub const MAX_LEAD_SAMPLES: usize = 100_000;
/// Most DMP basis functions accepted (the paper: 20).
pub const MAX_BASIS: usize = 256;

/// What the receiving edge expects.
#[derive(Clone, Copy, Debug)]
pub struct Expected<'a> {
    /// Its skill.
    pub skill: &'a str,
    /// Its robot's DOF.
    pub dof: usize,
    /// Its robot's task space.
    pub space: &'a TaskSpace,
}

/// Why a model was refused; [`ModelRejection::reason`] is its key in an
/// edge's `rejected` counts.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ModelRejection {
    /// Another skill's model.
    #[error("model of skill {got:?}, this edge runs {want:?}")]
    Skill {
        /// In the model.
        got: String,
        /// The edge's.
        want: String,
    },
    /// Sizes that do not fit the robot or each other.
    #[error("model shape: {0}")]
    Shape(String),
    /// A NaN or infinity.
    #[error("model {0} is not finite")]
    NotFinite(&'static str),
    /// β beyond [`MAX_ABS_BETA`].
    #[error("model β has |β| = {0:e} > {MAX_ABS_BETA:e}")]
    Magnitude(f64),
    /// Input weights that are not those of their seed.
    #[error("model input weights are not those of seed {0}")]
    Weights(u64),
}

impl ModelRejection {
    /// The key of its count.
    #[must_use]
    pub fn reason(&self) -> &'static str {
        match self {
            Self::Skill { .. } => "skill",
            Self::Shape(_) => "shape",
            Self::NotFinite(_) => "not_finite",
            Self::Magnitude(_) => "magnitude",
            Self::Weights(_) => "weights",
        }
    }
}

/// A DMP an edge may build jobs with: 2..=[`MAX_BASIS`] basis functions
/// (the job's buffers grow with them), every parameter finite and > 0.
/// Shared by the model and the command checks.
///
/// # Errors
/// What is out of bounds, in words.
pub fn check_dmp(dmp: &DmpConfig) -> Result<(), String> {
    if !(2..=MAX_BASIS).contains(&dmp.basis) {
        return Err(format!("dmp.basis = {} outside 2..={MAX_BASIS}", dmp.basis));
    }
    let params = [
        ("k_s", dmp.k_s),
        ("width_per_spacing", dmp.width_per_spacing),
        ("fit_ridge", dmp.fit_ridge),
    ];
    match params.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        Some((name, v)) => Err(format!("dmp.{name} = {v}: must be finite and > 0")),
        None => Ok(()),
    }
}

fn finite(v: &[f64], what: &'static str) -> Result<(), ModelRejection> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ModelRejection::NotFinite(what))
    }
}

impl ElmModel {
    /// Accepts the model only if it fits `expected` (module doc).
    ///
    /// # Errors
    /// The first check that fails.
    pub fn check(&self, expected: &Expected<'_>) -> Result<(), ModelRejection> {
        let shape = |m: String| Err(ModelRejection::Shape(m));
        if self.skill != expected.skill {
            return Err(ModelRejection::Skill {
                got: self.skill.clone(),
                want: expected.skill.to_string(),
            });
        }
        let dmp = &self.dmp;
        check_dmp(dmp).map_err(ModelRejection::Shape)?;
        if self.dof != expected.dof || self.per_dof != dmp.params_per_dof() {
            return shape(format!(
                "θ of {} × {}, the robot takes {} × {}",
                self.dof,
                self.per_dof,
                expected.dof,
                dmp.params_per_dof()
            ));
        }
        if let Some(lead) = &self.lead {
            lead.check().map_err(ModelRejection::Shape)?;
            if lead.seconds > MAX_LEAD_S {
                return shape(format!(
                    "a lead of {} s, above {MAX_LEAD_S} s",
                    lead.seconds
                ));
            }
            if lead
                .duration_axis
                .is_some_and(|a| a >= expected.space.dim())
            {
                return shape("a lead's duration axis outside the task space".into());
            }
            // The longest rollout the lead would decode and fit (a DMP map
            // of that many samples per prediction): bounded, as the basis is.
            let motion = lead
                .duration_axis
                .and_then(|a| expected.space.axes().get(a))
                .map_or(0.0, |axis| axis.high.max(0.0));
            let len = (lead.fixed_s + motion) / lead.period_s;
            if !(lead.period_s >= MIN_LEAD_PERIOD_S && len <= MAX_LEAD_SAMPLES as f64) {
                return shape(format!(
                    "a lead over rollouts of {len:.0} samples of {} s (at most {MAX_LEAD_SAMPLES} of ≥ {MIN_LEAD_PERIOD_S} s)",
                    lead.period_s
                ));
            }
        }
        let input = &self.input;
        // The same axes and bounds; each axis' scale is the memory's own
        // representation (linear, log or log-reciprocal), which the model
        // carries — and must suit its bounds (a log of 0 would make every
        // prediction fail; a decoded space skips `TaskSpace::new`'s check).
        if !input.space().same_axes(expected.space) {
            return shape("another task space".into());
        }
        if let Err(e) = crate::task::TaskSpace::new(input.space().axes().to_vec()) {
            return shape(format!("its task space: {e}"));
        }
        let hidden = input.hidden();
        if hidden == 0 || hidden > MAX_HIDDEN {
            return shape(format!("{hidden} hidden units outside 1..={MAX_HIDDEN}"));
        }
        let outputs = self.dof * self.per_dof;
        let rows = input.features();
        if self.beta.len() != rows * outputs {
            return shape(format!(
                "β has {} values, {rows} × {outputs} expected",
                self.beta.len()
            ));
        }
        finite(&self.beta, "β")?;
        let max = self.beta.iter().fold(0.0_f64, |m, b| m.max(b.abs()));
        if max > MAX_ABS_BETA {
            return Err(ModelRejection::Magnitude(max));
        }
        // The input layer is fixed by its seed: regenerate and compare
        // (also covers the sizes and finiteness of W_inp and b).
        if *input != ElmInput::new(input.space().clone(), hidden, input.seed()) {
            return Err(ModelRejection::Weights(input.seed()));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn space() -> TaskSpace {
        TaskSpace::from_bounds(&[("shape", 0.0, 1.0), ("load_kg", 0.0, 2.0)]).expect("valid")
    }

    fn model() -> ElmModel {
        let dmp = DmpConfig::default();
        ElmModel {
            skill: "arm2".into(),
            version: 3,
            samples: 3,
            dof: 2,
            per_dof: dmp.params_per_dof(),
            input: ElmInput::new(space(), 50, 7),
            beta: vec![0.5; 50 * 2 * dmp.params_per_dof()],
            dmp,
            lead: None,
            learner: "learner-1".into(),
            session: 42,
        }
    }

    fn expected(space: &TaskSpace) -> Expected<'_> {
        Expected {
            skill: "arm2",
            dof: 2,
            space,
        }
    }

    #[test]
    fn a_model_of_the_skill_passes_and_each_defect_is_named() {
        let s = space();
        assert_eq!(model().check(&expected(&s)), Ok(()));
        let reason = |m: ElmModel| m.check(&expected(&s)).expect_err("refused").reason();
        let mut m = model();
        m.skill = "affetto".into();
        assert_eq!(reason(m), "skill");
        let mut m = model();
        m.beta[7] = f64::NAN;
        assert_eq!(reason(m), "not_finite");
        let mut m = model();
        m.beta[7] = 1e12;
        assert_eq!(reason(m), "magnitude");
        let mut m = model();
        m.beta.push(0.0);
        assert_eq!(reason(m), "shape");
        let mut m = model();
        m.dof = 6;
        assert_eq!(reason(m), "shape");
        let mut m = model();
        m.dmp.basis = 100_000;
        assert_eq!(reason(m), "shape");
        // A lead: a sound one passes, a negative, huge or misplaced one not.
        let lead = crate::dmp::Lead {
            seconds: 0.3,
            period_s: 0.02,
            fixed_s: 4.0,
            duration_axis: None,
        };
        let mut m = model();
        m.lead = Some(lead);
        assert_eq!(m.check(&expected(&s)), Ok(()));
        for bad in [
            crate::dmp::Lead {
                seconds: -0.1,
                ..lead
            },
            crate::dmp::Lead {
                seconds: 10.0,
                ..lead
            },
            crate::dmp::Lead {
                period_s: f64::NAN,
                ..lead
            },
            crate::dmp::Lead {
                duration_axis: Some(2),
                ..lead
            },
            crate::dmp::Lead {
                period_s: 1e-300,
                ..lead
            },
            crate::dmp::Lead {
                fixed_s: 1e300,
                ..lead
            },
        ] {
            let mut m = model();
            m.lead = Some(bad);
            assert_eq!(reason(m), "shape", "{bad:?}");
        }
        let mut m = model();
        m.input = ElmInput::new(space(), 50, 8);
        assert_eq!(
            m.check(&expected(&s)),
            Ok(()),
            "another seed's own weights are fine"
        );
        // A memory that scales an axis on a log scale holds the same tasks:
        // taken; other bounds are another task space: refused.
        let log = TaskSpace::from_bounds(&[("shape", 0.0, 1.0), ("load_kg", 0.5, 2.0)])
            .expect("valid")
            .with_scale("load_kg", crate::task::AxisScale::Log)
            .expect("positive");
        let mut m = model();
        m.input = ElmInput::new(log.clone(), 50, 7);
        assert_eq!(reason(m), "shape", "bounds 0.5–2 are not 0–2");
        let s2 = log.linear();
        let mut m = model();
        m.input = ElmInput::new(log, 50, 7);
        assert_eq!(
            m.check(&expected(&s2)),
            Ok(()),
            "a log axis over the same bounds"
        );
        // A decoded space skips `TaskSpace::new`: a log-reciprocal scale on
        // an axis that reaches 0 is refused by the check itself.
        let bad: TaskSpace = serde_json::from_str(
            r#"{"axes":[{"name":"shape","low":0.0,"high":1.0,"scale":"log-reciprocal"},
                        {"name":"load_kg","low":0.0,"high":2.0}]}"#,
        )
        .expect("decodes");
        let mut m = model();
        m.input = ElmInput::new(bad, 50, 7);
        assert_eq!(reason(m), "shape", "1/0 on the shape axis");
    }

    proptest! {
        /// Any single value of β changed to a non-finite or huge number is refused.
        #[test]
        fn no_bad_beta_passes(i in 0usize..2200, bad in prop_oneof![
            Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), 1e10f64..1e300,
        ]) {
            let s = space();
            let mut m = model();
            m.beta[i] = bad;
            prop_assert!(m.check(&expected(&s)).is_err());
        }
    }
}
