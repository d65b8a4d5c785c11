//! Acceptance tests of issue 8 (integrity): no corrupted, foreign or
//! unverified file is ever accepted by `run` (resume), `verify`,
//! `summarize` or `report`; resume after any damage is byte-identical to an
//! uninterrupted run; manifests whose derived quantities cannot be computed
//! are refused before OUT exists; part files do not grow with the level
//! count.

use airgem_runner::experiment::Experiment;
use airgem_runner::experiment::Manifest;
use airgem_runner::experiment::Record;
use airgem_runner::store::Dataset;
use bytes::Bytes;
use parquet::file::reader::{FileReader, SerializedFileReader};
use serde_json::{json, Value};
use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use tempfile::TempDir;

use crate::common::*;

// ---------------------------------------------------------------- helpers

/// `airgem run MANIFEST --out OUT --quiet --no-report --threads 2`.
const FLAGS: &[&str] = &["--no-report", "--threads", "2"];

/// Assert that `out` holds exactly the files `want` (shots/, digests/,
/// manifest.json, summary), byte for byte.
fn assert_files_equal(out: &Path, want: &BTreeMap<String, Vec<u8>>, what: &str) {
    assert_same_files(
        &dataset_files(out),
        want,
        &format!("{what}, against the uninterrupted run"),
    );
}

/// `airgem verify OUT`: (exit code, the paths named on stdout with their
/// reasons, stderr).
fn verify(out: &Path) -> (Option<i32>, BTreeMap<String, String>, String) {
    let o = airgem(&["verify", s(out)]);
    let mut named = BTreeMap::new();
    if !o.status.success() {
        for line in text(&o.stdout).lines() {
            let (path, reason) = line
                .split_once(": ")
                .unwrap_or_else(|| panic!("verify line not 'PATH: reason': {line}"));
            named.insert(path.to_string(), reason.to_string());
        }
    }
    (o.status.code(), named, text(&o.stderr))
}

fn assert_verified(out: &Path) {
    let (code, named, err) = verify(out);
    assert_eq!(code, Some(0), "verify: {named:?} {err}");
}

/// `verify` exits 1 and names exactly `paths` (absolute), one line each.
fn assert_verify_names(out: &Path, paths: &BTreeSet<PathBuf>) -> BTreeMap<String, String> {
    let (code, named, err) = verify(out);
    assert_eq!(code, Some(1), "verify: {named:?} {err}");
    assert!(err.starts_with("error: "), "{err}");
    let want: BTreeSet<String> = paths.iter().map(|p| p.display().to_string()).collect();
    let got: BTreeSet<String> = named.keys().cloned().collect();
    assert_eq!(got, want, "verify named other files");
    named
}

/// `cmd OUT` (summarize or report) refuses with exit 1 and a one-line error
/// naming one of `paths`.
fn assert_refuses(cmd: &str, out: &Path, paths: &BTreeSet<PathBuf>) {
    let o = airgem(&[cmd, s(out)]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
    assert!(!err.contains("panicked"), "{cmd}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{cmd}: not one line: {err}");
    assert!(
        paths.iter().any(|p| err.contains(&p.display().to_string())),
        "{cmd} does not name a damaged file ({paths:?}): {err}"
    );
}

/// Where in a Parquet file a corruption lands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Region {
    /// The leading `PAR1`.
    HeadMagic,
    /// The trailing `PAR1`.
    TailMagic,
    /// The 4-byte footer length.
    FooterLength,
    /// The thrift footer (schema, row groups, column statistics, key-value
    /// metadata).
    Footer,
    /// The first bytes of a column chunk: its first page header (with the
    /// page's statistics).
    PageHeader,
    /// Inside a column chunk, past its first page header: page data.
    PageData,
    /// Anywhere between the magic and the footer.
    Body,
}

const REGIONS: [Region; 7] = [
    Region::HeadMagic,
    Region::TailMagic,
    Region::FooterLength,
    Region::Footer,
    Region::PageHeader,
    Region::PageData,
    Region::Body,
];

/// Byte ranges of a Parquet file by region (column chunks from its metadata).
struct Regions {
    len: usize,
    footer: (usize, usize),
    /// (start, compressed size) of every column chunk.
    columns: Vec<(usize, usize)>,
}

fn regions(bytes: &[u8]) -> Regions {
    let len = bytes.len();
    let flen = u32::from_le_bytes(bytes[len - 8..len - 4].try_into().unwrap()) as usize;
    let reader = SerializedFileReader::new(Bytes::copy_from_slice(bytes)).unwrap();
    let mut columns = Vec::new();
    for rg in reader.metadata().row_groups() {
        for c in rg.columns() {
            let start = c
                .dictionary_page_offset()
                .unwrap_or(c.data_page_offset())
                .min(c.data_page_offset()) as usize;
            columns.push((start, c.compressed_size() as usize));
        }
    }
    Regions {
        len,
        footer: (len - 8 - flen, len - 8),
        columns,
    }
}

