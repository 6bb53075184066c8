//! The real robot (or `skillmem-edge affetto-sim`) behind Affetto's UDP
//! protocol ([`super::wire`]) as a [`Plant`]: the edge's hardware driver.
//!
//! Every valid sensor packet goes through the controller-side filter of
//! affctrllib (a 5th-order 10 Hz Butterworth on q, p_a and p_b, per packet
//! at the robot's 100 Hz; [`UdpSettings::filter`] and
//! [`UdpSettings::filter_pressures`], on by default), primed at the first
//! packet, and again at the first after a silence of the sensor time-out,
//! so that it starts without a transient.
//!
//! One non-blocking socket bound to the controller's address. Each tick,
//! [`Plant::refresh`] takes the newest sensor packet that has arrived (all
//! waiting datagrams are drained, in their order of arrival) just before the
//! controller reads it. A datagram from another address than the robot's
//! ([`UdpSettings::sensor_from`]) is refused unread
//! ([`PlantCounters::wrong_source`]: any host on the network could otherwise
//! steer the arm with well-formed packets); a malformed one is counted in
//! [`PlantCounters::malformed`] and skipped; one byte for byte equal to the
//! packet before is counted in [`PlantCounters::repeated`] and taken like
//! any other (a network's duplicate, or a robot at rest whose readings did
//! not change: the two cannot be told apart, and skipping the second would
//! time out a robot that holds still). A tick that finds no fresh packet (after the first packet) is a
//! gap ([`PlantCounters::gaps`]; the controller reuses the last reading).
//! [`Plant::step`] quantises the 12 valve commands (kPa →
//! 0–255) and sends one command packet to the robot. The control loop's
//! realtime pacing gives the 30 Hz; the step itself never blocks. When the
//! silence would pass [`UdpSettings::sensor_timeout_ms`] before the next tick
//! (silence + one period ≥ time-out; the silence counts from the bind), the
//! refresh fails with [`PlantFault::SensorTimeout`] and the loop sends the plant to
//! its safe state ([`Plant::safe`]: every valve vented, code 0). Nothing here
//! allocates after [`AffettoUdp::bind`].

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::chain::NJ;
use super::common::N_CHAMBERS;
use super::sensor::PacketFilter;
use super::valve::quantise_kpa;
use super::wire::{self, CONTROLLER_PORT, MAX_COMMAND_BYTES, ROBOT_PORT};
use crate::plant::{Plant, PlantCounters, PlantFault, Sensed};

/// Where the robot is and how long it may be silent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UdpSettings {
    /// The robot's address (it listens there for command packets).
    #[serde(default = "default_robot")]
    pub robot: SocketAddr,
    /// This controller's address (the robot sends sensor packets there).
    #[serde(default = "default_listen")]
    pub listen: SocketAddr,
    /// Silence after which the plant goes to its safe state, ms.
    #[serde(default = "default_timeout")]
    pub sensor_timeout_ms: u32,
    /// The address sensor packets must come from; datagrams from any other
    /// are refused and counted. Unset: the robot's address. Port 0: any
    /// port of that host (a robot that sends from another port than it
    /// listens on).
    #[serde(default)]
    pub sensor_from: Option<SocketAddr>,
    /// Low-pass every received packet's q as affctrllib's `AffState` does
    /// (5th-order Butterworth, 10 Hz at the robot's 100 Hz): the robot
    /// sends raw readings, and so does `affetto-sim`.
    #[serde(default = "default_filter")]
    pub filter: bool,
    /// With `filter`, the pressures too (affctrllib filters q, p_a and p_b
    /// alike; `false` matches the `smooth` model's unfiltered pressures).
    #[serde(default = "default_filter")]
    pub filter_pressures: bool,
}

fn default_filter() -> bool {
    true
}

fn default_robot() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], ROBOT_PORT))
}
fn default_listen() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], CONTROLLER_PORT))
}
fn default_timeout() -> u32 {
    200
}

