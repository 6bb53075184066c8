//! The durable skill memory (`--memory DIR`): what a learner must not lose
//! when it crashes, and how it comes back.
//!
//! A skill's durable state is its memory PS(τ) (the OS-ELM's β and P, the
//! version), its delay history and its floor history. Every change of it is an [`Entry`] of the
//! [`journal`], appended and flushed to disk *before* the change is made in
//! memory and before the model version that contains it is published (the
//! learner publishes after [`crate::skill::Skill::finish_task`] returns).
//! Every [`DEFAULT_SNAPSHOT_EVERY`] journal entries a [`snapshot`] of the whole state
//! is written atomically. Start-up is: the newest valid snapshot, then the
//! journal's entries after it replayed through the same code that made them
//! ([`apply`]), a torn last record dropped with a warning. The OS-ELM's
//! update is deterministic, so the recovered PS(τ) is bit-identical to the
//! one before the crash (`learner/tests/memory_store.rs`).
//!
//! Directory:
//!
//! | file | what |
//! |---|---|
//! | `meta.json` | skill, memory settings, θ's shape, task space: checked against the learner's at start-up |
//! | `journal.bin` | the entries, checksummed records ([`journal`]) |
//! | `snapshot-<n>.bin` | the state after n entries, the newest two ([`snapshot`]) |
//! | `lock` | held (an advisory file lock) by the one learner using the directory |

pub mod export;
pub mod journal;
pub mod snapshot;

use std::collections::BTreeSet;
use std::fs::File;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use skillmem_shared::dmp::DmpConfig;
use skillmem_shared::task::TaskSpace;
use thiserror::Error;

use journal::Journal;
pub use journal::{Entry, Sample, SessionTag};
use snapshot::Snapshot;

use crate::delay::DelayHistory;
use crate::floor::FloorHistory;
use crate::skill_memory::{MemoryConfig, MemoryError, SkillMemory};

/// Samples between snapshots.
pub const DEFAULT_SNAPSHOT_EVERY: u64 = 16;
/// Format of `meta.json`.
const META_FORMAT: u32 = 1;

/// Why the store failed.
#[derive(Debug, Error)]
pub enum StoreError {
    /// A file operation failed.
    #[error("{path}: {error}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The error.
        error: std::io::Error,
    },
    /// The directory has no `meta.json`.
    #[error("{0}: not a skillmem memory directory (no meta.json)")]
    NotAMemory(PathBuf),
    /// A file's contents are not what was written.
    #[error("{path}: corrupt at byte {offset}: {what}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Where.
        offset: u64,
        /// What is wrong.
        what: String,
    },
    /// The directory holds another skill's memory, or other settings.
    #[error("{path}: holds {field} = {stored}, this learner has {wanted} (use another --memory directory, or the settings it was made with)")]
    Mismatch {
        /// `meta.json`.
        path: PathBuf,
        /// The field.
        field: &'static str,
        /// In the directory.
        stored: String,
        /// The learner's.
        wanted: String,
    },
    /// Another process holds the directory.
    #[error("{0}: another learner is using this memory directory")]
    Locked(PathBuf),
    /// An entry could not be encoded.
    #[error("cannot encode a journal entry: {0}")]
    Encode(String),
    /// Replaying an entry failed: the journal does not fit this memory.
    #[error("{path}: entry {index} cannot be replayed: {error}")]
    Replay {
        /// The journal.
        path: PathBuf,
        /// Entry index, 0-based.
        index: usize,
        /// Why.
        error: MemoryError,
    },
}

impl StoreError {
    pub(crate) fn io(path: &Path, error: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            error,
        }
    }
}

