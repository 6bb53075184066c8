//! `memory export` / `memory import`: a memory directory as one JSON file,
//! for operators (back-ups, moving a skill to another learner host, reading
//! what a robot learnt).
//!
//! The file holds the directory's meta and every journal entry in order:
//!
//! ```json
//! {"format": "skillmem-memory", "version": 1, "meta": {…},
//!  "entries": [{"Probe": {"steps": 9, "seconds": 0.3, "source": "Probe"}},
//!              {"Sample": {"version": 1, "task": [0.5, 5.0], "theta": {…}, …}}, …]}
//! ```
//!
//! Floats are written and read back exactly (serde_json's `float_roundtrip`),
//! and importing replays the entries through the journal of a new
//! directory: the imported PS(τ) is bit-identical to the exported one.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{fresh_state, inspect, Entry, MemoryStore, Meta, StoreError};

/// Name in the file's `format` field.
pub const FORMAT: &str = "skillmem-memory";
/// Version of the export format.
pub const VERSION: u32 = 1;

/// The exported file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Export {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// What the memory is.
    pub meta: Meta,
    /// Every change, in order.
    pub entries: Vec<Entry>,
}

/// The export of `dir`.
///
/// # Errors
/// As [`inspect`].
pub fn export(dir: &Path) -> Result<Export, StoreError> {
    let (inspection, _, entries) = inspect(dir, fresh_state)?;
    Ok(Export {
        format: FORMAT.into(),
        version: VERSION,
        meta: inspection.meta,
        entries,
    })
}

/// Creates the memory directory `dir` (absent or empty) from `file`;
/// returns its model version.
///
/// # Errors
/// `dir` holds files already, the export is of another format, or an entry
/// does not replay (named by index).
pub fn import(file: &Export, dir: &Path) -> Result<u64, StoreError> {
    if file.format != FORMAT || file.version != VERSION {
        return Err(StoreError::Corrupt {
            path: dir.to_path_buf(),
            offset: 0,
            what: format!(
                "export format {} {}, this build reads {FORMAT} {VERSION}",
                file.format, file.version
            ),
        });
    }
    if std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_some()) {
        return Err(StoreError::Io {
            path: dir.to_path_buf(),
            error: std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "not empty: import creates a new memory directory",
            ),
        });
    }
    let (mut store, mut state, _) = MemoryStore::open(dir, fresh_state(&file.meta)?)?;
    for (index, e) in file.entries.iter().enumerate() {
        store.commit(&mut state, e.clone()).map_err(|e| match e {
            super::CommitError::Refused(error) => StoreError::Replay {
                path: dir.join("journal.bin"),
                index,
                error,
            },
            super::CommitError::Store(s) => s,
        })?;
    }
    store.snapshot(&state)?;
    Ok(state.memory.version())
}
