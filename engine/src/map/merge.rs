//! Joining the shards of a split build into the map a single build gives, bit for bit: the
//! shards are checked to belong to one map (the same key: the same executable and the same
//! identity), to be one split (`I/N` for one `N`, each `I` once) and to hold exactly the cells
//! their share assigns them; then the single build's walk runs over their rows instead of the
//! simulator, so the region table is numbered in the same order.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::build::BuildExtras;
use super::build::traverse;
use super::shard::{Shard, owned_cells};
use super::shard_file::{self, EXTENSION, ShardFile, ShardFileError};
use super::{BuildControl, Map, MapError, MapIdentity, MapRequest, cache};
use crate::space::{Cell, RegionId};

/// Why shards were not merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error("cannot read the directory {0}: {1}")]
    Unreadable(PathBuf, String),
    #[error(
        "{0} holds no shard files (*.{EXTENSION}); build them with `ccmt map SCENARIO --shard I/N -o DIR`"
    )]
    NoShards(PathBuf),
    #[error(transparent)]
    File(#[from] ShardFileError),
    #[error(
        "the shards belong to different maps (other scenarios, or other settings): {first} was built from {first_scenario}, {other} from {other_scenario}; keep one map's shards per directory"
    )]
    Foreign {
        first: PathBuf,
        first_scenario: PathBuf,
        other: PathBuf,
        other_scenario: PathBuf,
    },
    #[error(
        "the shards were built by another ccmt executable ({theirs}) than this one ({ours}); its simulators may step differently, so merge with the executable that built them, or rebuild the shards"
    )]
    OtherExecutable { theirs: String, ours: String },
    #[error(
        "the shards are of another map than {scenario} gives now (the scenario, or a file it reads, changed since they were built); rebuild the shards"
    )]
    OtherMap { scenario: PathBuf },
    #[error(
        "the shards are of different splits: {first} is shard {first_shard}, {other} is shard {other_shard}; remove the shards of the earlier split"
    )]
    MixedSplits {
        first: PathBuf,
        first_shard: Shard,
        other: PathBuf,
        other_shard: Shard,
    },
    #[error("{first} and {other} are both shard {shard}; remove one")]
    Duplicate {
        first: PathBuf,
        other: PathBuf,
        shard: Shard,
    },
    #[error(
        "{count} of the {of} shards are missing: {list}; build them with `ccmt map SCENARIO --shard I/{of} -o DIR`"
    )]
    Missing { count: usize, of: u32, list: String },
    #[error(
        "{file} does not hold the cells of shard {shard} ({why}); it was not written by this ccmt's split, rebuild it"
    )]
    WrongCells {
        file: PathBuf,
        shard: Shard,
        why: String,
    },
    #[error(transparent)]
    Map(#[from] MapError),
}

/// Every shard file in `dir`, read and checked one by one (sorted by name).
pub fn read_dir(dir: &Path) -> Result<Vec<(PathBuf, ShardFile)>, MergeError> {
    let unreadable = |e: std::io::Error| MergeError::Unreadable(dir.into(), e.to_string());
    let mut paths = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(unreadable)? {
        let path = entry.map_err(unreadable)?.path();
        if path.extension().is_some_and(|e| e == EXTENSION) && path.is_file() {
            paths.push(path);
        }
    }
    if paths.is_empty() {
        return Err(MergeError::NoShards(dir.into()));
    }
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let file = shard_file::read(&p)?;
            Ok((p, file))
        })
        .collect()
}