impl Regions {
    /// A random offset in `region`, and the most bytes to overwrite there.
    fn pick(&self, region: Region, rng: &mut SplitMix64) -> (usize, usize) {
        let col = |rng: &mut SplitMix64| self.columns[rng.range(0, self.columns.len())];
        match region {
            Region::HeadMagic => (rng.range(0, 4), 4),
            Region::TailMagic => (rng.range(self.len - 4, self.len), 4),
            Region::FooterLength => (rng.range(self.len - 8, self.len - 4), 4),
            Region::Footer => (rng.range(self.footer.0, self.footer.1), 64),
            Region::PageHeader => {
                let (start, size) = col(rng);
                (rng.range(start, start + size.min(12)), 4)
            }
            Region::PageData => {
                let (start, size) = col(rng);
                if size > 24 {
                    (rng.range(start + 16, start + size), 64)
                } else {
                    (rng.range(start, start + size), 64)
                }
            }
            Region::Body => (rng.range(4, self.footer.0), 64),
        }
    }
}

/// Overwrite 1 to `max` bytes at `at` (clipped to the file) with random
/// bytes that differ from the old ones; returns how many bytes changed.
fn corrupt(bytes: &mut [u8], at: usize, max: usize, rng: &mut SplitMix64) -> usize {
    let lens = [1usize, 2, 8, 64];
    let n = lens[rng.range(0, lens.len())]
        .min(max)
        .min(bytes.len() - at)
        .max(1);
    for b in &mut bytes[at..at + n] {
        let x = (rng.next_u64() % 255 + 1) as u8; // never 0: the byte changes
        *b ^= x;
    }
    n
}

/// Does a raw Parquet decoder (no digest) still read every row of `bytes`?
/// (The parquet crate's row reader, which decodes every column.)
fn decodes(bytes: &[u8]) -> bool {
    let Ok(reader) = SerializedFileReader::new(Bytes::copy_from_slice(bytes)) else {
        return false;
    };
    let Ok(rows) = reader.get_row_iter(None) else {
        return false;
    };
    let mut n = 0;
    for row in rows {
        if row.is_err() {
            return false;
        }
        n += 1;
    }
    n > 0
}

fn timed<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let t0 = Instant::now();
    let v = f();
    eprintln!("{what}: {:.2} s", t0.elapsed().as_secs_f64());
    v
}

// ---------------------------------------------------------------- a. corruption

/// 2 levels x 50 parts of 20 shots: 100 parts.
fn hundred_parts() -> Value {
    json!({
        "name": "integrity",
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [1.0, 2.0],
        "shots": 1000,
        "seed": 8,
        "chunk": 20
    })
}

#[test]
fn two_hundred_random_corruptions_are_all_detected_and_resume_is_byte_identical() {
    random_corruptions(&hundred_parts(), 20, 0x1553_0008);
}

/// The plane task's dataset (its own columns, the nullable u32 `stick` and
/// `bounces`, its summary) under the same sweep: 100 corruptions, each of
/// its 100 parts once.
#[test]
fn a_hundred_random_corruptions_of_a_plane_dataset_are_all_detected_and_redone() {
    random_corruptions(&as_plane(hundred_parts()), 10, 0x1553_0022);
}

