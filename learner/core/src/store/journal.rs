//! The journal: every change of a skill's durable state, appended in order.
//!
//! File layout (`DIR/journal.bin`):
//!
//! ```text
//! "SKJ1"                                       4-byte magic and format version
//! record*   record = len (u32 LE) ‖ crc32(payload) (u32 LE) ‖ payload (len bytes)
//! ```
//!
//! `payload` is the bincode encoding of one [`Entry`]. A record is appended
//! whole and flushed to disk (`fdatasync`) before [`Journal::append`]
//! returns, so that the model version containing it is published only once
//! it is durable. A crash during an append leaves at most one torn record,
//! at the end: [`read`] drops it (and says so) and reports everything
//! before it. A bad record anywhere else is corruption, not a crash, and is
//! an error naming its offset.

use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use skillmem_shared::dmp::Theta;
use skillmem_shared::task::Task;

use super::StoreError;
use crate::delay::DelayEstimate;

/// Magic and format version at the start of a journal.
pub const MAGIC: &[u8; 4] = b"SKJ1";
/// Length and checksum before each payload.
const FRAME: usize = 8;
/// No entry is near this large (a sample of 6 × 22 values is ~1.3 kB).
const MAX_PAYLOAD: u32 = 16 << 20;

/// Where a consolidated sample came from in a training session.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct SessionTag {
    /// The session's seed (it draws the session's tasks).
    pub seed: u64,
    /// The task's index in the session, 0-based.
    pub index: u64,
}

/// One consolidated sample and what the ILC reported of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Memory version after this sample.
    pub version: u64,
    /// τ.
    pub task: Task,
    /// θ*, the best θ the ILC found.
    pub theta: Theta,
    /// The delay the ILC used (recorded in the skill's delay history).
    pub delay: DelayEstimate,
    /// ILC rollouts.
    pub rollouts: u64,
    /// MSE of the first rollout (θ₀ = PS(τ)), the skill's unit.
    pub first_mse: f64,
    /// MSE of θ*.
    pub best_mse: f64,
    /// Why the ILC stopped.
    pub stop: String,
    /// The session task it answered, if it came from a session.
    pub session: Option<SessionTag>,
}

/// One change of the durable state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Entry {
    /// A delay probe's result: the skill's delay from then on.
    Probe(DelayEstimate),
    /// A consolidated sample.
    Sample(Sample),
}

/// What a journal holds.
#[derive(Debug, Default)]
pub struct Contents {
    /// The entries, in order.
    pub entries: Vec<Entry>,
    /// Bytes of valid journal (header and whole records).
    pub valid_len: u64,
    /// Bytes of a torn last record, dropped (0: none).
    pub torn_bytes: u64,
}

fn corrupt(path: &Path, offset: u64, what: &str) -> StoreError {
    StoreError::Corrupt {
        path: path.to_path_buf(),
        offset,
        what: what.to_string(),
    }
}

/// Reads the journal at `path` (an absent file holds nothing).
///
/// # Errors
/// I/O errors, a bad header, or a bad record that is not the last one.
pub fn read(path: &Path) -> Result<Contents, StoreError> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Contents::default()),
        Err(e) => return Err(StoreError::io(path, e)),
    };
    parse(path, &bytes)
}

