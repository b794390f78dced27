//! The simulators: the `System` trait (one deterministic step of length `dt`) and the registry
//! that builds a system from its `[system]` table in a scenario.
//!
//! A system owns its controller modes (they are part of its state machine), reads its own
//! parameters, and may look up the scenario's variables and components by name.

pub mod agv;
pub mod drift;
pub mod footprint;
pub mod tank;

use std::path::Path;
use std::sync::Arc;

use serde::de::DeserializeOwned;

use crate::scenario::source::{KeyPath, Problem, humanize_serde_message};
use crate::space::{Discrete, Variable};
use crate::system::footprint::{EditReach, Footprint};

/// Sample points of one cell, laid out as structure of arrays so that a system can advance
/// them together: `state[d * lanes + i]` is variable `d` of point `i`.
#[derive(Debug, Clone, Default)]
pub struct SampleBatch {
    pub lanes: usize,
    pub dimension: usize,
    pub state: Vec<f64>,
    pub modes: Vec<u32>,
    pub mode_count: usize,
}

impl SampleBatch {
    pub fn new(dimension: usize, mode_count: usize, lanes: usize) -> Self {
        Self {
            lanes,
            dimension,
            state: vec![0.0; dimension * lanes],
            modes: vec![0; mode_count * lanes],
            mode_count,
        }
    }

    /// Resizes to `lanes` points, keeping the capacity.
    pub fn resize(&mut self, lanes: usize) {
        self.lanes = lanes;
        self.state.resize(self.dimension * lanes, 0.0);
        self.modes.resize(self.mode_count * lanes, 0);
    }

    pub fn get(&self, d: usize, i: usize) -> f64 {
        self.state[d * self.lanes + i]
    }

    pub fn set(&mut self, d: usize, i: usize, x: f64) {
        self.state[d * self.lanes + i] = x;
    }

    pub fn mode(&self, k: usize, i: usize) -> u32 {
        self.modes[k * self.lanes + i]
    }

    pub fn set_mode(&mut self, k: usize, i: usize, m: u32) {
        self.modes[k * self.lanes + i] = m;
    }
}

/// Advances the points of a batch one by one through `System::step`.
pub fn step_each<S: System + ?Sized>(
    system: &S,
    dt: f64,
    batch: &mut SampleBatch,
    components: &[u32],
) {
    let mut x = vec![0.0; batch.dimension];
    let mut m = vec![0u32; batch.mode_count];
    for i in 0..batch.lanes {
        for (d, slot) in x.iter_mut().enumerate() {
            *slot = batch.get(d, i);
        }
        for (k, slot) in m.iter_mut().enumerate() {
            *slot = batch.mode(k, i);
        }
        system.step(dt, &mut x, &mut m, components);
        for (d, &value) in x.iter().enumerate() {
            batch.set(d, i, value);
        }
        for (k, &value) in m.iter().enumerate() {
            batch.set_mode(k, i, value);
        }
    }
}

/// How the sample points of a cell are advanced: together, as the system's batched step does
/// (the default), or one by one through `System::step`. Both give the same end states bit for
/// bit; the benchmarks time one against the other in one process.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub enum Stepping {
    #[default]
    Batched,
    PointByPoint,
}

/// A deterministic simulator of the dynamic system.
///
/// `step` advances a continuous state (in scenario variable order) and the controller modes by
/// `dt` seconds under fixed component states (0-based, in scenario component order). It must be
/// a pure function of its arguments: the Markov property rests on it. A state that leaves the
/// variable bounds or becomes NaN is fine: the map sends it to a sink.
pub trait System: Send + Sync + std::any::Any {
    /// The kind name scenarios use (`drift`, `agv`, `tank`).
    fn kind(&self) -> &'static str;

    /// Controller modes, in the order they appear in cell vectors after the variables.
    fn modes(&self) -> &[Discrete] {
        &[]
    }

    /// Mode values a scenario's initial state starts in when it names none.
    fn default_modes(&self) -> Vec<u32> {
        vec![0; self.modes().len()]
    }

    fn step(&self, dt: f64, state: &mut [f64], modes: &mut [u32], components: &[u32]);

    /// Advances every point of a batch. The default steps them one by one; a system whose step
    /// vectorises over points overrides it (the same end states as `step`, bit for bit).
    fn step_batch(&self, dt: f64, batch: &mut SampleBatch, components: &[u32]) {
        step_each(self, dt, batch, components);
    }