/// `rounds` rounds of 10 corruptions of 10 distinct parts of the 100 parts
/// of `manifest`'s run, each in its own region of the file: `verify` names
/// every damaged part, `summarize` and `report` refuse, a rerun redoes
/// exactly those parts, and the folder is byte-identical to the first run.
fn random_corruptions(manifest: &Value, rounds: usize, seed: u64) {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", manifest);
    let out = tmp.path().join("out");
    timed("first run", || run_ok(&m, &out, FLAGS));
    let original = dataset_files(&out);
    let ds = Dataset::open(&out).unwrap();
    let plan = *ds.plan();
    assert_eq!(plan.total_chunks(), 100);
    let part_paths: Vec<PathBuf> = (0..plan.total_chunks())
        .map(|g| {
            let c = plan.chunk_at(g);
            ds.layout().part(&c)
        })
        .collect();
    assert_verified(&out);

    let mut rng = SplitMix64(seed);
    let mut by_region: BTreeMap<Region, usize> = BTreeMap::new();
    let mut silent = 0; // corruptions a plain Parquet reader does not notice
    let mut corrupted_parts = BTreeSet::new();
    let per_round = 10;
    let t0 = Instant::now();
    // Two random permutations of the 100 parts, cut into batches of 10:
    // every part is corrupted twice, in two different batches.
    let mut order = Vec::new();
    for _ in 0..2 {
        let mut perm: Vec<usize> = (0..part_paths.len()).collect();
        for i in (1..perm.len()).rev() {
            perm.swap(i, rng.range(0, i + 1));
        }
        order.extend(perm);
    }
    for round in 0..rounds {
        // 10 distinct parts, each corrupted once in its own region.
        let chosen: Vec<usize> = order[round * per_round..(round + 1) * per_round].to_vec();
        let mut damaged = BTreeSet::new();
        for (j, &i) in chosen.iter().enumerate() {
            let path = &part_paths[i];
            let mut bytes = fs::read(path).unwrap();
            let before = bytes.clone();
            let r = regions(&bytes);
            if round == 0 && j == 0 {
                // The issue's reproduction: 64 bytes bytes(range(64)) in
                // the middle, which a decoder reads without complaint.
                let mid = bytes.len() / 2;
                for (k, b) in bytes[mid..mid + 64].iter_mut().enumerate() {
                    *b = k as u8;
                }
                *by_region.entry(Region::Body).or_default() += 1;
            } else {
                let region = REGIONS[(round * per_round + j) % REGIONS.len()];
                let (at, max) = r.pick(region, &mut rng);
                corrupt(&mut bytes, at, max, &mut rng);
                *by_region.entry(region).or_default() += 1;
            }
            assert_ne!(bytes, before, "the corruption changed no byte");
            if decodes(&bytes) {
                silent += 1;
            }
            fs::write(path, &bytes).unwrap();
            damaged.insert(path.clone());
            corrupted_parts.insert(i);
        }
        let named = assert_verify_names(&out, &damaged);
        for reason in named.values() {
            assert!(reason.contains("SHA-256"), "{reason}");
        }
        assert_refuses("summarize", &out, &damaged);
        assert_refuses("report", &out, &damaged);
        let stdout = run_ok(&m, &out, FLAGS);
        assert!(
            stdout.contains(&format!("wrote {per_round} files"))
                && stdout.contains(&format!("{} already complete", 100 - per_round))
                && says_redone(&stdout, per_round),
            "round {round}: {stdout}"
        );
        assert_files_equal(&out, &original, &format!("after round {round}"));
    }
    eprintln!(
        "{} corruptions in {} of 100 parts, by region {by_region:?}; {silent} of them still decode \
         as Parquet without error (only the digest catches those); {:.1} s",
        rounds * per_round,
        corrupted_parts.len(),
        t0.elapsed().as_secs_f64()
    );
    let total = rounds * per_round;
    assert_eq!(by_region.values().sum::<usize>(), total);
    assert!(
        REGIONS
            .iter()
            .all(|r| by_region.get(r).copied().unwrap_or(0) >= total / REGIONS.len() - 1),
        "{by_region:?}"
    );
    assert_eq!(
        corrupted_parts.len(),
        100,
        "corruptions not spread across parts"
    );
    assert!(
        silent > 0,
        "no corruption was silent to the decoder: the test is too easy"
    );
    assert_verified(&out);
    // The digests check with standard tools from OUT.
    let sums = Command::new("sh")
        .arg("-c")
        .arg("cat digests/*/*.sha256 | sha256sum -c --quiet --strict")
        .current_dir(&out)
        .output()
        .unwrap();
    assert!(
        sums.status.success(),
        "sha256sum -c: {}{}",
        text(&sums.stdout),
        text(&sums.stderr)
    );
}

