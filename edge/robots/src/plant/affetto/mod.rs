//! The simulated 6-DOF pneumatic arm of Affetto as a [`Plant`] (paper §III-B).
//!
//! Two models of the pneumatics ([`AffettoModel`]), one arm. `flow`, as
//! hard as the robot, is the default; `smooth`, the first model, is kept
//! selectable and reported beside it (ARCHITECTURE.md, "The Affetto
//! plant").
//!
//! ```text
//! flow (as hard as the robot):
//!   valve commands a, b (kPa) ─ clip 0–600, 8-bit ─ network (40 ms + U(0, 3) ms per packet)
//!   ─ valve board latching at its own drifting 30 Hz clock            [board]
//!   ─ regulator with ±3 kPa hysteresis, ISO 6358 flow from a 700 kPa supply / to the atmosphere,
//!     ṗ = n/V(q)·(R·T·ṁ − p·V̇)                                        [flow]
//!   ─ τ = r·A·(p_a − p_b) − Stribeck friction (stiction)              [friction]
//! smooth (the model of the first review; kept for comparison):
//!   valve commands ─ clip, 8-bit ─ transport delay (40 ms + U(0, 33) ms per rollout)
//!   ─ first-order lag (fill 60 ms, exhaust 100 ms), rate limit, polytropic compression
//!   ─ τ = r·A·(p_a − p_b) − viscous (0.5–3.5 N·m·s/rad) and tanh-Coulomb friction   [valve]
//! both:
//!   ─ M(q) q̈ + C q̇ + g(q) = τ + limits(q, q̇)   (6-DOF chain, 1 ms)
//!   ─ sensors every 10 ms: q in % of range + noise, p_a, p_b + noise (flow: on the 0.1 grid
//!     of the robot's packets) → the controller's 5th-order 10 Hz Butterworth (flow: on q,
//!     p_a and p_b, as affctrllib; smooth: on q only)                  [sensor]
//! ```
//!
//! * [`chain`], [`dynamics`] — kinematics (hand point, Jacobian) and
//!   rigid-body dynamics (CRBA mass matrix, RNEA bias forces) of the
//!   child-sized right arm, with per-joint armature;
//! * [`flow`], [`board`], [`friction`] — the `flow` model's chambers,
//!   command path and seal friction, each parameter with its source;
//! * [`valve`] — command quantisation, piston geometry, joint limits, and the
//!   `smooth` model's chambers and friction;
//! * [`sensor`] — the 100 Hz sensors and the controller-side filter;
//! * [`common`] — joint limits in % of range, constants, noise.
//!
//! Why two models: the `smooth` model needed viscous friction of 0.5–3.5
//! N·m·s/rad (10–100× what small cylinders' seals give) to stop a PIDF limit
//! cycle, and two identical rollouts on it differ by only 0.04–0.37 % of the
//! PIDF-only MSE (`experiment plant`): nearly linear and nearly repeatable,
//! easier than the robot.
//! `skillmem-learner experiment plant` measures both.
//!
//! Integration: semi-implicit Euler at [`AffettoParams::physics_step_s`]
//! (1 ms), `q̇ += h q̈`, `q += h q̇`, the stiff friction taken linearly
//! implicitly (`(M + h D) q̈ = τ − F(q̇) − h(q, q̇)`, with `D` the viscous
//! coefficient for `smooth`, the friction curve's slope for `flow`;
//! [`chain::Chain::damped_accelerations`]). One [`Plant::step`] holds the 12
//! valve commands for one control period (1/30 s by default) and runs the
//! physics steps until the plant's clock reaches the end of it (the clock
//! counts control periods, so 1/30 s periods do not drift against the 1 ms
//! grid). [`Plant::sense`] reports what the controller sees (after its
//! filter): q in % of range, the 12 pressures in kPa; `dq` is left at zero
//! (the PIDF differentiates q itself, as Affetto's library does).
//! [`AffettoSim::packet`] is what the robot sends, before that filter.
//!
//! Per rollout ([`AffettoSim::new_rollout`]) the `smooth` model draws its
//! transport delay again from the plant's seeded RNG; the `flow` model's
//! delay varies per packet and with the board's phase. The arm is never
//! teleported: a rollout starts wherever the last one left it
//! ([`crate::robot::affetto`] homes it under PIDF). [`AffettoSim::new`]
//! starts at the rest pose with vented chambers.

pub mod board;
pub mod chain;
pub mod common;
pub mod dynamics;
pub mod flow;
pub mod friction;
pub mod sensor;
pub mod udp;
pub mod valve;
pub mod wire;

