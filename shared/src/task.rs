//! Task parameters τ and the task space a skill declares.
//!
//! A skill (one family of tasks on one robot, e.g. "arm2 tracks shape s with a
//! load of m kg") declares the name, unit and bounds of each component of τ.
//! The skill memory scales τ into [−1, 1] with those bounds before its
//! random projection (paper eq. 4), per axis linearly (the paper's)
//! `τ̂ᵢ = 2 (τᵢ − lowᵢ) / (highᵢ − lowᵢ) − 1`, or on a log scale
//! ([`AxisScale::Log`], for an axis such as a duration whose effect on the
//! dynamics goes with its ratio, not its difference)
//! `τ̂ᵢ = 2 (ln τᵢ − ln lowᵢ) / (ln highᵢ − ln lowᵢ) − 1`, or as two inputs
//! ([`AxisScale::LogReciprocal`]), that log and the reciprocal
//! `1 − 2 (1/τᵢ − 1/highᵢ) / (1/lowᵢ − 1/highᵢ)` (both −1 at the low bound):
//! the feed-forward a duration T needs goes with powers of 1/T (velocity,
//! acceleration), which a sigmoid of ln T alone bends poorly into
//! (`docs/memory.md`). Or an axis may be a *factor* ([`AxisScale::Factor`]):
//! it does not enter the hidden units at all but multiplies a second copy of
//! them by its position `ℓᵢ = (τᵢ − lowᵢ)/(highᵢ − lowᵢ) ∈ [0, 1]`, so the
//! memory is affine in that axis, `θ = a(τ') + ℓᵢ · b(τ')` (`crate::model`):
//! an arm's inverse dynamics are linear in its tip load. For distances
//! between tasks (the floor rule's neighbours) a factor counts as a linear
//! input. [`TaskSpace::input_dim`] counts the inputs,
//! [`TaskSpace::hidden_dim`] those the hidden units see.
//! The scale is the memory's representation, not the task's: two spaces
//! with the same axes and bounds hold the same tasks
//! ([`TaskSpace::same_axes`]).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One component of a task space, e.g. `load_kg ∈ [0, 2]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskAxis {
    /// Name with its unit, e.g. `"load_kg"`.
    pub name: String,
    /// Lowest allowed value.
    pub low: f64,
    /// Highest allowed value (`> low`).
    pub high: f64,
    /// How the memory scales it into [−1, 1].
    #[serde(default)]
    pub scale: AxisScale,
}

/// How a task axis is scaled into [−1, 1] for the memory (module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AxisScale {
    /// Linear between the bounds (the paper's).
    #[default]
    Linear,
    /// Linear in the logarithm (bounds > 0).
    Log,
    /// Two inputs: linear in the logarithm and in the reciprocal (bounds > 0).
    LogReciprocal,
    /// Not an input of the hidden units: a factor on a second copy of them
    /// (module doc). Any bounds.
    Factor,
}

impl std::str::FromStr for AxisScale {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "linear" => Ok(AxisScale::Linear),
            "log" => Ok(AxisScale::Log),
            "log-reciprocal" => Ok(AxisScale::LogReciprocal),
            "factor" => Ok(AxisScale::Factor),
            _ => Err(format!(
                "`{s}`: an axis scale is linear, log, log-reciprocal or factor"
            )),
        }
    }
}

impl AxisScale {
    /// How many inputs of the memory an axis of this scale makes.
    #[must_use]
    pub fn inputs(self) -> usize {
        match self {
            AxisScale::Linear | AxisScale::Log | AxisScale::Factor => 1,
            AxisScale::LogReciprocal => 2,
        }
    }

    /// Whether the axis needs positive bounds (a logarithm or reciprocal).
    #[must_use]
    pub fn needs_positive(self) -> bool {
        matches!(self, AxisScale::Log | AxisScale::LogReciprocal)
    }
}

impl TaskAxis {
    /// `v`'s place between the bounds, `(v − low)/(high − low)` ∈ [0, 1]
    /// (a factor's ℓ).
    #[must_use]
    pub fn place(&self, v: f64) -> f64 {
        (v - self.low) / (self.high - self.low)
    }

