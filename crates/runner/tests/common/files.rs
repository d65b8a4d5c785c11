//! What a folder holds: every file by relative path, fresh folders, the
//! byte-for-byte comparison of two results folders.
//!
//! Two kinds of walk: the `*files*` ones follow symbolic links (a link is
//! read as its target's bytes, a linked folder is walked), while
//! [`files_and_links`] lists a link as its target path and never follows
//! it (for folders with planted links, which may loop).

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// Relative path -> bytes.
pub type Files = BTreeMap<String, Vec<u8>>;

/// The leases folder and the single lock file of older engines: what
/// [`files_except`] leaves out to compare two results folders.
pub const LEASES: &[&str] = &[".lock", ".locks"];

/// Walk `d` (under `root`), following links, skipping the top-level names
/// in `skip`; a folder that cannot be read is a panic.
fn walk(root: &Path, d: &Path, skip: &[&str], out: &mut Files) {
    let entries = fs::read_dir(d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
    for e in entries {
        let p = e.unwrap().path();
        let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
        if skip.contains(&rel.as_str()) {
            continue;
        }
        if p.is_dir() {
            walk(root, &p, skip, out);
        } else {
            let bytes = fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            out.insert(rel, bytes);
        }
    }
}

/// Every file under `dir` (hidden ones too, links followed), relative path
/// -> bytes; a missing `dir` holds none.
pub fn all_files(dir: &Path) -> Files {
    files_under(dir, "")
}

/// Every file under `dir/sub` (hidden ones too, links followed), path
/// relative to `dir` -> bytes; a missing `dir/sub` holds none.
pub fn files_under(dir: &Path, sub: &str) -> Files {
    let mut out = Files::new();
    let start = dir.join(sub);
    if start.exists() {
        walk(dir, &start, &[], &mut out);
    }
    out
}

/// Every file under `dir` (which must exist; links followed) but the
/// top-level entries named in `skip` (e.g. [`LEASES`]).
pub fn files_except(dir: &Path, skip: &[&str]) -> Files {
    assert!(dir.is_dir(), "{} is not a folder", dir.display());
    let mut out = Files::new();
    walk(dir, dir, skip, &mut out);
    out
}

/// The dataset files of a results folder: everything under `shots/` and
/// `digests/`, `manifest.json` and `summary.*` (links followed; a missing
/// folder holds none).
pub fn dataset_files(out: &Path) -> Files {
    all_files(out)
        .into_iter()
        .filter(|(rel, _)| {
            rel.starts_with("shots/")
                || rel.starts_with("digests/")
                || rel.starts_with("summary.")
                || rel == "manifest.json"
        })
        .collect()
}

/// Every file under `dir` with links listed, not followed: relative path
/// -> bytes, a link's bytes being its target path; sorted by path.
pub fn files_and_links(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            let t = e.file_type().unwrap();
            if t.is_symlink() {
                out.push((
                    rel,
                    fs::read_link(&p)
                        .unwrap()
                        .into_os_string()
                        .into_encoded_bytes(),
                ));
            } else if t.is_dir() {
                stack.push(p);
            } else {
                out.push((rel, fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// Relative paths of the temporary files (names ending in `.tmp`, hidden
/// or not) anywhere under `dir`, leases included, links not followed; a
/// missing `dir` holds none.
pub fn temp_files(dir: &Path) -> Vec<String> {
    if !dir.exists() {
        return Vec::new();
    }
    files_and_links(dir)
        .into_iter()
        .map(|(rel, _)| rel)
        .filter(|rel| rel.ends_with(".tmp"))
        .collect()
}

/// `a` and `b` hold the same relative paths with the same bytes; `what`
/// names the comparison in the messages.
pub fn assert_same_files(a: &Files, b: &Files, what: &str) {
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "different files: {what}"
    );
    for (rel, bytes) in a {
        assert!(*bytes == b[rel], "{rel} differs: {what}");
    }
}

/// Copy every file under `src` (links followed) to the same relative path
/// under `dst`, creating the folders.
pub fn copy_files(src: &Path, dst: &Path) {
    for (rel, bytes) in all_files(src) {
        let p = dst.join(rel);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(p, bytes).unwrap();
    }
}

/// The bytes of `p` (a panic names it).
pub fn read(p: &Path) -> Vec<u8> {
    fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The text of `p` (a panic names it).
pub fn read_text(p: &Path) -> String {
    fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The text content of an SVG (its `<text>` elements joined by newlines).
pub fn svg_text(p: &Path) -> String {
    let s = String::from_utf8(read(p)).unwrap();
    let doc = roxmltree::Document::parse(&s)
        .unwrap_or_else(|e| panic!("{} is not XML: {e}", p.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.tag_name().name() == "text")
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join("\n")
}

/// A fresh, empty folder `group/name` under cargo's per-target temporary
/// folder (kept after the test, for a look).
pub fn fresh_dir(group: &str, name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

/// Set `p`'s modification time `secs_from_now` seconds from now (negative:
/// in the past).
pub fn set_mtime(p: &Path, secs_from_now: i64) {
    let f = fs::File::options().write(true).open(p).unwrap();
    let now = std::time::SystemTime::now();
    let d = std::time::Duration::from_secs(secs_from_now.unsigned_abs());
    let t = if secs_from_now >= 0 { now + d } else { now - d };
    f.set_modified(t).unwrap();
}
