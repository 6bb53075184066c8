//! The durable memory (`learner/core/src/store`): recovery is bit-identical,
//! whatever the snapshot cadence, with a torn last record or a corrupt
//! snapshot; corruption elsewhere, other settings and a second learner are
//! refused with the file named; export → import reproduces the memory.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skillmem_lab::delay::{DelayEstimate, DelaySource};
use skillmem_lab::experiment::local::LocalRunner;
use skillmem_lab::skill::Skill;
use skillmem_lab::skills::arm2::arm2_spec;
use skillmem_lab::store::{
    self, export, Entry, MemoryStore, Sample, SessionTag, State, StoreError,
};
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_shared::dmp::Theta;
use skillmem_shared::task::Task;

fn temp_dir(name: &str) -> PathBuf {
    static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let d = std::env::temp_dir().join(format!(
        "skillmem-store-{name}-{}-{}",
        std::process::id(),
        N.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn fresh(seed: u64) -> State {
    let skill = Skill::new(arm2_spec(seed)).expect("spec");
    State {
        memory: skill.memory().clone(),
        delays: Default::default(),
        floors: Default::default(),
    }
}

/// A random but valid entry: a delay probe now and then, else a sample.
fn entry(rng: &mut ChaCha8Rng, version: u64, index: u64) -> Entry {
    if rng.random_bool(0.1) {
        return Entry::Probe(DelayEstimate::new(
            rng.random_range(0..10),
            0.02,
            DelaySource::InputOutput,
        ));
    }
    let values = (0..44).map(|_| rng.random_range(-2.0..2.0)).collect();
    Entry::Sample(Sample {
        version,
        task: Task(vec![rng.random_range(0.0..1.0), rng.random_range(0.0..2.0)]),
        theta: Theta::from_values(2, 22, values).expect("finite"),
        delay: DelayEstimate::new(rng.random_range(0..8), 0.02, DelaySource::InputOutput),
        rollouts: rng.random_range(1..20),
        first_mse: 1e-3,
        best_mse: 1e-5,
        stop: "Tolerance".into(),
        session: Some(SessionTag { seed: 1, index }),
    })
}

/// Commits `n` random entries; returns the state after each.
fn fill(store: &mut MemoryStore, state: &mut State, n: usize, seed: u64) -> Vec<State> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut after = Vec::new();
    for i in 0..n {
        let e = entry(&mut rng, state.memory.version() + 1, i as u64);
        store.commit(state, e).expect("commit");
        after.push(state.clone());
    }
    after
}

/// θ = PS(τ) on a grid of tasks, as bits.
fn predictions(state: &State) -> Vec<u64> {
    let mut out = Vec::new();
    for i in 0..5 {
        for k in 0..3 {
            let t = Task(vec![i as f64 / 4.0, k as f64]);
            let theta = state.memory.predict(&t).expect("in space");
            out.extend(theta.values().iter().map(|v| v.to_bits()));
        }
    }
    out
}

fn journal(dir: &Path) -> PathBuf {
    dir.join("journal.bin")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Whatever the number of entries and the snapshot cadence, a reopened
    /// directory holds the same state, to the bit.
    #[test]
    fn recovery_is_bit_identical(n in 1usize..40, every in 1u64..12, seed in 0u64..1000) {
        let dir = temp_dir("prop");
        let before = {
            let (store, mut state, _) = MemoryStore::open(&dir, fresh(3)).expect("open");
            let mut store = store.with_snapshot_every(every);
            fill(&mut store, &mut state, n, seed);
            state
        };
        let (_, after, r) = MemoryStore::open(&dir, fresh(3)).expect("reopen");
        prop_assert_eq!(&after, &before);
        prop_assert_eq!(predictions(&after), predictions(&before));
        prop_assert_eq!(r.torn_bytes, 0);
        // Snapshots every `every` entries: at most `every - 1` left to replay.
        prop_assert!(r.replayed < every, "{:?}", r);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_torn_last_record_is_dropped_and_appends_go_on() {
    let dir = temp_dir("torn");
    let states = {
        let (mut store, mut state, _) = MemoryStore::open(&dir, fresh(3)).expect("open");
        fill(&mut store, &mut state, 10, 7)
    };
    // A crash part-way through the last append: cut 5 bytes off its end.
    let len = std::fs::metadata(journal(&dir)).expect("journal").len();
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(journal(&dir))
        .expect("open");
    f.set_len(len - 5).expect("truncate");
    drop(f);
    let (mut store, mut state, r) = MemoryStore::open(&dir, fresh(3)).expect("reopen");
    assert!(r.torn_bytes > 0, "{r:?}");
    assert_eq!(state, states[8], "the state before the torn entry");
    assert_eq!(predictions(&state), predictions(&states[8]));
    // The torn bytes are gone from the file: the next entry follows cleanly.
    fill(&mut store, &mut state, 3, 8);
    drop(store);
    let (_, again, r) = MemoryStore::open(&dir, fresh(3)).expect("reopen");
    assert_eq!(r.torn_bytes, 0);
    assert_eq!(again, state);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_corrupt_snapshot_is_skipped_for_an_older_one_or_the_journal() {
    let dir = temp_dir("snap");
    let before = {
        let (store, mut state, _) = MemoryStore::open(&dir, fresh(3)).expect("open");
        let mut store = store.with_snapshot_every(4);
        fill(&mut store, &mut state, 10, 9);
        state
    };
    let snaps = store::snapshot::list(&dir).expect("list");
    assert_eq!(snaps.len(), store::snapshot::KEEP, "{snaps:?}");
    // Flip one byte in the middle of the newest snapshot.
    let (_, newest) = &snaps[0];
    let mut bytes = std::fs::read(newest).expect("read");
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(newest, bytes).expect("write");
    let (_, after, r) = MemoryStore::open(&dir, fresh(3)).expect("reopen");
    assert_eq!(r.skipped_snapshots.len(), 1, "{r:?}");
    assert_eq!(r.snapshot_records, Some(snaps[1].0));
    assert_eq!(after, before);
    // With no usable snapshot at all, the whole journal is replayed.
    for (_, p) in &snaps {
        std::fs::write(p, b"garbage").expect("write");
    }
    let (_, after, r) = MemoryStore::open(&dir, fresh(3)).expect("reopen");
    assert_eq!(r.snapshot_records, None);
    assert_eq!(after, before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn corruption_before_the_end_is_an_error_naming_the_file_and_offset() {
    let dir = temp_dir("corrupt");
    {
        let (mut store, mut state, _) = MemoryStore::open(&dir, fresh(3)).expect("open");
        fill(&mut store, &mut state, 6, 11);
    }
    let mut bytes = std::fs::read(journal(&dir)).expect("read");
    bytes[20] ^= 0x01; // inside the first record's payload
    std::fs::write(journal(&dir), bytes).expect("write");
    // No snapshot covers it (cadence 16), so the journal must be read.
    let e = MemoryStore::open(&dir, fresh(3)).expect_err("corrupt");
    let text = e.to_string();
    assert!(matches!(e, StoreError::Corrupt { offset: 4, .. }), "{text}");
    assert!(text.contains("journal.bin"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn other_settings_and_a_second_learner_are_refused() {
    let dir = temp_dir("meta");
    let (store, _, _) = MemoryStore::open(&dir, fresh(3)).expect("open");
    let e = MemoryStore::open(&dir, fresh(3)).expect_err("locked");
    assert!(matches!(e, StoreError::Locked(_)), "{e}");
    drop(store);
    let e = MemoryStore::open(&dir, fresh(4)).expect_err("another seed");
    assert!(
        matches!(
            e,
            StoreError::Mismatch {
                field: "memory",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("meta.json"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_then_import_reproduces_the_memory() {
    let (a, b) = (temp_dir("exp-a"), temp_dir("exp-b"));
    let before = {
        let (mut store, mut state, _) = MemoryStore::open(&a, fresh(3)).expect("open");
        fill(&mut store, &mut state, 25, 13);
        state
    };
    let file = export::export(&a).expect("export");
    // Through JSON text, as an operator would move it.
    let text = serde_json::to_string(&file).expect("json");
    let back: export::Export = serde_json::from_str(&text).expect("parse");
    assert_eq!(back, file, "JSON floats round-trip exactly");
    assert_eq!(
        export::import(&back, &b).expect("import"),
        before.memory.version()
    );
    let (_, imported, _) = MemoryStore::open(&b, fresh(3)).expect("open");
    assert_eq!(imported, before);
    assert_eq!(predictions(&imported), predictions(&before));
    // Importing over a memory is refused.
    assert!(export::import(&back, &b).is_err());
    let (inspection, _, _) = store::inspect(&a, store::fresh_state).expect("inspect");
    assert_eq!(
        (inspection.skill.as_str(), inspection.version),
        ("arm2", before.memory.version())
    );
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

/// The real loop: ILC-trained samples and the delays it measured come back.
#[test]
fn a_trained_skill_reopens_with_its_memory_and_its_delays() {
    let dir = temp_dir("skill");
    let spec = arm2_spec(5);
    let tasks = [
        Task(vec![0.2, 1.0]),
        Task(vec![0.7, 0.5]),
        Task(vec![0.45, 2.0]),
    ];
    let (memory, delay) = {
        let (mut skill, r) = Skill::open(spec.clone(), &dir).expect("open");
        assert_eq!(r.replayed, 0);
        let mut runner = LocalRunner::new(Arm2Robot::default(), spec.dmp.clone());
        for t in &tasks {
            skill.train(&mut runner, t).expect("train");
        }
        (skill.memory().clone(), skill.delay())
    };
    let (skill, r) = Skill::open(spec, &dir).expect("reopen");
    assert_eq!(r.replayed, 3);
    assert_eq!(skill.memory(), &memory);
    assert_eq!(skill.delay(), delay);
    assert_eq!(skill.memory().version(), 3);
    let _ = std::fs::remove_dir_all(&dir);
}
