//! Confirmation of scenario classes by the continuous system (semantics §10 and §11): runs of
//! the system from the initial state, each run that enters the Top Event within the mission
//! credited, with its likelihood-ratio weight, to the class of its *last* component change
//! before the entry, as the decomposition attributes the chain's histories.
//!
//! The conventions are the chain's. A run's configuration at boundary `k` is the one after the
//! boundary's per-step changes (as the chain classifies `X_k`); at the boundary it enters the
//! event, the one under which the check found it there. Its last change is during the last
//! step `k → k+1` (`k < τ`, `τ` the entry boundary) whose end configuration differs from its
//! start: a per-step component's change drawn at boundary `k+1` (the Monte Carlo draws it at
//! the end of the step, at `(k+1)·dt`, and the step moved under the old configuration, as
//! `q = h·g` does), or a rate component's change at a time in `(k·dt, (k+1)·dt]`. The change
//! is `FaultTerm { state, step: k, label }`: `state` the chain state of the cell at boundary
//! `k` (the run's region there, under its configuration there), `label` that of the pair
//! (configuration at `k`, configuration at `k+1`). A change whose cell the map never reached
//! (no chain state) or whose pair has no label is counted as *unmapped*; a run that enters with
//! no change at all as *no change*; a run that starts in the event as *initial*.
//!
//! Where the two differ: a rate change in the very step of the entry, after the state entered
//! (the run stops just before the change), is not before the entry, so the run is credited to
//! an earlier change; the chain, which moves the whole step under the old configuration and
//! changes it at the end, credits that step's change. The difference is of the order of the
//! probability of a change within one step, far inside the verdict's factor.
//!
//! Each class's estimate gets the interval of the sequence confirmation (`Check`) and the
//! verdict its rule (`judge`, without a conditional check). A class with no hit has the upper
//! end of a zero count scaled by the largest weight of a run that made a change of the class,
//! whether or not it entered: a hit through the same draws would have weighed about as much.
//! (The sequences' one scale, the largest weight of an entering run, would do under a single
//! bias, where every run with one change weighs about `1/F`; steered, the weights differ from
//! class to class, and that scale would be too small for the classes the steering neglects.)
//!
//! The runs are those of the sequence confirmation (the same seed, streams and failure bias),
//! or *steered* (`Sampling::Steered`): failure biasing that varies with the step and the kind
//! of change, built by `steering` from the decomposition so that the first change out of a
//! state falls at the steps and of the kinds in proportion to the chain's fault terms
//! (exposure × fatality), mixed with a share of the plain bias. Its likelihood ratio is exact
//! (`montecarlo::steered`), so the estimates stay unbiased; only their spread changes.

use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::AtomicBool;

use crate::decompose::{ChangeLabels, Decomposition, FaultTerm};
use crate::markov::Chain;
use crate::model::Model;
use crate::montecarlo::interval;
use crate::montecarlo::steered::{Schedule, SteeredError, simulate_steered};
use crate::montecarlo::{
    Absorbed, BiasError, RunObserver, SimulationControl, SimulationError, SimulationRequest, Start,
    simulate_observed,
};
use crate::space::{Cell, CellSpace, ConfigId};

use super::{Check, Tally, Verdict, judge};

/// How the runs are drawn.
#[derive(Debug, Clone, Copy)]
pub enum Sampling<'a> {
    /// Failure biasing by one factor (1: plain sampling), as the sequence confirmation's runs.
    Biased(f64),
    /// Failure biasing by step and kind of change (`steering`).
    Steered(&'a Schedule),
}

/// What to confirm and how.
#[derive(Clone, Copy)]
pub struct ClassConfirmRequest<'a> {
    pub runs: u64,
    pub seed: u64,
    pub sampling: Sampling<'a>,
    /// The factor within which the chain's figure counts as confirmed.
    pub factor: f64,
    /// Fewer hits than this leave a class inconclusive.
    pub min_hits: u64,
    /// The Top Event, by index.
    pub event: usize,
    /// The chain's decomposition with the same classifier: its classes, mission time and parts.
    pub decomposition: &'a Decomposition,
    /// Where the runs begin: the scenario's initial state.
    pub start: &'a Start,
    /// Classes whose changes carry alike weights (the same label in the same window, in
    /// different regions): a class no run made its change in borrows the largest weight of a
    /// run that made a change of its group for its zero-hit bound, the weight a hit would have
    /// carried. `None`: such a class's bound is left unscaled.
    pub groups: Option<&'a (dyn Fn(usize) -> usize + Sync)>,
}

