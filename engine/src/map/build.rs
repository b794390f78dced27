//! Building the map: breadth-first over the reachable set (or over every cell), sample points
//! advanced by the system in parallel on rayon, arrivals counted per region.
//!
//! The result does not depend on the thread count: arrivals are integers summed per cell, and
//! regions are numbered in the order the (sequential) merge meets them. A build can resume from
//! an earlier map: cells already simulated are expanded from their stored rows, so a change
//! that makes new configurations reachable simulates only the new cells.

use std::collections::HashSet;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::endpoints::{ChunkKey, Endpoints, Landing};
use super::footprint::FootprintSink;
use super::quadrature::{CellScratch, Quadrature};
use super::{BuildRow, Extent, Map, MapStats, RegionIndex};
use crate::components::ConfigTransitions;
use crate::space::{Cell, CellSpace, ConfigId, RegionId, RegionKind};
use crate::system::footprint::Footprint;
use crate::system::{SampleBatch, Stepping, System, step_each};
use crate::topevent::TopEvent;

/// Sample points advanced together: one task of the parallel build, and the granularity at
/// which a cancel is seen.
pub const LANES: u32 = 64;

/// Cells merged at a time; bounds the memory of results waiting to be merged.
const BLOCK: usize = 4096;

/// Everything that determines `g`.
#[derive(Clone, Copy)]
pub struct MapRequest<'a> {
    pub space: &'a CellSpace,
    pub system: &'a dyn System,
    /// Time step in seconds.
    pub dt: f64,
    pub quadrature: &'a Quadrature,
    /// Configuration transitions: only their non-zero pattern matters here.
    pub transitions: &'a ConfigTransitions,
    /// Cells of every Top Event are absorbing and never simulated.
    pub top_events: &'a [TopEvent],
    pub extent: Extent,
    pub initial: &'a [Cell],
}

/// Progress of a build, reported at most every 50 ms and once at the end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapProgress {
    pub cells_done: u64,
    /// Cells known to need simulating so far (grows as the reachable set unfolds).
    pub cells_known: u64,
    pub samples_done: u64,
    pub elapsed: Duration,
    pub level: u32,
}

impl MapProgress {
    pub fn samples_per_second(&self) -> f64 {
        let s = self.elapsed.as_secs_f64();
        if s > 0.0 {
            self.samples_done as f64 / s
        } else {
            0.0
        }
    }
}

/// How a build is watched and stopped.
#[derive(Default, Clone, Copy)]
pub struct BuildControl<'a> {
    pub cancel: Option<&'a AtomicBool>,
    pub progress: Option<&'a (dyn Fn(&MapProgress) + Sync)>,
    /// Stop with an error once more cells than this would be simulated.
    pub max_cells: Option<u64>,
    /// End states kept from earlier builds: a cell found there is re-binned, not simulated, and
    /// what is simulated is kept there (grid quadrature only).
    pub endpoints: Option<&'a Endpoints>,
    /// Whether the system advances a cell's points together or one by one.
    pub stepping: Stepping,
}

/// Arrivals of a cell's sample points by region, sorted by region: what simulating it gives.
pub type Arrivals = Vec<(RegionId, u32)>;

/// What a build may take from elsewhere instead of simulating, and what it records beside the
/// map (the incremental rebuild after an edit uses both; `map::incremental`).
#[derive(Default, Clone, Copy)]
pub struct BuildExtras<'a> {
    /// The arrivals of a cell known to be what simulating it would give: such a cell is not
    /// simulated. The map is the one a build without it gives, bit for bit.
    pub reuse: Option<&'a (dyn Fn(Cell) -> Option<Arrivals> + Sync)>,
    /// Collects the footprint of every cell simulated.
    pub footprints: Option<&'a FootprintSink>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    #[error("the map build was cancelled")]
    Cancelled,
    #[error(
        "the simulator panicked on sample {sample} of {samples} in cell {cell} (state {state:?}): {message}"
    )]
    SimulatorPanicked {
        cell: String,
        sample: u32,
        samples: u32,
        state: Vec<f64>,
        message: String,
    },
    #[error(
        "the map would exceed {limit} cells (reached {reached} after {levels} levels); coarsen the partition or raise the limit"
    )]
    TooManyCells {
        limit: u64,
        reached: u64,
        levels: u32,
    },
    #[error("the map would need more than 2^32 regions; coarsen the partition")]
    RegionOverflow,
    #[error(
        "the map would hold more than 2^32 transitions under one configuration; coarsen the partition"
    )]
    TooManyTransitions,
    #[error("no shard holds the arrivals of cell {0}")]
    MissingRow(String),
}

