//! Refinement of a scenario's partition until its answer converges: each round maps the
//! scenario, runs the BPA and the weights, and splits the cells where the weight of the Top
//! Event lives (which is also where the artifacts of a coarse partition sit: the chain puts
//! its weight where it diffuses), until P(TE within T) and the best sequences' weights change
//! by less than a tolerance between rounds, or a budget of cells, rounds or time is spent.
//!
//! A round splits, per variable with more than one cell, the fewest partitions that carry a
//! share of the score (default 90 %) into halves, down to a least width. A cell's score is the
//! weight of every tree node whose sequence passes through it. Only the new cells are
//! simulated: the cells a split keeps are re-binned from where their sample points landed
//! (`map::endpoints`), which needs a grid quadrature (random points depend on the cell's id).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::analysis::Pipeline;
use crate::bpa::ROOT;
use crate::map::endpoints::Endpoints;
use crate::map::{BuildControl, MapError, build_map};
use crate::markov::{Chain, ChainError};
use crate::model::Model;
use crate::scenario::de::Real;
use crate::scenario::source::Problem;
use crate::scenario::{ParsedScenario, ScenarioDoc};
use crate::space::CellSpace;
use crate::weight::WeightError;

/// How far refinement goes.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineSettings {
    /// Converged when P(TE within T) and the best `compare` weights change by less than this,
    /// relative, between two rounds (the weights together: Σ |before − now| / Σ before, each
    /// sequence of the round before weighed on the new partition as the sum of the finer
    /// sequences it contains).
    pub tolerance: f64,
    /// How many of the best sequences' weights are compared.
    pub compare: usize,
    /// The mission time of P(TE within T) and of the weights, in steps.
    pub mission_steps: usize,
    /// Split the fewest partitions of a variable carrying this share of its score.
    pub share: f64,
    /// A partition narrower than this share of the variable's narrowest original cell is not
    /// split again.
    pub least_width: f64,
    /// Variables that may be split (by index); `None`: every variable with more than one cell.
    pub variables: Option<Vec<usize>>,
    pub max_rounds: usize,
    /// Regular cells (regions × configurations) the space may reach.
    pub max_cells: u64,
    /// Seconds of work after which no new round starts.
    pub max_seconds: f64,
}

impl Default for RefineSettings {
    fn default() -> Self {
        Self {
            tolerance: 0.05,
            compare: 10,
            mission_steps: 90,
            share: 0.9,
            least_width: 1.0 / 16.0,
            variables: None,
            max_rounds: 8,
            max_cells: 2_000_000,
            max_seconds: 120.0,
        }
    }
}

/// One round's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Round {
    pub round: usize,
    /// Cells per variable.
    pub partitions: Vec<u32>,
    pub cells_mapped: u64,
    /// Cells simulated in this round (the others re-binned from earlier rounds).
    pub cells_simulated: u64,
    pub seconds: f64,
    pub p_top_event: f64,
    /// The best weights, highest first.
    pub top_weights: Vec<f64>,
    /// The weights of the round before's best sequences, summed over the finer sequences of
    /// this round that they contain (empty in the first round): what is compared.
    pub previous_best_now: Vec<f64>,
    /// Relative change from the round before: of P(TE within T), and of the best weights
    /// together (`None` in the first round).
    pub change: Option<(f64, f64)>,
    /// Partitions split after this round, per variable (0 in the last).
    pub split: Vec<u32>,
}

/// Why refinement ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    Converged,
    NothingToSplit,
    Rounds,
    Cells { would_be: u64 },
    Time,
}

impl std::fmt::Display for Ending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Ending::Converged => f.write_str("converged"),
            Ending::NothingToSplit => {
                f.write_str("no partition is left to split (the least width is reached)")
            }
            Ending::Rounds => f.write_str("the number of rounds is spent before converging"),
            Ending::Cells { would_be } => write!(
                f,
                "the next round would have {would_be} cells, above the budget, before converging"
            ),
            Ending::Time => f.write_str("the time budget is spent before converging"),
        }
    }
}

