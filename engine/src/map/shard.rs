//! A map build split into shards, for machines that share a file system (a Slurm array job):
//! shard `I` of `N` simulates every `N`-th cell of the scenario's cell list, starting at the
//! `I`-th, and writes the arrivals it found (`shard_file`); `merge` joins the `N` shards into
//! the map a single build gives.
//!
//! The cell list is that of `extent = "full"`: every regular cell outside the Top Events,
//! configuration by configuration, region by region. A shard of a reachable-extent scenario
//! maps its share of that list too, because which cells are reachable is only known once the
//! cells before them are mapped; the merge then walks the reachable set breadth first over the
//! shards' rows, exactly as a single build walks it over the simulator's, and leaves the other
//! rows out. One array job, no rounds and no barrier between its tasks, at the price of
//! simulating cells the reachable map does not need (docs/scaling.md).
//!
//! Taking every `N`-th cell rather than `N` contiguous blocks spreads expensive and cheap
//! cells (fast and stopped cars, failed and working brakes) evenly over the shards.

use std::fmt;
use std::str::FromStr;

use super::build::simulate_cells;
use super::{BuildControl, MapError, MapRequest, MapStats};
use crate::space::{Cell, ConfigId, RegionId, RegionKind};

/// Shard `index` of `count` (0-based, as Slurm's `$SLURM_ARRAY_TASK_ID` of `--array=0-(N-1)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Why `I/N` is not a shard.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "`{0}` is not a shard: expected I/N with N at least 1 and I from 0 to N-1 (0-based, e.g. 0/4 … 3/4)"
)]
pub struct BadShard(pub String);

impl FromStr for Shard {
    type Err = BadShard;

    fn from_str(s: &str) -> Result<Self, BadShard> {
        let bad = || BadShard(s.to_string());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u32 = i.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// Whether a cell is never simulated: a sink, or inside a Top Event.
fn absorbing(req: &MapRequest<'_>, cell: Cell) -> bool {
    req.space.region_kind(cell.region) != RegionKind::Regular
        || req.top_events.iter().any(|t| t.contains(req.space, cell))
}

/// Every cell a shard may have to simulate, in the order shards take turns on: configuration
/// by configuration, region by region, the absorbing cells left out.
pub fn split_cells<'a>(req: &'a MapRequest<'a>) -> impl Iterator<Item = Cell> + 'a {
    let regions = req.space.regular_regions();
    (0..req.space.configs()).flat_map(move |config| {
        (0..regions)
            .map(move |region| Cell {
                region: RegionId(region),
                config: ConfigId(config),
            })
            .filter(move |&cell| !absorbing(req, cell))
    })
}

/// The cells shard `shard` simulates: every `count`-th of `split_cells`, from the `index`-th.
pub fn owned_cells(req: &MapRequest<'_>, shard: Shard) -> Vec<Cell> {
    split_cells(req)
        .skip(shard.index as usize)
        .step_by(shard.count as usize)
        .collect()
}

/// What a shard found: each owned cell with its arrivals (sorted by region), and the figures of
/// the work.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardRows {
    pub shard: Shard,
    pub rows: Vec<(Cell, Vec<(RegionId, u32)>)>,
    pub stats: MapStats,
}

/// Simulates a shard's cells.
pub fn build_shard(
    req: &MapRequest<'_>,
    control: &BuildControl<'_>,
    shard: Shard,
) -> Result<ShardRows, MapError> {
    let cells = owned_cells(req, shard);
    let (arrivals, stats) = simulate_cells(req, control, &cells)?;
    Ok(ShardRows {
        shard,
        rows: cells.into_iter().zip(arrivals).collect(),
        stats,
    })
}
