//! The Affetto station: the simulated arm with its PIDF, and homing.
//!
//! A rollout starts wherever the arm is. `begin` draws the rollout's
//! transport delay and starts a **homing** phase: the PIDF tracks a
//! minimum-jerk ramp from the sensed angles to q̃(0) over
//! [`Homing::ramp_s`], then holds q̃(0) for [`Homing::settle_s`], with zero
//! feed-forward; only then do the rollout's ticks begin. The PIDF is never
//! reset between rollouts (its integrator keeps holding the arm against
//! gravity, as on the robot), only when the station is made and when a
//! plant that had not reported yet first does (after holding vented); at the end of
//! homing [`Homing::integrator`] decides what its integrator starts the
//! rollout with ([`super::start_integrator`]). The record's stats report the
//! homing ticks and the RMS error left at its end. Between rollouts the PIDF
//! holds the last pose — or, before the plant has reported any (a robot that
//! is not up yet), keeps every valve vented and then holds where it first
//! reports; `safe` vents every chamber.

use serde::{Deserialize, Serialize};

use super::start_integrator::{StartIntegrator, StartState};
use crate::control::pidf::PidfController;
use crate::control::FeedbackController;
use crate::plant::affetto::chain::NJ;
use crate::plant::affetto::common::N_CHAMBERS;
use crate::plant::affetto::AffettoSim;
use crate::plant::{Plant, PlantFault, Sensed};
use crate::robot::shapes::min_jerk;
use crate::rollout::RolloutRun;
use crate::station::Station;

/// How the station brings the arm to a rollout's start pose.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Homing {
    /// Minimum-jerk ramp from where the arm is to q̃(0), s.
    pub ramp_s: f64,
    /// Hold at q̃(0) before the rollout, s.
    pub settle_s: f64,
    /// What the PIDF's integrator starts the rollout with.
    #[serde(default)]
    pub integrator: StartIntegrator,
}

impl Default for Homing {
    fn default() -> Self {
        Self {
            ramp_s: 1.5,
            settle_s: 1.0,
            integrator: StartIntegrator::default(),
        }
    }
}

/// Set-up of one Affetto rollout (nothing: the task lives in the reference).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AffettoSetup;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Homing { k: u64 },
    Playing,
}

/// The simulated Affetto arm with its PIDF.
pub struct AffettoStation<P: Plant = AffettoSim> {
    plant: P,
    pidf: PidfController,
    ramp_ticks: u64,
    settle_ticks: u64,
    period_s: f64,
    phase: Phase,
    from: [f64; NJ],
    to: [f64; NJ],
    hold: [f64; NJ],
    /// False until the plant has reported a pose to hold.
    hold_valid: bool,
    sensed: Sensed,
    q_ref: [f64; NJ],
    qd_ref: [f64; NJ],
    zero: [f64; NJ],
    u_fb: [f64; NJ],
    command: [f64; N_CHAMBERS],
    integrator: StartIntegrator,
    start: StartState<NJ>,
    /// The integral sums (% · tick) the last homing left and the rollout
    /// started with.
    last_start: ([f64; NJ], [f64; NJ]),
}

/// What a plant of this station offers beyond [`Plant`].
pub trait StationPlant {
    /// Called at the start of every rollout (a simulator draws its delay).
    fn new_rollout(&mut self) {}
    /// The plant's transport delay in this rollout, s, where it knows it.
    fn delay_s(&self) -> f64 {
        0.0
    }
    /// The driver's counters, where it keeps some (a network driver).
    fn counters(&self) -> Option<std::sync::Arc<crate::plant::PlantCounters>> {
        None
    }
    /// True once the plant has reported where it is (a network driver:
    /// after its first sensor packet; a simulator: always).
    fn has_reported(&self) -> bool {
        true
    }
}

impl StationPlant for AffettoSim {
    fn new_rollout(&mut self) {
        AffettoSim::new_rollout(self);
    }
    fn delay_s(&self) -> f64 {
        AffettoSim::delay_s(self)
    }
}

