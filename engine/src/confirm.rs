//! Confirmation of the listed sequences by the continuous system itself (semantics §10), never
//! by the chain. Two checks per sequence `s_d → … → s_1 → TE`:
//!
//! - **conditional**: runs that start uniformly in `s_d` (as the quadrature spreads points)
//!   and follow the sequence's component changes at its steps; a run counts when its state
//!   lies in each next cell's region at each step boundary, and for its last step it scores
//!   `Σ h(n | n_1)` over the configurations `n` under which its state is in the Top Event. The
//!   estimate of the path probability is the mean score times the product of the forced
//!   steps' `h`; it checks what the chain assumes inside the sequence (a uniform state in each
//!   cell), where numerical diffusion lives;
//! - **unconditional**: runs from the initial state with failure biasing (`montecarlo`); each
//!   entry into the Top Event within the mission time is credited to the cells of its last `d`
//!   step boundaries, for every `d` up to the depth. The estimate of a sequence's weight is
//!   the weighted share of runs credited to it. One set of runs checks every listed sequence at
//!   once, and lists the frequent entry sequences the tree does not hold.
//!
//! Intervals: Wilson's score interval, on the effective number of runs when the credits are
//! weighted (`montecarlo::interval::weighted`, as `ccmt simulate` reports), so never outside
//! `[0, 1]`. A check with no hit has the upper end of a zero count in `runs` runs times the
//! largest weight a run that entered the Top Event carried (a hit of the check would have
//! carried about as much; 1 when no run entered, and for the conditional check, whose credits
//! are shares of `h`).
//!
//! Verdict, with a factor `f` and a least number of hits: `artifact` when the chain's figure
//! exceeds `f` times the upper end of either check's 95 % interval; `confirmed` when the
//! unconditional check has enough hits and the chain's weight lies within a factor `f` of its
//! interval, and the conditional check does not contradict; `inconclusive` otherwise (too few
//! hits, or the chain below the interval by more than `f`: `ratio` tells which).

pub mod classes;

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::bpa::{ROOT, Tree};
use crate::markov::Chain;
use crate::model::Model;
use crate::montecarlo::interval::{self, Estimate};
use crate::montecarlo::stream::Stream;
use crate::montecarlo::{
    Absorbed, RunObserver, SimulationControl, SimulationError, SimulationRequest, Start,
    simulate_observed,
};
use crate::space::{Cell, RegionKind};
use crate::weight::Weights;

/// What to confirm and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfirmRequest<'a> {
    /// Runs of the unconditional check, and of the conditional check per sequence.
    pub runs: u64,
    pub seed: u64,
    /// Failure bias of the unconditional runs (1: plain sampling).
    pub bias: f64,
    /// The factor within which the chain's figure counts as confirmed.
    pub factor: f64,
    /// Fewer hits than this leave a check inconclusive.
    pub min_hits: u64,
    pub mission_steps: usize,
    /// The tree's nodes to confirm (the listed sequences).
    pub nodes: &'a [u32],
    /// Entry sequences the tree lacks to list, at most.
    pub missed: usize,
    /// Where the unconditional runs begin: the scenario's initial state.
    pub start: &'a Start,
}

/// A check's estimate with its 95 % interval and hits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    pub estimate: f64,
    pub low: f64,
    pub high: f64,
    pub hits: u64,
}

