//! A checked scenario turned into engine objects: the system, the cell space, the component
//! matrices and their product `h`, the quadrature, the initial distribution, the Top Events
//! and the analysis settings. Every check names the key at fault and what would be valid.

use std::collections::{BTreeMap, HashSet};
use std::sync::Arc;

use crate::components::{ConfigTransitions, MatrixError, ROW_SUM_TOLERANCE, StepMatrix};
use crate::map::{Extent, MapRequest, Quadrature};
use crate::scenario::de::{MatrixEntry, PerVariable};
use crate::scenario::doc::{
    AnalysisDoc, ComponentDoc, ExtentDoc, InitialDoc, QuadratureDoc, ScenarioDoc, TopEventDoc,
    VariableDoc,
};
use crate::scenario::source::{KeyPath, Problem, nearest};
use crate::scenario::{ParsedScenario, ScenarioError};
use crate::space::{Cell, CellSpace, Discrete, Variable};
use crate::system::{self, System, SystemContext};
use crate::topevent::TopEvent;

/// Default cap on BPA tree nodes.
pub const DEFAULT_NODE_CAP: u64 = 10_000_000;
/// Steps of forward evolution in the explorer's chart when a scenario gives none: 60 s for the
/// paper's car (2/3 s steps), long enough for it to reach the target from the start.
pub const DEFAULT_HORIZON: usize = 90;
/// The longest chart: forward evolution keeps one row of figures per step.
pub const MAX_HORIZON: usize = 1_000_000;

/// Largest number of sample points per cell.
pub const MAX_SAMPLES_PER_CELL: u64 = 1 << 24;

/// A unit of time that `dt` and rates may be given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TimeUnit {
    Second,
    Minute,
    Hour,
    Day,
    /// The Julian year, 365.25 days.
    Year,
}

impl TimeUnit {
    pub const ALL: [TimeUnit; 5] = [
        TimeUnit::Second,
        TimeUnit::Minute,
        TimeUnit::Hour,
        TimeUnit::Day,
        TimeUnit::Year,
    ];

