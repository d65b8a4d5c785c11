//! One lease file: its text (who holds it), and the verdict on it, live or
//! stale (see [`lock`](crate::store::lock) for the rules). A lease file is
//! read without following a link and as bytes: a link, damaged text or an
//! unreadable file is judged by its age, never an error that blocks the
//! folder; a stated timeout is capped at [`MAX_TIMEOUT`], and a
//! modification time in the future counts as now.

use crate::store::lock::{Claim, DEFAULT_TIMEOUT, MAX_TIMEOUT};
use rustix::fs::{flock, FlockOperation};
use std::fmt;
use std::fs::{self, OpenOptions};
use std::io::{self, Read};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

const MAGIC: &str = "airgem-lease 1";

/// Who holds a lease: the text of its file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Holder {
    /// The airgem command (`run`, `summarize`).
    pub command: String,
    /// Host name of the holder.
    pub host: String,
    /// Process id on that host.
    pub pid: u32,
    /// When the lease was taken, seconds since the Unix epoch.
    pub started: u64,
    /// The lease timeout the holder renews within, seconds.
    pub timeout: u64,
    /// Unique to this lease (host, pid, time, counter).
    pub nonce: String,
}

impl Holder {
    pub(crate) fn to_text(&self, claim: Claim) -> String {
        format!(
            "{MAGIC}\nclaim {claim}\ncommand {}\nhost {}\npid {}\nstarted {}\ntimeout {}\nnonce {}\n",
            self.command, self.host, self.pid, self.started, self.timeout, self.nonce
        )
    }

    /// Parse a lease file's text.
    pub fn parse(text: &str) -> Option<Holder> {
        let mut lines = text.lines();
        if lines.next()? != MAGIC {
            return None;
        }
        let mut get = |key: &str| -> Option<String> {
            let line = lines.next()?;
            line.strip_prefix(key)?
                .strip_prefix(' ')
                .map(|v| v.to_string())
        };
        let _claim = get("claim")?;
        Some(Holder {
            command: get("command")?,
            host: get("host")?,
            pid: get("pid")?.parse().ok()?,
            started: get("started")?.parse().ok()?,
            timeout: get("timeout")?.parse().ok()?,
            nonce: get("nonce")?,
        })
    }
}

impl fmt::Display for Holder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`airgem {}` (pid {} on host {})",
            self.command, self.pid, self.host
        )
    }
}

/// A lease file found in OUT, judged live or stale.
#[derive(Clone, Debug)]
pub struct Lease {
    /// The lease file.
    pub path: PathBuf,
    /// What it claims.
    pub claim: Claim,
    /// Its holder (None if the file is not a readable lease).
    pub holder: Option<Holder>,
    /// Seconds since it was last renewed.
    pub age: u64,
    /// Live (refuses a conflicting run) or stale (may be taken over).
    pub live: bool,
    /// Why it is live or stale, e.g. "renewed 3 s ago, lease 60 s".
    pub reason: String,
}

impl Lease {
    /// Who holds it, for messages.
    pub fn who(&self) -> String {
        match &self.holder {
            Some(h) => h.to_string(),
            None => "an unreadable lease".to_string(),
        }
    }
}

pub(crate) fn would_block(e: &rustix::io::Errno) -> bool {
    *e == rustix::io::Errno::WOULDBLOCK || *e == rustix::io::Errno::AGAIN
}

/// What a judged lease file was, so that only that file is removed when
/// it is taken over.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Seen {
    /// A readable file with this text.
    Text(String),
    /// A file that cannot be read (device, inode, modification time).
    Unreadable(u64, u64, i64),
    /// A symbolic link (never an airgem lease: they are regular files).
    Link,
}

impl Seen {
    /// Is the file at `p` still the one judged?
    pub(crate) fn is_at(&self, p: &Path) -> io::Result<bool> {
        let m = fs::symlink_metadata(p)?;
        Ok(match self {
            Seen::Text(t) => !m.is_symlink() && String::from_utf8_lossy(&fs::read(p)?) == *t,
            Seen::Unreadable(dev, ino, mtime) => {
                (m.dev(), m.ino(), m.mtime()) == (*dev, *ino, *mtime)
            }
            Seen::Link => m.is_symlink(),
        })
    }
}

/// A lease file's verdict, and what it was; None if it is gone.
pub(crate) struct Judged {
    pub(crate) lease: Lease,
    pub(crate) seen: Seen,
}