impl Check {
    /// The check of an estimate; `zero_hit_scale` is the largest weight a hit could have
    /// carried, which scales the upper end of a zero count (a weight of 1e-4 makes the upper
    /// end of no hit in 2000 runs 1.9e-7, not 1.9e-3). A scale of 0 (no run entered the Top
    /// Event, so no weight is known) leaves it unscaled.
    fn of(e: Estimate, zero_hit_scale: f64) -> Self {
        let high = if e.hits == 0 && zero_hit_scale > 0.0 {
            e.high * zero_hit_scale
        } else {
            e.high
        };
        Self {
            estimate: e.estimate,
            low: e.low,
            high,
            hits: e.hits,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Confirmed,
    Artifact,
    Inconclusive,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Confirmed => "confirmed",
            Verdict::Artifact => "artifact",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}

/// The confirmation of one sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Confirmation {
    /// Of the path probability, given a start in the first cell.
    pub conditional: Check,
    /// Of the weight, from the initial state within the mission time.
    pub unconditional: Check,
    /// Chain weight over the unconditional estimate (`None` when the estimate is 0).
    pub ratio: Option<f64>,
    pub verdict: Verdict,
}

/// An entry sequence the continuous system takes that the tree does not hold.
#[derive(Debug, Clone, PartialEq)]
pub struct Missed {
    /// From the first cell to the last before the event.
    pub cells: Vec<Cell>,
    pub check: Check,
    /// Whether the chain has every cell of it (else the map never reached one of them).
    pub mapped: bool,
}

/// The confirmation of a list of sequences.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfirmResult {
    pub runs: u64,
    pub seed: u64,
    pub bias: f64,
    pub factor: f64,
    pub min_hits: u64,
    /// One per requested node, in the request's order.
    pub sequences: Vec<Confirmation>,
    /// P(TE within T) by the unconditional runs (entries after the start).
    pub top_event: Check,
    pub missed: Vec<Missed>,
    /// The largest weight an unconditional run that entered the Top Event within the mission
    /// carried (0 when none entered): the scale of a zero count's upper end.
    pub largest_weight: f64,
}