/// One part of P(TE within T) checked: the continuous estimate against the chain's figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartCheck {
    pub check: Check,
    /// The chain's probability of the part.
    pub chain: f64,
    /// Chain over estimate (`None` when the estimate is 0).
    pub ratio: Option<f64>,
    pub verdict: Verdict,
    /// The scale of the zero-hit bound: the largest weight a run that made the part's change
    /// carried, entered or not (0 when no run did: the bound is left unscaled).
    pub scale: f64,
}

/// The confirmation of a decomposition's classes.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassConfirmResult {
    pub runs: u64,
    pub seed: u64,
    /// The failure bias (`None`: steered).
    pub bias: Option<f64>,
    pub factor: f64,
    pub min_hits: u64,
    /// One per class, in class order.
    pub classes: Vec<PartCheck>,
    /// Runs whose last change the classifier placed in no class.
    pub unclassified: PartCheck,
    /// Runs that entered with no component change.
    pub no_change: PartCheck,
    /// Runs that started in the Top Event.
    pub initial: PartCheck,
    /// Runs whose last change was out of a cell the map has no state for (or between
    /// configurations `h` does not join): the chain has no figure for them (0).
    pub unmapped: Check,
    /// The runs that made such a change, entered or not.
    pub unmapped_runs: u64,
    /// P(TE within T), every entry counted.
    pub total: PartCheck,
    /// The largest weight a run that entered within the mission carried (0 when none did):
    /// the scale of a zero count's upper end.
    pub largest_weight: f64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClassConfirmError {
    #[error("the class confirmation was cancelled")]
    Cancelled,
    #[error("the number of runs must be at least 1")]
    NoRuns,
    #[error("the factor must be a number >= 1; found {0}")]
    Factor(f64),
    #[error("the scenario has {count} Top Events; there is no event {event}")]
    NoSuchEvent { event: usize, count: usize },
    #[error("the classifier returned class {class}; the decomposition has {count} classes")]
    NoSuchClass { class: usize, count: usize },
    #[error(
        "the change labels were built for other component transitions: build them from this chain"
    )]
    LabelsMismatch,
    #[error("{0}")]
    Simulation(SimulationError),
    #[error("{0}")]
    Steered(SteeredError),
}

impl From<SimulationError> for ClassConfirmError {
    fn from(e: SimulationError) -> Self {
        match e {
            SimulationError::Cancelled => ClassConfirmError::Cancelled,
            e => ClassConfirmError::Simulation(e),
        }
    }
}

