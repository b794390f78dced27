//! An independent check of the cell discretization: Monte Carlo trajectories of the real,
//! continuous-time system, never of the cell chain.
//!
//! A run starts from the scenario's initial state (or uniformly in a cell), draws component
//! changes at their exact times from their rates (per-step probabilities change at step
//! boundaries, as they are defined), and advances the state with the system's own `step` over
//! the partial durations between those times. The state is classified with the model's cell
//! space and Top Events at every step boundary, at every component change (just before and
//! just after it) and, with `checks_per_step > 1`, at as many equally spaced times per step.
//! Top Events and sinks are absorbing, as in the chain: a run ends in the first it enters.
//!
//! Entering an event and leaving it again between two checks would go unseen. Neither shipped
//! system can: the tank's flow is constant between its switching levels, which lie inside the
//! domain, so a level beyond ±3 m only moves further out until a component changes (and every
//! change is a check); the car never reverses (`x` does not decrease), so it never leaves
//! `x ≥ 500 m`. A system whose events can be crossed and left needs `checks_per_step`.
//!
//! With failure biasing (`laws.rs`) a run carries the likelihood ratio of everything drawn up
//! to the check that stops it, and its weight is that ratio. A run stopped at the check just
//! before a component change is stopped because the change is due, so the change's ratio is in
//! its weight too: leaving it out biases the weighted mean (by a factor F on those stops).
//!
//! Runs are independent; run `i` draws from its own counter-based stream of the seed, and the
//! results are summed in run order, so the figures are the same on any number of threads.

pub mod interval;
pub mod laws;
pub mod start;
pub mod steered;
pub mod stream;

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use rayon::prelude::*;

use crate::model::Model;
use crate::space::{Position, RegionId, RegionKind, sink_name};
use crate::topevent::TopEvent;

pub use self::interval::Estimate;
pub use self::laws::{BiasError, Law};
pub use self::start::{Start, StartState};
use self::stream::Stream;

/// Runs per parallel task: the granularity of progress and of a cancel.
const BLOCK: u64 = 256;

/// What to simulate.
pub struct SimulationRequest<'a> {
    pub model: &'a Model,
    pub start: &'a Start,
    pub runs: u64,
    pub seed: u64,
    /// The horizon, in steps of the model's `dt`: the probabilities are reported at every
    /// boundary `k = 0 ..= steps`.
    pub steps: usize,
    /// Failure bias factor `F` (1: plain sampling).
    pub bias: f64,
    /// Checks of the state per step (1: at the step boundaries and component changes only).
    pub checks_per_step: u32,
}

/// Cancel and progress, both optional.
#[derive(Default)]
pub struct SimulationControl<'a> {
    pub cancel: Option<&'a AtomicBool>,
    /// Called with the number of runs done so far, from worker threads.
    pub progress: Option<&'a (dyn Fn(u64) + Sync)>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulationError {
    #[error("cancelled")]
    Cancelled,
    #[error("{0}")]
    Bias(#[from] BiasError),
    #[error("the number of runs must be at least 1")]
    NoRuns,
    #[error("checks per step must be at least 1")]
    NoChecks,
    #[error("at most 32 Top Events are supported; the scenario has {0}")]
    TooManyTopEvents(usize),
}

/// The probability of one Top Event or sink by each step boundary.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub name: String,
    /// `by_step[k]`: absorbed by time `k · dt`.
    pub by_step: Vec<Estimate>,
}

/// The outcome of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    pub runs: u64,
    pub seed: u64,
    pub steps: usize,
    /// Seconds per step.
    pub dt: f64,
    pub bias: f64,
    pub checks_per_step: u32,
    pub top_events: Vec<Curve>,
    /// Every sink of the space (as `forward` lists them), whether or not it is in an event.
    pub sinks: Vec<Curve>,
    /// Per sink: whether some Top Event names it.
    pub sink_in_event: Vec<bool>,
    /// Runs whose state became NaN or infinite.
    pub numerical_failures: u64,
    /// Largest likelihood-ratio weight of a run that was absorbed (1 without bias).
    pub max_weight: f64,
}

impl Simulation {
    pub fn weighted(&self) -> bool {
        self.bias != 1.0
    }
}

/// How a run ended, when it was absorbed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Outcome {
    /// The first boundary by which it was absorbed.
    step: u32,
    /// Bit `t`: in Top Event `t`.
    events: u32,
    /// Index of the sink among the space's sinks, or `NO_SINK`.
    sink: u32,
    weight: f64,
}

const NO_SINK: u32 = u32::MAX;