impl Default for UdpSettings {
    fn default() -> Self {
        Self {
            robot: default_robot(),
            listen: default_listen(),
            sensor_timeout_ms: default_timeout(),
            sensor_from: None,
            filter: default_filter(),
            filter_pressures: default_filter(),
        }
    }
}

/// The robot over UDP.
#[derive(Debug)]
pub struct AffettoUdp {
    settings: UdpSettings,
    socket: Result<UdpSocket, std::io::ErrorKind>,
    period_s: f64,
    last_packet: Instant,
    q: [f64; NJ],
    pressure: [f64; N_CHAMBERS],
    /// The controller-side filter, when [`UdpSettings::filter`]; set at
    /// the first packet.
    filter: Option<PacketFilter>,
    filter_primed: bool,
    /// The last accepted sensor datagram (to tell a duplicate).
    last_raw: [u8; MAX_DATAGRAM],
    last_len: usize,
    /// A fresh packet was taken since the last tick's refresh.
    fresh: bool,
    counters: Arc<PlantCounters>,
}

impl UdpSettings {
    /// True if a datagram from `from` may be a sensor packet of the robot.
    #[must_use]
    pub fn accepts(&self, from: SocketAddr) -> bool {
        let want = self.sensor_from.unwrap_or(self.robot);
        from.ip() == want.ip() && (want.port() == 0 || from.port() == want.port())
    }
}

/// The longest datagram read, bytes (a sensor packet is at most ~300).
const MAX_DATAGRAM: usize = 1024;

/// The robot's sensor rate, Hz (affctrllib: `[affetto.state] freq = 100`).
pub const SENSOR_RATE_HZ: f64 = 100.0;
/// The cut-off of affctrllib's Butterworth, Hz.
pub const FILTER_CUTOFF_HZ: f64 = 10.0;

impl AffettoUdp {
    /// Binds the controller's socket. A bind that fails is kept as the
    /// plant's fault: every step then reports it (the edge goes safe and
    /// says why) rather than the edge failing to start.
    #[must_use]
    pub fn bind(settings: UdpSettings, period_s: f64) -> Self {
        let socket = UdpSocket::bind(settings.listen)
            .and_then(|s| s.set_nonblocking(true).map(|()| s))
            .map_err(|e| e.kind());
        Self {
            settings,
            socket,
            period_s,
            last_packet: Instant::now(),
            q: [50.0; NJ],
            pressure: [0.0; N_CHAMBERS],
            filter: settings.filter.then(|| {
                PacketFilter::new(FILTER_CUTOFF_HZ, SENSOR_RATE_HZ, settings.filter_pressures)
                    .unwrap_or_else(|e| unreachable!("a valid constant design: {e}"))
            }),
            filter_primed: false,
            last_raw: [0; MAX_DATAGRAM],
            last_len: 0,
            fresh: false,
            counters: Arc::new(PlantCounters::default()),
        }
    }

    /// The driver's counters.
    #[must_use]
    pub fn counters(&self) -> Arc<PlantCounters> {
        self.counters.clone()
    }

