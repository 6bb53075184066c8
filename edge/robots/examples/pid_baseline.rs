//! PID-only tracking of the arm2 task: tip RMS error and joint MSE per load.
//!
//! `cargo run --release -p skillmem-robots --example pid_baseline`

use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::task::Task;

fn main() -> anyhow::Result<()> {
    let robot = Arm2Robot::default();
    let zero = robot.zero_ffwd();
    println!("shape  load_kg  tip_rms_mm  joint_mse_rad2  saturated_ticks");
    for index in [1, 50, 100] {
        for load in [0.0, 1.0, 2.0] {
            let task = Task(vec![ShapeFamily::shape_of_index(index), load]);
            let r = robot.execute(&task, &zero)?;
            println!(
                "#{index:<5} {load:<8} {:<11.1} {:<15.3e} {}",
                robot.tip_rms_error(&r) * 1e3,
                r.mse(),
                r.stats.saturated_ticks
            );
        }
    }
    Ok(())
}