/// Classifies continuous states with the model's cell space and Top Events.
///
/// It bins each variable with the space's own `Variable::position`, and remembers the last
/// partition's `[lo, hi)` per variable: a state still inside it is in the same partition (the
/// bounds are the very numbers `position` settles against), which spares the divisions on
/// most checks.
struct Classifier<'a> {
    model: &'a Model,
    partitions: Vec<u32>,
    bounds: Vec<(f64, f64)>,
}

impl<'a> Classifier<'a> {
    fn new(model: &'a Model) -> Self {
        let l = model.space.variables.len();
        Self {
            model,
            partitions: vec![0; l],
            bounds: vec![(f64::NAN, f64::NAN); l],
        }
    }

    /// The Top Events (as bits) and sink a state is in; `None` when it is in neither.
    fn absorbed(&mut self, state: &[f64], modes: &[u32], components: &[u32]) -> Option<(u32, u32)> {
        let space = &self.model.space;
        let mut regular = true;
        for (d, v) in space.variables.iter().enumerate() {
            let x = state[d];
            let (lo, hi) = self.bounds[d];
            if x >= lo && x < hi {
                continue;
            }
            match v.position(x) {
                Position::Cell(j) => {
                    self.partitions[d] = j;
                    self.bounds[d] = v.range(j);
                }
                _ => {
                    regular = false;
                    break;
                }
            }
        }
        let (region, kind) = if regular {
            (RegionId(u64::MAX), RegionKind::Regular)
        } else {
            let region = space.locate(state, modes);
            (region, space.region_kind(region))
        };
        let mut events = 0u32;
        for (t, event) in self.model.top_events.iter().enumerate() {
            if self.contains(event, region, kind, modes, components) {
                events |= 1 << t;
            }
        }
        let sink = match kind {
            RegionKind::Regular => NO_SINK,
            _ => (region.0 - space.regular_regions()) as u32,
        };
        (events != 0 || sink != NO_SINK).then_some((events, sink))
    }

    /// `TopEvent::contains` on a state whose partitions are known, without decoding a cell.
    fn contains(
        &self,
        event: &TopEvent,
        region: RegionId,
        kind: RegionKind,
        modes: &[u32],
        components: &[u32],
    ) -> bool {
        let allowed = event
            .components
            .iter()
            .zip(components)
            .all(|(a, &s)| a[s as usize]);
        if !allowed {
            return false;
        }
        match kind {
            RegionKind::Regular => {
                let Some(ranges) = &event.partitions else {
                    return false;
                };
                ranges
                    .iter()
                    .zip(&self.partitions)
                    .all(|(&(a, b), &j)| j >= a && j <= b)
                    && event.modes.iter().zip(modes).all(|(a, &m)| a[m as usize])
            }
            _ => event.sinks.contains(&region),
        }
    }
}

/// Watches the runs of `simulate_observed`: each run's state at every step boundary it
/// reaches unabsorbed (after the boundary's component changes, as the chain classifies a cell),
/// and how it ended. One observer sees the runs of one block, in run order.
pub trait RunObserver {
    /// Run `run` starts.
    fn start(&mut self, run: u64);
    /// The run is at boundary `k` (time `k·dt`) in this state, outside every Top Event and
    /// sink.
    fn boundary(&mut self, k: usize, state: &[f64], modes: &[u32], components: &[u32]);
    /// The run was absorbed at boundary `step` into the Top Events `events` (bits) or a sink,
    /// with this likelihood-ratio weight; or was not absorbed within the horizon (`None`).
    fn end(&mut self, absorbed: Option<Absorbed>);
    /// The check that absorbed the run saw this state and these components (called just
    /// before `end`; the components are those under which the state is in the event or sink:
    /// after the boundary's per-step changes, before a rate change the run stopped at).
    fn stopped(&mut self, _state: &[f64], _modes: &[u32], _components: &[u32]) {}
    /// The run reached the horizon unabsorbed with this likelihood-ratio weight (called just
    /// before `end(None)`).
    fn survived(&mut self, _weight: f64) {}
}

/// How an observed run was absorbed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Absorbed {
    pub step: usize,
    /// Bit `t`: in Top Event `t`.
    pub events: u32,
    pub weight: f64,
}

/// An observer that watches nothing.
struct Unobserved;

impl RunObserver for Unobserved {
    fn start(&mut self, _run: u64) {}
    fn boundary(&mut self, _k: usize, _state: &[f64], _modes: &[u32], _components: &[u32]) {}
    fn end(&mut self, _absorbed: Option<Absorbed>) {}
}