#[test]
fn damaged_digest_files_are_detected_and_redone() {
    let tmp = TempDir::new().unwrap();
    let mut man = hundred_parts();
    man["shots"] = json!(200); // 2 x 10 parts
    let m = write_manifest(tmp.path(), "m.json", &man);
    let out = tmp.path().join("out");
    run_ok(&m, &out, FLAGS);
    let original = dataset_files(&out);
    let ds = Dataset::open(&out).unwrap();
    let l = ds.layout();
    let digest = |level, k| l.digest(&ds.plan().chunk(level, k));
    let read = |p: &Path| fs::read_to_string(p).unwrap();
    // Each damage: (part, what to do with its digest file, expected reason).
    type Damage = Box<dyn Fn(&str) -> String>;
    let other_hex = read(&digest(1, 9))[..64].to_string();
    let damages: Vec<((usize, u64), Damage, &str)> = vec![
        (
            (0, 0),
            Box::new(|t: &str| t[..t.len() / 2].to_string()),
            "digest",
        ),
        (
            (0, 1),
            Box::new(|t: &str| t.trim_end().to_string()),
            "newline",
        ),
        (
            (0, 2),
            Box::new(|t: &str| {
                // One hex digit changed to another hex digit.
                let c = if t.as_bytes()[10] == b'0' { "1" } else { "0" };
                format!("{}{c}{}", &t[..10], &t[11..])
            }),
            "SHA-256",
        ),
        ((0, 3), Box::new(|_: &str| String::new()), "digest"),
        (
            (0, 4),
            Box::new(|t: &str| t.replace("part-00004", "part-00005")),
            "names",
        ),
        (
            (0, 5),
            Box::new(move |t: &str| format!("{other_hex}{}", &t[64..])),
            "SHA-256",
        ),
        (
            (1, 6),
            Box::new(|t: &str| t.replace("  ", " ")),
            "sha256sum",
        ),
        ((1, 7), Box::new(|t: &str| t.to_uppercase()), "digest"),
        ((1, 8), Box::new(|t: &str| format!("{t}{t}")), "digest"),
    ];
    let mut damaged = BTreeSet::new();
    for ((level, k), f, _) in &damages {
        let p = digest(*level, *k);
        let new = f(&read(&p));
        assert_ne!(new, read(&p));
        fs::write(&p, new).unwrap();
        damaged.insert(l.part(&ds.plan().chunk(*level, *k)));
    }
    let named = assert_verify_names(&out, &damaged);
    for ((level, k), _, why) in &damages {
        let reason = &named[&l.part(&ds.plan().chunk(*level, *k)).display().to_string()];
        assert!(
            reason.contains(why),
            "level {level} part {k}: {reason} lacks {why:?}"
        );
    }
    assert_refuses("summarize", &out, &damaged);
    assert_refuses("report", &out, &damaged);
    let stdout = run_ok(&m, &out, FLAGS);
    assert!(
        stdout.contains(&format!("wrote {} files", damages.len())),
        "{stdout}"
    );
    assert_files_equal(&out, &original, "after redoing damaged digests");
    assert_verified(&out);
}

// ---------------------------------------------------------------- b. foreign parts

fn three_levels() -> Value {
    json!({
        "name": "foreign",
        "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
        "levels": [0.5, 1.0, 10.0],
        "shots": 100,
        "seed": 12,
        "chunk": 50
    })
}

/// Put level 2's part 0 (with its digest file, its path edited to the new
/// place) at level 0 part 0, by copy or by symlink.
fn plant_level2_part_at_level0(out: &Path, symlink: bool) {
    let ds = Dataset::open(out).unwrap();
    let l = ds.layout();
    let (src, dst) = (
        l.part(&ds.plan().chunk(2, 0)),
        l.part(&ds.plan().chunk(0, 0)),
    );
    fs::remove_file(&dst).unwrap();
    if symlink {
        std::os::unix::fs::symlink("../level=2/part-00000.parquet", &dst).unwrap();
    } else {
        fs::copy(&src, &dst).unwrap();
    }
    let line = fs::read_to_string(l.digest(&ds.plan().chunk(2, 0))).unwrap();
    let edited = line.replace(
        &l.part_rel(&ds.plan().chunk(2, 0)),
        &l.part_rel(&ds.plan().chunk(0, 0)),
    );
    assert_ne!(line, edited);
    fs::write(l.digest(&ds.plan().chunk(0, 0)), edited).unwrap();
    // The planted part is what a digest check alone would accept.
    let sums = Command::new("sha256sum")
        .args(["-c", "--quiet", "--strict"])
        .arg(l.digest(&ds.plan().chunk(0, 0)))
        .current_dir(out)
        .output()
        .unwrap();
    assert!(sums.status.success(), "{}", text(&sums.stdout));
}

