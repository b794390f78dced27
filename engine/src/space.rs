//! The cell space of semantics §1: the partitions of the continuous variables (equal cells, or
//! cells between listed boundaries), controller modes and component states, the dense
//! mixed-radix ids that number every cell, and their decoding.
//!
//! A cell is a *region* (the continuous partition plus the controller modes: what the simulator
//! acts on) paired with a *configuration* (the component states: what the failure matrices act
//! on). Regions include one sink per variable side and a numerical-failure sink. Indices are
//! 0-based in memory and printed 1-based, as the paper prints them.

use std::fmt;
use std::sync::Arc;

/// The most cells a variable with listed boundaries may have: its boundaries are held in memory
/// (8 bytes each), where equal cells are computed.
pub const MAX_LISTED_CELLS: u32 = 1 << 24;

/// One continuous variable, cut into `cells` partitions of `[lower, upper)`: equal ones, or the
/// cells between listed boundaries (`Variable::with_boundaries`). `lower`, `upper` and `cells`
/// always describe the partition; build a variable with its constructors so that they agree
/// with the boundaries.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Short name used in scenario keys (`x`, `u`).
    pub name: String,
    /// Name for people (`x-Pos`, `Fwd Vel.`); the name when none is given.
    pub label: String,
    /// Unit for display (`m/s`); may be empty.
    pub unit: String,
    pub lower: f64,
    pub upper: f64,
    pub cells: u32,
    /// The `cells + 1` boundaries of a non-uniform partition, `lower` first and `upper` last;
    /// `None` for equal cells, whose boundaries are computed.
    edges: Option<Arc<[f64]>>,
}

/// Why a list of boundaries is not a partition. Indices are 0-based.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PartitionError {
    #[error("a partition needs at least two boundaries; {0} given")]
    TooFew(usize),
    #[error("boundary {} is {value}; boundaries are finite numbers", index + 1)]
    NotFinite { index: usize, value: f64 },
    #[error(
        "boundary {} ({value}) is not greater than boundary {index} ({previous}); boundaries increase strictly",
        index + 1
    )]
    NotIncreasing {
        index: usize,
        previous: f64,
        value: f64,
    },
    #[error("{0} cells; a variable with listed boundaries has at most {MAX_LISTED_CELLS}")]
    TooMany(usize),
}
/// Where a value falls with respect to a variable's partition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Position {
    Below,
    /// 0-based partition index.
    Cell(u32),
    Above,
    /// NaN: no position at all.
    Undefined,
}

impl Variable {
    /// `cells` equal partitions of `[lower, upper)`, labelled by the name and without a unit.
    /// The caller checks `lower < upper` and `cells >= 1` (the scenario reader does).
    pub fn uniform(name: &str, lower: f64, upper: f64, cells: u32) -> Self {
        debug_assert!(lower < upper && cells >= 1);
        Self {
            name: name.to_string(),
            label: name.to_string(),
            unit: String::new(),
            lower,
            upper,
            cells,
            edges: None,
        }
    }

    /// The cells between consecutive `boundaries`: at least two, finite, strictly increasing.
    /// Kept as listed even where they happen to be equal (a list equal to a uniform grid
    /// partitions the same way and bins by search instead of arithmetic).
    pub fn with_boundaries(name: &str, boundaries: Vec<f64>) -> Result<Self, PartitionError> {
        check_boundaries(&boundaries)?;
        let n = boundaries.len();
        Ok(Self {
            name: name.to_string(),
            label: name.to_string(),
            unit: String::new(),
            lower: boundaries[0],
            upper: boundaries[n - 1],
            cells: (n - 1) as u32,
            edges: Some(boundaries.into()),
        })
    }

    /// The same partition with a label and a unit for people.
    pub fn labelled(mut self, label: &str, unit: &str) -> Self {
        self.label = label.to_string();
        self.unit = unit.to_string();
        self
    }

    /// The listed boundaries of a non-uniform partition; `None` for equal cells.
    pub fn listed_boundaries(&self) -> Option<&[f64]> {
        self.edges.as_deref()
    }

    /// Whether the cells are equal (computed boundaries).
    pub fn is_uniform(&self) -> bool {
        self.edges.is_none()
    }