/// Samples `runs` trajectories and estimates the probability of each Top Event and sink by
/// each step boundary.
pub fn simulate(
    request: &SimulationRequest<'_>,
    control: &SimulationControl<'_>,
) -> Result<Simulation, SimulationError> {
    simulate_observed(request, control, || Unobserved).map(|(simulation, _)| simulation)
}

/// `simulate`, with an observer per block of runs (`observer()` makes one); the observers are
/// returned in block order, so that what they gathered can be summed in run order.
pub fn simulate_observed<O: RunObserver + Send>(
    request: &SimulationRequest<'_>,
    control: &SimulationControl<'_>,
    observer: impl Fn() -> O + Sync,
) -> Result<(Simulation, Vec<O>), SimulationError> {
    simulate_scheduled(request, None, control, observer)
}

/// `simulate_observed`, with the laws of each step taken from `schedule` (`steered`) instead
/// of the request's bias where one is given.
fn simulate_scheduled<O: RunObserver + Send>(
    request: &SimulationRequest<'_>,
    schedule: Option<&[Vec<Law>]>,
    control: &SimulationControl<'_>,
    observer: impl Fn() -> O + Sync,
) -> Result<(Simulation, Vec<O>), SimulationError> {
    let model = request.model;
    if request.runs == 0 {
        return Err(SimulationError::NoRuns);
    }
    if request.checks_per_step == 0 {
        return Err(SimulationError::NoChecks);
    }
    if model.top_events.len() > 32 {
        return Err(SimulationError::TooManyTopEvents(model.top_events.len()));
    }
    let laws = Law::for_model(model, request.bias)?;
    let sampler = Sampler {
        request,
        laws: &laws,
        schedule,
    };
    let blocks = request.runs.div_ceil(BLOCK);
    let done = AtomicU64::new(0);
    let cancelled = || control.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let results: Vec<(Vec<Outcome>, O)> = (0..blocks)
        .into_par_iter()
        .map(|b| {
            // After a cancel, the blocks not yet started are not even set up: with 10^9 runs
            // there are millions of them.
            if cancelled() {
                return None;
            }
            let mut out = Vec::new();
            let mut watch = observer();
            let mut classifier = Classifier::new(model);
            let first = b * BLOCK;
            let last = (first + BLOCK).min(request.runs);
            for run in first..last {
                watch.start(run);
                let outcome = sampler.run(run, &mut classifier, &mut watch);
                watch.end(outcome.map(|o| Absorbed {
                    step: o.step as usize,
                    events: o.events,
                    weight: o.weight,
                }));
                if let Some(o) = outcome {
                    out.push(o);
                }
            }
            let n = done.fetch_add(last - first, Ordering::Relaxed) + (last - first);
            if let Some(progress) = control.progress {
                progress(n);
            }
            Some((out, watch))
        })
        .while_some()
        .collect();
    if cancelled() {
        return Err(SimulationError::Cancelled);
    }
    let (outcomes, observers): (Vec<Vec<Outcome>>, Vec<O>) = results.into_iter().unzip();
    Ok((summarize(request, schedule.is_some(), &outcomes), observers))
}

struct Sampler<'a> {
    request: &'a SimulationRequest<'a>,
    laws: &'a [Law],
    /// Per step, the laws that replace `laws` (steered sampling).
    schedule: Option<&'a [Vec<Law>]>,
}