use std::fmt;
use std::str::FromStr;

use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use self::board::{BoardParams, ValveBoard};
use self::chain::{Chain, ChainParams, NJ};
use self::common::{JointLimits, SimRng, N_CHAMBERS};
use self::flow::{FlowChambers, FlowParams};
use self::friction::Stribeck;
use self::sensor::{SensorParams, Sensors};
use self::valve::{quantised_kpa, Chambers, PneumaticParams};
use super::{Plant, PlantFault, Sensed};

/// Which model of the pneumatics the simulated arm runs (module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AffettoModel {
    /// Regulators, ISO 6358 flow, chamber volumes, stiction, quantised
    /// sensors, per-packet delays: as hard as the robot (the default).
    #[default]
    Flow,
    /// First-order chamber lags, heavy viscous friction, per-rollout delay.
    Smooth,
}

impl AffettoModel {
    /// Both models, in the order help texts list them.
    pub const ALL: [AffettoModel; 2] = [AffettoModel::Flow, AffettoModel::Smooth];

    /// The name in configurations and on command lines.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Flow => "flow",
            Self::Smooth => "smooth",
        }
    }
}

impl fmt::Display for AffettoModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for AffettoModel {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown Affetto model {s:?} (known: flow, smooth)"))
    }
}

/// Everything that defines the simulated arm.
#[derive(Clone, Debug, PartialEq)]
pub struct AffettoParams {
    /// Which pneumatics model runs.
    pub model: AffettoModel,
    /// Links, joints, limits, rest pose.
    pub chain: ChainParams,
    /// Piston geometry and joint-limit springs (both models); the `smooth`
    /// model's valves, chambers and friction.
    pub pneumatic: PneumaticParams,
    /// The `flow` model's regulators and chambers.
    pub flow: FlowParams,
    /// The `flow` model's command path.
    pub board: BoardParams,
    /// The `flow` model's seal friction.
    pub friction: Stribeck,
    /// Sensor rate, resolution, noise, filter.
    pub sensor: SensorParams,
    /// Physics step, s (1 ms).
    pub physics_step_s: f64,
    /// Control period, s (1/30 s, Affetto's library).
    pub control_period_s: f64,
    /// Seed of the plant's noise and delays.
    pub seed: u64,
}

impl Default for AffettoParams {
    /// The default model's parameters.
    fn default() -> Self {
        Self::of_model(AffettoModel::default())
    }
}

impl AffettoParams {
    /// The default parameters of `model` (the `smooth` one's sensors are
    /// unquantised, with less noise, the pressures unfiltered).
    #[must_use]
    pub fn of_model(model: AffettoModel) -> Self {
        Self {
            model,
            chain: ChainParams::default(),
            pneumatic: PneumaticParams::default(),
            flow: FlowParams::default(),
            board: BoardParams::default(),
            friction: Stribeck::default(),
            sensor: match model {
                AffettoModel::Flow => SensorParams::default(),
                AffettoModel::Smooth => SensorParams::smooth(),
            },
            physics_step_s: 1e-3,
            control_period_s: 1.0 / 30.0,
            seed: 1,
        }
    }
}

/// The pneumatics of one model. One per simulated arm, moved never: the
/// size difference of the variants costs nothing, a box would cost an
/// indirection per physics step.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
enum Pneumatics {
    Smooth(Chambers),
    Flow {
        chambers: FlowChambers,
        board: ValveBoard,
    },
}

/// Invalid simulator parameters.
#[derive(Debug, thiserror::Error)]
#[error("invalid Affetto parameters: {0}")]
pub struct AffettoParamError(pub String);

/// The simulated arm.
#[derive(Clone, Debug)]
pub struct AffettoSim {
    params: AffettoParams,
    chain: Chain,
    pneumatics: Pneumatics,
    sensors: Sensors,
    limits: JointLimits,
    rng: SimRng,
    q: [f64; NJ],
    qd: [f64; NJ],
    /// Physics steps run.
    steps: u64,
    /// Control periods run.
    periods: u64,
    /// Physics steps per sensor sample.
    sensor_every: u64,
    delay_s: f64,
}