    pub fn symbol(self) -> &'static str {
        match self {
            TimeUnit::Second => "s",
            TimeUnit::Minute => "min",
            TimeUnit::Hour => "h",
            TimeUnit::Day => "d",
            TimeUnit::Year => "yr",
        }
    }

    pub fn seconds(self) -> f64 {
        match self {
            TimeUnit::Second => 1.0,
            TimeUnit::Minute => 60.0,
            TimeUnit::Hour => 3600.0,
            TimeUnit::Day => 86_400.0,
            TimeUnit::Year => 365.25 * 86_400.0,
        }
    }

    pub fn parse(symbol: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|u| u.symbol() == symbol)
    }

    fn valid_list(prefix: &str) -> String {
        Self::ALL
            .iter()
            .map(|u| format!("\"{prefix}{}\"", u.symbol()))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// How a component's matrix was given, for reports.
#[derive(Debug, Clone, PartialEq)]
pub enum MatrixSource {
    PerStep,
    /// Rates per `unit`, converted over `dt`.
    Rates {
        unit: TimeUnit,
        rates: Vec<Vec<f64>>,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub matrix: StepMatrix,
    pub source: MatrixSource,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Analysis {
    pub depth: usize,
    pub truncation: f64,
    pub node_cap: u64,
    /// Steps of forward evolution the explorer's chart shows.
    pub horizon: usize,
}

/// A rough upper bound of the memory a map build needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryEstimate {
    /// Cells that may be simulated: every regular cell for a full map (an upper bound for a
    /// reachable one).
    pub cells: u64,
    /// Assumed transitions per cell: the samples, or two cells per split dimension if fewer.
    pub transitions_per_cell: u64,
    pub bytes: u64,
}

/// Everything an analysis needs, checked.
#[derive(Clone)]
pub struct Model {
    pub name: String,
    pub description: String,
    pub origin: String,
    pub system_kind: String,
    pub system: Arc<dyn System>,
    pub space: CellSpace,
    /// Time step in seconds.
    pub dt: f64,
    /// The unit `dt` was given in, for display.
    pub time_unit: TimeUnit,
    pub components: Vec<Component>,
    pub transitions: ConfigTransitions,
    pub quadrature: Quadrature,
    pub extent: Extent,
    pub initial: Vec<(Cell, f64)>,
    /// The cells of `initial`, where the map starts.
    pub initial_cells: Vec<Cell>,
    pub top_events: Vec<TopEvent>,
    pub analysis: Analysis,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("name", &self.name)
            .field("system", &self.system_kind)
            .field("cells", &self.space.regular_cells())
            .finish_non_exhaustive()
    }
}

impl Model {
    /// Checks a parsed scenario and places the first problem in its file.
    pub fn from_parsed(parsed: &ParsedScenario) -> Result<Self, ScenarioError> {
        Self::from_doc(&parsed.doc, &parsed.source.origin, &parsed.base_dir)
            .map_err(|p| parsed.source.locate(p))
    }

    /// Checks a scenario document; the first problem found is returned.
    pub fn from_doc(
        doc: &ScenarioDoc,
        origin: &str,
        base_dir: &std::path::Path,
    ) -> Result<Self, Problem> {
        let root = KeyPath::root();
        let (dt, time_unit) = time_step(doc)?;
        let variables = variables(&doc.variables)?;
        let component_dims = component_dimensions(&doc.components)?;
        let system = system::build(
            &doc.system,
            &SystemContext {
                variables: &variables,
                components: &component_dims,
                dt,
                base_dir,
            },
        )?;
        let modes = system.modes().to_vec();
        let components = doc
            .components
            .iter()
            .enumerate()
            .map(|(i, c)| component(c, &root.key("components").index(i), dt))
            .collect::<Result<Vec<_>, _>>()?;
        let space = CellSpace::new(variables, modes, component_dims).map_err(|_| {
            Problem::new(
                root.key("variables"),
                "the number of cells (partitions × modes × component states) overflows 64 bits; use fewer cells",
            )
        })?;
        let quadrature = quadrature(&doc.quadrature, &space)?;
        let extent = match doc.map.extent {
            None | Some(ExtentDoc::Reachable) => Extent::Reachable,
            Some(ExtentDoc::Full) => Extent::Full,
        };
        if extent == Extent::Full {
            check_memory(&space, &quadrature)?;
        }
        let initial = initial(&doc.initial.0, &space, system.as_ref())?;
        let top_events = top_events(&doc.top_event.0, &space)?;
        let analysis = analysis(&doc.analysis)?;
        let matrices: Vec<StepMatrix> = components.iter().map(|c| c.matrix.clone()).collect();
        let transitions = ConfigTransitions::new(&space, &matrices);
        Ok(Self {
            name: doc.name.clone().unwrap_or_else(|| default_name(origin)),
            description: doc.description.clone().unwrap_or_default(),
            origin: origin.to_string(),
            system_kind: system.kind().to_string(),
            system,
            space,
            dt,
            time_unit,
            components,
            transitions,
            quadrature,
            extent,
            initial_cells: initial.iter().map(|&(c, _)| c).collect(),
            initial,
            top_events,
            analysis,
        })
    }

    /// The request that builds this model's map.
    pub fn map_request(&self) -> MapRequest<'_> {
        MapRequest {
            space: &self.space,
            system: self.system.as_ref(),
            dt: self.dt,
            quadrature: &self.quadrature,
            transitions: &self.transitions,
            top_events: &self.top_events,
            extent: self.extent,
            initial: &self.initial_cells,
        }
    }

    /// `dt` in the unit the scenario gave it in.
    pub fn dt_in_unit(&self) -> f64 {
        self.dt / self.time_unit.seconds()
    }

    pub fn memory_estimate(&self) -> MemoryEstimate {
        estimate_memory(&self.space, &self.quadrature)
    }

    /// Index of the Top Event with this name.
    pub fn top_event_index(&self, name: &str) -> Option<usize> {
        self.top_events.iter().position(|t| t.name == name)
    }

    /// A canonical description of everything that determines the map `g`: the system and its
    /// resolved parameters, the cell space, `dt`, the quadrature, the extent, the initial cells,
    /// the Top Events (never simulated) and the non-zero pattern of `h` (which cells are
    /// reachable). Two models with the same description have the same map.
    pub fn map_inputs(&self) -> String {
        let support: Vec<Vec<u32>> = (0..self.space.configs())
            .map(|n| {
                self.transitions
                    .successors(crate::space::ConfigId(n))
                    .iter()
                    .map(|s| s.config.0)
                    .collect()
            })
            .collect();
        format!(
            "system={} {}\nspace={:?}\ndt={:e}\nquadrature={:?}\nextent={:?}\ninitial={:?}\nevents={:?}\nsupport={:?}",
            self.system_kind,
            self.system.fingerprint(),
            self.space,
            self.dt,
            self.quadrature,
            self.extent,
            self.initial_cells,
            self.top_events
                .iter()
                .map(|t| (&t.partitions, &t.modes, &t.components, &t.sinks))
                .collect::<Vec<_>>(),
            support,
        )
    }

    /// Component transitions rebuilt from the current matrices (after an edit of a rate).
    pub fn rebuild_transitions(&mut self) {
        let matrices: Vec<StepMatrix> = self.components.iter().map(|c| c.matrix.clone()).collect();
        self.transitions = ConfigTransitions::new(&self.space, &matrices);
    }
}

