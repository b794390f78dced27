//! The analysis pipeline, in one place: a model on its map gives the chain; the chain the BPA's
//! tree from a Top Event (semantics §5); the tree its weights from the initial state (§8); and,
//! on the same chain, forward evolution (§6), first passage, the importance of each component
//! event (§9), the sampled uncertainty of the failure data and the confirmation by the
//! continuous system (§10). `ccmt run`, `ccmt refine`, `ccmt bench` and the explorer all go
//! through it, so that the chain and the BPA's parameters are derived from a model in one
//! place, and a setting added to the analysis is added here once.

use std::sync::atomic::AtomicBool;

use crate::bpa::{self, Arena, BpaParams, Stop, Tree};
use crate::classes::{self, ClassError, ClassReport, ClassSpec, MemberSettings};
use crate::confirm::{self, ConfirmError, ConfirmRequest, ConfirmResult};
use crate::importance::{self, ImportanceError, ImportanceTable};
use crate::map::Map;
use crate::markov::{Chain, ChainError, ForwardStep};
use crate::model::Model;
use crate::truncation::TruncationRule;
use crate::uncertainty::{self, Uncertainty, UncertaintyError, UncertaintyRequest};
use crate::weight::{self, WeightError, Weights};

impl Model {
    /// The Markov chain of this model on `map`: the map's `g` with the model's component
    /// transitions and Top Events. Refused when the transitions reach a cell the map never
    /// simulated.
    pub fn chain<'a>(&'a self, map: &'a Map) -> Result<Chain<'a>, ChainError> {
        Chain::new(map, &self.transitions, &self.top_events)
    }

    /// The BPA's parameters of this scenario's `[analysis]` for its Top Event `event`.
    pub fn bpa_params(&self, event: usize) -> BpaParams {
        let a = self.analysis;
        BpaParams {
            event,
            depth: a.depth,
            truncation: a.truncation,
            node_cap: a.node_cap,
        }
    }
}

/// One analysis of a model on its map: the chain, the BPA's parameters and the mission time
/// the weights and the importance are taken over. Each step of the pipeline is a method, so
/// that a front end computes what it shows and nothing else, every step on the same chain.
pub struct Pipeline<'a> {
    pub model: &'a Model,
    pub chain: Chain<'a>,
    pub params: BpaParams,
    /// The mission time `T` in steps.
    pub mission_steps: usize,
}

impl<'a> Pipeline<'a> {
    pub fn new(
        model: &'a Model,
        map: &'a Map,
        params: BpaParams,
        mission_steps: usize,
    ) -> Result<Self, ChainError> {
        Ok(Self {
            model,
            chain: model.chain(map)?,
            params,
            mission_steps,
        })
    }

    /// The BPA's tree (`cancel` is checked every 4096 nodes; a cancelled tree says so in its
    /// `stop`). The cumulative visits of every depth come with it where they fit
    /// (`Pipeline::visits`): a truncation by weight needs them, and by path they give the
    /// weight the truncation pruned per depth.
    pub fn search(&self, cancel: Option<&AtomicBool>) -> Tree {
        match self.visits(cancel) {
            Visits::Given(v) => bpa::search_in(
                &self.chain,
                self.params,
                Some(&v),
                cancel,
                &mut Arena::default(),
            ),
            Visits::Cancelled => Tree::stopped(self.params, Stop::Cancelled),
            Visits::TooLarge(bytes) if self.by_weight() => {
                Tree::stopped(self.params, Stop::VisitsTooLarge { bytes })
            }
            Visits::TooLarge(_) => bpa::search(&self.chain, self.params, cancel),
        }
    }

    fn by_weight(&self) -> bool {
        self.params.truncation.rule() == TruncationRule::Weight
    }

    /// The cumulative visits `V_{T−d}` of every depth `d` of the search (`Chain::
    /// cumulative_visits`), when they fit: a quarter of the memory this process may use for a
    /// truncation by weight, which needs them; 256 MiB by path, where they only report.
    pub fn visits(&self, cancel: Option<&AtomicBool>) -> Visits {
        let bytes = (self.params.depth as u64)
            .saturating_mul(self.chain.state_count() as u64)
            .saturating_mul(8);
        let limit = if self.by_weight() {
            crate::resources::memory_limit().map_or(u64::MAX, |l| l.bytes / 4)
        } else {
            256 << 20
        };
        if bytes > limit {
            return Visits::TooLarge(bytes);
        }
        match self.chain.cumulative_visits(
            &self.model.initial,
            self.mission_steps,
            self.params.depth,
            cancel,
        ) {
            Some(v) => Visits::Given(v),
            None => Visits::Cancelled,
        }
    }

    /// The weights of `tree`'s nodes from the initial state within the mission time.
    pub fn weigh(&self, tree: &Tree, cancel: Option<&AtomicBool>) -> Result<Weights, WeightError> {
        weight::weigh(
            &self.chain,
            tree,
            &self.model.initial,
            self.mission_steps,
            cancel,
        )
    }

    /// The importance of every component event for the Top Event within the mission time.
    pub fn importance(
        &self,
        cancel: Option<&AtomicBool>,
    ) -> Result<ImportanceTable, ImportanceError> {
        let matrices: Vec<_> = self
            .model
            .components
            .iter()
            .map(|c| c.matrix.clone())
            .collect();
        importance::importance(
            &self.chain,
            &self.model.space,
            &matrices,
            &self.model.initial,
            self.params.event,
            self.mission_steps,
            cancel,
        )
    }

