//! Snapshots: the whole durable state after the journal's first `records`
//! entries, so that start-up replays only what came after.
//!
//! File layout (`DIR/snapshot-<records, 20 digits>.bin`):
//!
//! ```text
//! "SKS4" ‖ crc32(payload) (u32 LE) ‖ len (u64 LE) ‖ payload = bincode(Snapshot)
//! ```
//!
//! (SKS2 since task axes carry their scale, SKS3 since a snapshot holds the
//! floors of [`crate::floor`], SKS4 since the memory holds its DMP and lead;
//! an older snapshot is skipped as not this
//! format, and the journal replays its entries instead.)
//!
//! A snapshot is written to `*.tmp`, flushed, renamed over its final name and
//! the directory flushed: a crash leaves either the old set of snapshots or
//! the new one, never a half-written file under a snapshot's name. The newest
//! [`KEEP`] are kept; a snapshot that fails its checksum is skipped (with a
//! warning) for the next older one, down to none (the whole journal is
//! replayed).

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{sync_dir, StoreError};
use crate::delay::DelayHistory;
use crate::floor::FloorHistory;
use crate::skill_memory::SkillMemory;

const MAGIC: &[u8; 4] = b"SKS4";
const HEADER: usize = 16;
/// Snapshots kept on disk.
pub const KEEP: usize = 2;

/// The durable state of a skill.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Journal entries it contains.
    pub records: u64,
    /// The skill memory.
    pub memory: SkillMemory,
    /// The skill's delay history.
    pub delays: DelayHistory,
    /// The consolidated samples' best MSEs.
    pub floors: FloorHistory,
}

fn name(records: u64) -> String {
    format!("snapshot-{records:020}.bin")
}

/// The snapshot files in `dir`, newest (most records) first.
///
/// # Errors
/// The directory cannot be listed.
pub fn list(dir: &Path) -> Result<Vec<(u64, PathBuf)>, StoreError> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| StoreError::io(dir, e))? {
        let e = e.map_err(|e| StoreError::io(dir, e))?;
        let file = e.file_name();
        let Some(s) = file.to_str() else { continue };
        if let Some(n) = s
            .strip_prefix("snapshot-")
            .and_then(|r| r.strip_suffix(".bin"))
            .and_then(|n| n.parse::<u64>().ok())
        {
            out.push((n, e.path()));
        }
    }
    out.sort_by_key(|e| std::cmp::Reverse(e.0));
    Ok(out)
}

/// Reads and checks one snapshot file.
///
/// # Errors
/// I/O, a bad header or checksum, or a payload that does not decode.
pub fn read(path: &Path) -> Result<Snapshot, StoreError> {
    let bytes = std::fs::read(path).map_err(|e| StoreError::io(path, e))?;
    let bad = |what: &str| StoreError::Corrupt {
        path: path.to_path_buf(),
        offset: 0,
        what: what.to_string(),
    };
    if bytes.len() < HEADER || &bytes[..4] != MAGIC {
        return Err(bad("not a skillmem snapshot"));
    }
    let crc = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[8..16]);
    let len = u64::from_le_bytes(len);
    let payload = &bytes[HEADER..];
    if payload.len() as u64 != len {
        return Err(bad("length does not match (truncated?)"));
    }
    if crc32fast::hash(payload) != crc {
        return Err(bad("checksum mismatch"));
    }
    super::decode(payload).map_err(|e| bad(&format!("does not decode: {e}")))
}

/// Writes `snapshot` into `dir` atomically, then removes all but the newest
/// [`KEEP`] snapshots.
///
/// # Errors
/// I/O errors, named with the path.
pub fn write(dir: &Path, snapshot: &Snapshot) -> Result<PathBuf, StoreError> {
    let payload = super::encode(snapshot)?;
    let path = dir.join(name(snapshot.records));
    let tmp = dir.join(format!("{}.tmp", name(snapshot.records)));
    {
        let io = |e| StoreError::io(&tmp, e);
        let mut f = File::create(&tmp).map_err(io)?;
        f.write_all(MAGIC).map_err(io)?;
        f.write_all(&crc32fast::hash(&payload).to_le_bytes())
            .map_err(io)?;
        f.write_all(&(payload.len() as u64).to_le_bytes())
            .map_err(io)?;
        f.write_all(&payload).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    std::fs::rename(&tmp, &path).map_err(|e| StoreError::io(&path, e))?;
    sync_dir(dir)?;
    for (_, old) in list(dir)?.into_iter().skip(KEEP) {
        let _ = std::fs::remove_file(old);
    }
    Ok(path)
}