    /// The `k`-th partition boundary, `0 <= k <= cells`. The end points are exactly `lower` and
    /// `upper`; binning and decoding both use these numbers, so a value equal to a printed
    /// boundary always lands in the upper cell.
    pub fn boundary(&self, k: u32) -> f64 {
        if let Some(edges) = &self.edges {
            return edges[k.min(self.cells) as usize];
        }
        if k == 0 {
            self.lower
        } else if k >= self.cells {
            self.upper
        } else {
            // Multiply before dividing: 600 · 123 / 150 is 492 exactly, where 600 · (123 / 150)
            // is 491.99999999999994.
            self.lower + (self.upper - self.lower) * f64::from(k) / f64::from(self.cells)
        }
    }

    /// The width of the equal cells; `None` when the cells are listed.
    pub fn uniform_width(&self) -> Option<f64> {
        self.is_uniform()
            .then(|| (self.upper - self.lower) / f64::from(self.cells))
    }

    /// The narrowest and the widest cell (the same for equal cells).
    pub fn width_range(&self) -> (f64, f64) {
        match &self.edges {
            None => {
                let w = (self.upper - self.lower) / f64::from(self.cells);
                (w, w)
            }
            Some(edges) => edges
                .windows(2)
                .map(|p| p[1] - p[0])
                .fold((f64::INFINITY, 0.0), |(lo, hi), w| (lo.min(w), hi.max(w))),
        }
    }

    /// The partition that holds `x` (`lower <= x < upper`), or the side it left by.
    pub fn position(&self, x: f64) -> Position {
        if x.is_nan() {
            return Position::Undefined;
        }
        if x < self.lower {
            return Position::Below;
        }
        if x >= self.upper {
            return Position::Above;
        }
        if let Some(edges) = &self.edges {
            // Boundaries at or below x: at least `lower`, at most every one but `upper`. A value
            // equal to a boundary counts it, so it lands in the upper cell.
            let at_or_below = edges.partition_point(|&b| b <= x);
            return Position::Cell((at_or_below - 1) as u32);
        }
        let width = (self.upper - self.lower) / f64::from(self.cells);
        let guess = ((x - self.lower) / width).floor();
        let mut j = if guess < 0.0 {
            0
        } else if guess >= f64::from(self.cells) {
            self.cells - 1
        } else {
            guess as u32
        };
        // The division may round across a boundary; settle against the boundaries themselves.
        while j > 0 && x < self.boundary(j) {
            j -= 1;
        }
        while j + 1 < self.cells && x >= self.boundary(j + 1) {
            j += 1;
        }
        Position::Cell(j)
    }

    /// `[lo, hi)` of the 0-based partition `j`.
    pub fn range(&self, j: u32) -> (f64, f64) {
        (self.boundary(j), self.boundary(j + 1))
    }

    pub fn centre(&self, j: u32) -> f64 {
        let (lo, hi) = self.range(j);
        0.5 * (lo + hi)
    }
}

fn check_boundaries(boundaries: &[f64]) -> Result<(), PartitionError> {
    if boundaries.len() < 2 {
        return Err(PartitionError::TooFew(boundaries.len()));
    }
    if boundaries.len() - 1 > MAX_LISTED_CELLS as usize {
        return Err(PartitionError::TooMany(boundaries.len() - 1));
    }
    for (index, &value) in boundaries.iter().enumerate() {
        if !value.is_finite() {
            return Err(PartitionError::NotFinite { index, value });
        }
        if index > 0 && value <= boundaries[index - 1] {
            return Err(PartitionError::NotIncreasing {
                index,
                previous: boundaries[index - 1],
                value,
            });
        }
    }
    Ok(())
}

/// A discrete dimension: a controller mode or a component, with named values.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Discrete {
    pub name: String,
    pub label: String,
    pub values: Vec<String>,
}

impl Discrete {
    pub fn len(&self) -> u32 {
        self.values.len() as u32
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    pub fn index_of(&self, value: &str) -> Option<u32> {
        self.values
            .iter()
            .position(|v| v == value)
            .map(|i| i as u32)
    }
}

/// Dense id of a region: the continuous partition and the controller modes, or a sink.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RegionId(pub u64);

/// Dense id of a configuration: one state per component.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ConfigId(pub u32);

/// A cell of the complete space: a region under a configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Cell {
    pub region: RegionId,
    pub config: ConfigId,
}