impl Sampler<'_> {
    /// One trajectory; `Some` when it is absorbed within the horizon.
    fn run(
        &self,
        run: u64,
        classifier: &mut Classifier<'_>,
        watch: &mut dyn RunObserver,
    ) -> Option<Outcome> {
        let request = self.request;
        let model = request.model;
        let system = model.system.as_ref();
        let laws_at = |k: usize| {
            self.schedule
                .and_then(|s| s.get(k))
                .map_or(self.laws, Vec::as_slice)
        };
        let mut laws = laws_at(0);
        let dt = model.dt;
        let weighted = request.bias != 1.0 || self.schedule.is_some();
        let mut stream = Stream::new(request.seed, run);
        let StartState {
            mut state,
            mut modes,
            mut components,
        } = request.start.sample(model, &mut stream);
        let mut log_weight = 0.0;
        let end = |step: usize, hit: (u32, u32), log_weight: f64| Outcome {
            step: step as u32,
            events: hit.0,
            sink: hit.1,
            weight: log_weight.exp(),
        };
        if let Some(hit) = classifier.absorbed(&state, &modes, &components) {
            watch.stopped(&state, &modes, &components);
            return Some(end(0, hit, log_weight));
        }
        watch.boundary(0, &state, &modes, &components);
        // The absolute time of each rate component's next change, the earliest of them, and
        // the log survival ratio per second of the current states.
        let mut clock: Vec<f64> = laws
            .iter()
            .zip(&components)
            .map(|(law, &s)| stream.exponential(law.biased_exit(s)))
            .collect();
        let mut next = earliest(&clock);
        let survival = |laws: &[Law], components: &[u32]| -> f64 {
            laws.iter()
                .zip(components)
                .map(|(law, &s)| law.log_survival_ratio(s))
                .sum()
        };
        let mut survival_rate = if weighted {
            survival(laws, &components)
        } else {
            0.0
        };
        let per_step = laws.iter().any(Law::is_per_step);
        let checks = request.checks_per_step;
        let mut t = 0.0;
        for k in 0..request.steps {
            if k > 0 && self.schedule.is_some() {
                // The step's own laws; a rate component's next change is drawn again at the
                // new rate (the exponential forgets the time already waited).
                laws = laws_at(k);
                for (m, law) in laws.iter().enumerate() {
                    if !law.is_per_step() {
                        clock[m] = t + stream.exponential(law.biased_exit(components[m]));
                    }
                }
                next = earliest(&clock);
                survival_rate = survival(laws, &components);
            }
            for c in 1..=checks {
                let t_check = if c == checks {
                    (k + 1) as f64 * dt
                } else {
                    (k as f64 + f64::from(c) / f64::from(checks)) * dt
                };
                loop {
                    let (m, t_change) = next;
                    let t_next = t_change.min(t_check);
                    let duration = t_next - t;
                    if duration > 0.0 {
                        system.step(duration, &mut state, &mut modes, &components);
                        log_weight += survival_rate * duration;
                        t = t_next;
                    }
                    if t_change > t_check {
                        break;
                    }
                    // Component `m` changes at `t`: check just before and just after. The
                    // change's own likelihood ratio counts in both: a run stopped "just
                    // before" is stopped because the change is due, so its weight must be the
                    // likelihood ratio of everything that decided the stop, the change too
                    // (without it the weights are biased by F per stop, and their mean is
                    // not the probability).
                    let (target, log_ratio) = laws[m].jump(components[m], stream.uniform());
                    log_weight += log_ratio;
                    if let Some(hit) = classifier.absorbed(&state, &modes, &components) {
                        watch.stopped(&state, &modes, &components);
                        return Some(end(k + 1, hit, log_weight));
                    }
                    components[m] = target;
                    clock[m] = t + stream.exponential(laws[m].biased_exit(target));
                    next = earliest(&clock);
                    if weighted {
                        survival_rate = survival(laws, &components);
                    }
                    if let Some(hit) = classifier.absorbed(&state, &modes, &components) {
                        watch.stopped(&state, &modes, &components);
                        return Some(end(k + 1, hit, log_weight));
                    }
                }
                if c == checks && per_step {
                    // The boundary: per-step changes first, then one check of the new cell,
                    // as the chain classifies (j, n) after q(j, n | j', n').
                    for (m, law) in laws.iter().enumerate() {
                        if law.is_per_step() {
                            let (target, log_ratio) = law.boundary(components[m], stream.uniform());
                            log_weight += log_ratio;
                            components[m] = target;
                        }
                    }
                }
                if let Some(hit) = classifier.absorbed(&state, &modes, &components) {
                    watch.stopped(&state, &modes, &components);
                    return Some(end(k + 1, hit, log_weight));
                }
            }
            watch.boundary(k + 1, &state, &modes, &components);
        }
        watch.survived(log_weight.exp());
        None
    }
}

/// The component with the earliest next change, and its time (infinite when none changes).
fn earliest(clock: &[f64]) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    for (m, &t) in clock.iter().enumerate() {
        if t < best.1 {
            best = (m, t);
        }
    }
    best
}