#[test]
fn a_part_of_another_level_with_a_matching_digest_is_foreign_and_redone() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &three_levels());
    for symlink in [false, true] {
        let out = tmp.path().join(if symlink { "symlink" } else { "copy" });
        run_ok(&m, &out, FLAGS);
        let original = dataset_files(&out);
        plant_level2_part_at_level0(&out, symlink);
        let ds = Dataset::open(&out).unwrap();
        let dst = ds.layout().part(&ds.plan().chunk(0, 0));
        let named = assert_verify_names(&out, &BTreeSet::from([dst.clone()]));
        let reason = &named[&dst.display().to_string()];
        if symlink {
            // A link is never read or written through (issue 19): every
            // command names it, and run refuses until it is removed.
            assert!(reason.contains("symbolic link"), "{reason}");
        } else {
            assert!(
                reason.contains("not this part") && reason.contains("airgem.level"),
                "{reason}"
            );
        }
        let one = BTreeSet::from([dst.clone()]);
        assert_refuses("summarize", &out, &one);
        assert_refuses("report", &out, &one);
        if symlink {
            let o = airgem(&["run", s(&m), "--out", s(&out), "--quiet"]);
            assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
            assert!(text(&o.stderr).contains(&format!("{}: a symbolic link", dst.display())));
            fs::remove_file(&dst).unwrap();
        }
        let stdout = run_ok(&m, &out, FLAGS);
        assert!(
            stdout.contains("wrote 1 files") && (symlink || says_redone(&stdout, 1)),
            "{stdout}"
        );
        // Redone as a regular file; level 2's part was not written through
        // the symlink.
        assert!(!fs::symlink_metadata(&dst).unwrap().file_type().is_symlink());
        assert_files_equal(&out, &original, if symlink { "symlink" } else { "copy" });
        assert_verified(&out);
    }
}

#[test]
fn a_part_of_another_chunk_or_experiment_is_foreign() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &three_levels());
    let out = tmp.path().join("out");
    run_ok(&m, &out, FLAGS);
    let original = dataset_files(&out);
    let mut other = three_levels();
    other["seed"] = json!(13);
    let om = tmp.path().join("other.json");
    fs::write(&om, other.to_string()).unwrap();
    let foreign = tmp.path().join("foreign");
    run_ok(&om, &foreign, FLAGS);
    let ds = Dataset::open(&out).unwrap();
    let l = ds.layout();
    // Part 1 of level 1 at part 0 of level 1 (digest path edited).
    fs::copy(
        l.part(&ds.plan().chunk(1, 1)),
        l.part(&ds.plan().chunk(1, 0)),
    )
    .unwrap();
    let line = fs::read_to_string(l.digest(&ds.plan().chunk(1, 1)))
        .unwrap()
        .replace(
            &l.part_rel(&ds.plan().chunk(1, 1)),
            &l.part_rel(&ds.plan().chunk(1, 0)),
        );
    fs::write(l.digest(&ds.plan().chunk(1, 0)), line).unwrap();
    // The same place of another experiment, with its own digest file.
    let fl = Dataset::open(&foreign).unwrap();
    fs::copy(
        fl.layout().part(&fl.plan().chunk(2, 1)),
        l.part(&ds.plan().chunk(2, 1)),
    )
    .unwrap();
    fs::copy(
        fl.layout().digest(&fl.plan().chunk(2, 1)),
        l.digest(&ds.plan().chunk(2, 1)),
    )
    .unwrap();
    let bad = BTreeSet::from([
        l.part(&ds.plan().chunk(1, 0)),
        l.part(&ds.plan().chunk(2, 1)),
    ]);
    let named = assert_verify_names(&out, &bad);
    assert!(
        named[&l.part(&ds.plan().chunk(1, 0)).display().to_string()].contains("airgem.chunk"),
        "{named:?}"
    );
    // The footer key naming the experiment (manifest hash, or the identity
    // hash of an extensible dataset).
    let r = &named[&l.part(&ds.plan().chunk(2, 1)).display().to_string()];
    assert!(
        r.starts_with("not this part of this experiment")
            && (r.contains("airgem.manifest_hash") || r.contains("airgem.identity")),
        "{named:?}"
    );
    let stdout = run_ok(&m, &out, FLAGS);
    assert!(says_redone(&stdout, 2), "{stdout}");
    assert_files_equal(&out, &original, "after redoing foreign parts");
}

// ---------------------------------------------------------------- c. crash leftovers and strays

#[test]
fn a_part_without_its_digest_is_incomplete_and_redone() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &three_levels());
    let out = tmp.path().join("out");
    run_ok(&m, &out, FLAGS);
    let original = dataset_files(&out);
    let ds = Dataset::open(&out).unwrap();
    let l = ds.layout();
    // A crash between the part's rename and its digest's: the part is in
    // place, the digest only as a hidden temporary file, or not at all.
    fs::rename(
        l.digest(&ds.plan().chunk(1, 1)),
        l.digest(&ds.plan().chunk(1, 1))
            .with_file_name(".part-00001.parquet.sha256.tmp"),
    )
    .unwrap();
    fs::remove_file(l.digest(&ds.plan().chunk(2, 0))).unwrap();
    let bad = BTreeSet::from([
        l.part(&ds.plan().chunk(1, 1)),
        l.part(&ds.plan().chunk(2, 0)),
    ]);
    let named = assert_verify_names(&out, &bad);
    assert!(named.values().all(|r| r.contains("no digest")), "{named:?}");
    assert_refuses("summarize", &out, &bad);
    let stdout = run_ok(&m, &out, FLAGS);
    assert!(
        stdout.contains("wrote 2 files") && stdout.contains("4 already complete"),
        "{stdout}"
    );
    assert_files_equal(&out, &original, "after redoing digest-less parts");
    assert_verified(&out);
}