/// Confirms `request.decomposition`'s classes (made with `classify` and `labels` on `chain`)
/// by simulating `model`'s system. `classify` is called on the last change of every run that
/// enters, as the decomposition called it on the chain's terms. `progress` gets the runs done
/// and the runs in all.
pub fn confirm_classes<F>(
    model: &Model,
    chain: &Chain<'_>,
    labels: &ChangeLabels,
    classify: F,
    request: &ClassConfirmRequest<'_>,
    cancel: Option<&AtomicBool>,
    progress: Option<&(dyn Fn(u64, u64) + Sync)>,
) -> Result<ClassConfirmResult, ClassConfirmError>
where
    F: Fn(FaultTerm) -> Option<usize> + Sync,
{
    if request.runs == 0 {
        return Err(ClassConfirmError::NoRuns);
    }
    if !(request.factor >= 1.0 && request.factor.is_finite()) {
        return Err(ClassConfirmError::Factor(request.factor));
    }
    if request.event >= model.top_events.len() {
        return Err(ClassConfirmError::NoSuchEvent {
            event: request.event,
            count: model.top_events.len(),
        });
    }
    if !labels.describes(chain.transitions) {
        return Err(ClassConfirmError::LabelsMismatch);
    }
    let d = request.decomposition;
    let class_count = d.classes.len();
    let (bias, schedule) = match request.sampling {
        Sampling::Biased(bias) => (bias, None),
        Sampling::Steered(schedule) => (1.0, Some(schedule)),
    };
    let simulation = SimulationRequest {
        model,
        start: request.start,
        runs: request.runs,
        seed: request.seed,
        steps: d.mission_steps,
        bias,
        checks_per_step: 1,
    };
    let runs = request.runs;
    let report = |n: u64| {
        if let Some(p) = progress {
            p(n, runs);
        }
    };
    let control = SimulationControl {
        cancel,
        progress: Some(&report),
    };
    let observer = || Credit {
        space: &model.space,
        chain,
        labels,
        classify: &classify,
        event: request.event,
        mission: d.mission_steps,
        class_count,
        cells: Vec::new(),
        stopped: None,
        survived: None,
        tallies: vec![Tally::default(); class_count + PARTS],
        exposed: vec![0.0; class_count + PARTS],
        unmapped_runs: 0,
        largest_weight: 0.0,
        bad_class: None,
    };
    let observers = match schedule {
        None => simulate_observed(&simulation, &control, observer)?.1,
        Some(schedule) => {
            simulate_steered(&simulation, schedule, &control, observer).map_err(|e| match e {
                SteeredError::Simulation(e) => ClassConfirmError::from(e),
                e => ClassConfirmError::Steered(e),
            })?
        }
    };
    let mut tallies = vec![Tally::default(); class_count + PARTS];
    let mut exposed = vec![0.0f64; class_count + PARTS];
    let mut unmapped_runs = 0;
    let mut largest_weight: f64 = 0.0;
    for o in &observers {
        if let Some(class) = o.bad_class {
            return Err(ClassConfirmError::NoSuchClass {
                class,
                count: class_count,
            });
        }
        for (total, t) in tallies.iter_mut().zip(&o.tallies) {
            total.merge(t);
        }
        for (most, &w) in exposed.iter_mut().zip(&o.exposed) {
            *most = most.max(w);
        }
        unmapped_runs += o.unmapped_runs;
        largest_weight = largest_weight.max(o.largest_weight);
    }
    let plain = schedule.is_none() && bias == 1.0;
    let check = |t: &Tally, scale: f64| {
        let e = if plain && t.squares == t.sum {
            interval::plain(t.hits, runs)
        } else {
            interval::weighted(t.sum, t.squares, t.hits, runs)
        };
        Check::of(e, scale)
    };
    let part_scaled = |t: &Tally, chain: f64, scale: f64| {
        let check = check(t, scale);
        PartCheck {
            check,
            chain,
            ratio: (check.estimate > 0.0).then(|| chain / check.estimate),
            verdict: judge(chain, &check, None, request.factor, request.min_hits),
            scale,
        }
    };
    // A class no run made its change in: the largest weight of a run that made its group's.
    let mut group_most: std::collections::HashMap<usize, f64> = std::collections::HashMap::new();
    if let Some(group) = request.groups {
        for (i, &w) in exposed.iter().take(class_count).enumerate() {
            let most = group_most.entry(group(i)).or_insert(0.0);
            *most = most.max(w);
        }
    }
    let scale_of = |i: usize| -> f64 {
        match (exposed[i], request.groups) {
            (w, _) if w > 0.0 || i >= class_count => w,
            (_, Some(group)) => group_most.get(&group(i)).copied().unwrap_or(0.0),
            (_, None) => 0.0,
        }
    };
    let part = |i: usize, chain: f64| part_scaled(&tallies[i], chain, scale_of(i));
    let base = class_count;
    Ok(ClassConfirmResult {
        runs,
        seed: request.seed,
        bias: schedule.is_none().then_some(bias),
        factor: request.factor,
        min_hits: request.min_hits,
        classes: d
            .classes
            .iter()
            .enumerate()
            .map(|(i, c)| part(i, c.probability))
            .collect(),
        unclassified: part(base + UNCLASSIFIED, d.unclassified.probability),
        no_change: part(base + NO_CHANGE, d.no_change),
        initial: part(base + INITIAL, d.initial),
        unmapped: check(&tallies[base + UNMAPPED], exposed[base + UNMAPPED]),
        unmapped_runs,
        total: part_scaled(&tallies[base + TOTAL], d.total, largest_weight),
        largest_weight,
    })
}

