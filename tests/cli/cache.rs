//! The map cache: reused when the inputs match (and equal to a fresh build), a file of other
//! inputs never read, and a stale file, every truncation and flipped bits detected, reported and
//! rebuilt, never trusted; writes leave no temporary files; `--no-cache` neither reads nor
//! writes it.

use std::path::Path;

use assert_cmd::Command;
use ccmt_engine::map::cache::{self, CacheMiss};
use ccmt_engine::map::{BuildControl, build_map};
use serde_json::Value;

const DRIFT: &str = "scenarios/drift-analytic.toml";

fn map_json(dir: &Path, scenario: &str, extra: &[&str]) -> (Value, String) {
    let out = Command::cargo_bin("ccmt")
        .unwrap()
        .args(["map", "--format", "json", "--cache-dir"])
        .arg(dir)
        .args(extra)
        .arg(scenario)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        serde_json::from_slice(&out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn a_built_map_is_reused_and_equals_a_fresh_build() {
    let dir = tempfile::tempdir().unwrap();
    let (first, _) = map_json(dir.path(), DRIFT, &[]);
    assert_eq!(first["cached"], false);
    let cached = files(dir.path());
    assert_eq!(cached.len(), 1, "one file, no temporary left: {cached:?}");
    assert!(cached[0].extension().is_some_and(|e| e == "map"));
    let (second, _) = map_json(dir.path(), DRIFT, &[]);
    assert_eq!(second["cached"], true);
    for key in ["cells_mapped", "transitions", "samples", "regions"] {
        assert_eq!(first[key], second[key], "{key}");
    }
    // Through the library: the loaded map is the built one, row by row.
    let model = ccmt_engine::model::load(Path::new(DRIFT)).unwrap();
    let fresh = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    cache::save(dir.path(), &model.map_identity(), &fresh).unwrap();
    let loaded = cache::load(dir.path(), &model.map_identity()).unwrap();
    assert_eq!(loaded.region_count(), fresh.region_count());
    for (i, config) in fresh.simulated_cells() {
        assert_eq!(loaded.region(i), fresh.region(i));
        assert!(
            loaded
                .row(i, config)
                .entries()
                .eq(fresh.row(i, config).entries())
        );
    }
    assert_eq!(loaded.stats, fresh.stats);
}

#[test]
fn other_inputs_never_read_a_cached_map() {
    let dir = tempfile::tempdir().unwrap();
    let a = ccmt_engine::model::load(Path::new(DRIFT)).unwrap();
    let text = std::fs::read_to_string(DRIFT)
        .unwrap()
        .replace("velocity = { x = 0.5 }", "velocity = { x = 0.25 }");
    let b_path = dir.path().join("b.toml");
    std::fs::write(&b_path, text).unwrap();
    let b = ccmt_engine::model::load(&b_path).unwrap();
    assert_ne!(cache::key(&a.map_identity()), cache::key(&b.map_identity()));
    let map_a = build_map(&a.map_request(), &BuildControl::default(), None).unwrap();
    let written = cache::save(dir.path(), &a.map_identity(), &map_a).unwrap();
    // Put A's file where B's would be: the key inside it tells them apart.
    std::fs::copy(
        &written,
        cache::path(dir.path(), &cache::key(&b.map_identity())),
    )
    .unwrap();
    assert!(matches!(
        cache::load(dir.path(), &b.map_identity()),
        Err(CacheMiss::Stale(_))
    ));
    // A failure rate is not part of the key: the map serves both.
    let c_text = std::fs::read_to_string(DRIFT)
        .unwrap()
        .replace("[\"rest\", 1e-3, 1e-4]", "[\"rest\", 2e-3, 1e-4]");
    let c_path = dir.path().join("c.toml");
    std::fs::write(&c_path, c_text).unwrap();
    let c = ccmt_engine::model::load(&c_path).unwrap();
    assert_eq!(cache::key(&a.map_identity()), cache::key(&c.map_identity()));
    assert!(cache::load(dir.path(), &c.map_identity()).is_ok());
}

#[test]
fn truncated_and_corrupted_files_are_detected_and_rebuilt() {
    // The key holds the identity of the executable, so the library's file (this test's) and the
    // command line's are checked apart.
    let dir = tempfile::tempdir().unwrap();
    let model = ccmt_engine::model::load(Path::new(DRIFT)).unwrap();
    let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    let file = cache::save(dir.path(), &model.map_identity(), &map).unwrap();
    let good = std::fs::read(&file).unwrap();
    // Every truncation is caught.
    for cut in [0, 7, 12, 40, good.len() / 2, good.len() - 1] {
        std::fs::write(&file, &good[..cut]).unwrap();
        assert!(
            matches!(
                cache::load(dir.path(), &model.map_identity()),
                Err(CacheMiss::Corrupt(..))
            ),
            "cut at {cut}"
        );
    }
    // A flipped bit anywhere in the payload or its checksum is caught.
    for at in [good.len() / 2, good.len() - 40, good.len() - 1] {
        let mut bad = good.clone();
        bad[at] ^= 0x10;
        std::fs::write(&file, &bad).unwrap();
        assert!(
            matches!(
                cache::load(dir.path(), &model.map_identity()),
                Err(CacheMiss::Corrupt(..) | CacheMiss::Stale(_))
            ),
            "byte {at}"
        );
    }
    // The command line reports a bad file of its own, rebuilds, and leaves a sound one.
    let cli = tempfile::tempdir().unwrap();
    map_json(cli.path(), DRIFT, &[]);
    let file = files(cli.path()).remove(0);
    let good = std::fs::read(&file).unwrap();
    std::fs::write(&file, &good[..good.len() - 5]).unwrap();
    let (v, stderr) = map_json(cli.path(), DRIFT, &[]);
    assert_eq!(v["cached"], false);
    assert!(stderr.contains("truncated or corrupted"), "{stderr}");
    assert_ne!(
        std::fs::read(&file).unwrap().len(),
        good.len() - 5,
        "the bad file was replaced"
    );
    let (v, _) = map_json(cli.path(), DRIFT, &[]);
    assert_eq!(v["cached"], true);
    assert_eq!(files(cli.path()).len(), 1);
}

#[test]
fn no_cache_neither_reads_nor_writes() {
    let dir = tempfile::tempdir().unwrap();
    let (v, _) = map_json(dir.path(), DRIFT, &["--no-cache"]);
    assert_eq!(v["cached"], false);
    assert!(files(dir.path()).is_empty());
    map_json(dir.path(), DRIFT, &[]);
    let (v, _) = map_json(dir.path(), DRIFT, &["--no-cache"]);
    assert_eq!(v["cached"], false, "the cached map is not read either");
}