#[test]
fn stray_files_are_refused_and_hidden_files_ignored() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &three_levels());
    let out = tmp.path().join("out");
    run_ok(&m, &out, FLAGS);
    // Hidden files (and `_`-prefixed ones, which pyarrow also skips) are
    // ignored by everyone.
    for hidden in [
        "shots/.DS_Store",
        "shots/level=0/.notes",
        "shots/_SUCCESS",
        "digests/level=1/.x",
    ] {
        fs::write(out.join(hidden), b"x").unwrap();
    }
    assert_verified(&out);
    assert!(run(&m, &out, FLAGS).status.success());
    assert!(airgem(&["summarize", s(&out)]).status.success());
    let before = dataset_files(&out);
    // Each stray alone: run, verify and summarize fail with exit 1 naming it.
    for stray in [
        "shots/level=0/notes.txt",
        "shots/level=0/part-0.parquet",
        "shots/level=1/part-00002.parquet",
        "shots/level=00/part-00000.parquet",
        "shots/level=3/part-00000.parquet",
        "shots/extra.parquet",
        "digests/level=2/part-00000.parquet",
        "digests/level=0/part-00009.parquet.sha256",
    ] {
        let p = out.join(stray);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(&p, b"not of this experiment").unwrap();
        // A stray inside a folder the plan does not name is reported as
        // that folder.
        let named_path =
            if stray.starts_with("shots/level=00/") || stray.starts_with("shots/level=3/") {
                p.parent().unwrap().to_path_buf()
            } else {
                p.clone()
            };
        let one = BTreeSet::from([named_path.clone()]);
        let named = assert_verify_names(&out, &one);
        assert!(
            named
                .values()
                .all(|r| r.contains("not a file of this experiment")),
            "{named:?}"
        );
        let o = run(&m, &out, FLAGS);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "run with stray {stray}: {err}");
        assert!(
            err.contains(&named_path.display().to_string()),
            "{stray}: {err}"
        );
        if named_path != p {
            fs::remove_dir_all(&named_path).unwrap();
        } else {
            fs::remove_file(&p).unwrap();
        }
        assert_eq!(
            dataset_files(&out),
            before,
            "{stray}: the refused commands changed OUT"
        );
    }
    assert_verified(&out);
}

#[test]
fn a_stray_file_makes_summarize_fail_naming_it() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &three_levels());
    let out = tmp.path().join("out");
    run_ok(&m, &out, FLAGS);
    fs::write(out.join("shots/.hidden"), b"x").unwrap();
    assert!(airgem(&["summarize", s(&out)]).status.success());
    // Readers of shots/ (pyarrow, DuckDB) would pick this file up, so a
    // summary of the folder must not pretend it is clean.
    let stray = out.join("shots/level=0/notes.parquet");
    fs::write(&stray, b"not of this experiment").unwrap();
    assert_refuses("summarize", &out, &BTreeSet::from([stray]));
}

// ---------------------------------------------------------------- d. manifest.json

#[test]
fn an_edited_derived_number_is_refused_naming_derived_digest() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &three_levels());
    let out = tmp.path().join("out");
    run_ok(&m, &out, FLAGS);
    let path = out.join("manifest.json");
    let mut rec: Value = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
    let y = rec["derived"]["y_star"].as_f64().unwrap();
    rec["derived"]["y_star"] = json!(y + 1e-9);
    fs::write(&path, serde_json::to_string_pretty(&rec).unwrap()).unwrap();
    for cmd in ["verify", "summarize", "report"] {
        let o = airgem(&[cmd, s(&out)]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
        assert!(
            err.contains("derived_digest") && err.contains("manifest.json"),
            "{cmd}: {err}"
        );
    }
    let parts_before = files_under(&out, "shots");
    let o = run(&m, &out, FLAGS);
    let err = text(&o.stderr);
    assert!(!o.status.success(), "run resumed a tampered folder");
    assert!(
        err.contains("derived_digest") && err.contains("refusing to resume"),
        "{err}"
    );
    assert_eq!(files_under(&out, "shots"), parts_before);
}

