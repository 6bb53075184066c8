//! The control thread's work allocates nothing: a counting global allocator
//! counts allocations made by this thread while the control loop takes a job,
//! runs every tick of a whole rollout (arm2, the simulated Affetto with its
//! homing, Affetto over UDP with a packet before every tick), and hands the
//! job back.

// A counting GlobalAlloc is unsafe to implement.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use skillmem_edge::link::{link, Job, JobTag};
use skillmem_edge::rt::control_loop::{ControlLoop, Step};
use skillmem_robots::job::JobBuilder;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::Robot;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::msg::RolloutId;
use skillmem_shared::task::Task;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// A control loop of `robot` with one job of `task` waiting (built on this
/// thread before anything is counted).
fn loop_with_job<R: Robot>(
    robot: &R,
    task: &Task,
) -> (
    ControlLoop<R::Station>,
    skillmem_edge::link::CommsEnd<R::Setup>,
) {
    let dmp = DmpConfig::default();
    // θ with some content, so that the decoded feed-forward is not all zero.
    let mut theta = Theta::zeros(robot.dof(), dmp.params_per_dof());
    for j in 0..robot.dof() {
        for (i, v) in theta.of_dof_mut(j).iter_mut().enumerate() {
            *v = 0.01 * (i % 7) as f64;
        }
    }
    let mut builder = JobBuilder::new(robot.clone());
    let prepared = builder.build(task, &theta, &dmp).expect("valid job");
    let (rt, mut comms) = link::<R::Setup>(8192);
    let control = ControlLoop::new(robot.station(), rt);
    let job = Job {
        tag: JobTag::Command(RolloutId { session: 1, seq: 1 }),
        setup: prepared.setup,
        run: prepared.run,
        model_version: 0,
        fault: None,
    };
    assert!(comms.jobs.push(job).is_ok());
    (control, comms)
}

/// Runs one rollout of `task` through the control loop; returns (ticks, allocations).
fn one_rollout<R: Robot>(robot: R, task: &Task) -> (u64, u64, u64) {
    let (mut control, mut comms) = loop_with_job(&robot, task);

    let before = count();
    let mut ticks = 0;
    while control.step() == Step::Played {
        ticks += 1;
    }
    let allocations = count() - before;
    // The job came back whole; its memory is freed here, on the comms side.
    let back = comms.done.pop().expect("finished job");
    assert!(back.fault.is_none());
    (ticks, allocations, back.run.record().stats.ticks)
}

#[test]
fn a_whole_arm2_rollout_through_the_control_loop_allocates_nothing() {
    let (ticks, allocations, recorded) = one_rollout(Arm2Robot::default(), &Task(vec![0.3, 1.0]));
    assert_eq!(ticks, 4000);
    assert_eq!(recorded, 4000);
    assert_eq!(allocations, 0, "{allocations} allocations in {ticks} ticks");
}

#[test]
fn a_whole_affetto_rollout_with_homing_allocates_nothing() {
    use skillmem_robots::plant::affetto::AffettoModel;
    for model in AffettoModel::ALL {
        let robot = AffettoRobot::of_model(model);
        let samples = robot.samples_for(3.0) as u64;
        let (ticks, allocations, recorded) = one_rollout(robot, &Task(vec![0.4, 3.0]));
        // Homing (2.5 s at 30 Hz) and the rollout's own ticks.
        assert_eq!(ticks, 75 + samples, "{model}");
        assert_eq!(recorded, samples, "{model}");
        assert_eq!(
            allocations, 0,
            "{model}: {allocations} allocations in {ticks} ticks"
        );
    }
}

#[test]
fn the_affetto_udp_driver_allocates_nothing_per_tick() {
    use skillmem_robots::plant::affetto::udp::UdpSettings;
    use skillmem_robots::plant::affetto::wire::{format_sensor, MAX_SENSOR_BYTES};
    use skillmem_robots::robot::affetto::AffettoHardware;
    use std::net::UdpSocket;

    let robot_socket = UdpSocket::bind("127.0.0.1:17590").expect("robot socket");
    robot_socket.set_nonblocking(true).expect("non-blocking");
    let robot = AffettoHardware {
        model: AffettoRobot::default(),
        udp: UdpSettings {
            robot: "127.0.0.1:17590".parse().expect("addr"),
            listen: "127.0.0.1:17591".parse().expect("addr"),
            sensor_timeout_ms: 60_000,
            sensor_from: None,
            filter: true,
            filter_pressures: true,
        },
    };
    let (mut control, mut comms) = loop_with_job(&robot, &Task(vec![0.4, 1.6]));
    // A sensor packet before every tick (the stand-in robot's part, not counted).
    let mut packet = [0u8; MAX_SENSOR_BYTES];
    let values: [f64; 18] = std::array::from_fn(|i| if i % 3 == 0 { 50.0 } else { 300.0 });
    let n = format_sensor(&values, &mut packet);
    let (mut ticks, mut allocations) = (0u64, 0u64);
    loop {
        robot_socket
            .send_to(&packet[..n], "127.0.0.1:17591")
            .expect("send");
        let before = count();
        let step = control.step();
        allocations += count() - before;
        if step != Step::Played {
            break;
        }
        ticks += 1;
        // Drain what the driver sent (commands), outside the count.
        let mut buf = [0u8; 256];
        while robot_socket.recv_from(&mut buf).is_ok() {}
    }
    let back = comms.done.pop().expect("finished job");
    assert!(back.fault.is_none(), "{:?}", back.fault);
    assert!(ticks > 75, "{ticks} ticks");
    assert_eq!(allocations, 0, "{allocations} allocations in {ticks} ticks");
}
