//! The shard count N of a results folder's last split, `OUT/.locks/shards`:
//! written by every sharded run (and `airgem slurm`), read by `airgem
//! status` for per-shard progress. Written atomically under a unique
//! temporary name (shards of one split record it at the same time) and
//! never through a link.

use crate::store::confined;
use crate::store::lock::{host_name, io_at, locks_dir, new_nonce, LockError, LOCKS_DIR};
use std::fs;
use std::io;
use std::path::Path;

/// The file (in [`LOCKS_DIR`]) that records the N of the last sharded run.
pub const SHARDS_FILE: &str = "shards";

/// Record `n` as the shard count of `out` (atomically).
pub fn record_shards(out: &Path, n: u64) -> Result<(), LockError> {
    let dir = locks_dir(out)?;
    let path = dir.join(SHARDS_FILE);
    let text = format!("{n}\n");
    if confined::read_nofollow(&path).ok().as_deref() == Some(text.as_bytes()) {
        return Ok(());
    }
    let tmp = format!(".{}.tmp", new_nonce(&host_name()));
    confined::write_atomic_as(out, &path, &tmp, text.as_bytes()).map_err(io_at(&path))
}

/// The shard count recorded by the last sharded run (or `airgem slurm`).
pub fn recorded_shards(out: &Path) -> Result<Option<u64>, LockError> {
    let path = out.join(LOCKS_DIR).join(SHARDS_FILE);
    match fs::read_to_string(&path) {
        Ok(t) => Ok(t.trim().parse().ok().filter(|n| *n >= 1)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(io_at(&path)(e)),
    }
}