#[test]
fn a_consistent_record_with_other_derived_quantities_is_refused_naming_the_field() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &three_levels());
    let out = tmp.path().join("out");
    run_ok(&m, &out, FLAGS);
    // A record whose derived section (and its digest) differ from what this
    // binary computes, as a binary with another libm would have written.
    let path = out.join("manifest.json");
    let mut rec = Record::parse(&fs::read_to_string(&path).unwrap()).unwrap();
    let computed = rec.derived.q_star.0[2].1;
    rec.derived.q_star.0[2].1 = f64::from_bits(computed.to_bits() + 1);
    rec.derived_digest = rec.derived.digest();
    let stored = rec.derived.q_star.0[2].1;
    fs::write(&path, rec.to_text()).unwrap();
    assert!(
        Record::parse(&rec.to_text()).is_ok(),
        "the edited record is self-consistent"
    );

    let before = dataset_files(&out);
    let o = run(&m, &out, FLAGS);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "derived.q_star.kappa_a: stored {}, computed {}",
            json!(stored),
            json!(computed)
        )),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert_eq!(dataset_files(&out), before, "the refused run changed OUT");
    // The parts were computed with the other derived quantities: readers
    // refuse them as foreign (airgem.derived_digest).
    let ds = Dataset::open(&out).unwrap();
    let all: BTreeSet<PathBuf> = (0..ds.plan().total_chunks())
        .map(|g| {
            let c = ds.plan().chunk_at(g);
            ds.layout().part(&c)
        })
        .collect();
    let named = assert_verify_names(&out, &all);
    // (airgem.derived_digest, or airgem.rows_digest: the digest of the
    // derived quantities the rows were computed with.)
    assert!(
        named
            .values()
            .all(|r| r.starts_with("not this part of this experiment") && r.contains("digest")),
        "{named:?}"
    );
    assert_refuses("summarize", &out, &all);
    assert_refuses("report", &out, &all);
}

