//! A checked scenario turned into engine objects: the system, the cell space, the component
//! matrices and their product `h`, the quadrature, the initial distribution, the Top Events
//! and the analysis settings. Every check names the key at fault and what would be valid; one
//! file per section of a scenario.

mod analysis;
mod classes;
mod component;
mod document;
mod initial;
mod map;
mod memory;
mod names;
mod quadrature;
mod time;
mod top_event;
mod variables;

use std::path::Path;
use std::sync::Arc;

pub use analysis::{
    DEFAULT_HORIZON, DEFAULT_NODE_CAP, MAX_HORIZON, check_depth, check_mission,
    check_truncation_rule,
};
pub use classes::{Bins, ClassSettings, MAX_CLASS_BINS};
pub use memory::{MemoryEstimate, estimate_memory};
pub use quadrature::MAX_SAMPLES_PER_CELL;
pub use time::{Span, TimeUnit};

use crate::components::{ConfigTransitions, StepMatrix};
use crate::map::{Extent, MapIdentity, MapRequest, Quadrature};
use crate::scenario::doc::{ExtentDoc, ScenarioDoc};
use crate::scenario::source::{KeyPath, Problem};
use crate::scenario::{ParsedScenario, ScenarioError};
use crate::space::{Cell, CellSpace};
use crate::system::{self, System, SystemContext};
use crate::topevent::TopEvent;
use crate::truncation::Truncation;

/// Reads, parses and checks a scenario file into a model.
pub fn load(path: &Path) -> Result<Model, ScenarioError> {
    load_parsed(path).map(|(_, model)| model)
}

/// Reads, parses and checks a scenario file: the document (for what only it says, such as
/// the exact initial point) and the model.
pub fn load_parsed(path: &Path) -> Result<(ParsedScenario, Model), ScenarioError> {
    let text = crate::scenario::read_text(path)?;
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let parsed = crate::scenario::parse(&path.display().to_string(), &text, &base)?;
    let model = Model::from_parsed(&parsed)?;
    Ok((parsed, model))
}

/// How a component's matrix was given, for reports and for rebuilding it from other values.
#[derive(Debug, Clone, PartialEq)]
pub enum MatrixSource {
    /// Per-step probabilities; per row, the column given as `"rest"`, if any.
    PerStep { rest: Vec<Option<usize>> },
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
    /// The entries whose values are uncertain (an error factor or bounds), in row order.
    pub uncertain: Vec<Uncertain>,
}

pub use component::{FailureLaw, Uncertain};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Analysis {
    pub depth: usize,
    pub truncation: Truncation,
    pub node_cap: u64,
    /// Steps of forward evolution the explorer's chart shows.
    pub horizon: usize,
    /// The mission time `T` of the weights, in steps: a sequence's weight is the probability
    /// of entering the Top Event through it within `T` steps of the start.
    pub mission_steps: usize,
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
    /// How the fault terms are gathered into scenario classes (`[analysis.classes]`).
    pub classes: ClassSettings,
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
        let (dt, time_unit) = time::time_step(doc)?;
        let variables = variables::variables(&doc.variables)?;
        let component_dims = component::component_dimensions(&doc.components)?;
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
            .map(|(i, c)| component::component(c, &root.key("components").index(i), dt))
            .collect::<Result<Vec<_>, _>>()?;
        let space = CellSpace::new(variables, modes, component_dims).map_err(|_| {
            Problem::new(
                root.key("variables"),
                "the number of cells (partitions × modes × component states) overflows 64 bits; use fewer cells",
            )
        })?;
        let quadrature = quadrature::quadrature(&doc.quadrature, &space)?;
        let extent = match doc.map.extent {
            None | Some(ExtentDoc::Reachable) => Extent::Reachable,
            Some(ExtentDoc::Full) => Extent::Full,
        };
        if extent == Extent::Full {
            memory::check_memory(&space, &quadrature)?;
        }
        let initial = initial::initial(&doc.initial.0, &space, system.as_ref())?;
        let top_events = top_event::top_events(&doc.top_event.0, &space)?;
        let analysis = analysis::analysis(&doc.analysis, dt, time_unit)?;
        let classes = classes::classes(
            doc.analysis.classes.as_ref(),
            &space.variables,
            dt,
            time_unit,
        )?;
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
            classes,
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

    /// Everything that determines this model's map `g`. A front end computes it once per
    /// change of the model and compares it with the identity its map was built for.
    pub fn map_identity(&self) -> MapIdentity {
        MapIdentity::of(&self.map_request())
    }
}

fn default_name(origin: &str) -> String {
    std::path::Path::new(origin)
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "scenario".to_string())
}
