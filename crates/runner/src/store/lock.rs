//! Who may write into a results folder, and when: one lease per claim.
//!
//! A run claims either the whole folder ([`Claim::All`]: an unsharded run,
//! `summarize`) or one shard K/N ([`Claim::Shard`]). Shards of one split
//! (the same N, distinct K) own disjoint chunks and may run at the same
//! time, on one host or many, over a shared file system. Two claims
//! conflict if either is the whole folder, if their N differ, or if they
//! are the same shard; a conflicting live claim refuses the run.
//!
//! Each claim is a lease file `OUT/.locks/all.lease` or
//! `OUT/.locks/shard-K-of-N.lease`. Its text (host, pid, command, start,
//! lease timeout, a unique nonce) is written and fsynced under a unique
//! temporary name, which is then hard-linked to the lease name. The link
//! fails if the name exists (atomically, on NFS and Lustre too), so a lease
//! appears complete or not at all. The holder keeps an exclusive `flock` on
//! it from before the link until it is gone.
//!
//! A lease is live, and refuses a conflicting run, unless it is stale:
//! * **same host** (the lease names this host): stale if no process holds
//!   its `flock`. The kernel drops a dead process's lock, so a killed run's
//!   lease is taken over at once, and a reused pid cannot keep it.
//! * **another host**: `flock` is not trustworthy on every shared file
//!   system, so the lease rule decides: the holder renews the lease by
//!   setting its modification time every timeout/4 (default timeout
//!   [`DEFAULT_TIMEOUT`], set by `AIRGEM_LEASE_TIMEOUT` in seconds), and the
//!   lease is stale once it has not been renewed for longer than the
//!   timeout it states. A live holder is never taken over while its host is
//!   up and its clock agrees with the others' to well within the timeout.
//!   (Where the file system does propagate `flock`, a held lock also counts
//!   as live.)
//!
//! A stale lease is taken over without a remove-then-create race: it is
//! renamed to a unique name, its text is compared with the text judged
//! stale (a different file is put back), and only then removed. A holder
//! releases its lease the same way, comparing inodes, so it never removes a
//! lease that is no longer its own. A holder that finds at a renewal that
//! its lease is no longer at its path has lost it: [`Lock::check`] fails,
//! and the run stops before writing another part. Claims on one host are
//! also serialized by a `flock` on `OUT/.locks/mutex`, so two conflicting
//! claims made at the same instant cannot both refuse each other.
//!
//! Every sharded run records its N in `OUT/.locks/shards`
//! ([`shards`](crate::store::shards)), which `airgem status` reads to
//! compute per-shard progress.

use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::JoinHandle;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use crate::store::confined;
use crate::store::lease::{judge, remove_checked, would_block, Holder, Lease};
use rustix::fs::{flock, FlockOperation};

/// The folder of lease files in OUT.
pub const LOCKS_DIR: &str = ".locks";
/// The lease timeout when `AIRGEM_LEASE_TIMEOUT` is not set.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(60);
/// The longest lease timeout honoured, set or stated: a lease file that
/// states a longer one (damaged, or written by hand) is judged by this, so
/// no lease can block a folder for longer than this after its holder is
/// gone.
pub const MAX_TIMEOUT: Duration = Duration::from_secs(3600);
/// The environment variable that sets the lease timeout, in whole seconds.
pub const TIMEOUT_ENV: &str = "AIRGEM_LEASE_TIMEOUT";

const LEASE_SUFFIX: &str = ".lease";

/// What a run writes: the whole folder, or one shard K/N of its chunks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Claim {
    /// Every chunk and the summary (an unsharded run, `summarize`).
    All,
    /// The chunks with global index mod `n` = `k`.
    Shard {
        /// Shard index, 0 <= k < n.
        k: u64,
        /// Number of shards.
        n: u64,
    },
}

