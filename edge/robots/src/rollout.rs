//! The rollout executor: one execution of a reference with a feed-forward signal.
//!
//! For control sample `n` (period Δ = `substeps` feedback ticks) and tick
//! `i = n · substeps + s`:
//!
//! ```text
//! u(t_i) = sat(u_fb(t_i) + u_ffwd[n])       (feed-forward held per control period)
//! ```
//!
//! The record stores q̃, q (and the chamber pressures, where the plant
//! senses them) at the first tick of each control period, the
//! held `u_ffwd[n]`, and the controller's feedback share `u_fb` (arm2:
//! `u − u_ffwd`; see [`crate::control`]) averaged over the period
//! ([`skillmem_shared::rollout`] defines the layout). [`execute`] runs
//! as fast as the CPU allows (simulated plants); the fixed-rate loop of the
//! edge process steps the same [`RolloutRun::tick`] against a clock.
//! After [`RolloutRun::new`] the ticks do not allocate.

use std::borrow::Cow;

use skillmem_shared::rollout::{RolloutRecord, RolloutStats};
use skillmem_shared::signal::Signal;
use thiserror::Error;

use crate::control::FeedbackController;
use crate::plant::{Plant, PlantFault, Sensed};
use crate::trajectory::JointTrajectory;

/// The sizes of a plant and its controller: DOF, command values, pressure
/// readings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Controlled DOF (= feed-forward channels).
    pub dof: usize,
    /// Command values per tick.
    pub actuators: usize,
    /// Pressure readings per sense.
    pub pressures: usize,
}

impl Layout {
    /// The layout of `plant`.
    #[must_use]
    pub fn of<P: Plant>(plant: &P) -> Self {
        Self {
            dof: plant.dof(),
            actuators: plant.actuators(),
            pressures: plant.pressures(),
        }
    }
}

/// Why a rollout could not start.
#[derive(Debug, Error, PartialEq)]
pub enum RolloutError {
    /// Reference, feed-forward, plant and controller disagree on the DOF.
    #[error("DOF mismatch: plant {plant}, controller {controller}, reference {reference}, feed-forward {ffwd}")]
    Dof {
        /// Plant DOF.
        plant: usize,
        /// Controller DOF.
        controller: usize,
        /// Reference channels.
        reference: usize,
        /// Feed-forward channels.
        ffwd: usize,
    },
    /// Plant and controller disagree on the number of actuator commands.
    #[error("the plant takes {plant} commands, the controller writes {controller}")]
    Actuators {
        /// Plant's.
        plant: usize,
        /// Controller's.
        controller: usize,
    },
    /// The reference does not cover `len(u_ffwd) × substeps` ticks.
    #[error("reference has {ticks} ticks, feed-forward {samples} samples × {substeps} ticks each")]
    Length {
        /// Reference ticks.
        ticks: usize,
        /// Feed-forward samples.
        samples: usize,
        /// Ticks per control period.
        substeps: usize,
    },
}

/// One rollout in progress: preallocated buffers and the tick counter.
/// It borrows or owns its reference and feed-forward (`RolloutRun<'static>`
/// with owned data moves to the real-time thread as a job).
pub struct RolloutRun<'a> {
    reference: Cow<'a, JointTrajectory>,
    u_ffwd: Cow<'a, Signal>,
    substeps: usize,
    tick: usize,
    sensed: Sensed,
    q_ref: Vec<f64>,
    qd_ref: Vec<f64>,
    ffwd: Vec<f64>,
    u_fb: Vec<f64>,
    command: Vec<f64>,
    record: RolloutRecord,
}

impl<'a> RolloutRun<'a> {
    /// Prepares a rollout of `reference` with the feed-forward `u_ffwd`
    /// (control rate; `substeps` feedback ticks per sample).
    pub fn new<P: Plant, C: FeedbackController>(
        plant: &P,
        controller: &C,
        reference: Cow<'a, JointTrajectory>,
        u_ffwd: Cow<'a, Signal>,
        substeps: usize,
    ) -> Result<Self, RolloutError> {
        if controller.dof() != plant.dof() {
            return Err(RolloutError::Dof {
                plant: plant.dof(),
                controller: controller.dof(),
                reference: reference.dof(),
                ffwd: u_ffwd.channels(),
            });
        }
        if controller.actuators() != plant.actuators() {
            return Err(RolloutError::Actuators {
                plant: plant.actuators(),
                controller: controller.actuators(),
            });
        }
        Self::for_layout(Layout::of(plant), reference, u_ffwd, substeps)
    }