/// What kind of region an id names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RegionKind {
    /// Inside the bounds of every variable.
    Regular,
    /// Left variable `variable` through its lower (`above == false`) or upper bound.
    Sink { variable: usize, above: bool },
    /// The simulator returned NaN or infinity.
    NumericalFailure,
}

/// Name of a sink, as scenario files and reports spell it: `x.below`, `x.above`,
/// `numerical_failure`.
pub fn sink_name(space: &CellSpace, kind: RegionKind) -> Option<String> {
    match kind {
        RegionKind::Regular => None,
        RegionKind::Sink { variable, above } => Some(format!(
            "{}.{}",
            space.variables[variable].name,
            if above { "above" } else { "below" }
        )),
        RegionKind::NumericalFailure => Some(NUMERICAL_FAILURE.to_string()),
    }
}

pub const NUMERICAL_FAILURE: &str = "numerical_failure";

/// Errors in building a cell space.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SpaceError {
    #[error("the cell space has more than 2^64 cells")]
    Overflow,
}

/// The complete cell space: variables, modes, components, and the mixed-radix numbering.
#[derive(Debug, Clone, PartialEq)]
pub struct CellSpace {
    pub variables: Vec<Variable>,
    pub modes: Vec<Discrete>,
    pub components: Vec<Discrete>,
    /// Number of regular regions: product of the partitions and mode counts.
    regular_regions: u64,
    /// Number of configurations: product of the component state counts.
    configs: u32,
}

impl CellSpace {
    pub fn new(
        variables: Vec<Variable>,
        modes: Vec<Discrete>,
        components: Vec<Discrete>,
    ) -> Result<Self, SpaceError> {
        let mut regular: u64 = 1;
        for v in &variables {
            regular = regular
                .checked_mul(u64::from(v.cells))
                .ok_or(SpaceError::Overflow)?;
        }
        for m in &modes {
            regular = regular
                .checked_mul(u64::from(m.len()))
                .ok_or(SpaceError::Overflow)?;
        }
        let mut configs: u64 = 1;
        for c in &components {
            configs = configs
                .checked_mul(u64::from(c.len()))
                .ok_or(SpaceError::Overflow)?;
        }
        if configs > u64::from(u32::MAX) {
            return Err(SpaceError::Overflow);
        }
        let total_regions = regular
            .checked_add(2 * variables.len() as u64 + 1)
            .ok_or(SpaceError::Overflow)?;
        total_regions
            .checked_mul(configs)
            .ok_or(SpaceError::Overflow)?;
        Ok(Self {
            variables,
            modes,
            components,
            regular_regions: regular,
            configs: configs as u32,
        })
    }

    pub fn regular_regions(&self) -> u64 {
        self.regular_regions
    }

    /// Regular regions plus the sinks.
    pub fn total_regions(&self) -> u64 {
        self.regular_regions + self.sink_count()
    }

    /// Sinks: two per variable and one for numerical failure.
    pub fn sink_count(&self) -> u64 {
        2 * self.variables.len() as u64 + 1
    }

    pub fn configs(&self) -> u32 {
        self.configs
    }

    /// Regular cells: regular regions times configurations (the paper's `J × N`, with modes).
    pub fn regular_cells(&self) -> u64 {
        self.regular_regions * u64::from(self.configs)
    }

    /// Dense id of a whole cell, configuration most significant.
    pub fn cell_id(&self, cell: Cell) -> u64 {
        u64::from(cell.config.0) * self.total_regions() + cell.region.0
    }

    pub fn cell_from_id(&self, id: u64) -> Cell {
        let total = self.total_regions();
        Cell {
            region: RegionId(id % total),
            config: ConfigId((id / total) as u32),
        }
    }

    pub fn region_kind(&self, region: RegionId) -> RegionKind {
        if region.0 < self.regular_regions {
            return RegionKind::Regular;
        }
        let k = region.0 - self.regular_regions;
        let l = self.variables.len() as u64;
        if k < 2 * l {
            RegionKind::Sink {
                variable: (k / 2) as usize,
                above: k % 2 == 1,
            }
        } else {
            RegionKind::NumericalFailure
        }
    }