impl Claim {
    /// The claim of a run with `--shard K/N` (given as (K, N)) or without.
    pub fn of(shard: Option<(u64, u64)>) -> Claim {
        match shard {
            None => Claim::All,
            Some((k, n)) => Claim::Shard { k, n },
        }
    }

    /// May runs holding `self` and `other` not run at the same time?
    pub fn conflicts(&self, other: &Claim) -> bool {
        match (self, other) {
            (Claim::Shard { k, n }, Claim::Shard { k: k2, n: n2 }) => n != n2 || k == k2,
            _ => true,
        }
    }

    /// The lease file's name in [`LOCKS_DIR`].
    pub fn file_name(&self) -> String {
        match self {
            Claim::All => format!("all{LEASE_SUFFIX}"),
            Claim::Shard { k, n } => format!("shard-{k}-of-{n}{LEASE_SUFFIX}"),
        }
    }

    /// The claim named by a lease file name, if it is one.
    pub fn from_file_name(name: &str) -> Option<Claim> {
        let stem = name.strip_suffix(LEASE_SUFFIX)?;
        if stem == "all" {
            return Some(Claim::All);
        }
        let (k, n) = stem.strip_prefix("shard-")?.split_once("-of-")?;
        let (k, n) = (k.parse().ok()?, n.parse().ok()?);
        (k < n && Claim::Shard { k, n }.file_name() == name).then_some(Claim::Shard { k, n })
    }
}

impl fmt::Display for Claim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Claim::All => f.write_str("the whole folder"),
            Claim::Shard { k, n } => write!(f, "shard {k}/{n}"),
        }
    }
}

/// Why a claim could not be taken or kept.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// A live run holds a conflicting claim.
    #[error("{}: {} is held by {} ({}), so {mine} cannot start: {}", lease.path.display(), lease.claim, lease.who(), lease.reason, hint(*mine, &lease.claim))]
    Held {
        /// The claim that was refused.
        mine: Claim,
        /// The live lease in the way.
        lease: Box<Lease>,
    },
    /// This run's lease was taken over (it was not renewed in time).
    #[error("{}: this run's lease was taken over by another run (it was not renewed within its timeout); stopping before writing another part", path.display())]
    Lost {
        /// The lease file.
        path: PathBuf,
    },
    /// The lease kept changing hands while it was being taken.
    #[error("{}: the lease keeps changing hands; try again", path.display())]
    Contended {
        /// The lease file.
        path: PathBuf,
    },
    /// `AIRGEM_LEASE_TIMEOUT` is not a whole number of seconds in
    /// 1..=[`MAX_TIMEOUT`].
    #[error("{TIMEOUT_ENV}={value}: expected a whole number of seconds from 1 to {}", MAX_TIMEOUT.as_secs())]
    BadTimeout {
        /// The variable's value.
        value: String,
    },
    /// A lock file could not be created, read, renamed or removed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
}

fn hint(mine: Claim, theirs: &Claim) -> &'static str {
    match (mine, theirs) {
        (a, b) if a == *b => "the same claim never runs twice",
        (Claim::All, _) => "a whole-folder run or summarize waits until no shard runs",
        (_, Claim::All) => "shards wait until the whole-folder run or summarize is done",
        _ => "shards that run at the same time must use the same N",
    }
}