/// The rows while they are being built, per configuration and region index.
struct Rows {
    per_config: Vec<Vec<Option<BuildRow>>>,
}

struct Table {
    regions: Vec<RegionId>,
    lookup: std::collections::HashMap<RegionId, RegionIndex>,
}

impl Table {
    fn index(&mut self, region: RegionId) -> Result<RegionIndex, MapError> {
        if let Some(&i) = self.lookup.get(&region) {
            return Ok(i);
        }
        let i = RegionIndex::try_from(self.regions.len()).map_err(|_| MapError::RegionOverflow)?;
        self.regions.push(region);
        self.lookup.insert(region, i);
        Ok(i)
    }
}

/// The arrivals of a cell as built elsewhere (by the shards of a split build).
pub(crate) type KnownRows<'a> = &'a dyn Fn(Cell) -> Result<Arrivals, MapError>;

/// Builds (or extends) the map.
pub fn build_map(
    req: &MapRequest<'_>,
    control: &BuildControl<'_>,
    previous: Option<Map>,
) -> Result<Map, MapError> {
    build_map_with(req, control, &BuildExtras::default(), previous)
}

/// Builds (or extends) the map, reusing and recording what `extras` says.
pub fn build_map_with(
    req: &MapRequest<'_>,
    control: &BuildControl<'_>,
    extras: &BuildExtras<'_>,
    previous: Option<Map>,
) -> Result<Map, MapError> {
    traverse(req, control, extras, previous, None)
}

