//! A map built in shards and merged against the map a single build gives (proptest on random
//! table chains of either extent): every N from 1 to more shards than cells, the shards through
//! their file format and merged in random order, give the single build's region table, rows and
//! counts; every cell is owned by exactly one shard. Each way a set of shards can be wrong is
//! refused with its own error: a missing shard, a duplicate, two splits, another scenario's shard,
//! a scenario changed since, another executable, a shard holding another share or arrivals that
//! are not its points; every flipped byte and every truncation of a shard file is caught.

use std::path::{Path, PathBuf};

use ccmt_engine::map::merge::{MergeError, check_split, merge};
use ccmt_engine::map::shard::{Shard, build_shard, owned_cells, split_cells};
use ccmt_engine::map::shard_file::{self, ShardFile, ShardFileError};
use ccmt_engine::map::{BuildControl, Extent, Map, MapIdentity, MapRequest};
use ccmt_engine::space::ConfigId;
use ccmt_testkit::random::{RandomChain, build, random_chain};
use proptest::prelude::*;

/// Everything of a map but the wall-clock figures: the region table, every row, the counts.
fn assert_same_map(merged: &Map, single: &Map) {
    assert_eq!(merged.region_count(), single.region_count(), "regions");
    for i in 0..single.region_count() as u32 {
        assert_eq!(merged.region(i), single.region(i), "region {i}");
    }
    assert_eq!(merged.configs(), single.configs());
    for n in 0..single.configs() as u32 {
        assert_eq!(
            merged.config_rows(ConfigId(n)),
            single.config_rows(ConfigId(n)),
            "rows of configuration {n}"
        );
    }
    let (a, b) = (&merged.stats, &single.stats);
    assert_eq!(
        (
            a.cells_mapped,
            a.transitions,
            a.samples,
            a.numerical_failures,
            a.sink_arrivals,
            a.levels
        ),
        (
            b.cells_mapped,
            b.transitions,
            b.samples,
            b.numerical_failures,
            b.sink_arrivals,
            b.levels
        )
    );
}

/// Shard `index` of `count` as written to and read back from its file.
fn shard(
    req: &MapRequest<'_>,
    identity: &MapIdentity,
    index: u32,
    count: u32,
) -> (PathBuf, ShardFile) {
    let rows =
        build_shard(req, &BuildControl::default(), Shard { index, count }).expect("shard builds");
    let path = PathBuf::from(shard_file::file_name(rows.shard));
    let bytes = shard_file::encode(identity, Path::new("table.toml"), &rows);
    let file = shard_file::decode(&path, &bytes).expect("a shard file reads back");
    assert_eq!(
        file.rows, rows,
        "the file round trip keeps the rows and figures"
    );
    (path, file)
}

fn check_split_and_merge(spec: &RandomChain, extent: Extent, count: u32, order_seed: u64) {
    let built = build(spec, extent);
    let req = built.setup.request();
    let identity = MapIdentity::of(&req);
    let single = built.setup.build();
    let mut files: Vec<_> = (0..count)
        .map(|i| shard(&req, &identity, i, count))
        .collect();
    // Every cell of the split list in exactly one shard.
    let all: Vec<_> = split_cells(&req).collect();
    let mut owned: Vec<_> = (0..count)
        .flat_map(|i| owned_cells(&req, Shard { index: i, count }))
        .collect();
    assert_eq!(owned.len(), all.len(), "no cell owned twice or left out");
    owned.sort_by_key(|c| (c.config.0, c.region.0));
    let mut sorted = all.clone();
    sorted.sort_by_key(|c| (c.config.0, c.region.0));
    assert_eq!(owned, sorted);
    // Any order of the files.
    let mut g = ccmt_testkit::random::Gen(order_seed);
    for i in (1..files.len()).rev() {
        files.swap(i, g.below(i as u64 + 1) as usize);
    }
    let ordered = check_split(files).expect("a complete split");
    let merged = merge(
        &req,
        &identity,
        Path::new("table.toml"),
        &ordered,
        &BuildControl::default(),
    )
    .expect("merges");
    assert_same_map(&merged, &single);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn merged_shards_are_the_single_build(
        spec in random_chain(),
        full in any::<bool>(),
        extra in 0u32..4,
        order_seed in any::<u64>(),
    ) {
        let extent = if full { Extent::Full } else { Extent::Reachable };
        let built = build(&spec, extent);
        let cells = split_cells(&built.setup.request()).count() as u32;
        // Every N from one shard to more shards than cells (empty shards included).
        for count in 1..=cells + 1 + extra {
            check_split_and_merge(&spec, extent, count, order_seed ^ u64::from(count));
        }
    }
}

/// A fixed small chain for the error cases.
fn fixed() -> RandomChain {
    RandomChain {
        cells: 5,
        samples: 3,
        mode_values: 2,
        component_states: vec![2, 3],
        te: (4, 4),
        te_configs: vec![vec![true, true], vec![true, true, true]],
        te_modes: vec![true, true],
        above_in_te: false,
        depth: 3,
        seed: 7,
    }
}

fn files_of(spec: &RandomChain, count: u32) -> Vec<(PathBuf, ShardFile)> {
    let built = build(spec, Extent::Reachable);
    let req = built.setup.request();
    let identity = MapIdentity::of(&req);
    (0..count)
        .map(|i| shard(&req, &identity, i, count))
        .collect()
}