impl AffettoSim {
    /// The arm at its rest pose, at rest, chambers vented.
    pub fn new(params: AffettoParams) -> Result<Self, AffettoParamError> {
        let bad = |e: &dyn std::fmt::Display| AffettoParamError(e.to_string());
        let chain = Chain::new(params.chain.clone()).map_err(|e| bad(&e))?;
        let limits = JointLimits::new(params.chain.lower_limit_rad, params.chain.upper_limit_rad)
            .map_err(|e| bad(&e))?;
        let h = params.physics_step_s;
        if !(h > 0.0 && params.control_period_s >= h) {
            return Err(AffettoParamError(format!(
                "physics step {h} s and control period {} s: need 0 < step ≤ period",
                params.control_period_s
            )));
        }
        let sensors = Sensors::new(params.sensor, limits).map_err(|e| bad(&e))?;
        let sensor_every = (1.0 / (params.sensor.sample_rate_hz * h)).round().max(1.0) as u64;
        let mut rng = SimRng::seed_from_u64(params.seed);
        let pneumatics = match params.model {
            AffettoModel::Smooth => {
                Pneumatics::Smooth(Chambers::new(params.pneumatic, h).map_err(|e| bad(&e))?)
            }
            AffettoModel::Flow => {
                params.friction.validate().map_err(|e| bad(&e))?;
                Pneumatics::Flow {
                    chambers: FlowChambers::new(params.flow, params.pneumatic, &limits)
                        .map_err(|e| bad(&e))?,
                    board: ValveBoard::new(params.board, 0.0, &mut rng).map_err(|e| bad(&e))?,
                }
            }
        };
        let mut sim = Self {
            rng,
            q: params.chain.rest_pose_rad,
            qd: [0.0; NJ],
            chain,
            pneumatics,
            sensors,
            limits,
            params,
            steps: 0,
            periods: 0,
            sensor_every,
            delay_s: 0.0,
        };
        sim.reset_pneumatics(0.0);
        let (q, p) = (sim.q, *sim.pressures());
        sim.sensors.reset_to(&q, &p);
        sim.new_rollout();
        Ok(sim)
    }

    fn reset_pneumatics(&mut self, pressure_kpa: f64) {
        match &mut self.pneumatics {
            Pneumatics::Smooth(chambers) => chambers.reset(pressure_kpa),
            Pneumatics::Flow { chambers, board } => {
                chambers.reset(pressure_kpa);
                board.reset(chambers.pressures()[0]);
            }
        }
    }

    /// Chamber pressures of the model (kPa, `[a₁, b₁, …]`), not as sensed.
    #[must_use]
    pub fn pressures(&self) -> &[f64; N_CHAMBERS] {
        match &self.pneumatics {
            Pneumatics::Smooth(chambers) => chambers.pressures(),
            Pneumatics::Flow { chambers, .. } => chambers.pressures(),
        }
    }

    /// `smooth`: draws this rollout's transport delay (base + uniform
    /// jitter). `flow`: nothing (its delay varies per packet on its own).
    pub fn new_rollout(&mut self) {
        let h = self.params.physics_step_s;
        match &mut self.pneumatics {
            Pneumatics::Smooth(chambers) => {
                let steps = self
                    .params
                    .pneumatic
                    .draw_delay_steps(h, &mut self.rng)
                    .min(chambers.delay_capacity_steps());
                // Within capacity by the `min` above.
                let _ = chambers.set_delay_steps(steps);
                self.delay_s = steps as f64 * h;
            }
            Pneumatics::Flow { board, .. } => {
                let b = board.params();
                // The mean command delay: dead time, half the jitter, half a board period.
                self.delay_s = b.dead_time_s + 0.5 * b.packet_jitter_s + 0.5 * board.period_s();
            }
        }
    }

    /// The command delay of the current rollout, s (`flow`: its mean).
    #[must_use]
    pub fn delay_s(&self) -> f64 {
        self.delay_s
    }

    /// Joint angles (rad) and velocities (rad/s) of the model.
    #[must_use]
    pub fn state(&self) -> ([f64; NJ], [f64; NJ]) {
        (self.q, self.qd)
    }

    /// Puts the arm at `q` (rad) at rest, chambers at `pressure_kpa`, sensors settled.
    pub fn set_state(&mut self, q: [f64; NJ], pressure_kpa: f64) {
        self.q = q;
        self.qd = [0.0; NJ];
        self.reset_pneumatics(pressure_kpa);
        let p = *self.pressures();
        self.sensors.reset_to(&self.q, &p);
    }

    /// The kinematic chain.
    #[must_use]
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Joint limits and the % mapping.
    #[must_use]
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &AffettoParams {
        &self.params
    }

    /// Sets the 12 valve commands `[a₁, b₁, …]` in kPa (quantised on the way).
    pub fn set_command(&mut self, command_kpa: &[f64; N_CHAMBERS]) {
        let now = self.time_s();
        match &mut self.pneumatics {
            Pneumatics::Smooth(chambers) => chambers.set_command(command_kpa),
            Pneumatics::Flow { board, .. } => {
                let q = command_kpa.map(quantised_kpa);
                board.send(now, &q, &mut self.rng);
            }
        }
    }