    pub fn sink_region(&self, kind: RegionKind) -> RegionId {
        match kind {
            RegionKind::Regular => panic!("a regular region is not a sink"),
            RegionKind::Sink { variable, above } => {
                RegionId(self.regular_regions + 2 * variable as u64 + u64::from(above))
            }
            RegionKind::NumericalFailure => {
                RegionId(self.regular_regions + 2 * self.variables.len() as u64)
            }
        }
    }

    /// Every sink region, in id order.
    pub fn sink_regions(&self) -> impl Iterator<Item = RegionId> + '_ {
        (self.regular_regions..self.total_regions()).map(RegionId)
    }

    /// Finds a sink by the name `sink_name` gives it.
    pub fn sink_by_name(&self, name: &str) -> Option<RegionId> {
        self.sink_regions()
            .find(|&r| sink_name(self, self.region_kind(r)).as_deref() == Some(name))
    }

    /// Every valid sink name, for error messages.
    pub fn sink_names(&self) -> Vec<String> {
        self.sink_regions()
            .filter_map(|r| sink_name(self, self.region_kind(r)))
            .collect()
    }

    /// Region of 0-based partition indices and mode values. Row-major: the last mode (or the
    /// last variable when there are no modes) varies fastest.
    pub fn region_of(&self, partitions: &[u32], modes: &[u32]) -> RegionId {
        debug_assert_eq!(partitions.len(), self.variables.len());
        debug_assert_eq!(modes.len(), self.modes.len());
        let mut id: u64 = 0;
        for (v, &j) in self.variables.iter().zip(partitions) {
            debug_assert!(j < v.cells);
            id = id * u64::from(v.cells) + u64::from(j);
        }
        for (m, &value) in self.modes.iter().zip(modes) {
            debug_assert!(value < m.len());
            id = id * u64::from(m.len()) + u64::from(value);
        }
        RegionId(id)
    }

    /// 0-based partition indices and mode values of a regular region.
    pub fn decode_region(&self, region: RegionId, partitions: &mut [u32], modes: &mut [u32]) {
        debug_assert!(region.0 < self.regular_regions);
        let mut id = region.0;
        for (m, slot) in self.modes.iter().zip(modes.iter_mut()).rev() {
            *slot = (id % u64::from(m.len())) as u32;
            id /= u64::from(m.len());
        }
        for (v, slot) in self.variables.iter().zip(partitions.iter_mut()).rev() {
            *slot = (id % u64::from(v.cells)) as u32;
            id /= u64::from(v.cells);
        }
    }

    /// The region a continuous state and modes fall in: the first variable outside its bounds
    /// names the sink; NaN or infinity in any variable is a numerical failure.
    pub fn locate(&self, state: &[f64], modes: &[u32]) -> RegionId {
        if state.iter().any(|x| !x.is_finite()) {
            return self.sink_region(RegionKind::NumericalFailure);
        }
        let mut id: u64 = 0;
        for (l, (v, &x)) in self.variables.iter().zip(state).enumerate() {
            match v.position(x) {
                Position::Cell(j) => id = id * u64::from(v.cells) + u64::from(j),
                Position::Below => {
                    return self.sink_region(RegionKind::Sink {
                        variable: l,
                        above: false,
                    });
                }
                Position::Above => {
                    return self.sink_region(RegionKind::Sink {
                        variable: l,
                        above: true,
                    });
                }
                Position::Undefined => return self.sink_region(RegionKind::NumericalFailure),
            }
        }
        for (m, &value) in self.modes.iter().zip(modes) {
            id = id * u64::from(m.len()) + u64::from(value);
        }
        RegionId(id)
    }

    pub fn config_of(&self, states: &[u32]) -> ConfigId {
        debug_assert_eq!(states.len(), self.components.len());
        let mut id: u32 = 0;
        for (c, &s) in self.components.iter().zip(states) {
            debug_assert!(s < c.len());
            id = id * c.len() + s;
        }
        ConfigId(id)
    }

    pub fn decode_config(&self, config: ConfigId, states: &mut [u32]) {
        let mut id = config.0;
        for (c, slot) in self.components.iter().zip(states.iter_mut()).rev() {
            *slot = id % c.len();
            id /= c.len();
        }
    }

    pub fn config_states(&self, config: ConfigId) -> Vec<u32> {
        let mut s = vec![0; self.components.len()];
        self.decode_config(config, &mut s);
        s
    }

    /// Decodes a cell for people and reports.
    pub fn describe(&self, cell: Cell) -> CellDescription {
        let components = self.config_states(cell.config);
        match self.region_kind(cell.region) {
            RegionKind::Regular => {
                let mut partitions = vec![0; self.variables.len()];
                let mut modes = vec![0; self.modes.len()];
                self.decode_region(cell.region, &mut partitions, &mut modes);
                CellDescription {
                    kind: RegionKind::Regular,
                    partitions,
                    modes,
                    components,
                }
            }
            kind => CellDescription {
                kind,
                partitions: Vec::new(),
                modes: Vec::new(),
                components,
            },
        }
    }

    /// The paper's cell vector, 1-based: partitions, then modes, then component states.
    /// Sinks have no partition vector; they print as their name.
    pub fn vector(&self, cell: Cell) -> CellVector {
        CellVector(self.describe(cell), self.sink_label(cell.region))
    }

    fn sink_label(&self, region: RegionId) -> Option<String> {
        sink_name(self, self.region_kind(region))
    }

    /// Centre of a regular region's continuous box.
    pub fn centre(&self, partitions: &[u32]) -> Vec<f64> {
        self.variables
            .iter()
            .zip(partitions)
            .map(|(v, &j)| v.centre(j))
            .collect()
    }

    /// Parses a 1-based cell vector (`[4 1 1 122 1 1 1]`, commas or spaces) into a regular cell.
    pub fn parse_vector(&self, text: &str) -> Result<Cell, String> {
        let inner = text.trim().trim_start_matches('[').trim_end_matches(']');
        let numbers: Result<Vec<u64>, _> = inner
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .map(str::parse::<u64>)
            .collect();
        let numbers = numbers.map_err(|_| format!("`{text}` is not a list of whole numbers"))?;
        let expected = self.variables.len() + self.modes.len() + self.components.len();
        if numbers.len() != expected {
            return Err(format!(
                "a cell vector has {expected} numbers here ({} variables, {} modes, {} components); `{text}` has {}",
                self.variables.len(),
                self.modes.len(),
                self.components.len(),
                numbers.len()
            ));
        }
        let mut partitions = Vec::with_capacity(self.variables.len());
        for (v, &n) in self.variables.iter().zip(&numbers) {
            if n < 1 || n > u64::from(v.cells) {
                return Err(format!(
                    "variable `{}` has cells 1 to {}; the vector gives {n}",
                    v.name, v.cells
                ));
            }
            partitions.push((n - 1) as u32);
        }
        let mut modes = Vec::with_capacity(self.modes.len());
        for (m, &n) in self
            .modes
            .iter()
            .zip(&numbers[self.variables.len()..self.variables.len() + self.modes.len()])
        {
            if n < 1 || n > u64::from(m.len()) {
                return Err(format!(
                    "mode `{}` has values 1 to {}; the vector gives {n}",
                    m.name,
                    m.len()
                ));
            }
            modes.push((n - 1) as u32);
        }
        let mut states = Vec::with_capacity(self.components.len());
        for (c, &n) in self
            .components
            .iter()
            .zip(&numbers[self.variables.len() + self.modes.len()..])
        {
            if n < 1 || n > u64::from(c.len()) {
                return Err(format!(
                    "component `{}` has states 1 to {}; the vector gives {n}",
                    c.name,
                    c.len()
                ));
            }
            states.push((n - 1) as u32);
        }
        Ok(Cell {
            region: self.region_of(&partitions, &modes),
            config: self.config_of(&states),
        })
    }
}

