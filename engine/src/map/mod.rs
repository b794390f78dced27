//! The cell-to-cell map `g` (semantics §2-3): for every mapped cell, how many of its sample points
//! land in each region after one step. Stored row-compressed per source configuration, with
//! u32 region indices and integer arrival counts, so that `g = count / samples` is exact.
//! Component transitions `h` are kept apart (`components.rs`): changing a failure rate never
//! touches the map.

pub mod build;
pub mod cache;
pub mod csr;
pub mod endpoints;
pub mod footprint;
pub mod footprint_cache;
pub mod identity;
pub mod incremental;
pub mod merge;
pub mod quadrature;
pub mod sealed;
pub mod sell;
pub mod shard;
pub mod shard_file;
pub mod store;

use std::collections::HashMap;

pub use build::{
    Arrivals, BuildControl, BuildExtras, MapError, MapProgress, MapRequest, build_map,
    build_map_with,
};
pub use csr::{Csr, Row};
pub use identity::{IdentityChange, MapIdentity};
pub use quadrature::Quadrature;
pub use store::{CacheNote, LoadedMap, MapOrigin, MapSource, load_or_build};

use crate::space::{Cell, CellSpace, ConfigId, RegionId};

/// Which cells the map covers (semantics §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Extent {
    /// The cells reachable from the initial cells.
    #[default]
    Reachable,
    /// Every regular cell outside the Top Event.
    Full,
}

/// Index of a region in a map's region table.
pub type RegionIndex = u32;

/// A row of arrivals as it is built: `(target region, count)` pairs.
pub type BuildRow = Vec<(RegionIndex, u32)>;

/// Figures of a map build, for reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MapStats {
    /// Cells simulated (rows of `g`).
    pub cells_mapped: u64,
    /// Non-zero entries of `g`.
    pub transitions: u64,
    /// Sample points simulated in this build (cells reused from an earlier map not counted).
    pub samples: u64,
    /// Sample points that came back NaN or infinite.
    pub numerical_failures: u64,
    /// Sample points that left the bounds.
    pub sink_arrivals: u64,
    /// Breadth-first levels of the reachable set.
    pub levels: u32,
    /// Wall-clock seconds of the build.
    pub seconds: f64,
    /// Seconds all threads together spent inside the system's step (the rest of
    /// `seconds × threads` is bookkeeping: sampling, binning, merging, or waiting).
    pub step_seconds: f64,
    /// Threads of the pool that built it.
    pub threads: usize,
}

impl MapStats {
    pub fn samples_per_second(&self) -> f64 {
        if self.seconds > 0.0 {
            self.samples as f64 / self.seconds
        } else {
            0.0
        }
    }
}

/// The cell-to-cell map.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    pub(crate) space: CellSpace,
    pub(crate) samples_per_cell: u32,
    pub(crate) regions: Vec<RegionId>,
    pub(crate) lookup: HashMap<RegionId, RegionIndex>,
    /// Per source configuration, one row per region of the table (empty when the region was
    /// not simulated under that configuration).
    pub(crate) rows: Vec<Csr>,
    pub stats: MapStats,
    /// The footprints of the simulated cells, when the build recorded them.
    pub(crate) trace: footprint::TraceSlot,
}

impl Map {
    pub fn space(&self) -> &CellSpace {
        &self.space
    }

    pub fn samples_per_cell(&self) -> u32 {
        self.samples_per_cell
    }

    /// Regions in the table: every region that is a source or a target of some row.
    pub fn region_count(&self) -> usize {
        self.regions.len()
    }

    pub fn region(&self, index: RegionIndex) -> RegionId {
        self.regions[index as usize]
    }

    pub fn index_of(&self, region: RegionId) -> Option<RegionIndex> {
        self.lookup.get(&region).copied()
    }

    pub fn configs(&self) -> usize {
        self.rows.len()
    }

    /// Chain states: every region of the table under every configuration.
    pub fn state_count(&self) -> usize {
        self.regions.len() * self.rows.len()
    }

    /// The chain state of a region under a configuration: `config · regions + region_index`.
    pub fn state(&self, region: RegionIndex, config: ConfigId) -> usize {
        config.0 as usize * self.regions.len() + region as usize
    }

    pub fn split(&self, state: usize) -> (RegionIndex, ConfigId) {
        let n = self.regions.len();
        ((state % n) as RegionIndex, ConfigId((state / n) as u32))
    }

    /// The cell of a chain state.
    pub fn state_cell(&self, state: usize) -> Cell {
        let (i, config) = self.split(state);
        Cell {
            region: self.regions[i as usize],
            config,
        }
    }