/// What a memory directory is for: checked at every start-up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Format of this file.
    pub format: u32,
    /// Skill name.
    pub skill: String,
    /// The memory's settings (hidden units, ridge, forgetting, weight seed).
    pub memory: MemoryConfig,
    /// θ's DOF.
    pub dof: usize,
    /// θ's values per DOF.
    pub per_dof: usize,
    /// The task space.
    pub space: TaskSpace,
    /// The DMP that decodes θ (absent in directories from before the
    /// memory's lead: their memories have none, and the DMP's shape is
    /// `per_dof`).
    #[serde(default)]
    pub dmp: Option<DmpConfig>,
}

impl Meta {
    /// The meta of a memory.
    #[must_use]
    pub fn of(memory: &SkillMemory) -> Self {
        Self {
            format: META_FORMAT,
            skill: memory.skill().to_string(),
            memory: *memory.config(),
            dof: memory.dof(),
            per_dof: memory.per_dof(),
            space: memory.space().clone(),
            dmp: Some(memory.dmp().clone()),
        }
    }

    fn check(&self, wanted: &Self, path: &Path) -> Result<(), StoreError> {
        fn same<T: PartialEq + std::fmt::Debug>(
            path: &Path,
            field: &'static str,
            stored: &T,
            wanted: &T,
        ) -> Result<(), StoreError> {
            if stored == wanted {
                return Ok(());
            }
            Err(StoreError::Mismatch {
                path: path.to_path_buf(),
                field,
                stored: format!("{stored:?}"),
                wanted: format!("{wanted:?}"),
            })
        }
        same(path, "format", &self.format, &wanted.format)?;
        same(path, "skill", &self.skill, &wanted.skill)?;
        same(path, "memory", &self.memory, &wanted.memory)?;
        same(path, "dof", &self.dof, &wanted.dof)?;
        same(path, "per_dof", &self.per_dof, &wanted.per_dof)?;
        same(path, "space", &self.space, &wanted.space)?;
        match (&self.dmp, &wanted.dmp) {
            (Some(stored), Some(wanted)) => same(path, "dmp", stored, wanted),
            _ => Ok(()),
        }
    }
}

/// The durable state itself.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// PS(τ).
    pub memory: SkillMemory,
    /// The delay history.
    pub delays: DelayHistory,
    /// The consolidated samples' best MSEs, for the stop rule's floor.
    pub floors: FloorHistory,
}

/// Applies one entry to a state: the one code path of both a live change and
/// its replay.
///
/// # Errors
/// The memory refuses the sample (τ outside the space, θ of another shape).
pub fn apply(state: &mut State, entry: &Entry) -> Result<(), MemoryError> {
    match entry {
        Entry::Probe(d) => state.delays.record(*d),
        Entry::Sample(s) => {
            // Consolidate first: a refused sample leaves the delays as they were.
            state.memory.consolidate(&s.task, &s.theta)?;
            state.delays.record(s.delay);
            // Consolidated, so τ is in the memory's space.
            if let Ok(x) = state.memory.space().scale(&s.task) {
                state.floors.record(x, s.best_mse);
            }
        }
    }
    Ok(())
}

/// How start-up went.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Recovery {
    /// Entries covered by the snapshot started from (`None`: none).
    pub snapshot_records: Option<u64>,
    /// Entries replayed from the journal after it.
    pub replayed: u64,
    /// Bytes of a torn last record dropped.
    pub torn_bytes: u64,
    /// Snapshots skipped as unusable, with why.
    pub skipped_snapshots: Vec<String>,
}

/// A directory's recovered state, without opening it for writing.
struct Recovered {
    state: State,
    recovery: Recovery,
    entries: Vec<Entry>,
    valid_len: u64,
}

fn journal_path(dir: &Path) -> PathBuf {
    dir.join("journal.bin")
}

fn meta_path(dir: &Path) -> PathBuf {
    dir.join("meta.json")
}

/// The disk codec of the journal and the snapshots (bincode 1.3, as on the
/// wire, but its own module: a disk format must outlive wire versions).
pub(crate) fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, StoreError> {
    bincode::serialize(value).map_err(|e| StoreError::Encode(e.to_string()))
}