/// Sums the outcomes in run order into estimates by step.
fn summarize(
    request: &SimulationRequest<'_>,
    scheduled: bool,
    outcomes: &[Vec<Outcome>],
) -> Simulation {
    let model = request.model;
    let space = &model.space;
    let steps = request.steps;
    let weighted = request.bias != 1.0 || scheduled;
    let sink_names: Vec<String> = space
        .sink_regions()
        .map(|r| sink_name(space, space.region_kind(r)).unwrap_or_default())
        .collect();
    #[derive(Clone)]
    struct Tally {
        sum: Vec<f64>,
        squares: Vec<f64>,
        hits: Vec<u64>,
    }
    let empty = Tally {
        sum: vec![0.0; steps + 1],
        squares: vec![0.0; steps + 1],
        hits: vec![0; steps + 1],
    };
    let mut events = vec![empty.clone(); model.top_events.len()];
    let mut sinks = vec![empty; sink_names.len()];
    let mut numerical_failures = 0;
    let mut max_weight: f64 = 0.0;
    let failure_sink =
        (space.sink_region(RegionKind::NumericalFailure).0 - space.regular_regions()) as u32;
    for o in outcomes.iter().flatten() {
        let k = o.step as usize;
        let add = |tally: &mut Tally| {
            tally.sum[k] += o.weight;
            tally.squares[k] += o.weight * o.weight;
            tally.hits[k] += 1;
        };
        for (t, tally) in events.iter_mut().enumerate() {
            if o.events & (1 << t) != 0 {
                add(tally);
            }
        }
        if o.sink != NO_SINK {
            add(&mut sinks[o.sink as usize]);
            if o.sink == failure_sink {
                numerical_failures += 1;
            }
        }
        max_weight = max_weight.max(o.weight);
    }
    let curve = |name: &str, tally: &Tally| {
        let (mut sum, mut squares, mut hits) = (0.0, 0.0, 0u64);
        let by_step = (0..=steps)
            .map(|k| {
                sum += tally.sum[k];
                squares += tally.squares[k];
                hits += tally.hits[k];
                if weighted {
                    interval::weighted(sum, squares, hits, request.runs)
                } else {
                    interval::plain(hits, request.runs)
                }
            })
            .collect();
        Curve {
            name: name.to_string(),
            by_step,
        }
    };
    Simulation {
        runs: request.runs,
        seed: request.seed,
        steps,
        dt: model.dt,
        bias: request.bias,
        checks_per_step: request.checks_per_step,
        top_events: model
            .top_events
            .iter()
            .zip(&events)
            .map(|(e, tally)| curve(&e.name, tally))
            .collect(),
        sinks: sink_names
            .iter()
            .zip(&sinks)
            .map(|(name, tally)| curve(name, tally))
            .collect(),
        sink_in_event: space
            .sink_regions()
            .map(|r| model.top_events.iter().any(|e| e.sinks.contains(&r)))
            .collect(),
        numerical_failures,
        max_weight,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::Cell;

    /// The classifier agrees with `CellSpace::locate` and `TopEvent::contains` on states all
    /// over and outside the domain, NaN included, in any order of visits (its memory of the
    /// last partition must never change an answer).
    #[test]
    fn the_classifier_agrees_with_the_cell_space() {
        let text = r#"
[system]
kind = "drift"
velocity = { x = 1.0 }
[time]
dt = 1.0
[[variables]]
name = "x"
lower = -3
upper = 3
cells = 7
[[variables]]
name = "y"
lower = 0
upper = 1
cells = 3
[[components]]
name = "c"
states = ["ok", "bad"]
per_step = [["rest", 0.1], [0, 1]]
[quadrature]
points = [2, 2]
[initial]
state = { x = 0, y = 0.5 }
[[top_event]]
name = "box"
bounds = { x = [1, 3], y = [0, 0.5] }
components = { c = ["bad"] }
[[top_event]]
name = "edge"
sinks = ["x.below", "y.above"]
[[top_event]]
name = "wide"
bounds = { x = [-3, 0] }
sinks = ["x.above"]
components = { c = ["ok"] }
[analysis]
depth = 3
truncation = 1e-6
"#;
        let parsed = crate::scenario::parse("t.toml", text, std::path::Path::new(".")).unwrap();
        let model = Model::from_parsed(&parsed).unwrap();
        let mut classifier = Classifier::new(&model);
        let mut stream = Stream::new(3, 0);
        let special = [f64::NAN, f64::INFINITY, -3.0, 3.0, 1.0, 0.0];
        for i in 0..20_000 {
            let mut state = [-4.0 + 8.0 * stream.uniform(), -0.5 + 2.0 * stream.uniform()];
            if i % 17 == 0 {
                state[(i / 17) % 2] = special[(i / 34) % special.len()];
            }
            let components = [u32::from(stream.uniform() < 0.5)];
            let got = classifier.absorbed(&state, &[], &components);
            let cell = Cell {
                region: model.space.locate(&state, &[]),
                config: model.space.config_of(&components),
            };
            let mut events = 0;
            for (t, e) in model.top_events.iter().enumerate() {
                if e.contains(&model.space, cell) {
                    events |= 1 << t;
                }
            }
            let sink = match model.space.region_kind(cell.region) {
                RegionKind::Regular => NO_SINK,
                _ => (cell.region.0 - model.space.regular_regions()) as u32,
            };
            let expected = (events != 0 || sink != NO_SINK).then_some((events, sink));
            assert_eq!(got, expected, "state {state:?}, components {components:?}");
        }
    }
}