    /// Sends 12 valve codes.
    fn send(&self, codes: &[u8; N_CHAMBERS]) -> Result<(), PlantFault> {
        let socket = self.socket.as_ref().map_err(|k| PlantFault::Link(*k))?;
        let mut buf = [0u8; MAX_COMMAND_BYTES];
        let n = wire::format_command(codes, &mut buf);
        match socket.send_to(&buf[..n], self.settings.robot) {
            Ok(_) => Ok(()),
            // A full send buffer or an unreachable port (ICMP) is the robot's
            // silence, which the sensor time-out catches.
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::ConnectionRefused
                ) =>
            {
                Ok(())
            }
            Err(e) => Err(PlantFault::Link(e.kind())),
        }
    }

    /// Takes every waiting datagram; keeps the newest valid sensor packet.
    fn drain(&mut self) {
        let mut buf = [0u8; MAX_DATAGRAM];
        loop {
            let Ok(socket) = self.socket.as_ref() else {
                return;
            };
            match socket.recv_from(&mut buf) {
                Ok((_, from)) if !self.settings.accepts(from) => {
                    self.counters.wrong_source.fetch_add(1, Ordering::Relaxed);
                }
                Ok((n, _)) => match wire::parse_sensor(&buf[..n]) {
                    Ok(v) => {
                        if buf[..n] == self.last_raw[..self.last_len] {
                            self.counters.repeated.fetch_add(1, Ordering::Relaxed);
                        }
                        self.last_len = n;
                        self.last_raw[..n].copy_from_slice(&buf[..n]);
                        self.take(&v);
                    }
                    Err(_) => {
                        self.counters.malformed.fetch_add(1, Ordering::Relaxed);
                    }
                },
                // WouldBlock: nothing more waiting; ConnectionRefused: an ICMP
                // echo of an earlier send to a closed port.
                Err(_) => return,
            }
        }
    }

    /// Takes one sensor packet's 18 values (through the filter, if any).
    fn take(&mut self, v: &[f64; wire::SENSOR_VALUES]) {
        let q: [f64; NJ] = std::array::from_fn(|j| v[3 * j]);
        let p: [f64; N_CHAMBERS] = std::array::from_fn(|c| v[3 * (c / 2) + 1 + c % 2]);
        // After a silence the filter would ring from the old readings:
        // start it anew at the first packet.
        if self.last_packet.elapsed().as_secs_f64() * 1e3
            >= f64::from(self.settings.sensor_timeout_ms)
        {
            self.filter_primed = false;
        }
        match &mut self.filter {
            Some(f) => {
                if !self.filter_primed {
                    f.reset_to(&q, &p);
                    self.filter_primed = true;
                }
                f.process(&q, &p);
                self.q = *f.q_pct();
                self.pressure = *f.pressures_kpa();
            }
            None => {
                self.q = q;
                self.pressure = p;
            }
        }
        self.last_packet = Instant::now();
        self.fresh = true;
        self.counters.packets.fetch_add(1, Ordering::Relaxed);
        self.counters.link_down.store(false, Ordering::Relaxed);
    }
}

impl Plant for AffettoUdp {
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
        self.period_s
    }

    fn step(&mut self, command: &[f64]) -> Result<(), PlantFault> {
        let codes: [u8; N_CHAMBERS] = std::array::from_fn(|i| quantise_kpa(command[i]));
        self.send(&codes)
    }

    fn refresh(&mut self) -> Result<(), PlantFault> {
        self.fresh = false;
        self.drain();
        if !self.fresh && self.counters.packets.load(Ordering::Relaxed) > 0 {
            self.counters.gaps.fetch_add(1, Ordering::Relaxed);
        }
        // The time-out holds to the tick: a silence that would pass it before
        // the next tick ends the rollout now.
        let silent = self.last_packet.elapsed().as_secs_f64();
        let ms = (silent * 1e3) as u32;
        if ((silent + self.period_s) * 1e3) as u32 >= self.settings.sensor_timeout_ms {
            self.counters.timeouts.fetch_add(1, Ordering::Relaxed);
            self.counters.link_down.store(true, Ordering::Relaxed);
            return Err(PlantFault::SensorTimeout { ms });
        }
        Ok(())
    }

    fn sense(&self, out: &mut Sensed) {
        out.q.copy_from_slice(&self.q);
        out.dq.fill(0.0);
        out.pressure.copy_from_slice(&self.pressure);
    }

    fn safe(&mut self) {
        let _ = self.send(&[0; N_CHAMBERS]);
        // Keep reading, so that a robot that comes back is seen at once.
        self.drain();
    }
}

impl crate::robot::affetto::StationPlant for AffettoUdp {
    fn new_rollout(&mut self) {
        // A fresh rollout gets a fresh time-out window once the robot talks.
        self.drain();
    }

    fn counters(&self) -> Option<Arc<PlantCounters>> {
        Some(self.counters.clone())
    }

    fn has_reported(&self) -> bool {
        self.counters.packets.load(Ordering::Relaxed) > 0
    }
}