/// The breadth-first build; a fresh cell's arrivals come from the simulator (or from rows
/// `extras` lends), or from `known` when given, so that a map joined from shards numbers its
/// regions as a single build does.
pub(crate) fn traverse(
    req: &MapRequest<'_>,
    control: &BuildControl<'_>,
    extras: &BuildExtras<'_>,
    previous: Option<Map>,
    known: Option<KnownRows<'_>>,
) -> Result<Map, MapError> {
    let started = Instant::now();
    let space = req.space;
    let configs = space.configs() as usize;
    let samples = req.quadrature.samples_per_cell();
    let (mut table, mut rows, mut stats) = match previous {
        Some(map) if map.samples_per_cell == samples && map.space == *space => unpack(map),
        _ => (
            Table {
                regions: Vec::new(),
                lookup: Default::default(),
            },
            Rows {
                per_config: vec![Vec::new(); configs],
            },
            MapStats::default(),
        ),
    };
    stats.samples = 0;
    stats.numerical_failures = 0;
    stats.sink_arrivals = 0;
    stats.levels = 0;
    let counters = Counters::new(started);
    let absorbing = |cell: Cell| -> bool {
        space.region_kind(cell.region) != RegionKind::Regular
            || req.top_events.iter().any(|t| t.contains(space, cell))
    };
    let already = |rows: &Rows, table: &Table, cell: Cell| -> bool {
        table
            .lookup
            .get(&cell.region)
            .and_then(|&i| rows.per_config[cell.config.0 as usize].get(i as usize))
            .is_some_and(Option::is_some)
    };

    // Initial cells get a region index even when absorbing, so that every initial cell is a
    // state of the chain.
    for &cell in req.initial {
        table.index(cell.region)?;
    }
    let mut seen: HashSet<Cell> = HashSet::new();
    let mut frontier: Vec<Cell> = Vec::new();
    match req.extent {
        Extent::Reachable => {
            for &cell in req.initial {
                if !absorbing(cell) && seen.insert(cell) {
                    frontier.push(cell);
                }
            }
        }
        Extent::Full => {
            for config in 0..configs as u32 {
                for region in 0..space.regular_regions() {
                    if region % 65_536 == 0 && cancelled(control) {
                        return Err(MapError::Cancelled);
                    }
                    let cell = Cell {
                        region: RegionId(region),
                        config: ConfigId(config),
                    };
                    if !absorbing(cell) {
                        frontier.push(cell);
                    }
                }
            }
        }
    }

    let mut level = 0u32;
    while !frontier.is_empty() {
        level += 1;
        let to_simulate = frontier
            .iter()
            .filter(|&&c| !already(&rows, &table, c))
            .count() as u64;
        counters.known.fetch_add(to_simulate, Ordering::Relaxed);
        if let Some(limit) = control.max_cells {
            let total = counters.known.load(Ordering::Relaxed) + stats.cells_mapped;
            if total > limit {
                return Err(MapError::TooManyCells {
                    limit,
                    reached: total,
                    levels: level,
                });
            }
        }
        let mut next: Vec<Cell> = Vec::new();
        for block in frontier.chunks(BLOCK) {
            if cancelled(control) {
                return Err(MapError::Cancelled);
            }
            let mut reused: Vec<Option<Arrivals>> = block
                .iter()
                .map(|&c| {
                    extras
                        .reuse
                        .filter(|_| !already(&rows, &table, c))
                        .and_then(|reuse| reuse(c))
                })
                .collect();
            let reused_count = reused.iter().filter(|r| r.is_some()).count() as u64;
            counters.known.fetch_sub(reused_count, Ordering::Relaxed);
            let fresh: Vec<Cell> = block
                .iter()
                .zip(&reused)
                .filter(|&(&c, r)| r.is_none() && !already(&rows, &table, c))
                .map(|(&c, _)| c)
                .collect();
            let mut results = match known {
                Some(rows) => fresh
                    .iter()
                    .map(|&c| rows(c))
                    .collect::<Result<Vec<_>, _>>()?,
                None => simulate_block(req, control, extras, &counters, &fresh, level)?,
            }
            .into_iter();
            for (k, &cell) in block.iter().enumerate() {
                let source = table.index(cell.region)?;
                let config_rows = &mut rows.per_config[cell.config.0 as usize];
                if config_rows.len() <= source as usize {
                    config_rows.resize(source as usize + 1, None);
                }
                let targets: BuildRow = match &config_rows[source as usize] {
                    Some(row) => row.clone(),
                    None => {
                        let arrivals = match reused[k].take() {
                            Some(arrivals) => arrivals,
                            None => results.next().expect("one result per fresh cell"),
                        };
                        let mut row = Vec::with_capacity(arrivals.len());
                        for (region, count) in arrivals {
                            match space.region_kind(region) {
                                RegionKind::Regular => {}
                                RegionKind::NumericalFailure => {
                                    stats.numerical_failures += u64::from(count)
                                }
                                RegionKind::Sink { .. } => stats.sink_arrivals += u64::from(count),
                            }
                            row.push((table.index(region)?, count));
                        }
                        stats.cells_mapped += 1;
                        stats.transitions += row.len() as u64;
                        let config_rows = &mut rows.per_config[cell.config.0 as usize];
                        config_rows[source as usize] = Some(row.clone());
                        row
                    }
                };
                if req.extent == Extent::Full {
                    continue;
                }
                for &(target, _) in &targets {
                    let region = table.regions[target as usize];
                    if space.region_kind(region) != RegionKind::Regular {
                        continue;
                    }
                    for step in req.transitions.successors(cell.config) {
                        let next_cell = Cell {
                            region,
                            config: step.config,
                        };
                        if !absorbing(next_cell) && seen.insert(next_cell) {
                            next.push(next_cell);
                        }
                    }
                }
            }
        }
        frontier = next;
    }
    stats.samples = counters.samples.load(Ordering::Relaxed);
    stats.step_seconds = counters.step_nanos.load(Ordering::Relaxed) as f64 * 1e-9;
    stats.levels = level;
    stats.seconds = started.elapsed().as_secs_f64();
    stats.threads = rayon::current_num_threads();
    counters.report(control, level, true);
    pack(space.clone(), samples, table, rows, stats)
}