/// Checks that the shards are one map's complete split; returns them ordered by index.
pub fn check_split(
    files: Vec<(PathBuf, ShardFile)>,
) -> Result<Vec<(PathBuf, ShardFile)>, MergeError> {
    let Some((first, head)) = files.first() else {
        return Err(MergeError::NoShards(PathBuf::from(".")));
    };
    for (path, file) in &files[1..] {
        if file.map_key() != head.map_key() {
            return Err(MergeError::Foreign {
                first: first.clone(),
                first_scenario: head.scenario.clone(),
                other: path.clone(),
                other_scenario: file.scenario.clone(),
            });
        }
        if file.executable() != head.executable() {
            return Err(MergeError::OtherExecutable {
                theirs: file.executable().to_string(),
                ours: head.executable().to_string(),
            });
        }
        if file.rows.shard.count != head.rows.shard.count {
            return Err(MergeError::MixedSplits {
                first: first.clone(),
                first_shard: head.rows.shard,
                other: path.clone(),
                other_shard: file.rows.shard,
            });
        }
    }
    let count = head.rows.shard.count;
    let mut slots: Vec<Option<(PathBuf, ShardFile)>> = (0..count).map(|_| None).collect();
    for (path, file) in files {
        let slot = &mut slots[file.rows.shard.index as usize];
        if let Some((other, _)) = slot {
            return Err(MergeError::Duplicate {
                first: other.clone(),
                other: path,
                shard: file.rows.shard,
            });
        }
        *slot = Some((path, file));
    }
    let missing: Vec<u32> = (0..count)
        .filter(|&i| slots[i as usize].is_none())
        .collect();
    if !missing.is_empty() {
        let mut list: Vec<String> = missing.iter().take(12).map(u32::to_string).collect();
        if missing.len() > 12 {
            list.push("…".into());
        }
        return Err(MergeError::Missing {
            count: missing.len(),
            of: count,
            list: list.join(", "),
        });
    }
    Ok(slots.into_iter().flatten().collect())
}

/// Joins a complete split (`check_split`) of the map of `request` into that map. `scenario`
/// names the scenario in errors.
pub fn merge(
    request: &MapRequest<'_>,
    identity: &MapIdentity,
    scenario: &Path,
    shards: &[(PathBuf, ShardFile)],
    control: &BuildControl<'_>,
) -> Result<Map, MergeError> {
    let started = Instant::now();
    let ours = cache::key(identity);
    let (ours_exe, ours_map) = ours.split_once('\n').unwrap_or((&ours, ""));
    if let Some((_, head)) = shards.first() {
        if head.map_key() != ours_map {
            return Err(MergeError::OtherMap {
                scenario: scenario.into(),
            });
        }
        if head.executable() != ours_exe {
            return Err(MergeError::OtherExecutable {
                theirs: head.executable().to_string(),
                ours: ours_exe.to_string(),
            });
        }
    }
    let mut rows: HashMap<Cell, &[(RegionId, u32)]> = HashMap::new();
    for (path, file) in shards {
        let shard = file.rows.shard;
        let owned = owned_cells(request, shard);
        let wrong = |why: String| MergeError::WrongCells {
            file: path.clone(),
            shard,
            why,
        };
        if owned.len() != file.rows.rows.len() {
            return Err(wrong(format!(
                "{} cells where the share has {}",
                file.rows.rows.len(),
                owned.len()
            )));
        }
        let samples = request.quadrature.samples_per_cell();
        let regions = request.space.total_regions();
        for (k, (want, (cell, arrivals))) in owned.iter().zip(&file.rows.rows).enumerate() {
            if want != cell {
                return Err(wrong(format!("its cell {} is not the share's", k + 1)));
            }
            let total: u64 = arrivals.iter().map(|&(_, n)| u64::from(n)).sum();
            let sorted = arrivals.windows(2).all(|w| w[0].0 < w[1].0);
            if total != u64::from(samples)
                || !sorted
                || arrivals.iter().any(|&(r, n)| r.0 >= regions || n == 0)
            {
                return Err(wrong(format!(
                    "the arrivals of its cell {} are not {samples} points in distinct regions",
                    k + 1
                )));
            }
            rows.insert(*cell, arrivals.as_slice());
        }
    }
    let space = request.space;
    let lookup = |cell: Cell| {
        rows.get(&cell)
            .map(|r| r.to_vec())
            .ok_or_else(|| MapError::MissingRow(space.vector(cell).to_string()))
    };
    let mut map = traverse(
        request,
        control,
        &BuildExtras::default(),
        None,
        Some(&lookup),
    )?;
    // The figures of a single build: every mapped cell's points simulated once. The times are
    // the split's: the slowest shard plus the merge (all shards running at once), and the
    // threads and step time of all shards together.
    let shard_stats = shards.iter().map(|(_, f)| &f.rows.stats);
    map.stats.samples = map.stats.cells_mapped * u64::from(map.samples_per_cell);
    map.stats.step_seconds = shard_stats.clone().map(|s| s.step_seconds).sum();
    map.stats.threads = shard_stats.clone().map(|s| s.threads).sum();
    map.stats.seconds =
        shard_stats.map(|s| s.seconds).fold(0.0, f64::max) + started.elapsed().as_secs_f64();
    Ok(map)
}