fn default_name(origin: &str) -> String {
    std::path::Path::new(origin)
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "scenario".to_string())
}

fn time_step(doc: &ScenarioDoc) -> Result<(f64, TimeUnit), Problem> {
    let key = KeyPath::root().key("time");
    let unit = match &doc.time.unit {
        None => TimeUnit::Second,
        Some(u) => TimeUnit::parse(u).ok_or_else(|| {
            Problem::new(
                key.key("unit"),
                format!(
                    "unknown time unit \"{u}\" (valid: {})",
                    TimeUnit::valid_list("")
                ),
            )
        })?,
    };
    let dt = doc.time.dt.value;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Problem::new(
            key.key("dt"),
            format!("the time step is {dt}; it must be a number > 0"),
        ));
    }
    Ok((dt * unit.seconds(), unit))
}

fn variables(docs: &[VariableDoc]) -> Result<Vec<Variable>, Problem> {
    let key = KeyPath::root().key("variables");
    if docs.is_empty() {
        return Err(Problem::new(
            key,
            "no variables; add at least one [[variables]] table with name, lower, upper and cells",
        ));
    }
    let mut names = HashSet::new();
    let mut out = Vec::with_capacity(docs.len());
    for (i, v) in docs.iter().enumerate() {
        let k = key.index(i);
        unique_name(&mut names, &v.name, &k.key("name"), "variable")?;
        let (lower, upper) = (v.lower.value, v.upper.value);
        if !lower.is_finite() {
            return Err(Problem::new(k.key("lower"), "must be a finite number"));
        }
        if !upper.is_finite() {
            return Err(Problem::new(k.key("upper"), "must be a finite number"));
        }
        if lower >= upper {
            return Err(Problem::new(
                k.key("upper"),
                format!(
                    "variable `{}`: upper ({upper}) must be greater than lower ({lower})",
                    v.name
                ),
            ));
        }
        if v.cells < 1 || v.cells > i64::from(u32::MAX) {
            return Err(Problem::new(
                k.key("cells"),
                format!(
                    "variable `{}` has {} cells; give a whole number from 1 to {}",
                    v.name,
                    v.cells,
                    u32::MAX
                ),
            ));
        }
        out.push(Variable {
            name: v.name.clone(),
            label: v.label.clone().unwrap_or_else(|| v.name.clone()),
            unit: v.unit.clone().unwrap_or_default(),
            lower,
            upper,
            cells: v.cells as u32,
        });
    }
    Ok(out)
}

fn check_name(name: &str, key: &KeyPath) -> Result<(), Problem> {
    if name.is_empty() || name.contains(char::is_whitespace) || name.contains(['.', '[', ']']) {
        return Err(Problem::new(
            key.clone(),
            format!(
                "`{name}` cannot be a name; use letters, digits, `_` or `-` (labels may have spaces)"
            ),
        ));
    }
    Ok(())
}

/// A name that can be used as a key and is not yet taken by another `what`.
fn unique_name(
    names: &mut HashSet<String>,
    name: &str,
    key: &KeyPath,
    what: &str,
) -> Result<(), Problem> {
    check_name(name, key)?;
    if !names.insert(name.to_string()) {
        return Err(Problem::new(
            key.clone(),
            format!("a {what} named `{name}` is already defined; names must be unique"),
        ));
    }
    Ok(())
}

