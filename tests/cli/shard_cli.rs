//! `ccmt map --shard I/N -o DIR` and `ccmt merge DIR` from the command line, on a coarse paper
//! baseline (reachable extent) and on the drift in full extent (40 shards for 24 cells): the
//! merged cache entry has the single build's name and equals it in every byte but the wall-clock
//! figures and the checksum over them, the chain exported from it equals a single build's byte
//! for byte, and a directory of shards that is incomplete, mixed or corrupted is refused with
//! exit status 2 and a message that names the problem, caching nothing.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

/// A reachable-extent scenario (the paper's car at a coarse partition, for speed) and a
/// full-extent one.
const DRIFT: &str = "scenarios/drift-analytic.toml";

fn ccmt(cache: &Path) -> Command {
    let mut c = Command::cargo_bin("ccmt").unwrap();
    c.arg("--quiet").arg("--cache-dir").arg(cache);
    c
}

/// A coarse copy of the paper baseline (reachable extent, several configurations).
fn coarse_car(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string("scenarios/paper-baseline.toml")
        .unwrap()
        .replace("cells = 150", "cells = 30");
    assert!(
        text.contains("cells = 30"),
        "the baseline's 150 distance cells"
    );
    let path = dir.join("coarse-car.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn full_drift(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(DRIFT)
        .unwrap()
        .replace("[initial]", "[map]\nextent = \"full\"\n\n[initial]");
    let path = dir.join("full-drift.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn only_file(dir: &Path, ext: &str) -> PathBuf {
    let files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    assert_eq!(
        files.len(),
        1,
        "one .{ext} file in {}: {files:?}",
        dir.display()
    );
    files[0].clone()
}

/// Bytes at the end of a cache file that depend on the clock: the thread count, the seconds
/// and the step seconds of the build (8 bytes each), then the SHA-256 over the payload.
const CLOCK_TAIL: usize = 3 * 8 + 32;

fn shard_all(scenario: &Path, shards: u32, dir: &Path, order: &[u32]) {
    for &i in order {
        ccmt(dir)
            .arg("map")
            .arg(scenario)
            .args(["--shard", &format!("{i}/{shards}"), "-o"])
            .arg(dir)
            .assert()
            .success();
    }
}

fn merged_equals_single_build(scenario: &Path, shards: u32, order: &[u32]) {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, merged, single) = (
        tmp.path().join("shards"),
        tmp.path().join("merged"),
        tmp.path().join("single"),
    );
    shard_all(scenario, shards, &dir, order);
    let merge = ccmt(&merged).arg("merge").arg(&dir).assert().success();
    let merge_report = String::from_utf8(merge.get_output().stdout.clone()).unwrap();
    let map = ccmt(&single).arg("map").arg(scenario).assert().success();
    let map_report = String::from_utf8(map.get_output().stdout.clone()).unwrap();
    // The reports agree line by line but for the wall-clock lines.
    let clockless = |s: &str| -> Vec<String> {
        s.lines()
            .filter(|l| {
                !["Seconds", "Samples per second", "Threads"]
                    .iter()
                    .any(|k| l.starts_with(k))
            })
            .map(str::to_string)
            .collect()
    };
    assert_eq!(clockless(&merge_report), clockless(&map_report));
    // The cache entries: the same file name (the same key) and the same bytes up to the clock.
    let (a, b) = (only_file(&merged, "map"), only_file(&single, "map"));
    assert_eq!(a.file_name(), b.file_name(), "the same cache key");
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert_eq!(a.len(), b.len());
    assert!(
        a[..a.len() - CLOCK_TAIL] == b[..b.len() - CLOCK_TAIL],
        "the merged cache entry differs from the single build's before its clock figures"
    );
    // The chain read back from each cache, exported, byte for byte.
    let mut drn = Vec::new();
    for cache in [&merged, &single] {
        let out = tmp.path().join("chain.drn");
        ccmt(cache)
            .arg("export")
            .arg(scenario)
            .args(["--format", "drn", "--output"])
            .arg(&out)
            .assert()
            .success();
        drn.push(std::fs::read(&out).unwrap());
    }
    assert!(!drn[0].is_empty());
    assert!(drn[0] == drn[1], "the exported chains differ");
}

#[test]
fn a_reachable_map_merged_from_shards_is_the_single_build() {
    let tmp = tempfile::tempdir().unwrap();
    let car = coarse_car(tmp.path());
    merged_equals_single_build(&car, 1, &[0]);
    merged_equals_single_build(&car, 3, &[2, 0, 1]);
}

#[test]
fn a_full_map_merged_from_shards_is_the_single_build() {
    let tmp = tempfile::tempdir().unwrap();
    let drift = full_drift(tmp.path());
    // More shards than the 24 cells outside the Top Event: some shards are empty.
    merged_equals_single_build(&drift, 2, &[1, 0]);
    merged_equals_single_build(&drift, 40, &(0..40).rev().collect::<Vec<_>>());
}

fn merge_fails(dir: &Path, cache: &Path) -> String {
    let out = ccmt(cache).arg("merge").arg(dir).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "exit status of a refused merge");
    assert!(
        std::fs::read_dir(cache).map_or(true, |mut d| d.next().is_none()),
        "nothing cached"
    );
    String::from_utf8(out.stderr).unwrap()
}