/// Merges `files` into the reachable map of `spec`, as `ccmt merge` would.
fn merge_reachable(
    spec: &RandomChain,
    files: Vec<(PathBuf, ShardFile)>,
) -> Result<Map, MergeError> {
    let built = build(spec, Extent::Reachable);
    let req = built.setup.request();
    merge(
        &req,
        &MapIdentity::of(&req),
        Path::new("table.toml"),
        &check_split(files).unwrap(),
        &BuildControl::default(),
    )
}

#[test]
fn a_missing_shard_is_named() {
    let mut files = files_of(&fixed(), 4);
    files.remove(2);
    match check_split(files) {
        Err(MergeError::Missing { count, of, list }) => {
            assert_eq!((count, of, list.as_str()), (1, 4, "2"));
        }
        other => panic!("expected a missing shard, got {other:?}"),
    }
}

#[test]
fn a_shard_given_twice_is_refused() {
    let mut files = files_of(&fixed(), 3);
    let mut copy = files[1].clone();
    copy.0 = PathBuf::from("copy-of-shard-1.ccmtshard");
    files.push(copy);
    match check_split(files) {
        Err(MergeError::Duplicate { shard, other, .. }) => {
            assert_eq!(shard, Shard { index: 1, count: 3 });
            assert_eq!(other, PathBuf::from("copy-of-shard-1.ccmtshard"));
        }
        other => panic!("expected a duplicate, got {other:?}"),
    }
}

#[test]
fn shards_of_two_splits_are_refused() {
    let mut files = files_of(&fixed(), 2);
    files.extend(files_of(&fixed(), 3));
    assert!(matches!(
        check_split(files),
        Err(MergeError::MixedSplits { .. })
    ));
}

#[test]
fn a_shard_of_another_scenario_is_refused() {
    let mut other = fixed();
    other.seed = 8; // other dynamics: another map
    let mut files = files_of(&fixed(), 2);
    files[1] = files_of(&other, 2).remove(1);
    assert!(matches!(
        check_split(files),
        Err(MergeError::Foreign { .. })
    ));
}

#[test]
fn shards_of_another_map_than_the_scenario_gives_now_are_refused() {
    let files = files_of(&fixed(), 2);
    let mut changed = fixed();
    changed.seed = 9;
    let result = merge_reachable(&changed, files);
    assert!(
        matches!(result, Err(MergeError::OtherMap { .. })),
        "{result:?}"
    );
}

#[test]
fn shards_of_another_executable_are_refused() {
    let mut files = files_of(&fixed(), 2);
    for (_, f) in &mut files {
        let rest = f.map_key().to_string();
        f.key = format!("ccmt 0.0.0 exe-size=1 exe-mtime=2\n{rest}");
    }
    let result = merge_reachable(&fixed(), files);
    assert!(
        matches!(result, Err(MergeError::OtherExecutable { .. })),
        "{result:?}"
    );
}

#[test]
fn a_shard_holding_another_share_is_refused() {
    let mut files = files_of(&fixed(), 3);
    // Shard 0's file relabelled as shard 1 and the other way round: the labels are complete,
    // the cells are not where they belong.
    files[0].1.rows.shard.index = 1;
    files[1].1.rows.shard.index = 0;
    let result = merge_reachable(&fixed(), files);
    assert!(
        matches!(result, Err(MergeError::WrongCells { .. })),
        "{result:?}"
    );
}

#[test]
fn arrivals_that_are_not_the_cells_points_are_refused() {
    let mut files = files_of(&fixed(), 2);
    let (_, arrivals) = files[0]
        .1
        .rows
        .rows
        .iter_mut()
        .find(|(_, a)| !a.is_empty())
        .unwrap();
    arrivals[0].1 += 1;
    let result = merge_reachable(&fixed(), files);
    assert!(
        matches!(result, Err(MergeError::WrongCells { .. })),
        "{result:?}"
    );
}

#[test]
fn every_altered_or_truncated_byte_of_a_shard_file_is_caught() {
    let built = build(&fixed(), Extent::Full);
    let req = built.setup.request();
    let rows = build_shard(&req, &BuildControl::default(), Shard { index: 1, count: 2 }).unwrap();
    let bytes = shard_file::encode(&MapIdentity::of(&req), Path::new("t.toml"), &rows);
    let path = Path::new("shard-1-of-2.ccmtshard");
    for at in 0..bytes.len() {
        let mut altered = bytes.clone();
        altered[at] ^= 0x10;
        let result = shard_file::decode(path, &altered);
        assert!(result.is_err(), "a flipped bit at byte {at} went unnoticed");
        let result = shard_file::decode(path, &bytes[..at]);
        assert!(
            result.is_err(),
            "a file cut after {at} bytes went unnoticed"
        );
    }
    match shard_file::decode(path, &bytes[..bytes.len() - 1]) {
        Err(ShardFileError::Corrupt(..)) => {}
        other => panic!("expected a corrupt file, got {other:?}"),
    }
    match shard_file::decode(path, b"PK\x03\x04 not a shard at all") {
        Err(ShardFileError::NotAShard(p)) => assert_eq!(p, path),
        other => panic!("expected not a shard, got {other:?}"),
    }
}

#[test]
fn shard_specs_are_zero_based_and_checked() {
    assert_eq!("0/1".parse::<Shard>(), Ok(Shard { index: 0, count: 1 }));
    assert_eq!("3/4".parse::<Shard>(), Ok(Shard { index: 3, count: 4 }));
    for bad in ["4/4", "1/0", "-1/3", "1", "a/b", "1/2/3", ""] {
        assert!(bad.parse::<Shard>().is_err(), "{bad} accepted");
    }
}