    /// `v` linear between the bounds onto [−1, 1].
    #[must_use]
    pub fn linear_input(&self, v: f64) -> f64 {
        2.0 * (v - self.low) / (self.high - self.low) - 1.0
    }

    /// `ln v` linear between the bounds' logs onto [−1, 1] (bounds > 0).
    #[must_use]
    pub fn log_input(&self, v: f64) -> f64 {
        2.0 * (v / self.low).ln() / (self.high / self.low).ln() - 1.0
    }

    /// `1/v` between the bounds' reciprocals onto [−1, 1], −1 at the low
    /// bound (bounds > 0).
    #[must_use]
    pub fn reciprocal_input(&self, v: f64) -> f64 {
        1.0 - 2.0 * (1.0 / v - 1.0 / self.high) / (1.0 / self.low - 1.0 / self.high)
    }
}

/// The declared bounds of τ for one skill.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskSpace {
    axes: Vec<TaskAxis>,
}

/// Task parameters τ: one value per axis of the skill's [`TaskSpace`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Task(pub Vec<f64>);

/// Why a task or a task space was rejected.
#[derive(Debug, Error, PartialEq)]
pub enum TaskError {
    /// τ has the wrong number of components.
    #[error("task has {got} components, the skill's task space has {want}")]
    Dimension {
        /// Components given.
        got: usize,
        /// Components declared.
        want: usize,
    },
    /// A component is outside its declared bounds (or not finite).
    #[error("task component `{name}` = {value} is outside [{low}, {high}]")]
    OutOfBounds {
        /// Axis name.
        name: String,
        /// Value given.
        value: f64,
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// An axis was declared with `high <= low` or non-finite bounds.
    #[error("task axis `{name}` has invalid bounds [{low}, {high}]")]
    BadAxis {
        /// Axis name.
        name: String,
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
}

impl TaskSpace {
    /// A task space from `(name, low, high)` triples; rejects empty or
    /// inverted bounds.
    pub fn from_bounds(axes: &[(&str, f64, f64)]) -> Result<Self, TaskError> {
        Self::new(
            axes.iter()
                .map(|&(name, low, high)| TaskAxis {
                    name: name.into(),
                    low,
                    high,
                    scale: AxisScale::Linear,
                })
                .collect(),
        )
    }

    /// A task space from its axes; rejects empty or inverted bounds.
    pub fn new(axes: Vec<TaskAxis>) -> Result<Self, TaskError> {
        for a in &axes {
            // Written so that NaN bounds fail too.
            let log_ok = !a.scale.needs_positive() || a.low > 0.0;
            if !(a.low.is_finite() && a.high.is_finite() && a.high > a.low && log_ok) {
                return Err(TaskError::BadAxis {
                    name: a.name.clone(),
                    low: a.low,
                    high: a.high,
                });
            }
        }
        Ok(Self { axes })
    }

    /// The axes.
    #[must_use]
    pub fn axes(&self) -> &[TaskAxis] {
        &self.axes
    }

    /// This space with axis `name` scaled by `scale` (no such axis, or a
    /// log scale of an axis that reaches 0 or below: an error).
    pub fn with_scale(&self, name: &str, scale: AxisScale) -> Result<Self, TaskError> {
        let mut axes = self.axes.clone();
        let axis = axes
            .iter_mut()
            .find(|a| a.name == name)
            .ok_or_else(|| TaskError::BadAxis {
                name: name.into(),
                low: f64::NAN,
                high: f64::NAN,
            })?;
        axis.scale = scale;
        Self::new(axes)
    }

    /// Every axis scaled linearly (the paper's representation).
    #[must_use]
    pub fn linear(&self) -> Self {
        let mut s = self.clone();
        for a in &mut s.axes {
            a.scale = AxisScale::Linear;
        }
        s
    }

    /// The same axes (names, bounds), whatever their scales: the same tasks.
    #[must_use]
    pub fn same_axes(&self, other: &TaskSpace) -> bool {
        self.linear() == other.linear()
    }

    /// Number of components of τ.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.axes.len()
    }

    /// Number of the memory's inputs: [`TaskSpace::scale`]'s length.
    #[must_use]
    pub fn input_dim(&self) -> usize {
        self.axes.iter().map(|a| a.scale.inputs()).sum()
    }

    /// Checks that `task` lies in this space.
    pub fn validate(&self, task: &Task) -> Result<(), TaskError> {
        if task.0.len() != self.axes.len() {
            return Err(TaskError::Dimension {
                got: task.0.len(),
                want: self.axes.len(),
            });
        }
        for (a, &v) in self.axes.iter().zip(&task.0) {
            if !(v >= a.low && v <= a.high) {
                return Err(TaskError::OutOfBounds {
                    name: a.name.clone(),
                    value: v,
                    low: a.low,
                    high: a.high,
                });
            }
        }
        Ok(())
    }

    /// Number of inputs of the hidden units: [`TaskSpace::input_dim`]
    /// without the factors.
    #[must_use]
    pub fn hidden_dim(&self) -> usize {
        self.axes
            .iter()
            .filter(|a| a.scale != AxisScale::Factor)
            .map(|a| a.scale.inputs())
            .sum()
    }

    /// Number of factor axes ([`AxisScale::Factor`]).
    #[must_use]
    pub fn factor_count(&self) -> usize {
        self.axes
            .iter()
            .filter(|a| a.scale == AxisScale::Factor)
            .count()
    }

    /// τ as the memory's input layer takes it: the hidden units' inputs
    /// (as [`TaskSpace::scale`], without the factors) and each factor's
    /// position `ℓ ∈ [0, 1]` in its bounds, in axis order.
    pub fn split(&self, task: &Task) -> Result<(Vec<f64>, Vec<f64>), TaskError> {
        let x = self.scale(task)?;
        let (mut inputs, mut factors) = (Vec::with_capacity(x.len()), Vec::new());
        let mut at = 0;
        for (a, &v) in self.axes.iter().zip(&task.0) {
            let n = a.scale.inputs();
            if a.scale == AxisScale::Factor {
                factors.push(a.place(v));
            } else {
                inputs.extend_from_slice(&x[at..at + n]);
            }
            at += n;
        }
        Ok((inputs, factors))
    }

    /// τ scaled into [−1, 1] by the declared bounds, one value per input
    /// ([`TaskSpace::input_dim`]; validated first).
    pub fn scale(&self, task: &Task) -> Result<Vec<f64>, TaskError> {
        self.validate(task)?;
        let mut x = Vec::with_capacity(self.input_dim());
        for (a, &v) in self.axes.iter().zip(&task.0) {
            match a.scale {
                AxisScale::Linear | AxisScale::Factor => x.push(a.linear_input(v)),
                AxisScale::Log => x.push(a.log_input(v)),
                AxisScale::LogReciprocal => {
                    x.push(a.log_input(v));
                    x.push(a.reciprocal_input(v));
                }
            }
        }
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn space() -> TaskSpace {
        TaskSpace::new(vec![
            TaskAxis {
                name: "shape".into(),
                low: 0.0,
                high: 1.0,
                scale: AxisScale::Linear,
            },
            TaskAxis {
                name: "load_kg".into(),
                low: 0.0,
                high: 2.0,
                scale: AxisScale::Linear,
            },
        ])
        .expect("valid axes")
    }

    #[test]
    fn scales_bounds_to_unit_box() {
        let s = space();
        assert_eq!(
            s.scale(&Task(vec![0.0, 2.0])).expect("in bounds"),
            vec![-1.0, 1.0]
        );
        assert_eq!(
            s.scale(&Task(vec![0.5, 1.0])).expect("in bounds"),
            vec![0.0, 0.0]
        );
    }

    #[test]
    fn rejects_out_of_bounds_nan_and_bad_axes() {
        let s = space();
        assert!(matches!(
            s.validate(&Task(vec![0.5, 2.5])),
            Err(TaskError::OutOfBounds { .. })
        ));
        assert!(s.validate(&Task(vec![f64::NAN, 1.0])).is_err());
        assert!(matches!(
            s.validate(&Task(vec![0.5])),
            Err(TaskError::Dimension { got: 1, want: 2 })
        ));
        assert!(TaskSpace::new(vec![TaskAxis {
            name: "x".into(),
            low: 1.0,
            high: f64::NAN,
            scale: AxisScale::Linear,
        }])
        .is_err());
    }

    #[test]
    fn a_log_axis_scales_ratios_evenly_and_keeps_the_same_tasks() {
        let lin = TaskSpace::from_bounds(&[("shape", 0.0, 1.0), ("duration_s", 1.6, 25.6)])
            .expect("valid");
        let log = lin
            .with_scale("duration_s", AxisScale::Log)
            .expect("positive");
        let at = |t: f64| log.scale(&Task(vec![0.5, t])).expect("in bounds")[1];
        assert!((at(1.6) + 1.0).abs() < 1e-12 && (at(25.6) - 1.0).abs() < 1e-12);
        // 1.6 → 6.4 (×4) spans as much as 6.4 → 25.6 (×4).
        assert!((at(6.4) - 0.0).abs() < 1e-12, "{}", at(6.4));
        assert!(log.same_axes(&lin) && log != lin);
        assert_eq!(log.linear(), lin);
        assert!(lin.with_scale("shape", AxisScale::Log).is_err(), "log of 0");
        assert!(lin.with_scale("nope", AxisScale::Log).is_err());
    }

    #[test]
    fn a_log_reciprocal_axis_makes_two_inputs_on_the_unit_box() {
        let lin = TaskSpace::from_bounds(&[("shape", 0.0, 1.0), ("duration_s", 1.6, 25.6)])
            .expect("valid");
        let lr = lin
            .with_scale("duration_s", AxisScale::LogReciprocal)
            .expect("positive");
        assert_eq!((lin.input_dim(), lr.input_dim(), lr.dim()), (2, 3, 2));
        let x = |t: f64| lr.scale(&Task(vec![0.5, t])).expect("in bounds");
        for (got, want) in x(1.6).iter().zip([0.0, -1.0, -1.0]) {
            assert!((got - want).abs() < 1e-12, "{:?}", x(1.6));
        }
        for (got, want) in x(25.6).iter().zip([0.0, 1.0, 1.0]) {
            assert!((got - want).abs() < 1e-12, "{:?}", x(25.6));
        }
        // 1/T at 3.2 s is halfway in 1/T between 1.6 s and ∞; here 1/25.6 is the top.
        let mid = 1.0 - 2.0 * (1.0 / 3.2 - 1.0 / 25.6) / (1.0 / 1.6 - 1.0 / 25.6);
        assert!((x(3.2)[2] - mid).abs() < 1e-12 && (x(6.4)[1]).abs() < 1e-12);
        assert!(lr.same_axes(&lin) && lr.linear() == lin);
        assert!(
            lin.with_scale("shape", AxisScale::LogReciprocal).is_err(),
            "1/0"
        );
    }

    #[test]
    fn a_factor_leaves_the_hidden_inputs_and_gives_its_place_in_its_bounds() {
        let lin =
            TaskSpace::from_bounds(&[("shape", 0.0, 1.0), ("load_kg", 0.0, 2.0)]).expect("valid");
        let f = lin
            .with_scale("load_kg", AxisScale::Factor)
            .expect("any bounds");
        assert_eq!((f.input_dim(), f.hidden_dim(), f.factor_count()), (2, 1, 1));
        assert_eq!((lin.hidden_dim(), lin.factor_count()), (2, 0));
        // scale() keeps the factor as a linear input (for distances).
        assert_eq!(
            f.scale(&Task(vec![0.25, 1.5])).expect("in"),
            lin.scale(&Task(vec![0.25, 1.5])).expect("in")
        );
        let (x, l) = f.split(&Task(vec![0.25, 1.5])).expect("in bounds");
        assert!((x[0] + 0.5).abs() < 1e-12 && x.len() == 1, "{x:?}");
        assert!((l[0] - 0.75).abs() < 1e-12 && l.len() == 1, "{l:?}");
        assert!(f.split(&Task(vec![0.25, 2.5])).is_err(), "out of bounds");
        assert!(f.same_axes(&lin) && f.linear() == lin);
        assert_eq!("factor".parse::<AxisScale>(), Ok(AxisScale::Factor));
        // A factor needs no positive bounds.
        let signed = TaskSpace::from_bounds(&[("x", -1.0, 1.0)]).expect("valid");
        assert!(signed.with_scale("x", AxisScale::Factor).is_ok());
    }
}
