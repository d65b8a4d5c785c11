//! Files inside a results folder, written and read without ever following a
//! symbolic link.
//!
//! Invariant: nothing airgem writes under a folder `root` (a results folder
//! `OUT`, or the folder a Slurm script goes to) can land outside it. Every
//! folder between `root` and the file is opened relative to its parent's
//! handle with `O_NOFOLLOW | O_DIRECTORY` (created with `mkdirat` when it is
//! missing), the temporary file is created in the last one with
//! `O_CREAT | O_EXCL | O_NOFOLLOW`, and it is renamed onto its final name
//! with `renameat` after the final name has been checked not to be a
//! symbolic link or a folder. A symbolic link anywhere on that path is an
//! error naming it ([`symlink_error`]); it is never followed, replaced or
//! removed. `root` itself may be reached through symbolic links: it is the
//! user's choice of folder.
//!
//! Readers open part and digest files with `O_NOFOLLOW` too
//! ([`read_nofollow`]), and [`symlinks_under`] lists every symbolic link in
//! a folder tree, for `airgem verify` and `airgem status`.

use rustix::fs::{self as rfs, AtFlags, FileType, Mode, OFlags};
use rustix::io::Errno;
use std::fs::File;
use std::io::{self, Read, Write};
use std::os::fd::OwnedFd;
use std::path::{Component, Path, PathBuf};

/// The error for a symbolic link at `path`, where airgem reads or writes.
pub fn symlink_error(path: &Path) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!(
            "{} is a symbolic link: airgem never reads or writes through one (it could point outside the results folder); remove it or replace it with a real file or folder",
            path.display()
        ),
    )
}

fn not_a_folder(path: &Path) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!(
            "{} is in the way: a folder belongs there; move it out of the results folder",
            path.display()
        ),
    )
}

fn a_folder(path: &Path) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!(
            "{} is a folder where airgem writes a file: move it out of the results folder",
            path.display()
        ),
    )
}

/// The file type of `name` in the folder `dir`, without following a link;
/// None if nothing is there.
fn kind_at(dir: &OwnedFd, name: &Path) -> io::Result<Option<FileType>> {
    match rfs::statat(dir, name, AtFlags::SYMLINK_NOFOLLOW) {
        Ok(st) => Ok(Some(FileType::from_raw_mode(st.st_mode))),
        Err(Errno::NOENT) => Ok(None),
        Err(e) => Err(e.into()),
    }
}

/// `rel`'s plain names, refusing `..`, absolute parts and prefixes.
fn names(rel: &Path) -> io::Result<Vec<&Path>> {
    rel.components()
        .filter(|c| *c != Component::CurDir)
        .map(|c| match c {
            Component::Normal(n) => Ok(Path::new(n)),
            _ => Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("{} leaves its folder", rel.display()),
            )),
        })
        .collect()
}

/// Open the folder `root/rel`, one component at a time without following a
/// symbolic link, creating the missing ones if `create`.
pub fn open_dir(root: &Path, rel: &Path, create: bool) -> io::Result<OwnedFd> {
    let flags = OFlags::RDONLY | OFlags::DIRECTORY | OFlags::CLOEXEC;
    let mut fd = rfs::open(root, flags, Mode::empty()).map_err(|e| at(root, e.into()))?;
    let mut here = root.to_path_buf();
    for name in names(rel)? {
        here.push(name);
        let mut created = false;
        fd = loop {
            match rfs::openat(&fd, name, flags | OFlags::NOFOLLOW, Mode::empty()) {
                Ok(next) => break next,
                Err(Errno::NOENT) if create && !created => {
                    match rfs::mkdirat(&fd, name, Mode::from_raw_mode(0o777)) {
                        Ok(()) | Err(Errno::EXIST) => created = true,
                        Err(e) => return Err(at(&here, e.into())),
                    }
                }
                Err(Errno::LOOP | Errno::NOTDIR) => {
                    return Err(match kind_at(&fd, name)? {
                        Some(FileType::Symlink) => symlink_error(&here),
                        _ => not_a_folder(&here),
                    })
                }
                Err(e) => return Err(at(&here, e.into())),
            }
        };
    }
    Ok(fd)
}