pub(crate) fn io_at(path: &Path) -> impl FnOnce(io::Error) -> LockError + '_ {
    move |source| LockError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The lease timeout: `AIRGEM_LEASE_TIMEOUT` seconds (at most
/// [`MAX_TIMEOUT`]), or [`DEFAULT_TIMEOUT`].
pub fn lease_timeout() -> Result<Duration, LockError> {
    match std::env::var(TIMEOUT_ENV) {
        Err(_) => Ok(DEFAULT_TIMEOUT),
        Ok(v) => match v.trim().parse::<u64>() {
            Ok(s) if (1..=MAX_TIMEOUT.as_secs()).contains(&s) => Ok(Duration::from_secs(s)),
            _ => Err(LockError::BadTimeout { value: v }),
        },
    }
}

/// This machine's host name (as `uname -n`).
pub fn host_name() -> String {
    rustix::system::uname()
        .nodename()
        .to_string_lossy()
        .into_owned()
}

fn unix_now() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// `host` as it stands in a nonce (characters other than [A-Za-z0-9-] as
/// `_`).
fn nonce_host(host: &str) -> String {
    host.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

pub(crate) fn new_nonce(host: &str) -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let host = nonce_host(host);
    format!(
        "{host}.{}.{nanos}.{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

/// A `flock` on `OUT/.locks/mutex` that serializes claims on one host
/// (released on drop). Where the file system refuses `flock`, or a holder
/// keeps it for longer than [`MUTEX_WAIT`] (a stopped process), claims go
/// ahead without it: the lease protocol does not depend on it.
struct Mutex {
    _held: Option<File>,
}

/// How long a claim waits for the claim mutex.
const MUTEX_WAIT: Duration = Duration::from_secs(10);

impl Mutex {
    fn take(dir: &Path) -> Result<Mutex, LockError> {
        let path = dir.join("mutex");
        // A link there is not airgem's: it is removed (which touches only
        // the link), never followed, like a link at a lease's name.
        if fs::symlink_metadata(&path).is_ok_and(|m| m.is_symlink()) {
            fs::remove_file(&path).map_err(io_at(&path))?;
        }
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .custom_flags(rustix::fs::OFlags::NOFOLLOW.bits() as i32)
            .open(&path)
            .map_err(|e| match e.raw_os_error() {
                Some(code) if code == rustix::io::Errno::LOOP.raw_os_error() => LockError::Io {
                    path: path.clone(),
                    source: confined::symlink_error(&path),
                },
                _ => io_at(&path)(e),
            })?;
        let t0 = std::time::Instant::now();
        loop {
            match flock(&file, FlockOperation::NonBlockingLockExclusive) {
                Ok(()) => return Ok(Mutex { _held: Some(file) }),
                Err(e) if would_block(&e) && t0.elapsed() < MUTEX_WAIT => {
                    std::thread::sleep(Duration::from_millis(2));
                }
                Err(rustix::io::Errno::INTR) => {}
                Err(_) => return Ok(Mutex { _held: None }),
            }
        }
    }
}

/// The leases in `out` (none if it has no `.locks` folder), in name order,
/// each judged live or stale.
pub fn leases(out: &Path) -> Result<Vec<Lease>, LockError> {
    let dir = out.join(LOCKS_DIR);
    let host = host_name();
    let mut found = Vec::new();
    for (claim, path) in lease_files(&dir)? {
        if let Some(j) = judge(&path, claim, &host).map_err(io_at(&path))? {
            found.push(j.lease);
        }
    }
    Ok(found)
}

fn lease_files(dir: &Path) -> Result<Vec<(Claim, PathBuf)>, LockError> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_at(dir)(e)),
    };
    let mut out = Vec::new();
    for e in entries {
        let e = e.map_err(io_at(dir))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if let Some(c) = Claim::from_file_name(&name) {
            out.push((c, e.path()));
        }
    }
    out.sort_by(|a, b| a.1.cmp(&b.1));
    Ok(out)
}

