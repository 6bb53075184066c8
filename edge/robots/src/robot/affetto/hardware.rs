//! Affetto itself, behind its UDP protocol: the same robot model (task
//! space, kinematics, references, PIDF, homing) as the simulated arm, with
//! the plant replaced by the network driver [`AffettoUdp`].

use skillmem_shared::task::{Task, TaskSpace};

use super::{AffettoRobot, AffettoSetup, AffettoStation};
use crate::control::pidf::PidfController;
use crate::plant::affetto::udp::{AffettoUdp, UdpSettings};
use crate::robot::{Robot, RobotError};
use crate::rollout::Layout;
use crate::trajectory::JointTrajectory;

/// The robot model of [`AffettoRobot`] driving a robot over UDP.
#[derive(Clone, Debug)]
pub struct AffettoHardware {
    /// Task family, kinematics, PIDF gains, homing.
    pub model: AffettoRobot,
    /// The robot's and this controller's addresses, the sensor time-out.
    pub udp: UdpSettings,
}

impl Robot for AffettoHardware {
    type Setup = AffettoSetup;
    type Station = AffettoStation<AffettoUdp>;

    fn describe(&self) -> String {
        format!(
            "affetto over UDP (robot {}, listening on {}, sensor time-out {} ms)",
            self.udp.robot, self.udp.listen, self.udp.sensor_timeout_ms
        )
    }

    fn task_space(&self) -> TaskSpace {
        AffettoRobot::task_space()
    }

    fn layout(&self) -> Layout {
        self.model.layout()
    }

    fn control_period_s(&self) -> f64 {
        self.model.control_period_s()
    }

    fn substeps(&self) -> usize {
        1
    }

    fn control_samples(&self, task: &Task) -> usize {
        self.model.control_samples(task)
    }

    fn reference_key(&self, task: &Task) -> Vec<u64> {
        self.model.reference_key(task)
    }

    fn reference(&self, task: &Task) -> Result<JointTrajectory, RobotError> {
        self.model.reference(task)
    }

    fn setup(&self, _task: &Task) -> AffettoSetup {
        AffettoSetup
    }

    fn station(&self) -> AffettoStation<AffettoUdp> {
        let period = self.model.plant.control_period_s;
        let pidf = PidfController::new(self.model.gains, period)
            .unwrap_or_else(|e| unreachable!("validated gains: {e}"));
        AffettoStation::new(
            AffettoUdp::bind(self.udp, period),
            pidf,
            self.model.homing,
            period,
        )
    }
}