/// Decodes what [`encode`] wrote.
pub(crate) fn decode<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    bincode::deserialize(bytes).map_err(|e| e.to_string())
}

pub(crate) fn sync_dir(dir: &Path) -> Result<(), StoreError> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| StoreError::io(dir, e))
}

/// Reads `meta.json`, if the directory has one.
///
/// # Errors
/// It exists and cannot be read or parsed.
pub fn read_meta(dir: &Path) -> Result<Option<Meta>, StoreError> {
    let path = meta_path(dir);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| StoreError::Corrupt {
                path,
                offset: 0,
                what: e.to_string(),
            }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(StoreError::io(&path, e)),
    }
}

fn write_meta(dir: &Path, meta: &Meta) -> Result<(), StoreError> {
    let path = meta_path(dir);
    let tmp = dir.join("meta.json.tmp");
    let text = serde_json::to_string_pretty(meta).map_err(|e| StoreError::Encode(e.to_string()))?;
    std::fs::write(&tmp, text + "\n").map_err(|e| StoreError::io(&tmp, e))?;
    File::open(&tmp)
        .and_then(|f| f.sync_all())
        .map_err(|e| StoreError::io(&tmp, e))?;
    std::fs::rename(&tmp, &path).map_err(|e| StoreError::io(&path, e))?;
    sync_dir(dir)
}

/// Recovers the state of `dir` from `fresh` (the untrained state of the
/// skill it holds): the newest usable snapshot and the journal after it.
fn recover(dir: &Path, fresh: State) -> Result<Recovered, StoreError> {
    let jpath = journal_path(dir);
    let contents = journal::read(&jpath)?;
    let mut recovery = Recovery {
        torn_bytes: contents.torn_bytes,
        ..Recovery::default()
    };
    let samples_before = |n: usize| {
        contents.entries[..n]
            .iter()
            .filter(|e| matches!(e, Entry::Sample(_)))
            .count() as u64
    };
    let mut start: Option<Snapshot> = None;
    for (records, path) in snapshot::list(dir)? {
        let usable = snapshot::read(&path).and_then(|s| {
            let n = usize::try_from(s.records).unwrap_or(usize::MAX);
            if s.records != records || n > contents.entries.len() {
                Err(StoreError::Corrupt {
                    path: path.clone(),
                    offset: 0,
                    what: format!(
                        "covers {} entries, the journal has {}",
                        s.records,
                        contents.entries.len()
                    ),
                })
            } else if s.memory.version() != samples_before(n) {
                Err(StoreError::Corrupt {
                    path: path.clone(),
                    offset: 0,
                    what: "its memory version does not match the journal".into(),
                })
            } else {
                Ok(s)
            }
        });
        match usable {
            Ok(s) => {
                start = Some(s);
                break;
            }
            Err(e) => {
                tracing::warn!("skipping snapshot: {e}");
                recovery.skipped_snapshots.push(e.to_string());
            }
        }
    }
    let (mut state, from) = match start {
        Some(s) => {
            recovery.snapshot_records = Some(s.records);
            (
                State {
                    memory: s.memory,
                    delays: s.delays,
                    floors: s.floors,
                },
                usize::try_from(s.records).unwrap_or(usize::MAX),
            )
        }
        None => (fresh, 0),
    };
    for (i, e) in contents.entries.iter().enumerate().skip(from) {
        apply(&mut state, e).map_err(|error| StoreError::Replay {
            path: jpath.clone(),
            index: i,
            error,
        })?;
        if let Entry::Sample(s) = e {
            if s.version != state.memory.version() {
                return Err(StoreError::Corrupt {
                    path: jpath.clone(),
                    offset: 0,
                    what: format!(
                        "entry {i} says version {}, replay reached {}",
                        s.version,
                        state.memory.version()
                    ),
                });
            }
        }
        recovery.replayed += 1;
    }
    if recovery.torn_bytes > 0 {
        tracing::warn!(
            "{}: dropped a torn last record ({} bytes): a crash during an append; the entry before it is the last one kept",
            jpath.display(),
            recovery.torn_bytes
        );
    }
    Ok(Recovered {
        state,
        recovery,
        entries: contents.entries,
        valid_len: contents.valid_len,
    })
}