fn component_dimensions(docs: &[ComponentDoc]) -> Result<Vec<Discrete>, Problem> {
    let key = KeyPath::root().key("components");
    let mut names = HashSet::new();
    let mut out = Vec::with_capacity(docs.len());
    for (i, c) in docs.iter().enumerate() {
        let k = key.index(i);
        unique_name(&mut names, &c.name, &k.key("name"), "component")?;
        if c.states.is_empty() {
            return Err(Problem::new(
                k.key("states"),
                "a component needs at least one state",
            ));
        }
        let mut states = HashSet::new();
        for (j, s) in c.states.iter().enumerate() {
            if s.trim().is_empty() {
                return Err(Problem::new(
                    k.key("states").index(j),
                    "a state name cannot be empty",
                ));
            }
            if !states.insert(s) {
                return Err(Problem::new(
                    k.key("states").index(j),
                    format!("state `{s}` is listed twice; state names must be unique"),
                ));
            }
        }
        out.push(Discrete {
            name: c.name.clone(),
            label: c.label.clone().unwrap_or_else(|| c.name.clone()),
            values: c.states.clone(),
        });
    }
    Ok(out)
}

fn component(doc: &ComponentDoc, key: &KeyPath, dt: f64) -> Result<Component, Problem> {
    let states = doc.states.len();
    let matrix_problem = |which: &str, e: MatrixError| -> Problem {
        let k = match &e {
            MatrixError::RowLength { row, .. }
            | MatrixError::RowSum { row, .. }
            | MatrixError::RateDiagonal { row, .. } => key.key(which).index(row - 1),
            MatrixError::OutOfRange { row, col, .. } | MatrixError::BadRate { row, col, .. } => {
                key.key(which).index(row - 1).index(col - 1)
            }
            MatrixError::RowCount { .. } => key.key(which),
        };
        Problem::new(k, format!("component `{}`: the matrix {e}", doc.name))
    };
    match (&doc.per_step, &doc.rates) {
        (Some(_), Some(_)) => Err(Problem::new(
            key.key("rates"),
            format!(
                "component `{}` gives both `per_step` and `rates`; give one of them",
                doc.name
            ),
        )),
        (None, None) => Err(Problem::new(
            key.clone(),
            format!(
                "component `{}` needs `per_step` (a matrix of per-step probabilities) or `rates` with `rate_unit`",
                doc.name
            ),
        )),
        (Some(rows), None) => {
            if doc.rate_unit.is_some() {
                return Err(Problem::new(
                    key.key("rate_unit"),
                    "`rate_unit` applies to `rates`; per-step probabilities have no unit",
                ));
            }
            let mut resolved = Vec::with_capacity(rows.len());
            for (i, row) in rows.iter().enumerate() {
                let rests = row.iter().filter(|e| **e == MatrixEntry::Rest).count();
                if rests > 1 {
                    return Err(Problem::new(
                        key.key("per_step").index(i),
                        "\"rest\" may appear once in a row",
                    ));
                }
                let given: f64 = row
                    .iter()
                    .filter_map(|e| match e {
                        MatrixEntry::Value(r) => Some(r.value),
                        MatrixEntry::Rest => None,
                    })
                    .sum();
                let rest = 1.0 - given;
                if rests == 1 && rest < -ROW_SUM_TOLERANCE {
                    return Err(Problem::new(
                        key.key("per_step").index(i),
                        format!(
                            "component `{}`: the other entries of row {} sum to {given}, leaving nothing for \"rest\"; they must sum to at most 1",
                            doc.name,
                            i + 1
                        ),
                    ));
                }
                resolved.push(
                    row.iter()
                        .map(|e| match e {
                            MatrixEntry::Value(r) => r.value,
                            MatrixEntry::Rest => rest.max(0.0),
                        })
                        .collect::<Vec<f64>>(),
                );
            }
            let matrix = StepMatrix::from_rows(&resolved, states)
                .map_err(|e| matrix_problem("per_step", e))?;
            Ok(Component {
                matrix,
                source: MatrixSource::PerStep,
            })
        }
        (None, Some(rows)) => {
            let Some(unit_text) = &doc.rate_unit else {
                return Err(Problem::new(
                    key.key("rates"),
                    format!(
                        "component `{}` gives rates without `rate_unit` (valid: {})",
                        doc.name,
                        TimeUnit::valid_list("1/")
                    ),
                ));
            };
            let unit = unit_text
                .strip_prefix("1/")
                .and_then(TimeUnit::parse)
                .ok_or_else(|| {
                    Problem::new(
                        key.key("rate_unit"),
                        format!(
                            "unknown rate unit \"{unit_text}\" (valid: {})",
                            TimeUnit::valid_list("1/")
                        ),
                    )
                })?;
            let rates: Vec<Vec<f64>> = rows
                .iter()
                .map(|r| r.iter().map(|x| x.value).collect())
                .collect();
            // Rates per unit, over dt in the same unit.
            let matrix = StepMatrix::from_rates(&rates, states, dt / unit.seconds())
                .map_err(|e| matrix_problem("rates", e))?;
            Ok(Component {
                matrix,
                source: MatrixSource::Rates { unit, rates },
            })
        }
    }
}