/// The outcome: every round, why it ended, and the refined partitions as cell boundaries per
/// variable (the last round's).
#[derive(Debug, Clone)]
pub struct Refinement {
    pub rounds: Vec<Round>,
    pub ending: Ending,
    pub boundaries: Vec<Vec<f64>>,
    /// The refined scenario document: the input with each variable's boundaries listed, and
    /// the mission time of the rounds when it is not the input's.
    pub doc: ScenarioDoc,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RefineError {
    #[error("the refinement was cancelled")]
    Cancelled,
    #[error(
        "refinement re-maps only the new cells, which needs a grid quadrature ([quadrature] points); random points depend on the cell"
    )]
    RandomQuadrature,
    #[error("the refined scenario is not valid: {0}")]
    Invalid(String),
    #[error("{0}")]
    Map(MapError),
    #[error("{0}")]
    Chain(#[from] ChainError),
}

/// Refines `parsed`'s partition; `report` sees each round as it ends.
pub fn refine(
    parsed: &ParsedScenario,
    settings: &RefineSettings,
    cancel: Option<&AtomicBool>,
    report: &mut dyn FnMut(&Round),
) -> Result<Refinement, RefineError> {
    let started = Instant::now();
    let origin = &parsed.source.origin;
    let mut doc = parsed.doc.clone();
    let mut model = Model::from_doc(&doc, origin, &parsed.base_dir)
        .map_err(|p| RefineError::Invalid(p.message))?;
    if !matches!(model.quadrature, crate::map::Quadrature::Grid { .. }) {
        return Err(RefineError::RandomQuadrature);
    }
    let splittable: Vec<usize> = settings.variables.clone().unwrap_or_else(|| {
        (0..model.space.variables.len())
            .filter(|&l| model.space.variables[l].cells > 1)
            .collect()
    });
    let least: Vec<f64> = model
        .space
        .variables
        .iter()
        .map(|v| v.width_range().0 * settings.least_width)
        .collect();
    let store = Endpoints::new();
    let mut rounds: Vec<Round> = Vec::new();
    let mut previous_best: Vec<Vec<CellBox>> = Vec::new();
    let cancelled = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let ending = loop {
        let round_started = Instant::now();
        let before = store.counts().1;
        let map = build_map(
            &model.map_request(),
            &BuildControl {
                cancel,
                endpoints: Some(&store),
                ..Default::default()
            },
            None,
        )
        .map_err(|e| match e {
            MapError::Cancelled => RefineError::Cancelled,
            e => RefineError::Map(e),
        })?;
        let chunks_simulated = store.counts().1 - before;
        let pipeline = Pipeline::new(&model, &map, model.bpa_params(0), settings.mission_steps)?;
        let chain = &pipeline.chain;
        let tree = pipeline.search(cancel);
        if cancelled() {
            return Err(RefineError::Cancelled);
        }
        let weights = pipeline.weigh(&tree, cancel).map_err(|e| match e {
            WeightError::Cancelled => RefineError::Cancelled,
            WeightError::Chain(e) => RefineError::Chain(e),
        })?;
        let best: Vec<u32> = tree
            .ranked_by(&weights.node)
            .into_iter()
            .take(settings.compare)
            .collect();
        let top: Vec<f64> = best.iter().map(|&n| weights.node[n as usize]).collect();
        let p = weights.coverage.exact;
        // The round before's best sequences, weighed on this round's partition.
        let previous_best_now: Vec<f64> = previous_best
            .iter()
            .map(|boxes| contained_weight(chain, &tree, &weights.node, boxes))
            .collect();
        let change = rounds.last().map(|last| {
            let dp = relative_change(last.p_top_event, p);
            // The change of the best weights taken together: Σ |before − now| / Σ before.
            let moved: f64 = last
                .top_weights
                .iter()
                .zip(&previous_best_now)
                .map(|(&a, &b)| (a - b).abs())
                .sum();
            let total: f64 = last.top_weights.iter().sum();
            let dw = if total > 0.0 { moved / total } else { 0.0 };
            (dp, dw)
        });
        previous_best = best
            .iter()
            .map(|&n| sequence_boxes(chain, &tree, n))
            .collect();
        let chunks_per_cell = u64::from(
            model
                .quadrature
                .samples_per_cell()
                .div_ceil(crate::map::build::LANES),
        );
        let mut round = Round {
            round: rounds.len(),
            partitions: model.space.variables.iter().map(|v| v.cells).collect(),
            cells_mapped: map.stats.cells_mapped,
            cells_simulated: chunks_simulated / chunks_per_cell.max(1),
            seconds: round_started.elapsed().as_secs_f64(),
            p_top_event: p,
            top_weights: top,
            previous_best_now,
            change,
            split: vec![0; model.space.variables.len()],
        };
        let converged =
            change.is_some_and(|(dp, dw)| dp < settings.tolerance && dw < settings.tolerance);
        if converged {
            report(&round);
            rounds.push(round);
            break Ending::Converged;
        }
        if rounds.len() + 1 >= settings.max_rounds {
            report(&round);
            rounds.push(round);
            break Ending::Rounds;
        }
        if started.elapsed().as_secs_f64() >= settings.max_seconds {
            report(&round);
            rounds.push(round);
            break Ending::Time;
        }
        // Split where the weight lives.
        let scores = partition_scores(chain, &tree, &weights.node, &model.space);
        let mut next: Vec<Vec<f64>> = model
            .space
            .variables
            .iter()
            .map(|v| (0..=v.cells).map(|k| v.boundary(k)).collect())
            .collect();
        for &l in &splittable {
            let chosen = heaviest(&scores[l], settings.share);
            let v = &model.space.variables[l];
            let mut split = Vec::new();
            for j in chosen {
                let (lo, hi) = v.range(j);
                if hi - lo > 2.0 * least[l] {
                    split.push(0.5 * (lo + hi));
                }
            }
            round.split[l] = split.len() as u32;
            next[l].extend(split);
            next[l].sort_by(f64::total_cmp);
        }
        let would_be: u64 = next
            .iter()
            .map(|b| (b.len() - 1) as u64)
            .product::<u64>()
            .saturating_mul(
                model
                    .space
                    .modes
                    .iter()
                    .map(|m| u64::from(m.len()))
                    .product(),
            )
            .saturating_mul(u64::from(model.space.configs()));
        report(&round);
        let nothing = round.split.iter().all(|&n| n == 0);
        rounds.push(round);
        if nothing {
            break Ending::NothingToSplit;
        }
        if would_be > settings.max_cells {
            break Ending::Cells { would_be };
        }
        set_boundaries(&mut doc, &next);
        model = Model::from_doc(&doc, origin, &parsed.base_dir)
            .map_err(|p: Problem| RefineError::Invalid(format!("{}: {}", p.key, p.message)))?;
    };
    let boundaries = model
        .space
        .variables
        .iter()
        .map(|v| (0..=v.cells).map(|k| v.boundary(k)).collect())
        .collect();
    if model.analysis.mission_steps != settings.mission_steps {
        doc.analysis.mission_time = Some(crate::scenario::de::SpanText::Steps(
            settings.mission_steps as i64,
        ));
    }
    Ok(Refinement {
        rounds,
        ending,
        boundaries,
        doc,
    })
}

