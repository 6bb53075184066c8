//! `experiment ilc --replay N`: the best θ played again. On arm2, whose
//! rollouts repeat exactly, every replay gives the best rollout's MSE (so
//! the replays play the best θ, not the last one) and the luck of "the best
//! of rollouts 1–10" is nil; on the flow model the replays scatter, and more
//! draws from them can only lower their expected least.

use skillmem_lab::experiment::{ilc, local, replay};
use skillmem_lab::optimize::IlcOutcome;
use skillmem_lab::skills::affetto::AFFETTO;
use skillmem_lab::skills::arm2::ARM2;
use skillmem_lab::skills::SkillDef;
use skillmem_robots::kind::{PlantConfig, PlantKind};
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::task::Task;

fn ilc_and_replays(
    skill: &SkillDef,
    plant: PlantKind,
    task: Task,
    n: usize,
) -> (IlcOutcome, Vec<f64>) {
    let make = local::factory(&PlantConfig::of(plant), (skill.spec)(0).dmp).expect("valid plant");
    let mut runner = make();
    let options = ilc::IlcOptions {
        rollouts: Some(6),
        ..ilc::IlcOptions::default()
    };
    let outcome = ilc::run(skill, runner.as_mut(), &task, &options).expect("ILC runs");
    let replays = ilc::replay_best(runner.as_mut(), &task, &outcome, n).expect("replays run");
    (outcome, replays)
}

#[test]
fn arm2_replays_the_best_theta_exactly() {
    let task = Task(vec![ShapeFamily::shape_of_index(50), 1.0]);
    let (outcome, replays) = ilc_and_replays(&ARM2, PlantKind::Arm2, task.clone(), 4);
    assert_eq!(replays.len(), 4);
    let best = outcome.best_mse();
    // The last rollout is not the best one here, or the test would not
    // tell a replay of the best θ from one of the last.
    assert!(outcome.mse.iter().filter(|&&m| m == best).count() == 1);
    for m in &replays {
        assert!(
            (m - best).abs() <= 1e-12 * best,
            "replay {m} against best {best}"
        );
    }
    let ratio = replay::expected_best_of(&replays, 10) / replay::expected_best_of(&replays, 50);
    assert!((ratio - 1.0).abs() < 1e-12);
    let dir = std::env::temp_dir().join(format!("skillmem-ilc-replay-{}", std::process::id()));
    let md = ilc::write(&ARM2, "arm2", &task, &outcome, &replays, &dir).expect("writes");
    let csv = std::fs::read_to_string(dir.join("replay.csv")).expect("replay.csv");
    assert_eq!(csv.lines().next(), Some("replay,mse"));
    assert_eq!(csv.lines().count(), 5);
    assert!(md.contains("played 4 more times"), "{md}");
    assert!(md.contains("= 1.00"), "{md}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn flow_replays_scatter() {
    let task = Task(vec![ShapeFamily::shape_of_index(25), 1.6]);
    let (outcome, replays) = ilc_and_replays(&AFFETTO, PlantKind::Affetto, task, 12);
    let [mean, _, least, most] = replay::summary(&replays);
    assert!(most > least, "the flow model's replays all gave {least}");
    assert!(mean.is_finite() && mean > 0.0);
    let (b10, b50) = (
        replay::expected_best_of(&replays, 10),
        replay::expected_best_of(&replays, 50),
    );
    assert!(b50 < b10 && b10 < mean, "{b50} {b10} {mean}");
    assert!(outcome.best_mse() > 0.0);
}