    /// The chain state of a cell, if its region is in the table.
    pub fn state_of(&self, cell: Cell) -> Option<usize> {
        self.index_of(cell.region)
            .map(|i| self.state(i, cell.config))
    }

    /// A map from its parts: the region table and, per configuration, the rows of arrivals
    /// by region index (`None` for a region not simulated under it).
    pub fn from_parts(
        space: CellSpace,
        samples_per_cell: u32,
        regions: Vec<RegionId>,
        rows: Vec<Vec<Option<BuildRow>>>,
        stats: MapStats,
    ) -> Result<Self, MapError> {
        let n = regions.len();
        let empty: BuildRow = Vec::new();
        let rows = rows
            .iter()
            .map(|config_rows| {
                let each = (0..n).map(|i| match config_rows.get(i) {
                    Some(Some(row)) => row.as_slice(),
                    _ => empty.as_slice(),
                });
                Csr::from_rows(each, samples_per_cell).map_err(|_| MapError::TooManyTransitions)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let lookup = regions
            .iter()
            .enumerate()
            .map(|(i, &r)| (r, i as RegionIndex))
            .collect();
        Ok(Self {
            space,
            samples_per_cell,
            regions,
            lookup,
            rows,
            stats,
            trace: Default::default(),
        })
    }

    /// The footprints of the simulated cells, when the build recorded them.
    pub fn trace(&self) -> Option<&std::sync::Arc<footprint::MapTrace>> {
        self.trace.0.as_ref()
    }

    /// The map with `trace` attached.
    pub fn with_trace(mut self, trace: Option<std::sync::Arc<footprint::MapTrace>>) -> Self {
        self.trace = footprint::TraceSlot(trace);
        self
    }

    /// Whether two maps have the same cells, region table, rows and build counts (everything
    /// but the timings and the thread count): the maps a full and an incremental build must
    /// share bit for bit.
    pub fn same_as(&self, other: &Map) -> bool {
        let (a, b) = (&self.stats, &other.stats);
        self.space == other.space
            && self.samples_per_cell == other.samples_per_cell
            && self.regions == other.regions
            && self.rows == other.rows
            && a.cells_mapped == b.cells_mapped
            && a.transitions == b.transitions
            && a.numerical_failures == b.numerical_failures
            && a.sink_arrivals == b.sink_arrivals
            && a.levels == b.levels
    }

    pub fn is_simulated(&self, region: RegionIndex, config: ConfigId) -> bool {
        self.rows[config.0 as usize].has_row(region as usize)
    }

    pub fn row(&self, region: RegionIndex, config: ConfigId) -> Row<'_> {
        self.rows[config.0 as usize].row(region as usize)
    }

    /// The rows of one source configuration.
    pub fn config_rows(&self, config: ConfigId) -> &Csr {
        &self.rows[config.0 as usize]
    }

    /// `g(to | from)`: the fraction of `from`'s sample points that land in `to`.
    pub fn g(&self, from: Cell, to: RegionId) -> f64 {
        let (Some(i), Some(j)) = (self.index_of(from.region), self.index_of(to)) else {
            return 0.0;
        };
        let row = self.row(i, from.config);
        row.targets.iter().position(|&t| t == j).map_or(0.0, |k| {
            f64::from(row.count(k)) / f64::from(self.samples_per_cell)
        })
    }

    /// Arrivals of `from`'s sample points in `to` (the numerator of `g`).
    pub fn arrivals(&self, from: Cell, to: RegionId) -> u32 {
        let (Some(i), Some(j)) = (self.index_of(from.region), self.index_of(to)) else {
            return 0;
        };
        let row = self.row(i, from.config);
        row.targets
            .iter()
            .position(|&t| t == j)
            .map_or(0, |k| row.count(k))
    }

    /// Every simulated cell, configuration by configuration.
    pub fn simulated_cells(&self) -> impl Iterator<Item = (RegionIndex, ConfigId)> + '_ {
        self.rows.iter().enumerate().flat_map(|(n, rows)| {
            (0..rows.rows())
                .filter(|&i| rows.has_row(i))
                .map(move |i| (i as RegionIndex, ConfigId(n as u32)))
        })
    }

    /// Bytes held by the rows of `g` (row pointers, targets and counts).
    pub fn rows_bytes(&self) -> usize {
        self.rows.iter().map(Csr::memory_bytes).sum()
    }

    /// Bytes held by the rows and the region table (with its lookup).
    pub fn memory_bytes(&self) -> usize {
        self.rows_bytes()
            + self.regions.len() * (size_of::<RegionId>() * 3 + size_of::<RegionIndex>())
    }
}
