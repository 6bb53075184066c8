//! `skillmem.Arm2()` and `skillmem.Affetto()`: the simulated plants under
//! their own feedback controllers (arm2's PID, Affetto's PIDF), to try the
//! learning without a robot: `rollout(task, u_ffwd) → q`.
//!
//! Each keeps one station across rollouts, as the in-process runner of the
//! experiments does (`skillmem_lab::experiment::local`): a plant that starts
//! where its last rollout ended (Affetto) does so here too.

use std::borrow::Cow;

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use skillmem_robots::plant::affetto::AffettoModel;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::Robot;
use skillmem_robots::rollout::RolloutRun;
use skillmem_robots::station::play;
use skillmem_shared::signal::Signal;
use skillmem_shared::task::Task;

use crate::err;
use crate::runner::{array_to_signal, signal_to_array};

/// The reference q̃ of `task` at the control rate (every `substeps`-th tick).
pub fn control_reference<R: Robot>(robot: &R, task: &Task) -> PyResult<Signal> {
    robot.task_space().validate(task).map_err(err::value)?;
    let r = robot.reference(task).map_err(err::value)?;
    let (sub, n) = (robot.substeps(), robot.control_samples(task));
    let channels: Vec<Vec<f64>> = (0..r.dof())
        .map(|j| (0..n).map(|i| r.q.at(j, i * sub)).collect())
        .collect();
    Signal::from_channels(&channels, robot.control_period_s())
        .ok_or_else(|| err::value("an empty reference"))
}

/// One rollout of `task` with the feed-forward `u` on `station`: q.
fn rollout<R: Robot>(
    robot: &R,
    station: &mut R::Station,
    task: &Task,
    u: Signal,
) -> PyResult<Signal> {
    robot.task_space().validate(task).map_err(err::value)?;
    let n = robot.control_samples(task);
    if u.len() != n || u.channels() != robot.dof() {
        return Err(err::value(format!(
            "u_ffwd is {} × {}, this task needs {n} samples × {} DOF",
            u.len(),
            u.channels(),
            robot.dof()
        )));
    }
    let reference = robot.reference(task).map_err(err::value)?;
    let run = RolloutRun::for_layout(
        robot.layout(),
        Cow::Owned(reference),
        Cow::Owned(u),
        robot.substeps(),
    )
    .map_err(err::value)?;
    let record = play(station, &robot.setup(task), run).map_err(err::value)?;
    Ok(record.q)
}

macro_rules! plant {
    ($name:ident, $robot:ty, $doc:literal, { $($new:tt)* }) => {
        #[doc = $doc]
        #[pyclass(module = "skillmem", unsendable)]
        pub struct $name {
            robot: $robot,
            station: <$robot as Robot>::Station,
        }

        impl $name {
            fn of(robot: $robot) -> Self {
                Self {
                    station: robot.station(),
                    robot,
                }
            }
        }

        #[pymethods]
        impl $name {
            $($new)*

            /// q (samples × DOF) of one rollout of `task` with the
            /// feed-forward `u_ffwd` (samples × DOF) under the plant's
            /// feedback controller.
            fn rollout<'py>(
                &mut self,
                py: Python<'py>,
                task: Vec<f64>,
                u_ffwd: PyReadonlyArray2<'py, f64>,
            ) -> PyResult<Bound<'py, PyArray2<f64>>> {
                let period = <$robot as Robot>::control_period_s(&self.robot);
                let u = array_to_signal(&u_ffwd, period, "u_ffwd")?;
                let q = rollout(&self.robot, &mut self.station, &Task(task), u)?;
                Ok(signal_to_array(py, &q))
            }

            /// The reference q̃ of `task` (samples × DOF) at the control rate.
            fn reference<'py>(&self, py: Python<'py>, task: Vec<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
                Ok(signal_to_array(py, &control_reference(&self.robot, &Task(task))?))
            }

            /// Control samples of a rollout of `task`.
            fn samples(&self, task: Vec<f64>) -> usize {
                <$robot as Robot>::control_samples(&self.robot, &Task(task))
            }

            /// The control period, s.
            #[getter]
            fn period_s(&self) -> f64 {
                <$robot as Robot>::control_period_s(&self.robot)
            }

            /// Degrees of freedom.
            #[getter]
            fn dof(&self) -> usize {
                self.robot.dof()
            }
        }
    };
}

plant!(
    Arm2,
    Arm2Robot,
    "The simulated compliant 2-DOF arm (torque-driven, under its PID): `Arm2()`; τ = (shape, load kg).",
    {
        #[new]
        fn new() -> Self {
            Self::of(Arm2Robot::default())
        }
    }
);
plant!(
    Affetto,
    AffettoRobot,
    "The simulated pneumatic Affetto arm (valve pressures, under its PIDF at 30 Hz): `Affetto(model=\"flow\")` or `\"smooth\"`; τ = (shape, duration s).",
    {
        #[new]
        #[pyo3(signature = (model = "flow"))]
        fn new(model: &str) -> PyResult<Self> {
            let model: AffettoModel = model.parse().map_err(err::value)?;
            Ok(Self::of(AffettoRobot::of_model(model)))
        }
    }
);
