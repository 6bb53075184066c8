//! The simulated 6-DOF pneumatic arm of Affetto as a [`Plant`] (paper §III-B,
//! DESIGN.md §4).
//!
//! ```text
//! valve commands a, b (kPa) ─ clip 0–600, 8-bit ─ transport delay (40 ms + U(0, 33) ms per rollout)
//!   ─ chamber lag (fill 60 ms, exhaust 100 ms), rate limit, polytropic compression by the
//!     piston's motion (the co-contraction stiffness) ─ τ = r·A·(p_a − p_b)
//!   ─ M(q) q̈ + C q̇ + g(q) = τ − friction(q̇) + limits(q, q̇)   (6-DOF chain, 1 ms)
//!   ─ sensors every 10 ms: q in % of range + noise → 5th-order 10 Hz Butterworth; p_a, p_b + noise
//! ```
//!
//! * [`chain`], [`dynamics`] — kinematics (hand point, Jacobian) and
//!   rigid-body dynamics (CRBA mass matrix, RNEA bias forces) of the
//!   child-sized right arm, with per-joint armature;
//! * [`valve`] — the command path, chambers, torque, friction, joint limits;
//! * [`sensor`] — the 100 Hz sensors and their filter;
//! * [`common`] — joint limits in % of range, constants, noise.
//!
//! Integration: semi-implicit Euler at [`AffettoParams::physics_step_s`]
//! (1 ms), `q̇ += h q̈`, `q += h q̇`, with the viscous friction `B q̇` taken
//! implicitly (`(M + h B) q̈ = τ − h(q, q̇) − B q̇`,
//! [`chain::Chain::damped_accelerations`]): pneumatic joints are heavily
//! damped (seal friction, throttled flow), and the explicit step would not
//! be stable for the wrist's small inertia. One [`Plant::step`] holds the 12
//! valve commands for one control period (1/30 s by default) and runs the
//! physics steps until the plant's clock reaches the end of it (the clock
//! counts control periods, so 1/30 s periods do not drift against the 1 ms
//! grid). [`Plant::sense`] reports the latest sensor sample: q in % of
//! range after the filter, the 12 pressures in kPa; `dq` is left at zero
//! (the PIDF differentiates q itself, as Affetto's library does).
//!
//! Per rollout ([`AffettoSim::new_rollout`]) the transport delay is drawn
//! again from the plant's seeded RNG. The arm is never teleported: a
//! rollout starts wherever the last one left it ([`crate::robot::affetto`]
//! homes it under PIDF). [`AffettoSim::new`] starts at the rest pose with
//! vented chambers.

pub mod chain;
pub mod common;
pub mod dynamics;
pub mod sensor;
pub mod udp;
pub mod valve;
pub mod wire;

use rand::SeedableRng;

use self::chain::{Chain, ChainParams, NJ};
use self::common::{JointLimits, SimRng, N_CHAMBERS};
use self::sensor::{SensorParams, Sensors};
use self::valve::{Chambers, PneumaticParams};
use super::{Plant, PlantFault, Sensed};

/// Everything that defines the simulated arm.
#[derive(Clone, Debug, PartialEq)]
pub struct AffettoParams {
    /// Links, joints, limits, rest pose.
    pub chain: ChainParams,
    /// Valves, chambers, friction, joint-limit springs.
    pub pneumatic: PneumaticParams,
    /// Sensor rate, filter, noise.
    pub sensor: SensorParams,
    /// Physics step, s (1 ms).
    pub physics_step_s: f64,
    /// Control period, s (1/30 s, Affetto's library).
    pub control_period_s: f64,
    /// Seed of the plant's noise and per-rollout delays.
    pub seed: u64,
}

impl Default for AffettoParams {
    fn default() -> Self {
        Self {
            chain: ChainParams::default(),
            pneumatic: PneumaticParams::default(),
            sensor: SensorParams::default(),
            physics_step_s: 1e-3,
            control_period_s: 1.0 / 30.0,
            seed: 1,
        }
    }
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
    chambers: Chambers,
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
        let chambers = Chambers::new(params.pneumatic, h).map_err(|e| bad(&e))?;
        let sensors = Sensors::new(params.sensor, limits).map_err(|e| bad(&e))?;
        let sensor_every = (1.0 / (params.sensor.sample_rate_hz * h)).round().max(1.0) as u64;
        let mut sim = Self {
            rng: SimRng::seed_from_u64(params.seed),
            q: params.chain.rest_pose_rad,
            qd: [0.0; NJ],
            chain,
            chambers,
            sensors,
            limits,
            params,
            steps: 0,
            periods: 0,
            sensor_every,
            delay_s: 0.0,
        };
        sim.chambers.reset(0.0);
        let (q, p) = (sim.q, *sim.chambers.pressures());
        sim.sensors.reset_to(&q, &p);
        sim.new_rollout();
        Ok(sim)
    }

    /// Draws this rollout's transport delay (base + uniform jitter).
    pub fn new_rollout(&mut self) {
        let h = self.params.physics_step_s;
        let steps = self
            .params
            .pneumatic
            .draw_delay_steps(h, &mut self.rng)
            .min(self.chambers.delay_capacity_steps());
        // Within capacity by the `min` above.
        let _ = self.chambers.set_delay_steps(steps);
        self.delay_s = steps as f64 * h;
    }

    /// The transport delay of the current rollout, s.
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
        self.chambers.reset(pressure_kpa);
        let p = *self.chambers.pressures();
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
        self.chambers.set_command(command_kpa);
    }

    /// Sets the 12 valve commands as the wire protocol's 0–255 codes.
    pub fn set_codes(&mut self, codes: &[u8; N_CHAMBERS]) {
        self.chambers.set_codes(codes);
    }

    /// One physics step of `physics_step_s`; samples the sensors on their grid.
    pub fn physics_step(&mut self) {
        let h = self.params.physics_step_s;
        self.chambers.step(h);
        self.chambers.compress(&self.qd, h);
        let p = &self.params.pneumatic;
        let drive = self.chambers.torques();
        // Coulomb friction explicitly; the viscous part implicitly (below).
        let coulomb = p.coulomb_friction(&self.qd);
        let limit = p.limit_torque(&self.q, &self.qd, &self.limits);
        let tau: [f64; NJ] = std::array::from_fn(|j| drive[j] + coulomb[j] + limit[j]);
        let qdd = self
            .chain
            .damped_accelerations(&self.q, &self.qd, &tau, &p.viscous_nms_per_rad, h)
            .unwrap_or([0.0; NJ]);
        for ((q, qd), a) in self.q.iter_mut().zip(&mut self.qd).zip(qdd) {
            *qd += h * a;
            *q += h * *qd;
        }
        self.steps += 1;
        if self.steps.is_multiple_of(self.sensor_every) {
            let pressures = *self.chambers.pressures();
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

    /// The latest sensor packet: q (%), p_a, p_b (kPa) per joint, in joint order.
    #[must_use]
    pub fn packet(&self) -> [f64; 3 * NJ] {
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