impl ConfirmResult {
    /// The share of `total` (the listed sequences' weight) carried by those judged artifacts.
    pub fn artifact_share(&self, weights: &[f64]) -> f64 {
        let total: f64 = weights.iter().sum();
        let artifacts: f64 = self
            .sequences
            .iter()
            .zip(weights)
            .filter(|(c, _)| c.verdict == Verdict::Artifact)
            .map(|(_, w)| w)
            .sum();
        if total > 0.0 { artifacts / total } else { 0.0 }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfirmError {
    #[error("the confirmation was cancelled")]
    Cancelled,
    #[error("the number of runs must be at least 1")]
    NoRuns,
    #[error("the factor must be a number >= 1; found {0}")]
    Factor(f64),
    #[error("{0}")]
    Simulation(#[from] SimulationError),
}

/// A default failure bias for the unconditional runs: about half a component change per run
/// over the mission (plain sampling when changes are that frequent already).
pub fn default_bias(model: &Model, mission_steps: usize) -> f64 {
    let initial = model.initial.first().map(|(c, _)| c.config);
    let leave: f64 = initial.map_or(0.0, |config| {
        1.0 - model.transitions.probability(config, config)
    });
    let expected = leave * mission_steps as f64;
    if expected <= 0.0 || expected >= 0.5 {
        1.0
    } else {
        (0.5 / expected).min(1e12)
    }
}

/// Confirms `request.nodes` of `tree` (their weights in `weights`) by simulating `model`'s
/// system. `progress` gets the runs done and the runs in all.
pub fn confirm(
    model: &Model,
    chain: &Chain<'_>,
    tree: &Tree,
    weights: &Weights,
    request: &ConfirmRequest<'_>,
    cancel: Option<&AtomicBool>,
    progress: Option<&(dyn Fn(u64, u64) + Sync)>,
) -> Result<ConfirmResult, ConfirmError> {
    if request.runs == 0 {
        return Err(ConfirmError::NoRuns);
    }
    if !(request.factor >= 1.0 && request.factor.is_finite()) {
        return Err(ConfirmError::Factor(request.factor));
    }
    let total_work = request.runs * (request.nodes.len() as u64 + 1);
    let done = std::sync::atomic::AtomicU64::new(0);
    let report = |n: u64| {
        let all = done.fetch_add(n, Ordering::Relaxed) + n;
        if let Some(p) = progress {
            p(all, total_work);
        }
    };
    let conditional: Vec<Check> = request
        .nodes
        .iter()
        .enumerate()
        .map(|(k, &node)| {
            let check = conditional_check(model, chain, tree, node, request, k as u64, cancel);
            report(request.runs);
            check
        })
        .collect::<Result<_, _>>()?;
    let unconditional = unconditional_runs(model, chain, tree, request, cancel, &report)?;
    let zero_scale = unconditional.largest_weight;
    let factor = request.factor;
    let sequences = request
        .nodes
        .iter()
        .zip(&conditional)
        .map(|(&node, &conditional)| {
            let tally = unconditional
                .credited
                .get(&node)
                .copied()
                .unwrap_or_default();
            let unconditional = Check::of(tally.estimate(request.runs, request.bias), zero_scale);
            let weight = weights.node[node as usize];
            let path = tree.nodes[node as usize].path_probability;
            let verdict = judge(
                weight,
                &unconditional,
                Some((path, &conditional)),
                factor,
                request.min_hits,
            );
            Confirmation {
                conditional,
                unconditional,
                ratio: (unconditional.estimate > 0.0).then(|| weight / unconditional.estimate),
                verdict,
            }
        })
        .collect();
    let mut missed: Vec<Missed> = unconditional
        .missed
        .into_iter()
        .map(|(cells, tally)| {
            let mapped = cells.iter().all(|&c| chain.state_of(c).is_some());
            Missed {
                cells,
                check: Check::of(tally.estimate(request.runs, request.bias), zero_scale),
                mapped,
            }
        })
        .collect();
    missed.sort_by(|a, b| {
        b.check
            .estimate
            .total_cmp(&a.check.estimate)
            .then_with(|| a.cells.len().cmp(&b.cells.len()))
            .then_with(|| a.cells.cmp(&b.cells))
    });
    missed.truncate(request.missed);
    Ok(ConfirmResult {
        runs: request.runs,
        seed: request.seed,
        bias: request.bias,
        factor,
        min_hits: request.min_hits,
        sequences,
        top_event: Check::of(unconditional.top_event, zero_scale),
        missed,
        largest_weight: zero_scale,
    })
}

/// The verdict rule of semantics §10 on a chain figure and the unconditional check of it, with
/// the conditional check of its path probability where there is one (`(path probability,
/// check)`): `artifact` when a chain figure exceeds `factor` times the upper end of its check;
/// `confirmed` when the unconditional check has `min_hits` hits, the figure times `factor`
/// reaches its lower end, and the conditional check (with hits enough) does not put the path
/// probability below its interval by more than `factor`; `inconclusive` otherwise.
pub fn judge(
    figure: f64,
    unconditional: &Check,
    conditional: Option<(f64, &Check)>,
    factor: f64,
    min_hits: u64,
) -> Verdict {
    let over = |c: f64, check: &Check| c > factor * check.high;
    if over(figure, unconditional) || conditional.is_some_and(|(path, check)| over(path, check)) {
        Verdict::Artifact
    } else if unconditional.hits >= min_hits
        && figure * factor >= unconditional.low
        && !conditional
            .is_some_and(|(path, check)| check.hits >= min_hits && path * factor < check.low)
    {
        Verdict::Confirmed
    } else {
        Verdict::Inconclusive
    }
}

/// Sums of weights credited to one sequence.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Tally {
    sum: f64,
    squares: f64,
    hits: u64,
}

impl Tally {
    fn add(&mut self, w: f64) {
        self.sum += w;
        self.squares += w * w;
        self.hits += 1;
    }

    fn merge(&mut self, other: &Tally) {
        self.sum += other.sum;
        self.squares += other.squares;
        self.hits += other.hits;
    }

    /// The estimate over `runs` runs: Wilson's interval at `runs` when every credit was 1
    /// (plain sampling of a yes-or-no outcome), else Wilson's interval on the effective number
    /// of runs of the weighted mean (clamped to `[0, 1]`, as `ccmt simulate` reports).
    fn estimate(&self, runs: u64, bias: f64) -> Estimate {
        if bias == 1.0 && self.squares == self.sum {
            return interval::plain(self.hits, runs);
        }
        interval::weighted(self.sum, self.squares, self.hits, runs)
    }
}

/// The conditional check of one node: `runs` runs from its first cell along its cells.
fn conditional_check(
    model: &Model,
    chain: &Chain<'_>,
    tree: &Tree,
    node: u32,
    request: &ConfirmRequest<'_>,
    index: u64,
    cancel: Option<&AtomicBool>,
) -> Result<Check, ConfirmError> {
    let path = tree.path(node);
    let cells: Vec<Cell> = path
        .iter()
        .map(|&i| chain.cell(tree.nodes[i as usize].state as usize))
        .collect();
    let event = &model.top_events[tree.params.event];
    let space = &model.space;
    let forced: f64 = cells
        .windows(2)
        .map(|w| model.transitions.probability(w[0].config, w[1].config))
        .product();
    let last = cells[cells.len() - 1];
    let entries = model.transitions.successors(last.config);
    let start = Start::cell(model, cells[0]).expect("a node's cell is regular");
    // The conditional runs of node `index` draw from their own streams: seed, then index.
    let seed = crate::random::splitmix64(request.seed ^ 0x636f_6e64_6974_696f) ^ index;
    const BLOCK: u64 = 256;
    let blocks = request.runs.div_ceil(BLOCK);
    let tallies: Vec<Option<Tally>> = (0..blocks)
        .into_par_iter()
        .map(|b| {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return None;
            }
            let mut tally = Tally::default();
            for run in b * BLOCK..((b + 1) * BLOCK).min(request.runs) {
                let mut stream = Stream::new(seed, run);
                let s = start.sample(model, &mut stream);
                let (mut state, mut modes) = (s.state, s.modes);
                for (k, cell) in cells.iter().enumerate() {
                    let components = space.config_states(cell.config);
                    model
                        .system
                        .step(model.dt, &mut state, &mut modes, &components);
                    let region = space.locate(&state, &modes);
                    if let Some(next) = cells.get(k + 1) {
                        if region != next.region {
                            break;
                        }
                        continue;
                    }
                    // The last step: the share of h under which the state is in the event.
                    let score: f64 = entries
                        .iter()
                        .filter(|step| {
                            event.contains(
                                space,
                                Cell {
                                    region,
                                    config: step.config,
                                },
                            )
                        })
                        .map(|step| step.probability)
                        .sum();
                    if score > 0.0 {
                        tally.add(score);
                    }
                }
            }
            Some(tally)
        })
        .collect();
    let mut total = Tally::default();
    for t in tallies {
        total.merge(&t.ok_or(ConfirmError::Cancelled)?);
    }
    let e = total.estimate(request.runs, 1.0);
    let scaled = Estimate {
        estimate: e.estimate * forced,
        low: e.low * forced,
        high: e.high * forced,
        ..e
    };
    Ok(Check::of(scaled, 1.0))
}

/// What the unconditional runs gathered.
struct Unconditional {
    top_event: Estimate,
    /// Per listed node.
    credited: HashMap<u32, Tally>,
    /// Entry sequences the tree does not hold.
    missed: HashMap<Vec<Cell>, Tally>,
    largest_weight: f64,
}

/// One block's observer: the cells of the current run's boundaries, and the credits.
struct Credit<'a> {
    model: &'a Model,
    chain: &'a Chain<'a>,
    tree: &'a Tree,
    event: usize,
    depth: usize,
    mission: usize,
    listed: &'a HashMap<u32, ()>,
    cells: Vec<Cell>,
    credited: HashMap<u32, Tally>,
    missed: HashMap<Vec<Cell>, Tally>,
    top: Tally,
    largest_weight: f64,
}