fn quadrature(doc: &QuadratureDoc, space: &CellSpace) -> Result<Quadrature, Problem> {
    let key = KeyPath::root().key("quadrature");
    let q = match (&doc.points, doc.random) {
        (Some(_), Some(_)) => {
            return Err(Problem::new(
                key.key("random"),
                "give `points` (a grid per variable) or `random` (a count of random points), not both",
            ));
        }
        (None, None) => {
            return Err(Problem::new(
                key,
                "give `points` (a grid per variable, e.g. points = { x = 4 }) or `random` (a count of random points)",
            ));
        }
        (Some(points), None) => {
            if doc.seed.is_some() {
                return Err(Problem::new(
                    key.key("seed"),
                    "`seed` applies to `random` points; a grid has no seed",
                ));
            }
            let mut per = vec![1i64; space.variables.len()];
            match points {
                PerVariable::List(list) => {
                    if list.len() != space.variables.len() {
                        return Err(Problem::new(
                            key.key("points"),
                            format!(
                                "gives {} counts; there are {} variables ({})",
                                list.len(),
                                space.variables.len(),
                                variable_names(space)
                            ),
                        ));
                    }
                    per.clone_from(list);
                }
                PerVariable::ByName(map) => {
                    for (name, &n) in map {
                        let Some(i) = space.variables.iter().position(|v| &v.name == name) else {
                            return Err(unknown_name(
                                key.key("points").key(name),
                                "variable",
                                name,
                                space.variables.iter().map(|v| v.name.as_str()),
                            ));
                        };
                        per[i] = n;
                    }
                }
            }
            for (i, &n) in per.iter().enumerate() {
                if n < 1 {
                    let k = match points {
                        PerVariable::List(_) => key.key("points").index(i),
                        PerVariable::ByName(_) => key.key("points").key(&space.variables[i].name),
                    };
                    return Err(Problem::new(
                        k,
                        format!(
                            "variable `{}` gets {n} points; each variable needs at least 1",
                            space.variables[i].name
                        ),
                    ));
                }
            }
            let total = per
                .iter()
                .try_fold(1u64, |acc, &n| acc.checked_mul(n as u64))
                .unwrap_or(u64::MAX);
            if total > MAX_SAMPLES_PER_CELL {
                return Err(Problem::new(
                    key.key("points"),
                    format!("{total} points per cell; at most {MAX_SAMPLES_PER_CELL} are allowed"),
                ));
            }
            Quadrature::Grid {
                points: per.iter().map(|&n| n as u32).collect(),
            }
        }
        (None, Some(count)) => {
            if count < 1 || count as u64 > MAX_SAMPLES_PER_CELL {
                return Err(Problem::new(
                    key.key("random"),
                    format!(
                        "{count} points per cell; give a whole number from 1 to {MAX_SAMPLES_PER_CELL}"
                    ),
                ));
            }
            let seed = doc.seed.unwrap_or(0);
            if seed < 0 {
                return Err(Problem::new(
                    key.key("seed"),
                    "the seed is a whole number >= 0",
                ));
            }
            Quadrature::Random {
                count: count as u32,
                seed: seed as u64,
            }
        }
    };
    Ok(q)
}

fn variable_names(space: &CellSpace) -> String {
    space
        .variables
        .iter()
        .map(|v| format!("`{}`", v.name))
        .collect::<Vec<_>>()
        .join(", ")
}

fn unknown_name<'a>(
    key: KeyPath,
    what: &str,
    name: &str,
    valid: impl Iterator<Item = &'a str> + Clone,
) -> Problem {
    let list = valid
        .clone()
        .map(|v| format!("`{v}`"))
        .collect::<Vec<_>>()
        .join(", ");
    let hint = match nearest(name, valid) {
        Some(best) => format!(": did you mean `{best}`?"),
        None => String::new(),
    };
    let list = if list.is_empty() {
        "none".to_string()
    } else {
        list
    };
    Problem::new(
        key,
        format!("no {what} is named `{name}`{hint} (valid: {list})"),
    )
}