/// Simulates the given cells, no more (a shard's share of a split build): each cell's arrivals
/// sorted by region, and the figures of the work (one level; every cell counted as mapped).
pub(crate) fn simulate_cells(
    req: &MapRequest<'_>,
    control: &BuildControl<'_>,
    cells: &[Cell],
) -> Result<(Vec<Arrivals>, MapStats), MapError> {
    let started = Instant::now();
    let counters = Counters::new(started);
    counters.known.store(cells.len() as u64, Ordering::Relaxed);
    let mut stats = MapStats::default();
    let mut out = Vec::with_capacity(cells.len());
    for block in cells.chunks(BLOCK) {
        if cancelled(control) {
            return Err(MapError::Cancelled);
        }
        for arrivals in simulate_block(req, control, &BuildExtras::default(), &counters, block, 1)?
        {
            for &(region, count) in &arrivals {
                match req.space.region_kind(region) {
                    RegionKind::Regular => {}
                    RegionKind::NumericalFailure => stats.numerical_failures += u64::from(count),
                    RegionKind::Sink { .. } => stats.sink_arrivals += u64::from(count),
                }
            }
            stats.cells_mapped += 1;
            stats.transitions += arrivals.len() as u64;
            out.push(arrivals);
        }
    }
    stats.samples = counters.samples.load(Ordering::Relaxed);
    stats.step_seconds = counters.step_nanos.load(Ordering::Relaxed) as f64 * 1e-9;
    stats.levels = 1;
    stats.seconds = started.elapsed().as_secs_f64();
    stats.threads = rayon::current_num_threads();
    counters.report(control, 1, true);
    Ok((out, stats))
}

fn cancelled(control: &BuildControl<'_>) -> bool {
    control.cancel.is_some_and(|f| f.load(Ordering::Relaxed))
}

struct Counters {
    started: Instant,
    /// Nanoseconds spent in the system's step, all threads together.
    step_nanos: AtomicU64,
    cells: AtomicU64,
    known: AtomicU64,
    samples: AtomicU64,
    last_report: Mutex<Instant>,
}

impl Counters {
    fn new(started: Instant) -> Self {
        Self {
            started,
            step_nanos: AtomicU64::new(0),
            cells: AtomicU64::new(0),
            known: AtomicU64::new(0),
            samples: AtomicU64::new(0),
            last_report: Mutex::new(started),
        }
    }

    fn report(&self, control: &BuildControl<'_>, level: u32, last: bool) {
        let Some(progress) = control.progress else {
            return;
        };
        if !last {
            let Ok(mut at) = self.last_report.try_lock() else {
                return;
            };
            if at.elapsed() < Duration::from_millis(50) {
                return;
            }
            *at = Instant::now();
        }
        progress(&MapProgress {
            cells_done: self.cells.load(Ordering::Relaxed),
            cells_known: self.known.load(Ordering::Relaxed),
            samples_done: self.samples.load(Ordering::Relaxed),
            elapsed: self.started.elapsed(),
            level,
        });
    }
}

/// Per-worker buffers.
struct Worker {
    batch: SampleBatch,
    scratch: CellScratch,
    point: Vec<f64>,
    modes: Vec<u32>,
    components: Vec<u32>,
    landed: Vec<RegionId>,
}