/// A cell as what it covers, independent of the partition: the bounds of each variable, the
/// modes and the configuration.
#[derive(Debug, Clone, PartialEq)]
struct CellBox {
    bounds: Vec<(f64, f64)>,
    modes: Vec<u32>,
    config: u32,
}

impl CellBox {
    fn of(space: &CellSpace, cell: crate::space::Cell) -> Self {
        let mut partitions = vec![0u32; space.variables.len()];
        let mut modes = vec![0u32; space.modes.len()];
        space.decode_region(cell.region, &mut partitions, &mut modes);
        Self {
            bounds: space
                .variables
                .iter()
                .zip(&partitions)
                .map(|(v, &j)| v.range(j))
                .collect(),
            modes,
            config: cell.config.0,
        }
    }

    fn contains(&self, other: &CellBox) -> bool {
        self.config == other.config
            && self.modes == other.modes
            && self
                .bounds
                .iter()
                .zip(&other.bounds)
                .all(|(&(lo, hi), &(a, b))| lo <= a && b <= hi)
    }
}

/// A node's sequence as boxes, nearest the Top Event first.
fn sequence_boxes(chain: &Chain<'_>, tree: &crate::bpa::Tree, node: u32) -> Vec<CellBox> {
    let space = chain.map.space();
    let mut path = tree.path(node);
    path.reverse();
    path.iter()
        .map(|&i| CellBox::of(space, chain.cell(tree.nodes[i as usize].state as usize)))
        .collect()
}