#[test]
fn a_bad_directory_of_shards_is_refused_with_a_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let dir = tmp.path().join("shards");
    std::fs::create_dir_all(&dir).unwrap();
    let err = merge_fails(&dir, &cache);
    assert!(err.contains("holds no shard files"), "{err}");

    shard_all(Path::new(DRIFT), 3, &dir, &[0, 2]);
    let err = merge_fails(&dir, &cache);
    assert!(err.contains("1 of the 3 shards are missing: 1"), "{err}");

    // A shard of another split.
    ccmt(&cache)
        .arg("map")
        .arg(DRIFT)
        .args(["--shard", "1/2", "-o"])
        .arg(&dir)
        .assert()
        .success();
    let err = merge_fails(&dir, &cache);
    assert!(err.contains("different splits"), "{err}");
    std::fs::remove_file(dir.join("shard-1-of-2.ccmtshard")).unwrap();

    // A shard of another scenario.
    let other = full_drift(tmp.path());
    ccmt(&cache)
        .arg("map")
        .arg(&other)
        .args(["--shard", "1/3", "-o"])
        .arg(&dir)
        .assert()
        .success();
    let err = merge_fails(&dir, &cache);
    assert!(err.contains("belong to different maps"), "{err}");

    // The right shard, then corrupted.
    shard_all(Path::new(DRIFT), 3, &dir, &[1]);
    let file = dir.join("shard-1-of-3.ccmtshard");
    let mut bytes = std::fs::read(&file).unwrap();
    let at = bytes.len() / 2;
    bytes[at] ^= 1;
    std::fs::write(&file, &bytes).unwrap();
    let err = merge_fails(&dir, &cache);
    assert!(
        err.contains("shard-1-of-3.ccmtshard is truncated or corrupted"),
        "{err}"
    );

    // A copy of a shard under another name.
    shard_all(Path::new(DRIFT), 3, &dir, &[1]);
    std::fs::copy(
        dir.join("shard-0-of-3.ccmtshard"),
        dir.join("again.ccmtshard"),
    )
    .unwrap();
    let err = merge_fails(&dir, &cache);
    assert!(err.contains("are both shard 0/3"), "{err}");
    std::fs::remove_file(dir.join("again.ccmtshard")).unwrap();

    // The scenario edited after the shards were built.
    let edited = tmp.path().join("edited.toml");
    std::fs::write(
        &edited,
        std::fs::read_to_string(DRIFT)
            .unwrap()
            .replace("x = 0.5", "x = 0.25"),
    )
    .unwrap();
    let out = ccmt(&cache)
        .arg("merge")
        .arg(&dir)
        .arg("--scenario")
        .arg(&edited)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("of another map than"), "{err}");

    // And complete, it merges.
    ccmt(&cache).arg("merge").arg(&dir).assert().success();
}

#[test]
fn bad_shard_options_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    for (args, says) in [
        (vec!["--shard", "4/4", "-o", "x"], "I from 0 to N-1"),
        (vec!["--shard", "1/0", "-o", "x"], "N at least 1"),
        (vec!["--shard", "1/2"], "--shard needs -o DIR"),
    ] {
        let out = ccmt(tmp.path())
            .arg("map")
            .arg(DRIFT)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