    /// Sets the 12 valve commands as the wire protocol's 0–255 codes.
    pub fn set_codes(&mut self, codes: &[u8; N_CHAMBERS]) {
        let now = self.time_s();
        match &mut self.pneumatics {
            Pneumatics::Smooth(chambers) => chambers.set_codes(codes),
            Pneumatics::Flow { board, .. } => {
                let kpa = codes.map(valve::code_to_kpa);
                board.send(now, &kpa, &mut self.rng);
            }
        }
    }

    /// One physics step of `physics_step_s`; samples the sensors on their grid.
    pub fn physics_step(&mut self) {
        let h = self.params.physics_step_s;
        let now = self.time_s();
        let p = &self.params.pneumatic;
        let limit = p.limit_torque(&self.q, &self.qd, &self.limits);
        let qdd = match &mut self.pneumatics {
            Pneumatics::Smooth(chambers) => {
                chambers.step(h);
                chambers.compress(&self.qd, h);
                let drive = chambers.torques();
                // Coulomb friction explicitly; the viscous part implicitly (below).
                let coulomb = p.coulomb_friction(&self.qd);
                let tau: [f64; NJ] = std::array::from_fn(|j| drive[j] + coulomb[j] + limit[j]);
                self.chain
                    .damped_accelerations(&self.q, &self.qd, &tau, &p.viscous_nms_per_rad, h)
            }
            Pneumatics::Flow { chambers, board } => {
                let command = *board.latched_at(now);
                chambers.step(&command, &self.q, &self.qd, h);
                let drive = chambers.torques();
                let f = &self.params.friction;
                // Linearly implicit: D = max(dF/dv, F/v) at q̇, τ' = τ − F(q̇) + D q̇.
                let slope: [f64; NJ] = std::array::from_fn(|j| f.damping(j, self.qd[j]));
                let tau: [f64; NJ] = std::array::from_fn(|j| {
                    drive[j] + limit[j] - f.force(j, self.qd[j]) + slope[j] * self.qd[j]
                });
                self.chain
                    .damped_accelerations(&self.q, &self.qd, &tau, &slope, h)
            }
        }
        .unwrap_or([0.0; NJ]);
        for ((q, qd), a) in self.q.iter_mut().zip(&mut self.qd).zip(qdd) {
            *qd += h * a;
            *q += h * *qd;
        }
        self.steps += 1;
        if self.steps.is_multiple_of(self.sensor_every) {
            let pressures = *self.pressures();
            self.sensors.sample(&self.q, &pressures, &mut self.rng);
        }
    }

    /// Runs physics steps until the clock reaches the end of the next control period.
    pub fn advance_period(&mut self) {
        self.periods += 1;
        let end = self.periods as f64 * self.params.control_period_s;
        let h = self.params.physics_step_s;
        while (self.steps as f64 + 0.5) * h < end {
            self.physics_step();
        }
    }

    /// The latest packet the robot sends (before the controller's filter):
    /// q (%), p_a, p_b (kPa) per joint, in joint order.
    #[must_use]
    pub fn packet(&self) -> [f64; 3 * NJ] {
        self.sensors.raw_packet()
    }

    /// The latest readings as the controller sees them (after its filter),
    /// in the packet's order.
    #[must_use]
    pub fn filtered_packet(&self) -> [f64; 3 * NJ] {
        self.sensors.packet()
    }

    /// Simulated time, s.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.params.physics_step_s
    }
}

impl Plant for AffettoSim {
    fn dof(&self) -> usize {
        NJ
    }

    fn actuators(&self) -> usize {
        N_CHAMBERS
    }

    fn pressures(&self) -> usize {
        N_CHAMBERS
    }

    fn period_s(&self) -> f64 {
        self.params.control_period_s
    }

    fn step(&mut self, command: &[f64]) -> Result<(), PlantFault> {
        let mut c = [0.0; N_CHAMBERS];
        c.copy_from_slice(&command[..N_CHAMBERS]);
        self.set_command(&c);
        self.advance_period();
        Ok(())
    }

    fn sense(&self, out: &mut Sensed) {
        out.q.copy_from_slice(self.sensors.q_pct());
        out.dq.fill(0.0);
        out.pressure.copy_from_slice(self.sensors.pressures_kpa());
    }

    fn safe(&mut self) {
        // Vent every chamber: the arm goes limp, as Affetto's does.
        self.set_command(&[0.0; N_CHAMBERS]);
    }
}