/// The tallies after the classes': the unclassified, no change, initial, unmapped and total.
const UNCLASSIFIED: usize = 0;
const NO_CHANGE: usize = 1;
const INITIAL: usize = 2;
const UNMAPPED: usize = 3;
const TOTAL: usize = 4;
const PARTS: usize = 5;

/// One block's observer: the cells of the current run's boundaries, and the credits.
struct Credit<'a, F> {
    space: &'a CellSpace,
    chain: &'a Chain<'a>,
    labels: &'a ChangeLabels,
    classify: &'a F,
    event: usize,
    mission: usize,
    class_count: usize,
    /// The run's cell at each boundary so far.
    cells: Vec<Cell>,
    /// The configuration the absorbing check saw.
    stopped: Option<ConfigId>,
    /// The weight of a run that reached the horizon.
    survived: Option<f64>,
    /// Per tally, the weights credited to it.
    tallies: Vec<Tally>,
    /// Per tally, the largest weight of a run that made its change (entered or not).
    exposed: Vec<f64>,
    /// Runs that made an unmapped change.
    unmapped_runs: u64,
    largest_weight: f64,
    bad_class: Option<usize>,
}

impl<F: Fn(FaultTerm) -> Option<usize>> Credit<'_, F> {
    /// The tally of the run's change during step `k → k+1`, from its cell at boundary `k` to
    /// configuration `to`.
    fn tally_of(&mut self, k: usize, to: ConfigId) -> usize {
        let base = self.class_count;
        let from = self.cells[k];
        let term = self
            .labels
            .label_of(from.config, to)
            .zip(self.chain.state_of(from))
            .map(|(label, state)| FaultTerm {
                state,
                step: k,
                label,
            });
        match term.map(self.classify) {
            None => base + UNMAPPED,
            Some(None) => base + UNCLASSIFIED,
            Some(Some(class)) if class < self.class_count => class,
            Some(Some(class)) => {
                self.bad_class = Some(class);
                base + UNCLASSIFIED
            }
        }
    }
}

impl<F: Fn(FaultTerm) -> Option<usize>> RunObserver for Credit<'_, F> {
    fn start(&mut self, _run: u64) {
        self.cells.clear();
        self.stopped = None;
        self.survived = None;
    }

    fn boundary(&mut self, _k: usize, state: &[f64], modes: &[u32], components: &[u32]) {
        self.cells.push(Cell {
            region: self.space.locate(state, modes),
            config: self.space.config_of(components),
        });
    }

    fn stopped(&mut self, _state: &[f64], _modes: &[u32], components: &[u32]) {
        self.stopped = Some(self.space.config_of(components));
    }

    fn survived(&mut self, weight: f64) {
        self.survived = Some(weight);
    }

    fn end(&mut self, absorbed: Option<Absorbed>) {
        let base = self.class_count;
        // The run's last boundary `n` and its configuration there: the entry's (or the sink's)
        // when it was absorbed, else the horizon's.
        let (weight, n, last) = match (absorbed, self.stopped) {
            (Some(a), Some(config)) => (a.weight, self.cells.len(), config),
            _ => match (self.survived, self.cells.last()) {
                (Some(w), Some(cell)) => (w, self.cells.len() - 1, cell.config),
                _ => return,
            },
        };
        let entered =
            absorbed.is_some_and(|a| a.events & (1 << self.event) != 0 && a.step <= self.mission);
        if absorbed.is_some_and(|a| a.step == 0) {
            self.exposed[base + INITIAL] = self.exposed[base + INITIAL].max(weight);
            if entered {
                self.tallies[base + INITIAL].add(weight);
                self.tallies[base + TOTAL].add(weight);
                self.largest_weight = self.largest_weight.max(weight);
            }
            return;
        }
        let mut credit = base + NO_CHANGE;
        let mut unmapped = false;
        for k in 0..n {
            let to = if k + 1 == n {
                last
            } else {
                self.cells[k + 1].config
            };
            if to != self.cells[k].config {
                credit = self.tally_of(k, to);
                self.exposed[credit] = self.exposed[credit].max(weight);
                unmapped |= credit == base + UNMAPPED;
            }
        }
        if credit == base + NO_CHANGE {
            self.exposed[credit] = self.exposed[credit].max(weight);
        }
        self.unmapped_runs += u64::from(unmapped);
        if entered {
            self.tallies[credit].add(weight);
            self.tallies[base + TOTAL].add(weight);
            self.largest_weight = self.largest_weight.max(weight);
        }
    }
}