    /// Forward evolution from the initial distribution for `steps` steps (fewer when
    /// cancelled).
    pub fn forward(&self, steps: usize, cancel: Option<&AtomicBool>) -> Vec<ForwardStep> {
        self.chain.forward_until(&self.model.initial, steps, cancel)
    }

    /// Per chain state, the probability of entering the Top Event within `K` steps (the sum
    /// of the first-passage probabilities).
    pub fn reach(&self) -> Vec<f64> {
        let passage = self
            .chain
            .first_passage(self.params.event, self.params.depth);
        let mut reach = vec![0.0; self.chain.state_count()];
        for f in &passage {
            for (r, p) in reach.iter_mut().zip(f) {
                *r += p;
            }
        }
        reach
    }

    /// The failure data sampled: P(TE by T) and the weights of `request.nodes`.
    pub fn uncertainty(
        &self,
        tree: &Tree,
        request: &UncertaintyRequest<'_>,
        cancel: Option<&AtomicBool>,
        progress: Option<&(dyn Fn(u64) + Sync)>,
    ) -> Result<Uncertainty, UncertaintyError> {
        uncertainty::sample(self.model, &self.chain, tree, request, cancel, progress)
    }

    /// The sequences `request.nodes` confirmed by the continuous system.
    pub fn confirm(
        &self,
        tree: &Tree,
        weights: &Weights,
        request: &ConfirmRequest<'_>,
        cancel: Option<&AtomicBool>,
        progress: Option<&(dyn Fn(u64, u64) + Sync)>,
    ) -> Result<ConfirmResult, ConfirmError> {
        confirm::confirm(
            self.model,
            &self.chain,
            tree,
            weights,
            request,
            cancel,
            progress,
        )
    }

    /// The scenario classes of the Top Event within the mission time (semantics §11), gathered
    /// as the scenario's `[analysis.classes]` says (the rest chosen from the chain), with
    /// their heaviest member sequences when `members` is given.
    pub fn classes(
        &self,
        members: Option<MemberSettings>,
        cancel: Option<&AtomicBool>,
    ) -> Result<ClassReport, ClassError> {
        let spec = ClassSpec::resolve(
            self.model,
            &self.chain,
            self.params.event,
            self.mission_steps,
            &self.model.classes,
        );
        classes::classes(
            self.model,
            &self.chain,
            self.params.event,
            self.mission_steps,
            &spec,
            members,
            cancel,
        )
    }

    /// The search one depth at a time, for teaching (`bpa::levels`), with each candidate's
    /// weight where the visits fit; `None` past `edge_limit` predecessor edges (or when a
    /// truncation by weight finds no room for the visits).
    pub fn levels(&self, edge_limit: u64) -> Option<Vec<bpa::Level>> {
        match self.visits(None) {
            Visits::Given(v) => bpa::levels(&self.chain, self.params, Some(&v), edge_limit),
            _ if self.by_weight() => None,
            _ => bpa::levels(&self.chain, self.params, None, edge_limit),
        }
    }
}

/// The cumulative visits of a search's depths, or why there are none.
pub enum Visits {
    Given(Vec<Vec<f64>>),
    /// They would take this many bytes, more than allowed.
    TooLarge(u64),
    Cancelled,
}

/// Why an analysis gave no result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error("the analysis was cancelled")]
    Cancelled,
    /// The map does not fit the model (it lacks cells the transitions reach, say).
    #[error("{0}")]
    Chain(#[from] ChainError),
}

impl From<WeightError> for AnalysisError {
    fn from(e: WeightError) -> Self {
        match e {
            WeightError::Cancelled => AnalysisError::Cancelled,
            WeightError::Chain(e) => AnalysisError::Chain(e),
        }
    }
}

/// What the explorer shows of an analysis, owned: the tree, its weights, the curve of forward
/// evolution and the reach of every state.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub params: BpaParams,
    pub tree: Tree,
    /// The tree's weights from the initial state over the model's mission time.
    pub weights: Weights,
    /// Forward evolution from the initial distribution.
    pub forward: Vec<ForwardStep>,
    /// Per chain state: the probability of entering the Top Event within `K` steps.
    pub reach: Vec<f64>,
}

/// The stages `analyse` reports, in order.
pub const ANALYSIS_STAGES: [&str; 4] = ["BPA", "weights", "forward evolution", "first passage"];

/// The BPA, the weights over the model's mission time, forward evolution for `forward_steps`
/// and first passage for one Top Event. `stage(k)` is called as stage `k` of
/// `ANALYSIS_STAGES` starts, and with `ANALYSIS_STAGES.len()` at the end.
pub fn analyse(
    model: &Model,
    map: &Map,
    params: BpaParams,
    forward_steps: usize,
    cancel: Option<&AtomicBool>,
    stage: &dyn Fn(usize),
) -> Result<Analysis, AnalysisError> {
    let cancelled = || cancel.is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed));
    let pipeline = Pipeline::new(model, map, params, model.analysis.mission_steps)?;
    stage(0);
    let tree = pipeline.search(cancel);
    if cancelled() {
        return Err(AnalysisError::Cancelled);
    }
    stage(1);
    let weights = pipeline.weigh(&tree, cancel)?;
    stage(2);
    let forward = pipeline.chain.forward(&model.initial, forward_steps);
    stage(3);
    let reach = pipeline.reach();
    stage(ANALYSIS_STAGES.len());
    Ok(Analysis {
        params,
        tree,
        weights,
        forward,
        reach,
    })
}
