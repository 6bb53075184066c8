//! What the control loop drives: a plant with its feedback controller.
//!
//! A [`Station`] starts a rollout ([`Station::begin`]: a simulated arm2 is
//! re-created at rest in the start pose with the task's load; a robot that
//! cannot be teleported brings itself there first, in ticks of its own),
//! runs its ticks, holds the pose between rollouts, and goes to its safe
//! state after a plant fault. All of it runs on the control thread and must
//! not allocate. [`play`] runs one rollout to the end as fast as the CPU
//! allows (in-process experiments, tests, benchmarks); the edge's control
//! loop calls the same methods against a clock.

use skillmem_shared::rollout::RolloutRecord;

use crate::plant::PlantFault;
use crate::rollout::RolloutRun;

/// A plant and its controller, driven by the control loop.
pub trait Station: Send + 'static {
    /// Per-rollout set-up sent with each job (e.g. arm2's load).
    type Setup: Send + 'static;
    /// Prepares `run` (its reference's first sample is the start pose).
    fn begin(&mut self, setup: &Self::Setup, run: &RolloutRun<'_>);
    /// One feedback tick of `run` (or of the station's own start-up phase
    /// before it); false once the run is done.
    fn tick(&mut self, run: &mut RolloutRun<'_>) -> Result<bool, PlantFault>;
    /// One tick between rollouts: hold the last pose.
    fn hold(&mut self) -> Result<(), PlantFault>;
    /// After a fault: command the plant's safe state.
    fn safe(&mut self);
    /// The plant driver's counters for the status, where it keeps some.
    fn counters(&self) -> Option<std::sync::Arc<crate::plant::PlantCounters>> {
        None
    }
}

/// Runs `run` on `station` to the end, as fast as the CPU allows.
pub fn play<T: Station>(
    station: &mut T,
    setup: &T::Setup,
    mut run: RolloutRun<'_>,
) -> Result<RolloutRecord, PlantFault> {
    station.begin(setup, &run);
    loop {
        match station.tick(&mut run) {
            Ok(true) => {}
            Ok(false) => break,
            Err(fault) => {
                station.safe();
                return Err(fault);
            }
        }
        if run.is_done() {
            break;
        }
    }
    Ok(run.into_record())
}