/// Simulates every sample point of `cells`; returns each cell's arrivals sorted by region.
fn simulate_block(
    req: &MapRequest<'_>,
    control: &BuildControl<'_>,
    extras: &BuildExtras<'_>,
    counters: &Counters,
    cells: &[Cell],
    level: u32,
) -> Result<Vec<Vec<(RegionId, u32)>>, MapError> {
    if cells.is_empty() {
        return Ok(Vec::new());
    }
    let samples = req.quadrature.samples_per_cell();
    let chunks_per_cell = samples.div_ceil(LANES);
    let tasks: Vec<(usize, u32)> = (0..cells.len())
        .flat_map(|c| (0..chunks_per_cell).map(move |k| (c, k * LANES)))
        .collect();
    let space = req.space;
    let results: Vec<(usize, Vec<(RegionId, u32)>)> = tasks
        .par_iter()
        .map_init(
            || Worker {
                batch: SampleBatch::new(space.variables.len(), space.modes.len(), LANES as usize),
                scratch: CellScratch::new(space),
                point: vec![0.0; space.variables.len()],
                modes: vec![0; space.modes.len()],
                components: vec![0; space.components.len()],
                landed: Vec::with_capacity(LANES as usize),
            },
            |w, &(c, first)| {
                if cancelled(control) {
                    return Err(MapError::Cancelled);
                }
                let cell = cells[c];
                let lanes = LANES.min(samples - first);
                let arrivals =
                    simulate_chunk(req, control, extras, w, counters, cell, first, lanes)?;
                counters
                    .samples
                    .fetch_add(u64::from(lanes), Ordering::Relaxed);
                if first + lanes == samples {
                    counters.cells.fetch_add(1, Ordering::Relaxed);
                }
                counters.report(control, level, false);
                Ok((c, arrivals))
            },
        )
        .collect::<Result<_, MapError>>()?;
    let mut per_cell: Vec<Vec<(RegionId, u32)>> = vec![Vec::new(); cells.len()];
    for (c, arrivals) in results {
        per_cell[c].extend(arrivals);
    }
    for arrivals in &mut per_cell {
        arrivals.sort_unstable_by_key(|&(r, _)| r);
        let mut merged: Vec<(RegionId, u32)> = Vec::with_capacity(arrivals.len());
        for &(r, n) in arrivals.iter() {
            match merged.last_mut() {
                Some((last, total)) if *last == r => *total += n,
                _ => merged.push((r, n)),
            }
        }
        *arrivals = merged;
    }
    Ok(per_cell)
}