    /// Prepares a rollout for a plant and controller of the given layout.
    pub fn for_layout(
        layout: Layout,
        reference: Cow<'a, JointTrajectory>,
        u_ffwd: Cow<'a, Signal>,
        substeps: usize,
    ) -> Result<Self, RolloutError> {
        let dof = layout.dof;
        if reference.dof() != dof || u_ffwd.channels() != dof {
            return Err(RolloutError::Dof {
                plant: dof,
                controller: dof,
                reference: reference.dof(),
                ffwd: u_ffwd.channels(),
            });
        }
        if substeps == 0 || reference.ticks() != u_ffwd.len() * substeps {
            return Err(RolloutError::Length {
                ticks: reference.ticks(),
                samples: u_ffwd.len(),
                substeps,
            });
        }
        let n = u_ffwd.len();
        let period = u_ffwd.period_s();
        let played = u_ffwd.as_ref().clone();
        Ok(Self {
            reference,
            u_ffwd,
            substeps,
            tick: 0,
            sensed: Sensed::with_pressures(dof, layout.pressures),
            q_ref: vec![0.0; dof],
            qd_ref: vec![0.0; dof],
            ffwd: vec![0.0; dof],
            u_fb: vec![0.0; dof],
            command: vec![0.0; layout.actuators],
            record: RolloutRecord {
                q_ref: Signal::zeros(dof, n, period),
                q: Signal::zeros(dof, n, period),
                u_ffwd: played,
                u_fb: Signal::zeros(dof, n, period),
                pressure: (layout.pressures > 0)
                    .then(|| Signal::zeros(layout.pressures, n, period)),
                stats: RolloutStats::default(),
            },
        })
    }

    /// The reference's first sample (the start pose), one value per DOF,
    /// written into `out`.
    pub fn start_pose(&self, out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate().take(self.reference.dof()) {
            *o = self.reference.q.at(j, 0);
        }
    }

    /// The record so far.
    #[must_use]
    pub fn record(&self) -> &RolloutRecord {
        &self.record
    }

    /// The record so far, for a station to add its counters (homing).
    pub fn record_mut(&mut self) -> &mut RolloutRecord {
        &mut self.record
    }

    /// The number of DOF.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.q_ref.len()
    }

    /// True when every tick has run.
    #[must_use]
    pub fn is_done(&self) -> bool {
        self.tick >= self.reference.ticks()
    }

    /// One feedback tick: sense, command, step the plant. Returns false once
    /// done, and the plant's fault if it could not step (the tick then does
    /// not count).
    pub fn tick<P: Plant, C: FeedbackController>(
        &mut self,
        plant: &mut P,
        controller: &mut C,
    ) -> Result<bool, PlantFault> {
        if self.is_done() {
            return Ok(false);
        }
        let (n, s) = (self.tick / self.substeps, self.tick % self.substeps);
        let dof = self.q_ref.len();
        plant.refresh()?;
        plant.sense(&mut self.sensed);
        for j in 0..dof {
            self.q_ref[j] = self.reference.q.at(j, self.tick);
            self.qd_ref[j] = self.reference.qd.at(j, self.tick);
            self.ffwd[j] = self.u_ffwd.at(j, n);
        }
        if s == 0 {
            for j in 0..dof {
                self.record.q_ref.set(j, n, self.q_ref[j]);
                self.record.q.set(j, n, self.sensed.q[j]);
            }
            if let Some(p) = &mut self.record.pressure {
                for (c, v) in self.sensed.pressure.iter().enumerate() {
                    p.set(c, n, *v);
                }
            }
        }
        let saturated = controller.command(
            &self.q_ref,
            &self.qd_ref,
            &self.sensed,
            &self.ffwd,
            &mut self.u_fb,
            &mut self.command,
        );
        plant.step(&self.command)?;
        let w = 1.0 / self.substeps as f64;
        for j in 0..dof {
            let fb = self.record.u_fb.at(j, n) + w * self.u_fb[j];
            self.record.u_fb.set(j, n, fb);
        }
        self.record.stats.ticks += 1;
        self.record.stats.saturated_ticks += u64::from(saturated);
        self.tick += 1;
        Ok(true)
    }

    /// The record (complete once [`RolloutRun::is_done`]).
    #[must_use]
    pub fn into_record(self) -> RolloutRecord {
        self.record
    }
}

/// Why a rollout did not complete.
#[derive(Debug, Error, PartialEq)]
pub enum ExecuteError {
    /// It could not start.
    #[error(transparent)]
    Setup(#[from] RolloutError),
    /// The plant failed part-way.
    #[error("plant fault: {0}")]
    Fault(#[from] PlantFault),
}

/// Runs a whole rollout as fast as the CPU allows. The plant must already be
/// in its start state and the controller reset.
pub fn execute<P: Plant, C: FeedbackController>(
    plant: &mut P,
    controller: &mut C,
    reference: &JointTrajectory,
    u_ffwd: &Signal,
    substeps: usize,
) -> Result<RolloutRecord, ExecuteError> {
    let mut run = RolloutRun::new(
        plant,
        controller,
        Cow::Borrowed(reference),
        Cow::Borrowed(u_ffwd),
        substeps,
    )?;
    while run.tick(plant, controller)? {}
    Ok(run.into_record())
}