/// A memory directory open for writing by this learner.
#[derive(Debug)]
pub struct MemoryStore {
    dir: PathBuf,
    journal: Journal,
    _lock: File,
    snapshot_every: u64,
    since_snapshot: u64,
    done: BTreeSet<SessionTag>,
}

impl MemoryStore {
    /// Opens (or creates) `dir` for the skill whose untrained state is
    /// `fresh`; returns the store and the recovered state.
    ///
    /// # Errors
    /// The directory cannot be created, is locked by another learner, holds
    /// another skill or settings, or is corrupt (named).
    pub fn open(dir: &Path, fresh: State) -> Result<(Self, State, Recovery), StoreError> {
        std::fs::create_dir_all(dir).map_err(|e| StoreError::io(dir, e))?;
        let lock_path = dir.join("lock");
        let lock = File::create(&lock_path).map_err(|e| StoreError::io(&lock_path, e))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(StoreError::Locked(dir.to_path_buf()))
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(StoreError::io(&lock_path, e)),
        }
        let wanted = Meta::of(&fresh.memory);
        match read_meta(dir)? {
            Some(stored) => stored.check(&wanted, &meta_path(dir))?,
            None => write_meta(dir, &wanted)?,
        }
        let r = recover(dir, fresh)?;
        let done = r
            .entries
            .iter()
            .filter_map(|e| match e {
                Entry::Sample(s) => s.session,
                Entry::Probe(_) => None,
            })
            .collect();
        let journal = Journal::open(&journal_path(dir), r.valid_len, r.entries.len() as u64)?;
        sync_dir(dir)?;
        let since =
            r.entries.len().saturating_sub(
                usize::try_from(r.recovery.snapshot_records.unwrap_or(0)).unwrap_or(0),
            ) as u64;
        Ok((
            Self {
                dir: dir.to_path_buf(),
                journal,
                _lock: lock,
                snapshot_every: DEFAULT_SNAPSHOT_EVERY,
                since_snapshot: since,
                done,
            },
            r.state,
            r.recovery,
        ))
    }

    /// Snapshots every `n` entries instead of [`DEFAULT_SNAPSHOT_EVERY`].
    #[must_use]
    pub fn with_snapshot_every(mut self, n: u64) -> Self {
        self.snapshot_every = n.max(1);
        self
    }

    /// The directory.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The session tasks already consolidated (a resumed session skips them).
    #[must_use]
    pub fn done(&self) -> &BTreeSet<SessionTag> {
        &self.done
    }

    /// Makes `entry` durable, then applies it to `state`: appended and
    /// flushed first, applied only once it is on disk; a snapshot follows
    /// when one is due. `state` is unchanged if anything fails.
    ///
    /// # Errors
    /// The entry does not apply (nothing is written), or I/O.
    pub fn commit(&mut self, state: &mut State, entry: Entry) -> Result<(), CommitError> {
        let mut next = state.clone();
        apply(&mut next, &entry)?;
        self.journal.append(&entry)?;
        if let Entry::Sample(Sample {
            session: Some(tag), ..
        }) = &entry
        {
            self.done.insert(*tag);
        }
        *state = next;
        self.since_snapshot += 1;
        if self.since_snapshot >= self.snapshot_every {
            self.snapshot(state)?;
        }
        Ok(())
    }

    /// Writes a snapshot of `state` now.
    ///
    /// # Errors
    /// I/O.
    pub fn snapshot(&mut self, state: &State) -> Result<PathBuf, StoreError> {
        let path = snapshot::write(
            &self.dir,
            &Snapshot {
                records: self.journal.entries(),
                memory: state.memory.clone(),
                delays: state.delays.clone(),
                floors: state.floors.clone(),
            },
        )?;
        self.since_snapshot = 0;
        Ok(path)
    }
}