#[allow(clippy::too_many_arguments)]
fn simulate_chunk(
    req: &MapRequest<'_>,
    control: &BuildControl<'_>,
    extras: &BuildExtras<'_>,
    w: &mut Worker,
    counters: &Counters,
    cell: Cell,
    first: u32,
    lanes: u32,
) -> Result<Vec<(RegionId, u32)>, MapError> {
    let space = req.space;
    w.batch.resize(lanes as usize);
    req.quadrature
        .fill(space, cell.region, first, &mut w.batch, &mut w.scratch);
    space.decode_config(cell.config, &mut w.components);
    let store = control
        .endpoints
        .filter(|_| matches!(req.quadrature, Quadrature::Grid { .. }));
    let key = store.map(|_| {
        ChunkKey::new(
            &w.scratch.lo,
            &w.scratch.hi,
            &w.scratch.modes,
            cell.config.0,
            first,
        )
    });
    let stored = match (store, &key) {
        (Some(store), Some(key)) => store.get(key),
        _ => None,
    };
    if let Some(landing) = stored {
        w.batch.state.copy_from_slice(&landing.state);
        w.batch.modes.copy_from_slice(&landing.modes);
        if let Some(sink) = extras.footprints {
            sink.record(cell, &Footprint::UNKNOWN);
        }
    } else {
        let start = w.batch.clone();
        let clock = Instant::now();
        let stepped = catch_unwind(AssertUnwindSafe(|| match extras.footprints {
            None => match control.stepping {
                Stepping::Batched => req.system.step_batch(req.dt, &mut w.batch, &w.components),
                Stepping::PointByPoint => {
                    step_each(req.system, req.dt, &mut w.batch, &w.components)
                }
            },
            Some(sink) => {
                let mut footprint = Footprint::default();
                if !req.system.step_batch_traced(
                    req.dt,
                    &mut w.batch,
                    &w.components,
                    &mut footprint,
                    control.stepping,
                ) {
                    match control.stepping {
                        Stepping::Batched => {
                            req.system.step_batch(req.dt, &mut w.batch, &w.components)
                        }
                        Stepping::PointByPoint => {
                            step_each(req.system, req.dt, &mut w.batch, &w.components)
                        }
                    }
                    footprint = Footprint::UNKNOWN;
                }
                sink.record(cell, &footprint);
            }
        }));
        counters
            .step_nanos
            .fetch_add(clock.elapsed().as_nanos() as u64, Ordering::Relaxed);
        if stepped.is_err() {
            return Err(find_panicking_sample(req, &start, cell, first));
        }
        if let (Some(store), Some(key)) = (store, key) {
            store.insert(
                key,
                Landing {
                    state: w.batch.state.clone(),
                    modes: w.batch.modes.clone(),
                },
            );
        }
    }
    w.landed.clear();
    for i in 0..lanes as usize {
        for (d, slot) in w.point.iter_mut().enumerate() {
            *slot = w.batch.get(d, i);
        }
        let mut valid_modes = true;
        for (k, slot) in w.modes.iter_mut().enumerate() {
            *slot = w.batch.mode(k, i);
            valid_modes &= *slot < space.modes[k].len();
        }
        let region = if valid_modes {
            space.locate(&w.point, &w.modes)
        } else {
            // A mode the system does not declare is as broken as a NaN.
            space.sink_region(RegionKind::NumericalFailure)
        };
        w.landed.push(region);
    }
    w.landed.sort_unstable();
    let mut out: Vec<(RegionId, u32)> = Vec::new();
    for &r in &w.landed {
        match out.last_mut() {
            Some((last, n)) if *last == r => *n += 1,
            _ => out.push((r, 1)),
        }
    }
    Ok(out)
}

/// Re-runs a batch that panicked point by point to name the point.
fn find_panicking_sample(
    req: &MapRequest<'_>,
    start: &SampleBatch,
    cell: Cell,
    first: u32,
) -> MapError {
    let space = req.space;
    let components = space.config_states(cell.config);
    let mut message = String::from("(no message)");
    let mut culprit = (first, Vec::new());
    for i in 0..start.lanes {
        let mut x: Vec<f64> = (0..start.dimension).map(|d| start.get(d, i)).collect();
        let mut m: Vec<u32> = (0..start.mode_count).map(|k| start.mode(k, i)).collect();
        let original = x.clone();
        let result = catch_unwind(AssertUnwindSafe(|| {
            req.system.step(req.dt, &mut x, &mut m, &components)
        }));
        if let Err(payload) = result {
            message = panic_message(payload.as_ref());
            culprit = (first + i as u32, original);
            break;
        }
    }
    MapError::SimulatorPanicked {
        cell: space.vector(cell).to_string(),
        sample: culprit.0 + 1,
        samples: req.quadrature.samples_per_cell(),
        state: culprit.1,
        message,
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}

fn unpack(map: Map) -> (Table, Rows, MapStats) {
    let per_config = map
        .rows
        .iter()
        .map(|rows| {
            (0..rows.rows())
                .map(|i| rows.has_row(i).then(|| rows.row(i).entries().collect()))
                .collect()
        })
        .collect();
    (
        Table {
            regions: map.regions,
            lookup: map.lookup,
        },
        Rows { per_config },
        map.stats,
    )
}

fn pack(
    space: CellSpace,
    samples: u32,
    table: Table,
    rows: Rows,
    stats: MapStats,
) -> Result<Map, MapError> {
    Map::from_parts(space, samples, table.regions, rows.per_config, stats)
}