impl<P: Plant + StationPlant> AffettoStation<P> {
    /// A station driving `plant` with `pidf` every `period_s`.
    pub fn new(plant: P, pidf: PidfController, homing: Homing, period_s: f64) -> Self {
        let ticks = |s: f64| (s / period_s).round().max(0.0) as u64;
        let mut sensed = Sensed::with_pressures(NJ, N_CHAMBERS);
        plant.sense(&mut sensed);
        let mut hold = [0.0; NJ];
        hold.copy_from_slice(&sensed.q);
        let hold_valid = plant.has_reported();
        Self {
            plant,
            pidf,
            ramp_ticks: ticks(homing.ramp_s).max(1),
            settle_ticks: ticks(homing.settle_s),
            period_s,
            phase: Phase::Playing,
            from: hold,
            to: hold,
            hold,
            hold_valid,
            sensed,
            q_ref: [0.0; NJ],
            qd_ref: [0.0; NJ],
            zero: [0.0; NJ],
            u_fb: [0.0; NJ],
            command: [0.0; N_CHAMBERS],
            integrator: homing.integrator,
            start: StartState::default(),
            last_start: ([0.0; NJ], [0.0; NJ]),
        }
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The PIDF's integral sums per joint (% · tick) that the last homing
    /// left, and that the last rollout started with ([`Homing::integrator`]).
    #[must_use]
    pub fn last_start_integral(&self) -> ([f64; NJ], [f64; NJ]) {
        self.last_start
    }

    /// One PIDF tick towards `self.q_ref` with zero feed-forward.
    fn track(&mut self) -> Result<(), PlantFault> {
        self.plant.refresh()?;
        self.plant.sense(&mut self.sensed);
        self.pidf.command(
            &self.q_ref,
            &self.qd_ref,
            &self.sensed,
            &self.zero,
            &mut self.u_fb,
            &mut self.command,
        );
        self.plant.step(&self.command)
    }
}

impl<P: Plant + StationPlant + Send + 'static> Station for AffettoStation<P> {
    type Setup = AffettoSetup;

    fn begin(&mut self, _setup: &AffettoSetup, run: &RolloutRun<'_>) {
        self.plant.new_rollout();
        run.start_pose(&mut self.to);
        self.plant.sense(&mut self.sensed);
        self.from.copy_from_slice(&self.sensed.q);
        // The PIDF keeps running (its integrator holds the arm against
        // gravity), as on the robot: no reset between rollouts.
        self.phase = Phase::Homing { k: 0 };
    }

    fn tick(&mut self, run: &mut RolloutRun<'_>) -> Result<bool, PlantFault> {
        match self.phase {
            Phase::Homing { k } => {
                let n = self.ramp_ticks as f64;
                let x = (k as f64 / n).min(1.0);
                let s = min_jerk(x);
                // dσ/dt of the minimum-jerk profile, 1/s.
                let ds = if k < self.ramp_ticks {
                    30.0 * x * x * (1.0 - x) * (1.0 - x) / (n * self.period_s)
                } else {
                    0.0
                };
                for j in 0..NJ {
                    let d = self.to[j] - self.from[j];
                    self.q_ref[j] = self.from[j] + d * s;
                    self.qd_ref[j] = d * ds;
                }
                self.track()?;
                let k = k + 1;
                if k >= self.ramp_ticks + self.settle_ticks {
                    self.plant.sense(&mut self.sensed);
                    let sq: f64 = (0..NJ)
                        .map(|j| (self.to[j] - self.sensed.q[j]).powi(2))
                        .sum();
                    let stats = &mut run.record_mut().stats;
                    stats.homing_ticks = k;
                    stats.homing_rms = (sq / NJ as f64).sqrt();
                    stats.plant_delay_s = self.plant.delay_s();
                    let pidf = self.pidf.pidf_mut();
                    let left = pidf.integral_sum();
                    let sum = self.start.start(self.integrator, left, &self.to);
                    pidf.set_integral_sum(sum);
                    self.last_start = (left, sum);
                    self.phase = Phase::Playing;
                } else {
                    self.phase = Phase::Homing { k };
                }
                Ok(true)
            }
            Phase::Playing => {
                let more = run.tick(&mut self.plant, &mut self.pidf)?;
                if run.is_done() {
                    self.plant.sense(&mut self.sensed);
                    self.hold.copy_from_slice(&self.sensed.q);
                    self.hold_valid = true;
                }
                Ok(more)
            }
        }
    }

    fn hold(&mut self) -> Result<(), PlantFault> {
        if !self.hold_valid {
            // Nothing reported yet (a robot that is not up): keep the valves
            // vented rather than pull towards a pose it may not be in; once
            // it reports, hold where it is.
            self.plant.safe();
            if !self.plant.has_reported() {
                return Ok(());
            }
            self.plant.sense(&mut self.sensed);
            self.hold.copy_from_slice(&self.sensed.q);
            self.hold_valid = true;
            self.pidf.reset(&[]);
        }
        self.q_ref = self.hold;
        self.qd_ref = [0.0; NJ];
        self.track()
    }

    fn safe(&mut self) {
        self.plant.safe();
    }

    fn counters(&self) -> Option<std::sync::Arc<crate::plant::PlantCounters>> {
        self.plant.counters()
    }
}