/// A cell decoded into its 0-based parts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CellDescription {
    pub kind: RegionKind,
    /// 0-based partition per variable (empty for sinks).
    pub partitions: Vec<u32>,
    /// 0-based mode values (empty for sinks).
    pub modes: Vec<u32>,
    /// 0-based component states.
    pub components: Vec<u32>,
}

impl CellDescription {
    /// The 1-based vector the paper prints; for sinks only the component states.
    pub fn one_based(&self) -> Vec<u64> {
        self.partitions
            .iter()
            .chain(&self.modes)
            .chain(&self.components)
            .map(|&i| u64::from(i) + 1)
            .collect()
    }
}

/// Displays like the paper: `[4 1 1 122 1 1 1]`; a sink as `[x.above | 1]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CellVector(pub CellDescription, Option<String>);

impl fmt::Display for CellVector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.0.one_based().iter().map(ToString::to_string).collect();
        match &self.1 {
            None => write!(f, "[{}]", parts.join(" ")),
            Some(name) if parts.is_empty() => write!(f, "[{name}]"),
            Some(name) => write!(f, "[{name} | {}]", parts.join(" ")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(name: &str, lower: f64, upper: f64, cells: u32) -> Variable {
        Variable::uniform(name, lower, upper, cells)
    }

    #[test]
    fn boundaries_land_in_the_upper_cell() {
        let v = var("x", 0.0, 1.0, 10);
        for k in 0..10 {
            assert_eq!(v.position(v.boundary(k)), Position::Cell(k), "boundary {k}");
        }
        assert_eq!(v.position(1.0), Position::Above);
        assert_eq!(v.position(-1e-300), Position::Below);
        assert_eq!(v.position(f64::NAN), Position::Undefined);
        // 0.3 / 0.1 rounds to 2.999...; the boundary 0.3 still starts cell 4 (1-based).
        assert_eq!(v.boundary(3), 0.3);
        assert_eq!(v.position(0.3), Position::Cell(3));
    }

    #[test]
    fn listed_boundaries_bin_by_search() {
        let v = Variable::with_boundaries("u", vec![0.0, 0.5, 4.0, 8.0, 20.0]).unwrap();
        assert_eq!((v.lower, v.upper, v.cells), (0.0, 20.0, 4));
        assert_eq!(v.range(1), (0.5, 4.0));
        assert_eq!(v.centre(0), 0.25);
        assert_eq!(v.width_range(), (0.5, 12.0));
        assert_eq!(v.uniform_width(), None);
        for (x, cell) in [
            (0.0, 0),
            (0.49, 0),
            (0.5, 1),
            (3.999, 1),
            (4.0, 2),
            (19.9, 3),
        ] {
            assert_eq!(v.position(x), Position::Cell(cell), "{x}");
        }
        assert_eq!(v.position(20.0), Position::Above);
        assert_eq!(v.position(-0.0), Position::Cell(0));
        assert_eq!(v.position(0.0f64.next_down()), Position::Below);
        assert_eq!(v.position(f64::NAN), Position::Undefined);
    }

    #[test]
    fn bad_boundary_lists_are_refused() {
        let e = |b: Vec<f64>| Variable::with_boundaries("x", b).unwrap_err().to_string();
        assert_eq!(
            e(vec![1.0]),
            "a partition needs at least two boundaries; 1 given"
        );
        assert_eq!(
            e(vec![0.0, 2.0, 2.0]),
            "boundary 3 (2) is not greater than boundary 2 (2); boundaries increase strictly"
        );
        assert_eq!(
            e(vec![0.0, f64::INFINITY]),
            "boundary 2 is inf; boundaries are finite numbers"
        );
    }

    #[test]
    fn paper_vector_prints_one_based() {
        let vars = vec![
            var("u", 0.0, 20.0, 5),
            var("v", -5.0, 5.0, 1),
            var("r", -0.5, 0.5, 1),
            var("x", 0.0, 600.0, 150),
            var("y", -6.0, 6.0, 1),
            var("psi", -1.0, 1.0, 1),
        ];
        let brake = Discrete {
            name: "brake".into(),
            label: "Brake State".into(),
            values: vec!["Normal".into(), "Minor".into(), "Major".into()],
        };
        let space = CellSpace::new(vars, vec![], vec![brake]).unwrap();
        // 14 m/s at x = 489 m: u cell 4 of [12,16), x cell 123 of [488, 492) (1-based).
        let region = space.locate(&[14.0, 0.0, 0.0, 489.0, 0.0, 0.0], &[]);
        let cell = Cell {
            region,
            config: ConfigId(0),
        };
        assert_eq!(space.vector(cell).to_string(), "[4 1 1 123 1 1 1]");
        assert_eq!(space.parse_vector("[4 1 1 123 1 1 1]").unwrap(), cell);
        assert_eq!(space.regular_cells(), 5 * 150 * 3);
        let sink = space.locate(&[14.0, 0.0, 0.0, 600.0, 0.0, 0.0], &[]);
        assert_eq!(
            space
                .vector(Cell {
                    region: sink,
                    config: ConfigId(2)
                })
                .to_string(),
            "[x.above | 3]"
        );
    }
}