fn at(path: &Path, e: io::Error) -> io::Error {
    io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

/// The folder of `path` relative to `root`, and its file name.
fn split<'a>(root: &Path, path: &'a Path) -> io::Result<(&'a Path, &'a Path)> {
    let rel = path.strip_prefix(root).map_err(|_| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} is not inside {}", path.display(), root.display()),
        )
    })?;
    let name = rel.file_name().map(Path::new).ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} names no file", path.display()),
        )
    })?;
    Ok((rel.parent().unwrap_or(Path::new("")), name))
}

/// Write `bytes` to `path`, which lies inside `root`, atomically: under the
/// hidden temporary name `.NAME.tmp` in the same folder, fsynced, renamed
/// into place, and the folder fsynced; missing folders are created. On
/// error the temporary file is removed and nothing is left at `path`. A
/// symbolic link at `path`, at its temporary name or at any folder between
/// `root` and `path` is an error naming it (see the module docs).
///
/// The temporary name is fixed, so only one writer at a time may write a
/// given file: the one holding the folder's claim (see
/// [`lock`](crate::store::lock)). Files that several processes may write
/// at once use [`write_atomic_as`] with a unique temporary name.
pub fn write_atomic(root: &Path, path: &Path, bytes: &[u8]) -> io::Result<()> {
    let name = path.file_name().map(Path::new).unwrap_or(Path::new(""));
    let tmp_name = format!(".{}.tmp", name.display());
    write_atomic_as(root, path, &tmp_name, bytes)
}

/// [`write_atomic`] under the temporary name `tmp_name` (a hidden name
/// ending in `.tmp`, in the same folder as `path`).
pub fn write_atomic_as(root: &Path, path: &Path, tmp_name: &str, bytes: &[u8]) -> io::Result<()> {
    let (rel_dir, name) = split(root, path)?;
    let dir = open_dir(root, rel_dir, true)?;
    let tmp_name = Path::new(tmp_name);
    let tmp_path = path.with_file_name(tmp_name);
    let file = create_new(&dir, tmp_name, &tmp_path)?;
    let result = (|| -> io::Result<()> {
        let mut f = File::from(file);
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        match kind_at(&dir, name)? {
            Some(FileType::Symlink) => return Err(symlink_error(path)),
            Some(FileType::Directory) => return Err(a_folder(path)),
            _ => {}
        }
        rfs::renameat(&dir, tmp_name, &dir, name)?;
        rfs::fsync(&dir)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = rfs::unlinkat(&dir, tmp_name, AtFlags::empty());
    }
    result
}

/// Remove the file at `path`, which lies inside `root`, if it is there,
/// never through a symbolic link on the way (a link at `path` itself is
/// removed: that touches only the link).
pub fn remove_file(root: &Path, path: &Path) -> io::Result<()> {
    let (rel_dir, name) = split(root, path)?;
    let dir = match open_dir(root, rel_dir, false) {
        Ok(d) => d,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e),
    };
    match rfs::unlinkat(&dir, name, AtFlags::empty()) {
        Ok(()) | Err(Errno::NOENT) => Ok(()),
        Err(e) => Err(at(path, e.into())),
    }
}

/// Create `name` in `dir` exclusively, never through a link. A leftover
/// regular file of that name (an interrupted write) is removed first.
fn create_new(dir: &OwnedFd, name: &Path, path: &Path) -> io::Result<OwnedFd> {
    let flags = OFlags::WRONLY | OFlags::CREATE | OFlags::EXCL | OFlags::NOFOLLOW | OFlags::CLOEXEC;
    let mode = Mode::from_raw_mode(0o666);
    for _ in 0..2 {
        match rfs::openat(dir, name, flags, mode) {
            Ok(fd) => return Ok(fd),
            Err(Errno::EXIST) => match kind_at(dir, name)? {
                Some(FileType::RegularFile) => match rfs::unlinkat(dir, name, AtFlags::empty()) {
                    Ok(()) | Err(Errno::NOENT) => {}
                    Err(e) => return Err(at(path, e.into())),
                },
                Some(FileType::Symlink) => return Err(symlink_error(path)),
                Some(FileType::Directory) => return Err(a_folder(path)),
                Some(_) => {
                    return Err(io::Error::new(
                        io::ErrorKind::InvalidInput,
                        format!(
                            "{} is not a regular file: move it out of the results folder",
                            path.display()
                        ),
                    ))
                }
                None => {}
            },
            Err(e) => return Err(at(path, e.into())),
        }
    }
    Err(io::Error::new(
        io::ErrorKind::AlreadyExists,
        format!("{}: keeps reappearing while it is written", path.display()),
    ))
}