/// The memory a map over every regular cell would need, roughly.
pub fn estimate_memory(space: &CellSpace, quadrature: &Quadrature) -> MemoryEstimate {
    let cells = space.regular_cells();
    let split = space.variables.iter().filter(|v| v.cells > 1).count() as u32;
    let fanout = u64::from(quadrature.samples_per_cell()).min(2u64.saturating_pow(split));
    // Per cell: row pointers of g and its transpose, the simulated flag, two probability
    // vectors and the region table; per transition: target and count, both directions.
    let per_cell = 16 + 1 + 16 + 32;
    let per_transition = 16;
    let bytes = cells.saturating_mul(per_cell + fanout * per_transition);
    MemoryEstimate {
        cells,
        transitions_per_cell: fanout,
        bytes,
    }
}

/// Physical memory of this machine, when it can be read.
pub fn physical_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn check_memory(space: &CellSpace, quadrature: &Quadrature) -> Result<(), Problem> {
    let estimate = estimate_memory(space, quadrature);
    if let Some(memory) = physical_memory()
        && estimate.bytes > memory
    {
        return Err(Problem::new(
            KeyPath::root().key("variables"),
            format!(
                "a full map of {} cells needs about {} of memory; this machine has {}. Use fewer cells, fewer points, or extent = \"reachable\"",
                estimate.cells,
                human_bytes(estimate.bytes),
                human_bytes(memory)
            ),
        ));
    }
    if space.regular_regions() + space.sink_count() > u64::from(u32::MAX) {
        return Err(Problem::new(
            KeyPath::root().key("variables"),
            format!(
                "a full map of {} regions exceeds the 2^32 regions a map can index; use fewer cells or extent = \"reachable\"",
                space.regular_regions()
            ),
        ));
    }
    Ok(())
}

pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} B")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

fn discrete_value(
    dims: &[Discrete],
    given: &BTreeMap<String, String>,
    key: &KeyPath,
    what: &str,
    defaults: &[u32],
) -> Result<Vec<u32>, Problem> {
    let mut values = defaults.to_vec();
    for (name, value) in given {
        let Some(i) = dims.iter().position(|d| &d.name == name) else {
            return Err(unknown_name(
                key.key(name),
                what,
                name,
                dims.iter().map(|d| d.name.as_str()),
            ));
        };
        let Some(v) = dims[i].index_of(value) else {
            return Err(unknown_name(
                key.key(name),
                &format!("value of {what} `{name}`"),
                value,
                dims[i].values.iter().map(String::as_str),
            ));
        };
        values[i] = v;
    }
    Ok(values)
}

fn initial(
    docs: &[InitialDoc],
    space: &CellSpace,
    system: &dyn System,
) -> Result<Vec<(Cell, f64)>, Problem> {
    let key = KeyPath::root().key("initial");
    if docs.is_empty() {
        return Err(Problem::new(
            key,
            "no initial state; add an [initial] table",
        ));
    }
    let given = docs.iter().filter(|d| d.probability.is_some()).count();
    if given != 0 && given != docs.len() {
        return Err(Problem::new(
            key,
            "give `probability` for every initial entry or for none (then they share it equally)",
        ));
    }
    let mut out = Vec::with_capacity(docs.len());
    for (i, d) in docs.iter().enumerate() {
        let k = if docs.len() == 1 {
            key.clone()
        } else {
            key.index(i)
        };
        let default_modes = system.default_modes();
        let modes = discrete_value(
            &space.modes,
            &d.modes,
            &k.key("modes"),
            "mode",
            &default_modes,
        )?;
        let states = discrete_value(
            &space.components,
            &d.components,
            &k.key("components"),
            "component",
            &vec![0; space.components.len()],
        )?;
        let partitions = match (&d.state, &d.cell) {
            (Some(_), Some(_)) => {
                return Err(Problem::new(
                    k.key("cell"),
                    "give `state` (a point) or `cell` (a 1-based cell vector), not both",
                ));
            }
            (None, None) => {
                return Err(Problem::new(
                    k,
                    format!(
                        "give `state`, a point by variable name ({}), or `cell`, a 1-based vector of partitions",
                        variable_names(space)
                    ),
                ));
            }
            (Some(point), None) => {
                for name in point.keys() {
                    if !space.variables.iter().any(|v| &v.name == name) {
                        return Err(unknown_name(
                            k.key("state").key(name),
                            "variable",
                            name,
                            space.variables.iter().map(|v| v.name.as_str()),
                        ));
                    }
                }
                let mut partitions = Vec::with_capacity(space.variables.len());
                for v in &space.variables {
                    let Some(x) = point.get(&v.name) else {
                        return Err(Problem::new(
                            k.key("state"),
                            format!("the initial state gives no value for variable `{}`", v.name),
                        ));
                    };
                    match v.position(x.value) {
                        crate::space::Position::Cell(j) => partitions.push(j),
                        _ => {
                            return Err(Problem::new(
                                k.key("state").key(&v.name),
                                format!(
                                    "the initial {} = {} lies outside the variable's bounds [{}, {})",
                                    v.name, x.value, v.lower, v.upper
                                ),
                            ));
                        }
                    }
                }
                partitions
            }
            (None, Some(vector)) => {
                if vector.len() != space.variables.len() {
                    return Err(Problem::new(
                        k.key("cell"),
                        format!(
                            "gives {} indices; there are {} variables ({})",
                            vector.len(),
                            space.variables.len(),
                            variable_names(space)
                        ),
                    ));
                }
                let mut partitions = Vec::with_capacity(vector.len());
                for (j, (v, &n)) in space.variables.iter().zip(vector).enumerate() {
                    if n < 1 || n > i64::from(v.cells) {
                        return Err(Problem::new(
                            k.key("cell").index(j),
                            format!(
                                "variable `{}` has cells 1 to {}; the vector gives {n}",
                                v.name, v.cells
                            ),
                        ));
                    }
                    partitions.push((n - 1) as u32);
                }
                partitions
            }
        };
        let probability = match &d.probability {
            None => 1.0 / docs.len() as f64,
            Some(p) => {
                if !(p.value > 0.0 && p.value <= 1.0) {
                    return Err(Problem::new(
                        k.key("probability"),
                        format!("probability {} must lie in (0, 1]", p.value),
                    ));
                }
                p.value
            }
        };
        out.push((
            Cell {
                region: space.region_of(&partitions, &modes),
                config: space.config_of(&states),
            },
            probability,
        ));
    }
    let total: f64 = out.iter().map(|(_, p)| p).sum();
    if (total - 1.0).abs() > ROW_SUM_TOLERANCE {
        return Err(Problem::new(
            key,
            format!("the initial probabilities sum to {total}; they must sum to 1"),
        ));
    }
    Ok(out)
}

