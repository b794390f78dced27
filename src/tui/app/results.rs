//! The results on screen and what they were computed with. A finished analysis is kept with
//! the map and the model it was computed on, and everything drawn from it (tree, Detail,
//! grid, chart, export) is read through those, never through a newer map: a map build that
//! finishes while the old tree is on screen cannot make the tree read its states through the
//! wrong table. Until the new analysis lands, the old results are shown marked stale.

use std::sync::Arc;

use super::{Edit, curve};
use ccmt_engine::analysis::Analysis;
use ccmt_engine::bpa::BpaParams;
use ccmt_engine::bpa::{ROOT, Tree};
use ccmt_engine::components::StepMatrix;
use ccmt_engine::map::Map;
use ccmt_engine::map::MapIdentity;
use ccmt_engine::model::Model;
use ccmt_engine::truncation::Truncation;

/// Everything an analysis depends on: the map's identity, the component matrices, the BPA's
/// settings, the chart's horizon and the mission time. Equal keys give equal analyses.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisKey {
    pub map: MapIdentity,
    pub matrices: Vec<StepMatrix>,
    pub params: BpaParams,
    pub horizon: usize,
    pub mission_steps: usize,
}

impl AnalysisKey {
    pub fn of(model: &Model, identity: &MapIdentity, event: usize) -> Self {
        Self {
            map: identity.clone(),
            matrices: model.components.iter().map(|c| c.matrix.clone()).collect(),
            params: model.bpa_params(event),
            horizon: model.analysis.horizon,
            mission_steps: model.analysis.mission_steps,
        }
    }
}

/// The scenario as it was when an analysis started: what exports record.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// "drift · modified: dt 0.5".
    pub label: String,
    pub edits: Vec<Edit>,
    /// The scenario's text with the edits.
    pub text: String,
}

/// A finished analysis with its own map and model.
#[derive(Clone)]
pub struct Results {
    pub analysis: Arc<Analysis>,
    /// The map the analysis was computed on.
    pub map: Arc<Map>,
    /// The model the analysis was computed for (names, component matrices, Top Events).
    pub model: Arc<Model>,
    /// What the analysis depends on; the results are current while it equals the model's.
    pub key: AnalysisKey,
    /// The design the analysis was started for.
    pub design: Arc<Design>,
    /// The headline figures, computed once.
    pub figures: Arc<Figures>,
    /// Per node: whether its sequence has a component change between two of its cells.
    pub with_change: Arc<Vec<bool>>,
}

impl Results {
    pub fn new(
        analysis: Analysis,
        map: Arc<Map>,
        model: Arc<Model>,
        key: AnalysisKey,
        design: Design,
    ) -> Self {
        let with_change = sequences_with_change(&analysis.tree, &map);
        let figures = Figures::of(&analysis, &model, &with_change);
        Self {
            analysis: Arc::new(analysis),
            map,
            model,
            key,
            design: Arc::new(design),
            figures: Arc::new(figures),
            with_change: Arc::new(with_change),
        }
    }
}

impl std::fmt::Debug for Results {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Results")
            .field("nodes", &self.analysis.tree.nodes.len())
            .field("cells_mapped", &self.map.stats.cells_mapped)
            .field("model", &self.model.name)
            .finish_non_exhaustive()
    }
}

/// Whether the step out of `node` (towards the Top Event) changes a component's state.
pub fn step_changes_component(tree: &Tree, map: &Map, node: u32) -> bool {
    let n = &tree.nodes[node as usize];
    n.parent != ROOT
        && map.state_cell(n.state as usize).config
            != map
                .state_cell(tree.nodes[n.parent as usize].state as usize)
                .config
}

/// Per node: whether some step of its sequence (from the node to the Top Event) changes a
/// component's state. Parents come before their children in the tree.
pub fn sequences_with_change(tree: &Tree, map: &Map) -> Vec<bool> {
    let mut out = vec![false; tree.nodes.len()];
    for (i, n) in tree.nodes.iter().enumerate() {
        if n.parent == ROOT {
            continue;
        }
        let parent = &tree.nodes[n.parent as usize];
        let changes =
            map.state_cell(n.state as usize).config != map.state_cell(parent.state as usize).config;
        out[i] = changes || out[n.parent as usize];
    }
    out
}

/// What a design comes to, for the header, the chart and the comparison of a pinned
/// reference against the current design.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    pub event: String,
    pub depth: usize,
    pub truncation: Truncation,
    pub nodes: usize,
    /// Nodes whose sequence has a component change (what `ccmt run --with-events` lists).
    pub fault_sequences: usize,
    /// The probability of entering the Top Event within the mission time through the kept
    /// fault sequences, each history counted once (weights, semantics §8).
    pub fault_weight: f64,
    /// `P(Top Event within the mission time)` by forward evolution.
    pub p_mission: f64,
    pub mission_steps: usize,
    /// Share of `p_mission` the kept depth-1 nodes carry.
    pub coverage: f64,
    /// `P(Top Event by step k)` for k = 0 … horizon.
    pub curve: Vec<f64>,
}

impl Figures {
    pub fn of(analysis: &Analysis, model: &Model, with_change: &[bool]) -> Self {
        let w = &analysis.weights;
        Self {
            event: model.top_events[analysis.params.event].name.clone(),
            depth: analysis.params.depth,
            truncation: analysis.params.truncation,
            nodes: analysis.tree.nodes.len(),
            fault_sequences: with_change.iter().filter(|&&c| c).count(),
            fault_weight: w.coverage.kept_with_component_events,
            p_mission: w.coverage.exact,
            mission_steps: w.mission_steps,
            coverage: w.coverage.fraction(),
            curve: curve(analysis),
        }
    }

    /// `P(Top Event by the last step of the chart)`.
    pub fn p_horizon(&self) -> f64 {
        self.curve.last().copied().unwrap_or(0.0)
    }
}

/// A design pinned for comparison: its figures are copied when pinned, so that later edits,
/// rebuilds and analyses leave it as it was.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// The scenario's name and its edits at the time ("drift · modified: dt 0.5").
    pub label: String,
    pub key: AnalysisKey,
    pub figures: Arc<Figures>,
}