/// Remove the temporary lease files (`.HOST.PID.*.tmp`) that processes of
/// this host left when they were killed while taking a lease: their pid no
/// longer runs. Files of live processes and of other hosts are left alone.
fn remove_orphaned_temps(dir: &Path, host: &str) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let prefix = format!(".{}.", nonce_host(host));
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = name
            .strip_prefix(&prefix)
            .filter(|_| name.ends_with(".tmp"))
        else {
            continue;
        };
        let pid = rest.split('.').next().and_then(|p| p.parse::<i32>().ok());
        let gone = pid
            .and_then(rustix::process::Pid::from_raw)
            .is_some_and(|p| rustix::process::test_kill_process(p) == Err(rustix::io::Errno::SRCH));
        if gone && e.file_type().is_ok_and(|t| t.is_file()) {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// `OUT/.locks`, created if missing; a symbolic link or a file there is an
/// error (leases are never written through a link).
pub(crate) fn locks_dir(out: &Path) -> Result<PathBuf, LockError> {
    let dir = out.join(LOCKS_DIR);
    confined::open_dir(out, Path::new(LOCKS_DIR), true).map_err(io_at(&dir))?;
    Ok(dir)
}

/// A held claim on a results folder: its lease is renewed by a background
/// thread and released (if it is still this run's) when this is dropped.
#[derive(Debug)]
pub struct Lock {
    claim: Claim,
    path: PathBuf,
    nonce: String,
    file: Arc<File>,
    lost: Arc<AtomicBool>,
    stop: Option<mpsc::Sender<()>>,
    renewer: Option<JoinHandle<()>>,
}

impl Lock {
    /// Take `claim` on `out` for `airgem command`, taking over stale
    /// conflicting leases; refused with [`LockError::Held`] if a live run
    /// holds a conflicting claim.
    pub fn acquire(out: &Path, claim: Claim, command: &str) -> Result<Lock, LockError> {
        let timeout = lease_timeout()?;
        let dir = locks_dir(out)?;
        let _mutex = Mutex::take(&dir)?;
        let host = host_name();
        remove_orphaned_temps(&dir, &host);
        let me = Holder {
            command: command.to_string(),
            host: host.clone(),
            pid: std::process::id(),
            started: unix_now(),
            timeout: timeout.as_secs(),
            nonce: new_nonce(&host),
        };
        let tmp = dir.join(format!(".{}.tmp", me.nonce));
        let file = write_lease(&tmp, &me.to_text(claim)).map_err(io_at(&tmp))?;
        let path = dir.join(claim.file_name());
        let taken = take(&dir, &path, &tmp, claim, &me, &file);
        let _ = fs::remove_file(&tmp);
        taken?;
        let lock = Lock::hold(claim, path, me.nonce, file, timeout);
        if let Claim::Shard { n, .. } = claim {
            crate::store::shards::record_shards(out, n)?;
        }
        Ok(lock)
    }

    fn hold(claim: Claim, path: PathBuf, nonce: String, file: File, timeout: Duration) -> Lock {
        let file = Arc::new(file);
        let lost = Arc::new(AtomicBool::new(false));
        let (stop, rx) = mpsc::channel::<()>();
        let renewer = {
            let (file, lost, path) = (file.clone(), lost.clone(), path.clone());
            std::thread::spawn(move || {
                while let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(timeout / 4) {
                    let _ = file.set_modified(SystemTime::now());
                    if !is_same_file(&path, &file) {
                        lost.store(true, Ordering::SeqCst);
                    }
                }
            })
        };
        Lock {
            claim,
            path,
            nonce,
            file,
            lost,
            stop: Some(stop),
            renewer: Some(renewer),
        }
    }

    /// The claim held.
    pub fn claim(&self) -> Claim {
        self.claim
    }

    /// The lease file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Fail if the lease has been lost (found at a renewal to be no longer
    /// at its path): the run must stop writing.
    pub fn check(&self) -> Result<(), LockError> {
        if self.lost.load(Ordering::SeqCst) {
            return Err(LockError::Lost {
                path: self.path.clone(),
            });
        }
        Ok(())
    }
}

/// Is the file at `path` the open `file` (same device and inode)?
fn is_same_file(path: &Path, file: &File) -> bool {
    match (fs::metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        (Err(e), _) if e.kind() == io::ErrorKind::NotFound => false,
        // Cannot tell (an I/O error): do not call the lease lost.
        _ => true,
    }
}

/// Create the temporary lease `tmp` holding `text`, fsynced and locked.
fn write_lease(tmp: &Path, text: &str) -> io::Result<File> {
    let mut f = OpenOptions::new()
        .read(true)
        .write(true)
        .create_new(true)
        .open(tmp)?;
    // A fresh file: only an unsupported flock can fail here, and then the
    // lease rule alone decides.
    let _ = flock(&f, FlockOperation::NonBlockingLockExclusive);
    f.write_all(text.as_bytes())?;
    f.sync_all()?;
    Ok(f)
}

/// Link `tmp` to `path` unless a live conflicting lease is in the way.
fn take(
    dir: &Path,
    path: &Path,
    tmp: &Path,
    claim: Claim,
    me: &Holder,
    file: &File,
) -> Result<(), LockError> {
    let grave = dir.join(format!(".{}.stale.tmp", me.nonce));
    for _ in 0..8 {
        check_conflicts(dir, path, &grave, claim, &me.host)?;
        match fs::hard_link(tmp, path) {
            Ok(()) => {
                // Re-check after linking: a conflicting claim made at the
                // same instant on another host is seen by one side at least.
                if let Err(e) = check_conflicts(dir, path, &grave, claim, &me.host) {
                    let _ = remove_checked(path, &grave, |p| Ok(is_same_file(p, file)));
                    return Err(e);
                }
                return Ok(());
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                match judge(path, claim, &me.host).map_err(io_at(path))? {
                    None => continue,
                    Some(j) if j.lease.live => {
                        return Err(LockError::Held {
                            mine: claim,
                            lease: Box::new(j.lease),
                        })
                    }
                    Some(j) => {
                        remove_checked(path, &grave, |p| j.seen.is_at(p)).map_err(io_at(path))?;
                    }
                }
            }
            Err(e) => return Err(io_at(path)(e)),
        }
    }
    Err(LockError::Contended {
        path: path.to_path_buf(),
    })
}

/// Refuse if a live lease other than `own` conflicts with `claim`; remove
/// the stale conflicting ones.
fn check_conflicts(
    dir: &Path,
    own: &Path,
    grave: &Path,
    claim: Claim,
    host: &str,
) -> Result<(), LockError> {
    for (other, path) in lease_files(dir)? {
        if path == own || !claim.conflicts(&other) {
            continue;
        }
        match judge(&path, other, host).map_err(io_at(&path))? {
            None => {}
            Some(j) if j.lease.live => {
                return Err(LockError::Held {
                    mine: claim,
                    lease: Box::new(j.lease),
                })
            }
            Some(j) => {
                remove_checked(&path, grave, |p| j.seen.is_at(p)).map_err(io_at(&path))?;
            }
        }
    }
    Ok(())
}

impl Drop for Lock {
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(t) = self.renewer.take() {
            let _ = t.join();
        }
        let grave = self
            .path
            .with_file_name(format!(".{}.release.tmp", self.nonce));
        let _ = remove_checked(&self.path, &grave, |p| Ok(is_same_file(p, &self.file)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_conflict_unless_distinct_shards_of_one_split() {
        let s = |k, n| Claim::Shard { k, n };
        assert!(!s(0, 4).conflicts(&s(1, 4)));
        assert!(s(1, 4).conflicts(&s(1, 4)));
        assert!(s(0, 4).conflicts(&s(1, 3)));
        assert!(Claim::All.conflicts(&s(0, 2)));
        assert!(s(0, 2).conflicts(&Claim::All));
        assert!(Claim::All.conflicts(&Claim::All));
        for c in [Claim::All, s(0, 1), s(12, 100)] {
            assert_eq!(Claim::from_file_name(&c.file_name()), Some(c));
        }
        for bad in [
            "shard-4-of-4.lease",
            "shard-01-of-4.lease",
            "all",
            "x.lease",
        ] {
            assert_eq!(Claim::from_file_name(bad), None, "{bad}");
        }
    }
}