impl RunObserver for Credit<'_> {
    fn start(&mut self, _run: u64) {
        self.cells.clear();
    }

    fn boundary(&mut self, _k: usize, state: &[f64], modes: &[u32], components: &[u32]) {
        let space = &self.model.space;
        self.cells.push(Cell {
            region: space.locate(state, modes),
            config: space.config_of(components),
        });
    }

    fn end(&mut self, absorbed: Option<Absorbed>) {
        let Some(a) = absorbed else { return };
        if a.events & (1 << self.event) == 0 || a.step > self.mission {
            return;
        }
        self.largest_weight = self.largest_weight.max(a.weight);
        if a.step > 0 {
            self.top.add(a.weight);
        }
        let boundaries = self.cells.len();
        // The cells of the last d boundaries before the entry, nearest the event first.
        let mut states: Vec<u64> = Vec::with_capacity(self.depth);
        let mut at = Some(ROOT);
        for d in 1..=self.depth.min(boundaries) {
            let cell = self.cells[boundaries - d];
            if self.model.space.region_kind(cell.region) != RegionKind::Regular {
                break;
            }
            let state = self.chain.state_of(cell).map(|s| s as u64);
            at = match (at, state) {
                (Some(parent), Some(s)) => child_with_state(self.tree, parent, s),
                _ => None,
            };
            states.push(state.unwrap_or(u64::MAX));
            match at {
                Some(node) if self.listed.contains_key(&node) => {
                    self.credited.entry(node).or_default().add(a.weight);
                }
                Some(_) => {}
                None => {
                    let cells: Vec<Cell> = self.cells[boundaries - d..].to_vec();
                    self.missed.entry(cells).or_default().add(a.weight);
                }
            }
        }
    }
}