fn top_events(docs: &[TopEventDoc], space: &CellSpace) -> Result<Vec<TopEvent>, Problem> {
    let key = KeyPath::root().key("top_event");
    if docs.is_empty() {
        return Err(Problem::new(key, "no Top Event; add a [top_event] table"));
    }
    let mut names = HashSet::new();
    let mut out = Vec::with_capacity(docs.len());
    for (i, d) in docs.iter().enumerate() {
        let k = if docs.len() == 1 {
            key.clone()
        } else {
            key.index(i)
        };
        let name = d.name.clone().unwrap_or_else(|| {
            if docs.len() == 1 {
                "Top Event".to_string()
            } else {
                format!("Top Event {}", i + 1)
            }
        });
        if !names.insert(name.clone()) {
            return Err(Problem::new(
                k.key("name"),
                format!("a Top Event named `{name}` is already defined; names must be unique"),
            ));
        }
        let event = top_event(d, name, space, &k)?;
        if event.regular_cell_count() + event.sink_cell_count() == 0 {
            return Err(Problem::new(
                k,
                format!(
                    "Top Event `{}` selects no cell: no cell centre lies inside its bounds with an allowed configuration. A cell belongs to the event when its centre lies in the bounds",
                    event.name
                ),
            ));
        }
        out.push(event);
    }
    Ok(out)
}

fn allowed_set(
    dims: &[Discrete],
    given: &BTreeMap<String, Vec<String>>,
    key: &KeyPath,
    what: &str,
) -> Result<Vec<Vec<bool>>, Problem> {
    let mut sets: Vec<Vec<bool>> = dims.iter().map(|d| vec![true; d.values.len()]).collect();
    for (name, values) in given {
        let Some(i) = dims.iter().position(|d| &d.name == name) else {
            return Err(unknown_name(
                key.key(name),
                what,
                name,
                dims.iter().map(|d| d.name.as_str()),
            ));
        };
        if values.is_empty() {
            return Err(Problem::new(
                key.key(name),
                format!("the list of allowed values of {what} `{name}` is empty"),
            ));
        }
        let mut set = vec![false; dims[i].values.len()];
        for (j, value) in values.iter().enumerate() {
            let Some(v) = dims[i].index_of(value) else {
                return Err(unknown_name(
                    key.key(name).index(j),
                    &format!("value of {what} `{name}`"),
                    value,
                    dims[i].values.iter().map(String::as_str),
                ));
            };
            set[v as usize] = true;
        }
        sets[i] = set;
    }
    Ok(sets)
}

