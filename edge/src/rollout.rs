//! The rollout executor: one execution of a reference with a feed-forward signal.
//!
//! For control sample `n` (period Δ = `substeps` feedback ticks) and tick
//! `i = n · substeps + s`:
//!
//! ```text
//! u(t_i) = sat(u_fb(t_i) + u_ffwd[n])       (feed-forward held per control period)
//! ```
//!
//! The record stores q̃ and q at the first tick of each control period, the
//! held `u_ffwd[n]`, and the feedback part `u − u_ffwd` averaged over the
//! period ([`skillmem_shared::rollout`] defines the layout). [`execute`] runs
//! as fast as the CPU allows (simulated plants); the fixed-rate loop of the
//! edge process steps the same [`RolloutRun::tick`] against a clock.
//! After [`RolloutRun::new`] the ticks do not allocate.

use std::borrow::Cow;

use skillmem_shared::rollout::{RolloutRecord, RolloutStats};
use skillmem_shared::signal::Signal;
use thiserror::Error;

use crate::control::FeedbackController;
use crate::plant::{Plant, Sensed};
use crate::trajectory::JointTrajectory;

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
        Self::for_dof(plant.dof(), controller.dof(), reference, u_ffwd, substeps)
    }

    /// Prepares a rollout for a plant and controller of the given DOF.
    pub fn for_dof(
        plant_dof: usize,
        controller_dof: usize,
        reference: Cow<'a, JointTrajectory>,
        u_ffwd: Cow<'a, Signal>,
        substeps: usize,
    ) -> Result<Self, RolloutError> {
        let dof = plant_dof;
        if controller_dof != dof || reference.dof() != dof || u_ffwd.channels() != dof {
            return Err(RolloutError::Dof {
                plant: dof,
                controller: controller_dof,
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
            sensed: Sensed::new(dof),
            q_ref: vec![0.0; dof],
            qd_ref: vec![0.0; dof],
            ffwd: vec![0.0; dof],
            command: vec![0.0; dof],
            record: RolloutRecord {
                q_ref: Signal::zeros(dof, n, period),
                q: Signal::zeros(dof, n, period),
                u_ffwd: played,
                u_fb: Signal::zeros(dof, n, period),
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

    /// True when every tick has run.
    #[must_use]
    pub fn is_done(&self) -> bool {
        self.tick >= self.reference.ticks()
    }

    /// One feedback tick: sense, command, step the plant. Returns false once done.
    pub fn tick<P: Plant, C: FeedbackController>(
        &mut self,
        plant: &mut P,
        controller: &mut C,
    ) -> bool {
        if self.is_done() {
            return false;
        }
        let (n, s) = (self.tick / self.substeps, self.tick % self.substeps);
        let dof = self.q_ref.len();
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
        }
        let saturated = controller.command(
            &self.q_ref,
            &self.qd_ref,
            &self.sensed,
            &self.ffwd,
            &mut self.command,
        );
        plant.step(&self.command);
        let w = 1.0 / self.substeps as f64;
        for j in 0..dof {
            let fb = self.record.u_fb.at(j, n) + w * (self.command[j] - self.ffwd[j]);
            self.record.u_fb.set(j, n, fb);
        }
        self.record.stats.ticks += 1;
        self.record.stats.saturated_ticks += u64::from(saturated);
        self.tick += 1;
        true
    }

    /// The record (complete once [`RolloutRun::is_done`]).
    #[must_use]
    pub fn into_record(self) -> RolloutRecord {
        self.record
    }
}

/// Runs a whole rollout as fast as the CPU allows. The plant must already be
/// in its start state and the controller reset.
pub fn execute<P: Plant, C: FeedbackController>(
    plant: &mut P,
    controller: &mut C,
    reference: &JointTrajectory,
    u_ffwd: &Signal,
    substeps: usize,
) -> Result<RolloutRecord, RolloutError> {
    let mut run = RolloutRun::new(
        plant,
        controller,
        Cow::Borrowed(reference),
        Cow::Borrowed(u_ffwd),
        substeps,
    )?;
    while run.tick(plant, controller) {}
    Ok(run.into_record())
}