/// The child of `parent` (or a depth-1 node for `ROOT`) whose cell is `state`.
fn child_with_state(tree: &Tree, parent: u32, state: u64) -> Option<u32> {
    let range = if parent == ROOT {
        tree.roots.clone()
    } else {
        tree.nodes[parent as usize].children()
    };
    range
        .into_iter()
        .find(|&i| u64::from(tree.nodes[i].state) == state)
        .map(|i| i as u32)
}

fn unconditional_runs(
    model: &Model,
    chain: &Chain<'_>,
    tree: &Tree,
    request: &ConfirmRequest<'_>,
    cancel: Option<&AtomicBool>,
    report: &(dyn Fn(u64) + Sync),
) -> Result<Unconditional, ConfirmError> {
    let listed: HashMap<u32, ()> = request.nodes.iter().map(|&n| (n, ())).collect();
    let simulation = SimulationRequest {
        model,
        start: request.start,
        runs: request.runs,
        seed: request.seed,
        steps: request.mission_steps,
        bias: request.bias,
        checks_per_step: 1,
    };
    let last_report = std::sync::atomic::AtomicU64::new(0);
    let progress = |n: u64| {
        let before = last_report.swap(n, Ordering::Relaxed);
        report(n.saturating_sub(before));
    };
    let control = SimulationControl {
        cancel,
        progress: Some(&progress),
    };
    let (_, observers) = simulate_observed(&simulation, &control, || Credit {
        model,
        chain,
        tree,
        event: tree.params.event,
        depth: tree.params.depth,
        mission: request.mission_steps,
        listed: &listed,
        cells: Vec::new(),
        credited: HashMap::new(),
        missed: HashMap::new(),
        top: Tally::default(),
        largest_weight: 0.0,
    })
    .map_err(|e| match e {
        SimulationError::Cancelled => ConfirmError::Cancelled,
        e => ConfirmError::Simulation(e),
    })?;
    let mut credited: HashMap<u32, Tally> = HashMap::new();
    let mut missed: HashMap<Vec<Cell>, Tally> = HashMap::new();
    let mut largest_weight: f64 = 0.0;
    let mut top = Tally::default();
    for o in observers {
        top.merge(&o.top);
        for (node, t) in o.credited {
            credited.entry(node).or_default().merge(&t);
        }
        for (cells, t) in o.missed {
            missed.entry(cells).or_default().merge(&t);
        }
        largest_weight = largest_weight.max(o.largest_weight);
    }
    let top_event = top.estimate(request.runs, request.bias);
    Ok(Unconditional {
        top_event,
        credited,
        missed,
        largest_weight,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wilson's score interval written out from its definition, for a proportion `p` of `n`.
    fn wilson_by_hand(p: f64, n: f64) -> (f64, f64) {
        let z = 1.959_963_984_540_054_f64;
        let centre = p + z * z / (2.0 * n);
        let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
        let d = 1.0 + z * z / n;
        ((centre - half) / d, (centre + half) / d)
    }

    fn tally(weights: &[f64]) -> Tally {
        let mut t = Tally::default();
        for &w in weights {
            t.add(w);
        }
        t
    }

    /// Weighted credits get Wilson's interval on the effective number of runs
    /// `n = p (1 - p) / v`, where `n p` is close to the effective number of hits
    /// `(Σw)² / Σw²`: with few hits it is as wide as a count that small (a normal interval of
    /// one hit reaches only about 3 p; Wilson's reaches about 5.6 p).
    #[test]
    fn weighted_credits_have_wilsons_interval_on_the_effective_runs() {
        let runs = 2000u64;
        for weights in [
            vec![1.2e-4],
            vec![1e-4, 1.1e-4],
            vec![7e-5, 1e-4, 1.2e-4, 9e-5, 8e-5],
            vec![0.3, 0.01, 0.02],
        ] {
            let t = tally(&weights);
            let e = t.estimate(runs, 1e4);
            let n = runs as f64;
            let sum: f64 = weights.iter().sum();
            let squares: f64 = weights.iter().map(|w| w * w).sum();
            let p = sum / n;
            let v = (squares / n - p * p) / n;
            let effective = p * (1.0 - p) / v;
            let hits = sum * sum / squares;
            assert!(
                (effective * p / hits - 1.0).abs() < 1e-2,
                "{weights:?}: {effective} runs at p = {p} are {} hits, not {hits}",
                effective * p
            );
            let (low, high) = wilson_by_hand(p, effective);
            assert!((e.estimate - p).abs() <= 1e-15 * p, "{e:?}");
            assert!(
                (e.low - low).abs() <= 1e-9 * p,
                "{weights:?}: {e:?} vs {low}"
            );
            assert!(
                (e.high - high).abs() <= 1e-9 * p,
                "{weights:?}: {e:?} vs {high}"
            );
            assert_eq!(e.hits, weights.len() as u64);
        }
        // One hit: the upper end is about 5.6 times the estimate.
        let e = tally(&[1e-4]).estimate(runs, 1e4);
        assert!(
            e.high > 5.0 * e.estimate && e.high < 6.0 * e.estimate,
            "{e:?}"
        );
    }

    /// Likelihood ratios above 1 can carry the weighted mean above 1; the interval stays in
    /// `[0, 1]`.
    #[test]
    fn the_interval_never_leaves_zero_to_one() {
        for (weights, runs) in [
            (vec![600.0, 700.0, 800.0], 1000u64),
            (vec![3.0; 40], 50),
            (vec![1e-3, 50.0], 20),
            (vec![2.0], 1),
        ] {
            let e = tally(&weights).estimate(runs, 0.5);
            assert!(e.high <= 1.0 && e.low >= 0.0, "{weights:?}: {e:?}");
            assert!(e.low <= e.high, "{e:?}");
        }
    }

    /// Unit credits of plain sampling are Wilson's interval at the number of runs; no hit at
    /// all is a zero count, whose upper end a check scales by the largest weight a hit could
    /// have carried (down as well as up).
    #[test]
    fn a_zero_count_scales_by_the_largest_weight() {
        let plain = tally(&[1.0; 37]).estimate(1000, 1.0);
        let (low, high) = wilson_by_hand(0.037, 1000.0);
        assert!((plain.low - low).abs() < 1e-12 && (plain.high - high).abs() < 1e-12);
        let none = Tally::default().estimate(2000, 1e4);
        let z2 = 1.959_963_984_540_054_f64.powi(2);
        assert!((none.high - z2 / (2000.0 + z2)).abs() < 1e-15, "{none:?}");
        let scaled = Check::of(none, 1.2e-4);
        assert!(
            (scaled.high - 1.2e-4 * z2 / (2000.0 + z2)).abs() < 1e-18,
            "{scaled:?}"
        );
        assert_eq!(Check::of(none, 3.0).high, 3.0 * none.high);
        // No run entered: nothing to scale by.
        assert_eq!(Check::of(none, 0.0).high, none.high);
        // With hits the interval is the estimate's own.
        let some = tally(&[1e-4, 2e-4]).estimate(2000, 1e4);
        assert_eq!(Check::of(some, 1e-4).high, some.high);
    }
}