fn top_event(
    d: &TopEventDoc,
    name: String,
    space: &CellSpace,
    k: &KeyPath,
) -> Result<TopEvent, Problem> {
    let components = allowed_set(
        &space.components,
        &d.components,
        &k.key("components"),
        "component",
    )?;
    let modes = allowed_set(&space.modes, &d.modes, &k.key("modes"), "mode")?;
    let mut sinks = Vec::with_capacity(d.sinks.len());
    for (j, s) in d.sinks.iter().enumerate() {
        let names = space.sink_names();
        let Some(region) = space.sink_by_name(s) else {
            return Err(unknown_name(
                k.key("sinks").index(j),
                "sink",
                s,
                names.iter().map(String::as_str),
            ));
        };
        sinks.push(region);
    }
    let (partitions, bounds) = match &d.bounds {
        None => (None, None),
        Some(given) => {
            let mut bounds: Vec<(f64, f64)> =
                space.variables.iter().map(|v| (v.lower, v.upper)).collect();
            for (var, pair) in given {
                let kk = k.key("bounds").key(var);
                let Some(i) = space.variables.iter().position(|v| &v.name == var) else {
                    return Err(unknown_name(
                        kk,
                        "variable",
                        var,
                        space.variables.iter().map(|v| v.name.as_str()),
                    ));
                };
                let v = &space.variables[i];
                let [lo, hi] = pair.as_slice() else {
                    return Err(Problem::new(
                        kk,
                        format!(
                            "give the event bounds as [lower, upper]; found {} numbers",
                            pair.len()
                        ),
                    ));
                };
                let (lo, hi) = (lo.value, hi.value);
                if !(lo.is_finite() && hi.is_finite()) || lo > hi {
                    return Err(Problem::new(
                        kk,
                        format!(
                            "event bounds [{lo}, {hi}] of `{var}` must be finite with lower <= upper"
                        ),
                    ));
                }
                if lo < v.lower || hi > v.upper || lo >= v.upper || hi <= v.lower {
                    return Err(Problem::new(
                        kk,
                        format!(
                            "event bounds [{lo}, {hi}] of `{var}` lie outside the variable's bounds [{}, {}]; they must lie inside them",
                            v.lower, v.upper
                        ),
                    ));
                }
                bounds[i] = (lo, hi);
            }
            let ranges = TopEvent::centre_ranges(space, &bounds);
            let partitions = ranges.into_iter().collect::<Option<Vec<_>>>();
            (
                Some(partitions.unwrap_or_default()).filter(|p| !p.is_empty()),
                Some(bounds),
            )
        }
    };
    // A box in which some variable has no centre selects no regular cell.
    let partitions = partitions.filter(|p| p.len() == space.variables.len());
    Ok(TopEvent {
        name,
        partitions,
        bounds,
        modes,
        components,
        sinks,
    })
}

fn analysis(doc: &AnalysisDoc) -> Result<Analysis, Problem> {
    let key = KeyPath::root().key("analysis");
    if doc.depth < 1 || doc.depth > i64::from(u16::MAX) {
        return Err(Problem::new(
            key.key("depth"),
            format!(
                "depth {} is not valid; the search depth is a whole number of steps from 1 to {}",
                doc.depth,
                u16::MAX
            ),
        ));
    }
    let eps = doc.truncation.value;
    if !(eps > 0.0 && eps <= 1.0) {
        return Err(Problem::new(
            key.key("truncation"),
            format!("truncation {eps} must lie in (0, 1]"),
        ));
    }
    let cap = doc.node_cap.unwrap_or(DEFAULT_NODE_CAP as i64);
    if cap < 1 {
        return Err(Problem::new(
            key.key("node_cap"),
            format!("node_cap {cap} must be a whole number >= 1"),
        ));
    }
    let horizon = doc.horizon.unwrap_or(DEFAULT_HORIZON as i64);
    if !(1..=MAX_HORIZON as i64).contains(&horizon) {
        return Err(Problem::new(
            key.key("horizon"),
            format!(
                "horizon {horizon} is not valid; the chart's horizon is a whole number of steps from 1 to {MAX_HORIZON}"
            ),
        ));
    }
    Ok(Analysis {
        depth: doc.depth as usize,
        truncation: eps,
        node_cap: cap as u64,
        horizon: horizon as usize,
    })
}