/// The weight of a coarser sequence on this tree: the sum over the nodes of its depth whose
/// every cell lies inside the sequence's cell at the same step.
fn contained_weight(
    chain: &Chain<'_>,
    tree: &crate::bpa::Tree,
    weights: &[f64],
    boxes: &[CellBox],
) -> f64 {
    let space = chain.map.space();
    let inside = |i: usize, k: usize| -> bool {
        boxes[k].contains(&CellBox::of(
            space,
            chain.cell(tree.nodes[i].state as usize),
        ))
    };
    let mut level: Vec<usize> = tree.roots.clone().filter(|&i| inside(i, 0)).collect();
    for k in 1..boxes.len() {
        level = level
            .iter()
            .flat_map(|&i| tree.nodes[i].children())
            .filter(|&c| inside(c, k))
            .collect();
    }
    level.iter().map(|&i| weights[i]).sum()
}

fn relative_change(old: f64, new: f64) -> f64 {
    let scale = old.abs().max(new.abs());
    if scale == 0.0 {
        0.0
    } else {
        (new - old).abs() / scale
    }
}

/// Per variable and partition index: the weight of every node whose sequence passes through a
/// cell of that partition.
fn partition_scores(
    chain: &Chain<'_>,
    tree: &crate::bpa::Tree,
    weights: &[f64],
    space: &CellSpace,
) -> Vec<Vec<f64>> {
    let dims = space.variables.len();
    let mut scores: Vec<Vec<f64>> = space
        .variables
        .iter()
        .map(|v| vec![0.0; v.cells as usize])
        .collect();
    let mut partitions = vec![0u32; dims];
    let mut modes = vec![0u32; space.modes.len()];
    for (i, &w) in weights.iter().enumerate().take(tree.nodes.len()) {
        if w <= 0.0 {
            continue;
        }
        let mut at = i as u32;
        while at != ROOT {
            let node = &tree.nodes[at as usize];
            let cell = chain.cell(node.state as usize);
            space.decode_region(cell.region, &mut partitions, &mut modes);
            for (l, &j) in partitions.iter().enumerate() {
                scores[l][j as usize] += w;
            }
            at = node.parent;
        }
    }
    scores
}

/// The fewest partitions whose scores add up to `share` of the total, heaviest first.
fn heaviest(scores: &[f64], share: f64) -> Vec<u32> {
    let total: f64 = scores.iter().sum();
    if total <= 0.0 {
        return Vec::new();
    }
    let mut order: Vec<u32> = (0..scores.len() as u32).collect();
    order.sort_by(|&a, &b| {
        scores[b as usize]
            .total_cmp(&scores[a as usize])
            .then(a.cmp(&b))
    });
    let mut sum = 0.0;
    let mut out = Vec::new();
    for j in order {
        if sum >= share * total || scores[j as usize] <= 0.0 {
            break;
        }
        sum += scores[j as usize];
        out.push(j);
    }
    out
}

/// Writes each variable's partition into the document as a list of boundaries.
fn set_boundaries(doc: &mut ScenarioDoc, boundaries: &[Vec<f64>]) {
    for (v, list) in doc.variables.iter_mut().zip(boundaries) {
        v.lower = None;
        v.upper = None;
        v.cells = None;
        v.refine = None;
        v.boundaries = Some(list.iter().map(|&x| Real::new(x)).collect());
    }
}
