//! Plants: what the feedback controller drives.
//!
//! A [`Plant`] advances by one feedback period holding a command, and reports
//! what its sensors see. The simulated compliant arm ([`arm2::Arm2`]) is one
//! implementation; the pneumatic Affetto arm (simulated, and the real robot
//! behind its UDP protocol) are others. The trait takes `&mut self` and
//! caller-owned buffers so that a step neither locks nor allocates.
//!
//! A command has [`Plant::actuators`] values: one torque per DOF for arm2,
//! two valve pressures per joint for an antagonistic pneumatic arm. A step
//! can fail ([`PlantFault`]: a robot behind a network can go silent); the
//! fault is a plain value, so reporting it allocates nothing.

pub mod affetto;
pub mod arm2;

use std::fmt;

/// What the controller sees of the plant at one instant. Buffers are sized once
/// ([`Sensed::new`], [`Sensed::with_pressures`]) and refilled by [`Plant::sense`].
#[derive(Clone, Debug, PartialEq)]
pub struct Sensed {
    /// Controlled joint positions q (arm2: link-side angle `q_a + q_p`, rad).
    pub q: Vec<f64>,
    /// Velocity the controller damps (arm2: the actuated joint's own velocity
    /// `q̇_a`, rad/s).
    pub dq: Vec<f64>,
    /// Chamber pressures `[p_a1, p_b1, p_a2, p_b2, …]` (kPa) of a pneumatic
    /// plant; empty for a torque-driven one.
    pub pressure: Vec<f64>,
}

impl Sensed {
    /// Zeroed buffers for `dof` joints without pressures.
    #[must_use]
    pub fn new(dof: usize) -> Self {
        Self::with_pressures(dof, 0)
    }

    /// Zeroed buffers for `dof` joints and `pressures` pressure readings.
    #[must_use]
    pub fn with_pressures(dof: usize, pressures: usize) -> Self {
        Self {
            q: vec![0.0; dof],
            dq: vec![0.0; dof],
            pressure: vec![0.0; pressures],
        }
    }
}

/// Why a plant could not step. `Copy`, so the real-time side reports it
/// without allocating.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantFault {
    /// No sensor packet for this long (ms).
    SensorTimeout {
        /// Silence so far, ms.
        ms: u32,
    },
    /// The link to the robot failed (an I/O error of this kind).
    Link(std::io::ErrorKind),
}

impl fmt::Display for PlantFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::SensorTimeout { ms } => write!(f, "no sensor data for {ms} ms"),
            Self::Link(kind) => write!(f, "robot link failed: {kind}"),
        }
    }
}

impl std::error::Error for PlantFault {}

/// A plant stepped at the feedback rate.
pub trait Plant {
    /// Number of controlled DOF.
    fn dof(&self) -> usize;
    /// Number of command values per step (arm2: one torque per DOF).
    fn actuators(&self) -> usize;
    /// Number of pressure readings in [`Sensed::pressure`] (0: none).
    fn pressures(&self) -> usize {
        0
    }
    /// Feedback period in s: the time one [`Plant::step`] advances.
    fn period_s(&self) -> f64;
    /// Advances one feedback period holding `command` ([`Plant::actuators`] values).
    fn step(&mut self, command: &[f64]) -> Result<(), PlantFault>;
    /// Takes in what the sensors reported since the last call, just before
    /// [`Plant::sense`] (a network driver reads its socket here, so that the
    /// controller sees the newest packet); a simulator has nothing to do.
    fn refresh(&mut self) -> Result<(), PlantFault> {
        Ok(())
    }
    /// Writes the current sensor readings into `out`.
    fn sense(&self, out: &mut Sensed);
    /// Commands the plant's safe state (e.g. valves vented); a simulated
    /// torque-driven plant has none beyond zero torque.
    fn safe(&mut self) {}
}

/// Counters a plant driver keeps for the edge's status (atomics: the
/// control thread writes them, the comms thread reads them).
#[derive(Debug, Default)]
pub struct PlantCounters {
    /// Sensor packets received and used.
    pub packets: std::sync::atomic::AtomicU64,
    /// Datagrams that were not sensor packets (counted and skipped).
    pub malformed: std::sync::atomic::AtomicU64,
    /// Sensor time-outs (each sends the plant to its safe state).
    pub timeouts: std::sync::atomic::AtomicU64,
    /// Datagrams from another address than the robot's (refused unread).
    pub wrong_source: std::sync::atomic::AtomicU64,
    /// Sensor packets identical to the one before (a duplicate on the
    /// network; skipped, so that the filter does not take it twice).
    pub repeated: std::sync::atomic::AtomicU64,
    /// Control ticks that found no fresh sensor packet (after the first).
    pub gaps: std::sync::atomic::AtomicU64,
    /// Set at a sensor time-out, cleared by the next sensor packet.
    pub link_down: std::sync::atomic::AtomicBool,
}

impl PlantCounters {
    /// The plant can run a rollout: a packet came, and none is overdue.
    #[must_use]
    pub fn ready(&self) -> bool {
        use std::sync::atomic::Ordering::Relaxed;
        self.packets.load(Relaxed) > 0 && !self.link_down.load(Relaxed)
    }
}