#[test]
fn a_tangent_basis_that_is_not_the_normal_s_is_refused_and_the_rows_digest_covers_it() {
    let tmp = TempDir::new().unwrap();
    let m = write_manifest(tmp.path(), "m.json", &three_levels());
    let out = tmp.path().join("out");
    run_ok(&m, &out, FLAGS);
    let path = out.join("manifest.json");
    let text_ = fs::read_to_string(&path).unwrap();
    let mut rec = Record::parse(&text_).unwrap();
    let rows_digest = rec.derived.rows_digest();
    assert_eq!(rec.derived.tangent_basis.len(), 2);
    // One ulp off in one entry, with every digest recomputed: only the
    // cross-check against the basis built from the normal can tell.
    let b = rec.derived.tangent_basis[1]
        .0
        .iter()
        .find(|(n, _)| n == "kappa_a")
        .unwrap()
        .1;
    for e in rec.derived.tangent_basis[1]
        .0
        .iter_mut()
        .filter(|(n, _)| n == "kappa_a")
    {
        e.1 = f64::from_bits(b.to_bits() + 1);
    }
    rec.derived_digest = rec.derived.digest();
    assert_ne!(rec.derived.rows_digest(), rows_digest);
    fs::write(&path, rec.to_text()).unwrap();
    for cmd in ["verify", "summarize", "report"] {
        let o = airgem(&[cmd, s(&out)]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
        assert!(err.contains("derived.tangent_basis"), "{cmd}: {err}");
    }
    let parts_before = files_under(&out, "shots");
    let o = run(&m, &out, FLAGS);
    let err = text(&o.stderr);
    assert!(!o.status.success(), "run resumed a tampered folder");
    assert!(
        err.contains("derived.tangent_basis") && err.contains("refusing to resume"),
        "{err}"
    );
    assert_eq!(files_under(&out, "shots"), parts_before);
}

// ---------------------------------------------------------------- e. fuzz-found manifests

/// `airgem run` on `text` into a fresh OUT: exit 2 within `limit`, a
/// one-line error naming `manifest field 'FIELD'`, and no OUT at all.
fn assert_refused_before_out(text_: &str, field: &str, limit: Duration) {
    let tmp = TempDir::new().unwrap();
    let m = tmp.path().join("m.json");
    fs::write(&m, text_).unwrap();
    let out = tmp.path().join("out");
    let t0 = Instant::now();
    let mut child = Command::new(bin())
        .args(["run", s(&m), "--out", s(&out), "--quiet"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{text_}: still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = child.wait_with_output().unwrap();
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{text_}: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains(&format!("manifest field '{field}'")),
        "{text_}: {err}"
    );
    assert!(!out.exists(), "{text_}: the output folder was created");
    // The library agrees on the field, at parse or at preparation time.
    match Manifest::parse(text_) {
        Err(e) => assert_eq!(e.path, field, "{e}"),
        Ok(man) => assert_eq!(Experiment::prepare(man).unwrap_err().path, field),
    }
}

const LIMIT: Duration = Duration::from_secs(20);

#[test]
fn fuzz_sigma_whose_square_overflows_is_refused_naming_noise_sigma() {
    // sigma^2 overflows: the covariance at multiplier 1 would be stored as
    // null. The level (1) is not at fault, the sigma is.
    assert_refused_before_out(
        r#"{"name":"t","noise":{"sigma":{"kO":1e160}},"levels":[1],"shots":10,"seed":1}"#,
        "noise.sigma",
        LIMIT,
    );
}

#[test]
fn fuzz_chunk_of_10_to_12_is_refused_naming_chunk() {
    // An 8 TB part buffer (the issue writes 10^12 as 1e12; the manifest
    // takes whole numbers only, so it is spelt out).
    assert_refused_before_out(
        r#"{"name":"t","noise":{"sigma":{"kO":1}},"levels":[1],"shots":1000000000000,"chunk":1000000000000,"seed":1}"#,
        "chunk",
        LIMIT,
    );
}

#[test]
fn fuzz_10_to_9_parts_are_refused_promptly_naming_chunk() {
    // 10^9 part files: refused at once (it used to plan them in memory).
    let t0 = Instant::now();
    assert_refused_before_out(
        r#"{"name":"t","noise":{"sigma":{"kO":1}},"levels":[1],"shots":1000000000,"chunk":1,"seed":1}"#,
        "chunk",
        LIMIT,
    );
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "not prompt: {:?}",
        t0.elapsed()
    );
}

#[test]
fn fuzz_levels_whose_noise_variance_over_or_underflows_are_refused_naming_levels() {
    // (sigma * level)^2 overflows, or underflows to a subnormal or zero.
    for level in ["1e308", "1e-310", "5e-324"] {
        assert_refused_before_out(
            &format!(
                r#"{{"name":"t","noise":{{"sigma":{{"kO":1}}}},"levels":[{level}],"shots":10,"seed":1}}"#
            ),
            "levels",
            LIMIT,
        );
    }
}

// ---------------------------------------------------------------- f. part size

#[test]
fn part_files_do_not_grow_with_the_level_count() {
    let tmp = TempDir::new().unwrap();
    let man = |levels: usize| {
        json!({
            "name": format!("levels-{levels}"),
            "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 1e-3, "y_p0": 1e-3}},
            "levels": {"logspace": [-3, 0, levels]},
            "shots": 1,
            "seed": 3
        })
    };
    let mut largest = Vec::new();
    for levels in [3usize, 300] {
        let dir = tmp.path().join(format!("m{levels}"));
        fs::create_dir(&dir).unwrap();
        let m = write_manifest(&dir, "m.json", &man(levels));
        let out = dir.join("out");
        timed(&format!("{levels} levels x 1 shot"), || {
            run_ok(&m, &out, FLAGS)
        });
        let parts = files_under(&out, "shots");
        assert_eq!(parts.len(), levels);
        let max = parts.values().map(Vec::len).max().unwrap();
        largest.push(max);
        // The canonical manifest is stored once, in manifest.json.
        let canonical = Manifest::parse(&man(levels).to_string())
            .unwrap()
            .canonical_text();
        let record = fs::read_to_string(out.join("manifest.json")).unwrap();
        let rec: Value = serde_json::from_str(&record).unwrap();
        assert_eq!(rec["manifest"].to_string(), canonical);
        let needle = canonical.as_bytes();
        let levels_text = serde_json::to_string(&rec["manifest"]["levels"]).unwrap();
        for (rel, b) in parts.iter().chain(&files_under(&out, "digests")) {
            assert!(
                !b.windows(needle.len()).any(|w| w == needle),
                "{rel} embeds the manifest"
            );
            assert!(
                !b.windows(levels_text.len())
                    .any(|w| w == levels_text.as_bytes()),
                "{rel} embeds the level list"
            );
        }
        if levels == 300 {
            assert!(out.join("shots/level=000/part-00000.parquet").is_file());
            assert!(out.join("shots/level=299/part-00000.parquet").is_file());
            assert!(
                max < 8 * 1024,
                "largest part of {levels} levels is {max} bytes"
            );
        }
    }
    eprintln!("largest part: {largest:?} bytes for 3 and 300 levels");
    // 100 times the levels: each part grows by at most a few bytes (the
    // wider level index), not with the manifest.
    assert!(largest[1] <= largest[0] + 64, "{largest:?}");
}
