//! The control thread's work allocates nothing: a counting global allocator
//! counts allocations made by this thread while the control loop takes a job,
//! runs every tick of a 4 s arm2 rollout, and hands the job back.

// A counting GlobalAlloc is unsafe to implement.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::borrow::Cow;
use std::cell::Cell;

use skillmem_edge::control::pid::Pid;
use skillmem_edge::link::{link, Job, JobTag};
use skillmem_edge::plant::arm2::Arm2Params;
use skillmem_edge::robot::arm2::Arm2Robot;
use skillmem_edge::rollout::RolloutRun;
use skillmem_edge::rt::control_loop::ControlLoop;
use skillmem_edge::rt::station::{Arm2Setup, Arm2Station};
use skillmem_shared::msg::RolloutId;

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

#[test]
fn a_whole_rollout_through_the_control_loop_allocates_nothing() {
    let robot = Arm2Robot::default();
    let reference = robot.reference(0.3).expect("reachable");
    let ffwd = robot.zero_ffwd();
    let (rt, mut comms) = link::<Arm2Setup>(8192);
    let station = Arm2Station::new(Arm2Params::default(), Pid::new(robot.gains.to_vec(), 0.001));
    let mut control = ControlLoop::new(station, rt);
    let run = RolloutRun::for_dof(2, 2, Cow::Owned(reference), Cow::Owned(ffwd), 20).expect("fits");
    let job = Job {
        tag: JobTag::Command(RolloutId { session: 1, seq: 1 }),
        setup: Arm2Setup { load_kg: 1.0 },
        run,
        model_version: 0,
    };
    assert!(comms.jobs.push(job).is_ok());

    let before = count();
    let mut ticks = 0;
    while control.step() {
        ticks += 1;
    }
    let allocations = count() - before;
    assert_eq!(ticks, 4000);
    assert_eq!(allocations, 0, "{allocations} allocations in {ticks} ticks");
    // The job came back whole; its memory is freed here, on the comms side.
    let back = comms.done.pop().expect("finished job");
    assert_eq!(back.run.record().stats.ticks, 4000);
}