/// Seconds since `modified`. A time in the future (a clock ahead, or a
/// file touched by hand) counts as now, and the file's time is set to now
/// where that is allowed, so the lease expires a timeout from now unless
/// its holder renews it.
fn age_of(path: &Path, modified: SystemTime) -> u64 {
    let now = SystemTime::now();
    match now.duration_since(modified) {
        Ok(d) => d.as_secs(),
        Err(_) => {
            let ts = rustix::fs::Timestamps {
                last_access: rustix::fs::Timespec {
                    tv_sec: 0,
                    tv_nsec: rustix::fs::UTIME_OMIT,
                },
                last_modification: rustix::fs::Timespec {
                    tv_sec: 0,
                    tv_nsec: rustix::fs::UTIME_NOW,
                },
            };
            let _ = rustix::fs::utimensat(
                rustix::fs::CWD,
                path,
                &ts,
                rustix::fs::AtFlags::SYMLINK_NOFOLLOW,
            );
            0
        }
    }
}

pub(crate) fn judge(path: &Path, claim: Claim, this_host: &str) -> io::Result<Option<Judged>> {
    let meta = match fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    let judged = |holder, age, live, reason: String, seen| {
        Some(Judged {
            lease: Lease {
                path: path.to_path_buf(),
                claim,
                holder,
                age,
                live,
                reason,
            },
            seen,
        })
    };
    if meta.is_symlink() {
        return Ok(judged(
            None,
            0,
            false,
            "a symbolic link, not a lease (airgem writes leases as regular files): never followed, and removed by the next claim".to_string(),
            Seen::Link,
        ));
    }
    let opened = OpenOptions::new()
        .read(true)
        .custom_flags(rustix::fs::OFlags::NOFOLLOW.bits() as i32)
        .open(path);
    let mut file = match opened {
        Ok(f) => f,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) if e.kind() == io::ErrorKind::PermissionDenied => {
            // Who holds it cannot be told: the lease rule with the longest
            // timeout decides.
            let age = age_of(path, meta.modified()?);
            let max = MAX_TIMEOUT.as_secs();
            let live = age <= max;
            let reason = if live {
                format!("it cannot be read ({e}), so it counts as live until it is {max} s old ({age} s now); remove it if no run holds it")
            } else {
                format!("it cannot be read ({e}) and is {age} s old, more than the longest lease ({max} s)")
            };
            let seen = Seen::Unreadable(meta.dev(), meta.ino(), meta.mtime());
            return Ok(judged(None, age, live, reason, seen));
        }
        Err(e) => return Err(e),
    };
    // Bytes, not text: a damaged lease is a lease nobody can be named for,
    // judged by its age, never an error that blocks the folder.
    let mut bytes = Vec::new();
    (&mut file).take(4096).read_to_end(&mut bytes)?;
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let holder = Holder::parse(&text);
    let age = age_of(path, file.metadata()?.modified()?);
    let timeout = holder
        .as_ref()
        .map_or(DEFAULT_TIMEOUT.as_secs(), |h| h.timeout)
        .min(MAX_TIMEOUT.as_secs());
    let same_host = holder.as_ref().is_some_and(|h| h.host == this_host);
    // A shared lock is refused while the holder keeps its exclusive lock;
    // probing this way never disturbs another prober.
    let probe = flock(&file, FlockOperation::NonBlockingLockShared);
    let (live, reason) = match probe {
        Err(e) if would_block(&e) => (true, "its holder holds its lock".to_string()),
        Ok(()) if same_host => (
            false,
            "no process on this host holds its lock: the holder is gone".to_string(),
        ),
        _ if age > timeout => (
            false,
            format!("not renewed for {age} s, longer than its {timeout} s lease"),
        ),
        _ => (
            true,
            format!(
                "renewed {age} s ago, lease {timeout} s; if that run is gone, the lease expires in {} s",
                timeout + 1 - age
            ),
        ),
    };
    Ok(judged(holder, age, live, reason, Seen::Text(text)))
}

/// Rename `path` to the unique `grave`, keep it removed if `is_it` says the
/// renamed file is the expected one, and put it back otherwise. True if a
/// file was removed. Never removes a file it did not check.
pub(crate) fn remove_checked(
    path: &Path,
    grave: &Path,
    is_it: impl FnOnce(&Path) -> io::Result<bool>,
) -> io::Result<bool> {
    match fs::rename(path, grave) {
        Ok(()) => {}
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(false),
        Err(e) => return Err(e),
    }
    let ours = is_it(grave);
    if !matches!(ours, Ok(true)) {
        match fs::hard_link(grave, path) {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e),
        }
    }
    fs::remove_file(grave)?;
    ours
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lease_text_round_trips() {
        let h = Holder {
            command: "run".into(),
            host: "node-7".into(),
            pid: 42,
            started: 1_700_000_000,
            timeout: 60,
            nonce: "node-7.42.1.0".into(),
        };
        let text = h.to_text(Claim::Shard { k: 1, n: 4 });
        assert_eq!(Holder::parse(&text), Some(h));
        assert_eq!(Holder::parse(""), None);
        assert_eq!(Holder::parse("1234\n"), None);
    }
}