/// The steering of `steering`: the share of each step's change probability that follows the
/// chain (the rest is the plain bias), and the plain bias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steering {
    /// In `[0, 1)`: 0.9 puts nine tenths of each change's biased probability where the chain's
    /// fault terms lie.
    pub follow: f64,
    /// The failure bias of the rest (`confirm::default_bias`).
    pub bias: f64,
}

impl Steering {
    /// Nine tenths by the chain, the rest by the default bias of `model` over `mission_steps`.
    pub fn new(model: &Model, mission_steps: usize) -> Self {
        Self {
            follow: 0.9,
            bias: super::default_bias(model, mission_steps),
        }
    }
}

/// A schedule of failure biases over `d`'s mission that steers the runs' changes by the
/// chain's fault terms (`d.by_label_step`).
///
/// For a component `m` in state `s`, the labels that change `m` alone out of `s` form a group
/// `G`, with `T(k, L)` the chain's fault terms of label `L` at step `k` and
/// `R_k = Σ_{j ≥ k} Σ_{L ∈ G} T(j, L) + (P(TE within T) − Σ_{j, L ∈ G} T(j, L))`: the mass of
/// the Top Event whose last change is a later change of the group, plus all the rest. The
/// chain's hazard of `L` at step `k` is `T(k, L) / R_k`: under it the first change out of `s`
/// falls at step `k` with label `L` with probability `T(k, L) / R_0`, in proportion to the
/// class figures the runs are to check, and no change happens with the share of the rest. The
/// schedule's probability of the change is `follow · T(k, L) / R_k + (1 − follow) · bias ·
/// p(L)`, so every change the true law allows keeps at least `(1 − follow) · bias` times its
/// probability. A transition that is no single-component label gets the plain bias; a
/// component of rates has one factor per step, the rate-weighted mean of its transitions'
/// (`Schedule::new`).
pub fn steering(
    model: &Model,
    labels: &ChangeLabels,
    d: &Decomposition,
    steer: Steering,
) -> Result<Schedule, BiasError> {
    if !(steer.bias.is_finite() && steer.bias > 0.0) {
        return Err(BiasError::NotPositive(steer.bias));
    }
    let follow = steer.follow.clamp(0.0, 1.0 - 1e-9);
    let t_steps = d.mission_steps;
    // hazard[(m, s, s')][k]: the chain's hazard of the single change (m, s → s') at step k.
    let mut hazard: HashMap<(usize, u32, u32), Vec<f64>> = HashMap::new();
    let mut groups: BTreeMap<(usize, u32), Vec<usize>> = BTreeMap::new();
    for (l, label) in labels.labels.iter().enumerate() {
        if let [change] = label.changes.as_slice() {
            groups
                .entry((change.component, change.from))
                .or_default()
                .push(l);
        }
    }
    for (_, group) in groups {
        let fault_of = |k: usize| -> f64 { group.iter().map(|&l| d.by_label_step[l][k]).sum() };
        let group_total: f64 = (0..t_steps).map(fault_of).sum();
        let rest = (d.total - group_total).max(0.0);
        let mut remaining = group_total + rest;
        let mut rows: Vec<Vec<f64>> = vec![vec![0.0; t_steps]; group.len()];
        for k in 0..t_steps {
            let here = fault_of(k);
            for (row, &l) in rows.iter_mut().zip(&group) {
                let t = d.by_label_step[l][k];
                row[k] = if remaining > 0.0 { t / remaining } else { 0.0 };
            }
            remaining = (remaining - here).max(0.0);
        }
        for (row, &l) in rows.into_iter().zip(&group) {
            let c = labels.labels[l].changes[0];
            hazard.insert((c.component, c.from, c.to), row);
        }
    }
    Schedule::new(model, t_steps, |k, m, s, to| {
        let p = model.components[m].matrix.row(s as usize)[to as usize];
        let chain = hazard.get(&(m, s, to)).map_or(0.0, |h| h[k]);
        if p > 0.0 {
            follow * chain / p + (1.0 - follow) * steer.bias
        } else {
            steer.bias
        }
    })
}