/// [`read`] on bytes already in memory; `path` names them in errors.
///
/// # Errors
/// As [`read`].
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Contents, StoreError> {
    if bytes.is_empty() {
        return Ok(Contents::default());
    }
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        // A header cut short by a crash at creation holds no record yet.
        if bytes.len() < MAGIC.len() && MAGIC.starts_with(bytes) {
            return Ok(Contents {
                torn_bytes: bytes.len() as u64,
                ..Contents::default()
            });
        }
        return Err(corrupt(path, 0, "not a skillmem journal (bad magic)"));
    }
    let mut at = MAGIC.len();
    let mut entries = Vec::new();
    while at < bytes.len() {
        let rest = &bytes[at..];
        let torn = |entries: Vec<Entry>| Contents {
            entries,
            valid_len: at as u64,
            torn_bytes: rest.len() as u64,
        };
        if rest.len() < FRAME {
            return Ok(torn(entries));
        }
        let len = u32::from_le_bytes([rest[0], rest[1], rest[2], rest[3]]);
        let crc = u32::from_le_bytes([rest[4], rest[5], rest[6], rest[7]]);
        if len > MAX_PAYLOAD {
            // A length this large is garbage: torn if nothing sane follows.
            return if rest.len() < FRAME + MAX_PAYLOAD as usize {
                Ok(torn(entries))
            } else {
                Err(corrupt(path, at as u64, "record length out of range"))
            };
        }
        let end = FRAME + len as usize;
        if rest.len() < end {
            return Ok(torn(entries));
        }
        let payload = &rest[FRAME..end];
        if crc32fast::hash(payload) != crc {
            if rest.len() == end {
                return Ok(torn(entries));
            }
            return Err(corrupt(
                path,
                at as u64,
                "checksum mismatch in a record that is not the last",
            ));
        }
        let entry: Entry = super::decode(payload).map_err(|e| {
            corrupt(
                path,
                at as u64,
                &format!("a record with a valid checksum does not decode: {e}"),
            )
        })?;
        entries.push(entry);
        at += end;
    }
    Ok(Contents {
        entries,
        valid_len: at as u64,
        torn_bytes: 0,
    })
}

/// One record's bytes.
///
/// # Errors
/// The entry cannot be encoded (it always can).
pub fn frame(entry: &Entry) -> Result<Vec<u8>, StoreError> {
    let payload = super::encode(entry)?;
    let len = u32::try_from(payload.len())
        .ok()
        .filter(|l| *l <= MAX_PAYLOAD)
        .ok_or_else(|| StoreError::Encode(format!("entry of {} bytes", payload.len())))?;
    let mut out = Vec::with_capacity(FRAME + payload.len());
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

/// The journal open for appending.
#[derive(Debug)]
pub struct Journal {
    file: File,
    path: PathBuf,
    entries: u64,
}

impl Journal {
    /// Opens `path` for appending after its `valid_len` bytes (a torn tail
    /// is cut off first), holding `entries` entries; creates it with its
    /// header if it is empty.
    ///
    /// # Errors
    /// I/O errors, named with the path.
    pub fn open(path: &Path, valid_len: u64, entries: u64) -> Result<Self, StoreError> {
        let io = |e| StoreError::io(path, e);
        let mut file = OpenOptions::new()
            .create(true)
            .read(true)
            .write(true)
            .truncate(false)
            .open(path)
            .map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        if valid_len < MAGIC.len() as u64 {
            file.set_len(0).map_err(io)?;
            file.write_all(MAGIC).map_err(io)?;
            file.sync_all().map_err(io)?;
        } else if len != valid_len {
            file.set_len(valid_len).map_err(io)?;
            file.sync_all().map_err(io)?;
        }
        // Appends go to the end whatever the cursor (O_APPEND semantics by
        // seeking once: this process is the only writer, see the lock).
        use std::io::Seek as _;
        file.seek(std::io::SeekFrom::End(0)).map_err(io)?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            entries,
        })
    }

    /// Appends `entry` and flushes it to disk.
    ///
    /// # Errors
    /// I/O errors, named with the path: the entry is then not durable.
    pub fn append(&mut self, entry: &Entry) -> Result<(), StoreError> {
        let bytes = frame(entry)?;
        let io = |e| StoreError::io(&self.path, e);
        self.file.write_all(&bytes).map_err(io)?;
        self.file.sync_data().map_err(io)?;
        self.entries += 1;
        Ok(())
    }

    /// Entries in the journal.
    #[must_use]
    pub fn entries(&self) -> u64 {
        self.entries
    }
}