    /// Advances a batch as `step_batch` does (to the same bits), together or point by point as
    /// `stepping` says, while recording in `footprint`
    /// what the step's outcome depended on (see `footprint`). Returns false, having done
    /// nothing, when the system does not trace its steps; then every edit of its parameters
    /// re-simulates every cell.
    fn step_batch_traced(
        &self,
        _dt: f64,
        _batch: &mut SampleBatch,
        _components: &[u32],
        _footprint: &mut Footprint,
        _stepping: Stepping,
    ) -> bool {
        false
    }

    /// Whether `step_batch_traced` records footprints (and `edit_reach` reads them). A map of a
    /// system that records none is built and cached without them.
    fn records_footprints(&self) -> bool {
        false
    }

    /// Which cells an edit from `before` (the system a map was built with) to `self` can
    /// change, judged from their footprints, conservatively; `None`: every cell.
    fn edit_reach(&self, _before: &dyn System) -> Option<EditReach> {
        None
    }

    /// Everything that determines the system's steps, resolved (parameters read from files
    /// included), as text: two systems with the same fingerprint step alike. It is part of a
    /// map's identity, so a system whose fingerprint left out a parameter would reuse stale
    /// cached maps; there is no default for that reason (a system without parameters says
    /// so with its kind).
    fn fingerprint(&self) -> String;

    /// Integrator steps one sample point takes per time step `dt`, for a system that
    /// integrates (benchmarks report steps per second).
    fn steps_per_sample(&self, _dt: f64) -> Option<u64> {
        None
    }

    /// The controller's regime in a state, as a person names it ("Light brake"): the discrete
    /// decision its rules make there, which the scenario classes split a region by. `None`:
    /// the system has no such decision beyond its modes.
    fn regime(&self, _state: &[f64], _modes: &[u32], _components: &[u32]) -> Option<String> {
        None
    }

    /// Facts about a state worth showing beside a cell (for a controller: the mode its rules
    /// would choose there), as `(what, value)` pairs.
    fn annotate(
        &self,
        _state: &[f64],
        _modes: &[u32],
        _components: &[u32],
    ) -> Vec<(String, String)> {
        Vec::new()
    }
}

/// What a system may know of the scenario when it is built.
#[derive(Debug, Clone, Copy)]
pub struct SystemContext<'a> {
    pub variables: &'a [Variable],
    pub components: &'a [Discrete],
    /// The time step in seconds.
    pub dt: f64,
    /// Directory of the scenario file, for parameter files it names.
    pub base_dir: &'a Path,
}

impl SystemContext<'_> {
    /// The scenario's component names, quoted, for messages (`none` when there are none).
    pub fn component_names(&self) -> String {
        let names: Vec<String> = self
            .components
            .iter()
            .map(|c| format!("`{}`", c.name))
            .collect();
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    }
}

/// Every system kind a scenario may name.
pub const KINDS: &[&str] = &["drift", "agv", "tank"];

/// Builds the system a scenario's `[system]` table describes. Problems are reported with key
/// paths under `system`.
pub fn build(table: &toml::Table, ctx: &SystemContext<'_>) -> Result<Arc<dyn System>, Problem> {
    let base = KeyPath::root().key("system");
    let kind = match table.get("kind") {
        Some(toml::Value::String(k)) => k.as_str(),
        Some(_) => {
            return Err(Problem::new(
                base.key("kind"),
                format!(
                    "expected a string naming the system (one of {})",
                    kinds_list()
                ),
            ));
        }
        None => {
            return Err(Problem::new(
                base.key("kind"),
                format!(
                    "missing key `kind`: name the system (one of {})",
                    kinds_list()
                ),
            ));
        }
    };
    let mut params = table.clone();
    params.remove("kind");
    match kind {
        "drift" => Ok(Arc::new(drift::Drift::build(params, ctx)?)),
        "agv" => Ok(Arc::new(agv::Agv::build(params, ctx)?)),
        "tank" => Ok(Arc::new(tank::Tank::build(params, ctx)?)),
        other => {
            let hint = match crate::scenario::source::nearest(other, KINDS.iter().copied()) {
                Some(best) => format!("; did you mean `{best}`?"),
                None => String::new(),
            };
            Err(Problem::new(
                base.key("kind"),
                format!("unknown system `{other}`{hint} (valid: {})", kinds_list()),
            ))
        }
    }
}

fn kinds_list() -> String {
    KINDS
        .iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Reads a system's parameter table into its serde type, reporting problems under `system`.
pub fn parse_params<T: DeserializeOwned>(table: toml::Table) -> Result<T, Problem> {
    let value = toml::Value::Table(table);
    serde_path_to_error::deserialize(value).map_err(|e| {
        let key = KeyPath::root()
            .key("system")
            .join(&KeyPath::from_serde(e.path()));
        Problem::new(key, humanize_serde_message(&e.inner().to_string()))
    })
}