/// Why a change could not be committed.
#[derive(Debug, Error)]
pub enum CommitError {
    /// The memory refused it: nothing was written.
    #[error(transparent)]
    Refused(#[from] MemoryError),
    /// It could not be made durable: the state is unchanged.
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// What `memory inspect` prints.
#[derive(Clone, Debug, Serialize)]
pub struct Inspection {
    /// The directory.
    pub dir: PathBuf,
    /// Skill name.
    pub skill: String,
    /// Model version (consolidations).
    pub version: u64,
    /// Samples learnt.
    pub samples: u64,
    /// Journal entries (samples and delay probes).
    pub entries: u64,
    /// The skill's delay prior, s, if it has one.
    pub delay_s: Option<f64>,
    /// How the state was recovered.
    pub recovery: Recovery,
    /// The directory's meta.
    pub meta: Meta,
}

/// Reads `dir` without changing it: the state a learner would start from.
/// `fresh` makes the untrained state of the skill `meta.json` names.
///
/// # Errors
/// No `meta.json`, or an error of the recovery.
pub fn inspect(
    dir: &Path,
    fresh: impl FnOnce(&Meta) -> Result<State, StoreError>,
) -> Result<(Inspection, State, Vec<Entry>), StoreError> {
    let meta = read_meta(dir)?.ok_or_else(|| StoreError::NotAMemory(dir.to_path_buf()))?;
    let r = recover(dir, fresh(&meta)?)?;
    let inspection = Inspection {
        dir: dir.to_path_buf(),
        skill: meta.skill.clone(),
        version: r.state.memory.version(),
        samples: r.state.memory.samples(),
        entries: r.entries.len() as u64,
        delay_s: r.state.delays.prior().map(|d| d.seconds),
        recovery: r.recovery,
        meta,
    };
    Ok((inspection, r.state, r.entries))
}

/// The untrained state of the memory `meta` describes.
///
/// # Errors
/// The meta's settings are invalid.
pub fn fresh_state(meta: &Meta) -> Result<State, StoreError> {
    // A directory from before the meta held the DMP: its skill's (the one
    // it was made with, as the memory settings are), else one of its shape.
    let dmp = meta.dmp.clone().unwrap_or_else(|| {
        crate::skills::find(&meta.skill)
            .map(|s| (s.spec)(0).dmp)
            .unwrap_or_else(|_| DmpConfig {
                basis: meta.per_dof.saturating_sub(2),
                ..DmpConfig::default()
            })
    });
    let memory = SkillMemory::new(meta.memory, &meta.skill, meta.space.clone(), meta.dof, &dmp)
        .map_err(|e| StoreError::Corrupt {
            path: PathBuf::from("meta.json"),
            offset: 0,
            what: e.to_string(),
        })?;
    Ok(State {
        memory,
        delays: DelayHistory::default(),
        floors: FloorHistory::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `meta.json` from before the meta held the DMP (an old directory, or
    /// an export of one) makes a memory with its skill's DMP, so that the
    /// directory it is imported into is the one the learner opens.
    #[test]
    fn an_old_meta_gets_its_skills_dmp() {
        let spec = (crate::skills::arm2::ARM2.spec)(1);
        let memory = SkillMemory::new(spec.memory, "arm2", spec.space.clone(), spec.dof, &spec.dmp)
            .expect("valid");
        let mut meta = Meta::of(&memory);
        meta.dmp = None;
        let state = fresh_state(&meta).expect("valid");
        assert_eq!(state.memory.dmp(), &spec.dmp);
        assert_eq!(Meta::of(&state.memory), Meta::of(&memory));
    }
}