/// Read the file at `path` without following a symbolic link at its last
/// component (a link there is [`symlink_error`]). `NotFound` as `fs::read`.
pub fn read_nofollow(path: &Path) -> io::Result<Vec<u8>> {
    let flags = OFlags::RDONLY | OFlags::NOFOLLOW | OFlags::CLOEXEC;
    let fd = match rfs::open(path, flags, Mode::empty()) {
        Ok(fd) => fd,
        Err(Errno::LOOP) => return Err(symlink_error(path)),
        Err(e) => return Err(e.into()),
    };
    let mut bytes = Vec::new();
    File::from(fd).read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Every symbolic link in the tree under `root` (not `root` itself), in
/// path order; links are listed, never followed. Unreadable folders are an
/// error.
pub fn symlinks_under(root: &Path) -> io::Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
            Err(e) => return Err(at(&dir, e)),
        };
        for e in entries {
            let e = e.map_err(|err| at(&dir, err))?;
            // DirEntry::file_type does not follow links.
            let t = e.file_type().map_err(|err| at(&e.path(), err))?;
            if t.is_symlink() {
                found.push(e.path());
            } else if t.is_dir() {
                stack.push(e.path());
            }
        }
    }
    found.sort();
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::symlink;

    #[test]
    fn writes_inside_and_refuses_every_link_on_the_way() {
        let t = tempfile::tempdir().unwrap();
        let root = t.path().join("out");
        std::fs::create_dir(&root).unwrap();
        let outside = t.path().join("outside");
        std::fs::create_dir(&outside).unwrap();
        let victim = t.path().join("victim");
        std::fs::write(&victim, "VICTIM").unwrap();

        // A plain write creates the folders.
        let p = root.join("a/b/file.txt");
        write_atomic(&root, &p, b"one").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"one");
        write_atomic(&root, &p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");

        // A link at the temporary name, at the final name, at a folder.
        symlink(&victim, root.join("a/b/.file.txt.tmp")).unwrap();
        let e = write_atomic(&root, &p, b"three").unwrap_err();
        assert!(
            e.to_string().contains(".file.txt.tmp is a symbolic link"),
            "{e}"
        );
        std::fs::remove_file(root.join("a/b/.file.txt.tmp")).unwrap();
        let q = root.join("a/b/linked.txt");
        symlink(&victim, &q).unwrap();
        let e = write_atomic(&root, &q, b"three").unwrap_err();
        assert!(
            e.to_string().contains("linked.txt is a symbolic link"),
            "{e}"
        );
        assert!(std::fs::symlink_metadata(&q).unwrap().is_symlink());
        symlink(&outside, root.join("shots")).unwrap();
        let e = write_atomic(&root, &root.join("shots/level=0/x"), b"x").unwrap_err();
        assert!(e.to_string().contains("shots is a symbolic link"), "{e}");
        // A dangling link is refused the same way.
        symlink(t.path().join("nowhere"), root.join("dangling")).unwrap();
        assert!(write_atomic(&root, &root.join("dangling"), b"x").is_err());
        assert!(!t.path().join("nowhere").exists());

        // Nothing outside changed, and no temporary file is left.
        assert_eq!(std::fs::read(&victim).unwrap(), b"VICTIM");
        assert_eq!(std::fs::read_dir(&outside).unwrap().count(), 0);
        let left: Vec<_> = std::fs::read_dir(root.join("a/b"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(left.iter().all(|n| !n.ends_with(".tmp")), "{left:?}");

        // A leftover regular temporary file is replaced.
        std::fs::write(root.join("a/b/.file.txt.tmp"), "stale").unwrap();
        write_atomic(&root, &p, b"four").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"four");

        // A folder at the final name, a path leaving root.
        std::fs::create_dir(root.join("dir")).unwrap();
        assert!(write_atomic(&root, &root.join("dir"), b"x").is_err());
        assert!(write_atomic(&root, &root.join("../escape"), b"x").is_err());
        assert!(!t.path().join("escape").exists());

        // Reading refuses a link; the walk lists every one.
        assert!(read_nofollow(&q)
            .unwrap_err()
            .to_string()
            .contains("symbolic link"));
        assert_eq!(read_nofollow(&p).unwrap(), b"four");
        let links = symlinks_under(&root).unwrap();
        assert_eq!(
            links,
            vec![
                root.join("a/b/linked.txt"),
                root.join("dangling"),
                root.join("shots")
            ]
        );
    }
}
