//! Uncertainty of the failure data, as PRA practice propagates it: the uncertain entries of the
//! component matrices (an error factor or bounds beside a value) are sampled `N` times, and
//! each sample re-runs forward evolution on the same map (never the simulator), giving
//! P(TE by T), the weight of each listed sequence and the curve P(TE by step k). The report is
//! their mean and 5 / 50 / 95 % points.
//!
//! Sample `i` draws from the stream `(seed, i)`, so the figures are the same on any thread
//! count. A draw that makes a per-step row invalid (its `"rest"` below 0) is drawn again from
//! the same stream and counted.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use rayon::prelude::*;

use crate::bpa::Tree;
use crate::components::{ConfigTransitions, StepMatrix};
use crate::markov::{Chain, ChainError};
use crate::model::Model;
use crate::montecarlo::stream::Stream;
use crate::space::ConfigId;

/// Mean and 5 / 50 / 95 % points of a sampled figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantiles {
    pub mean: f64,
    pub p05: f64,
    pub p50: f64,
    pub p95: f64,
}

impl Quantiles {
    /// From samples (in any order): the mean, and quantiles by linear interpolation between
    /// order statistics (Hyndman and Fan's type 7, numpy's default).
    pub fn of(samples: &[f64]) -> Self {
        let mut sorted = samples.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let at = |q: f64| -> f64 {
            if n == 0 {
                return f64::NAN;
            }
            let h = (n - 1) as f64 * q;
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        };
        Self {
            mean: samples.iter().sum::<f64>() / n.max(1) as f64,
            p05: at(0.05),
            p50: at(0.5),
            p95: at(0.95),
        }
    }
}

/// What the sampling computes.
#[derive(Debug, Clone, PartialEq)]
pub struct UncertaintyRequest<'a> {
    pub samples: usize,
    pub seed: u64,
    /// The mission time of P(TE by T) and of the weights, in steps.
    pub mission_steps: usize,
    /// The tree's nodes whose weights are sampled (the listed sequences).
    pub nodes: &'a [u32],
    /// Steps of the sampled curve P(TE by step k), `0` for none.
    pub curve_steps: usize,
}

/// The sampled figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    pub samples: usize,
    pub seed: u64,
    /// Uncertain entries sampled per run.
    pub entries: usize,
    /// Draws taken again because they made a row invalid.
    pub redrawn: u64,
    pub top_event: Quantiles,
    /// One per requested node, in the request's order.
    pub sequences: Vec<Quantiles>,
    /// Per step `k = 0 ..= curve_steps`.
    pub curve: Vec<Quantiles>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UncertaintyError {
    #[error(
        "the scenario gives no uncertain failure data; write an entry as {{ value = 2e-7, error_factor = 3 }} or {{ value = 2e-7, bounds = [1e-7, 4e-7] }}"
    )]
    NothingUncertain,
    #[error("the number of samples must be at least 1")]
    NoSamples,
    #[error(
        "a sample of the failure data keeps making a row invalid (component `{component}`); the bounds or error factor reach probabilities that leave nothing for \"rest\""
    )]
    Unsampleable { component: String },
    #[error("the uncertainty analysis was cancelled")]
    Cancelled,
    #[error("{0}")]
    Chain(#[from] ChainError),
}

/// One sample's figures.
struct Sample {
    top_event: f64,
    weights: Vec<f64>,
    curve: Vec<f64>,
}

/// How a listed node's path probability is rebuilt under other `h`: per step, the terms
/// `g × h(to | from)` with `g` fixed by the map.
struct PathTerms {
    steps: Vec<Vec<(f64, ConfigId, ConfigId)>>,
}

impl PathTerms {
    fn of(chain: &Chain<'_>, tree: &Tree, node: u32) -> Self {
        let path = tree.path(node);
        let event = tree.params.event;
        let inv = 1.0 / f64::from(chain.map.samples_per_cell());
        let steps = path
            .iter()
            .enumerate()
            .map(|(k, &i)| {
                let from = tree.nodes[i as usize].state as usize;
                let next = path
                    .get(k + 1)
                    .map(|&j| tree.nodes[j as usize].state as usize);
                let (region, config) = chain.split(from);
                let mut terms = Vec::new();
                for step in chain.transitions.successors(config) {
                    for (target, count) in chain.map.row(region, config).entries() {
                        let s = chain.state(target, step.config);
                        let wanted = match next {
                            Some(t) => s == t,
                            None => chain.in_top_event(s, event),
                        };
                        if wanted {
                            terms.push((f64::from(count) * inv, config, step.config));
                        }
                    }
                }
                terms
            })
            .collect();
        Self { steps }
    }

    fn probability(&self, transitions: &ConfigTransitions) -> f64 {
        self.steps
            .iter()
            .map(|terms| {
                terms
                    .iter()
                    .map(|&(g, from, to)| g * transitions.probability(from, to))
                    .sum::<f64>()
            })
            .product()
    }
}

/// Samples the failure data of `model` and propagates it to P(TE by T), the weights of the
/// requested nodes of `tree` and the curve. `progress` gets the number of samples done.
pub fn sample(
    model: &Model,
    chain: &Chain<'_>,
    tree: &Tree,
    request: &UncertaintyRequest<'_>,
    cancel: Option<&AtomicBool>,
    progress: Option<&(dyn Fn(u64) + Sync)>,
) -> Result<Uncertainty, UncertaintyError> {
    let entries: usize = model.components.iter().map(|c| c.uncertain.len()).sum();
    if entries == 0 {
        return Err(UncertaintyError::NothingUncertain);
    }
    if request.samples == 0 {
        return Err(UncertaintyError::NoSamples);
    }
    let event = tree.params.event;
    let terms: Vec<PathTerms> = request
        .nodes
        .iter()
        .map(|&n| PathTerms::of(chain, tree, n))
        .collect();
    let depth_of: Vec<usize> = request.nodes.iter().map(|&n| tree.depth(n)).collect();
    let state_of: Vec<usize> = request
        .nodes
        .iter()
        .map(|&n| tree.nodes[n as usize].state as usize)
        .collect();
    let redrawn = AtomicU64::new(0);
    let done = AtomicU64::new(0);
    let cancelled = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let runs: Vec<Result<Sample, UncertaintyError>> = (0..request.samples)
        .into_par_iter()
        .map(|i| {
            if cancelled() {
                return Err(UncertaintyError::Cancelled);
            }
            let matrices = draw(model, request.seed, i as u64, &redrawn)?;
            let transitions = ConfigTransitions::new(&model.space, &matrices);
            let sampled = chain.with_transitions(&transitions)?;
            let run = sweep(
                &sampled,
                &model.initial,
                event,
                request,
                &terms,
                &depth_of,
                &state_of,
                &transitions,
            );
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                p(n);
            }
            Ok(run)
        })
        .collect();
    let mut samples = Vec::with_capacity(runs.len());
    for r in runs {
        samples.push(r?);
    }
    let column = |f: &dyn Fn(&Sample) -> f64| -> Quantiles {
        Quantiles::of(&samples.iter().map(f).collect::<Vec<_>>())
    };
    Ok(Uncertainty {
        samples: request.samples,
        seed: request.seed,
        entries,
        redrawn: redrawn.load(Ordering::Relaxed),
        top_event: column(&|s| s.top_event),
        sequences: (0..request.nodes.len())
            .map(|k| column(&|s| s.weights[k]))
            .collect(),
        curve: (0..=request.curve_steps.min(curve_len(&samples)))
            .map(|k| column(&|s| s.curve[k]))
            .collect(),
    })
}

fn curve_len(samples: &[Sample]) -> usize {
    samples
        .first()
        .map_or(0, |s| s.curve.len().saturating_sub(1))
}

/// Sample `i`'s component matrices.
fn draw(
    model: &Model,
    seed: u64,
    i: u64,
    redrawn: &AtomicU64,
) -> Result<Vec<StepMatrix>, UncertaintyError> {
    /// Draws a sample may take again before the data is declared unsampleable.
    const TRIES: usize = 1000;
    let mut stream = Stream::new(seed, i);
    let mut out = Vec::with_capacity(model.components.len());
    for (m, c) in model.components.iter().enumerate() {
        if c.uncertain.is_empty() {
            out.push(c.matrix.clone());
            continue;
        }
        let mut tries = 0;
        loop {
            let values: Vec<f64> = c
                .uncertain
                .iter()
                .map(|u| u.law.at(stream.normal(), stream.uniform()))
                .collect();
            match c.with_values(&values, model.dt) {
                Ok(matrix) => {
                    out.push(matrix);
                    break;
                }
                Err(_) if tries < TRIES => {
                    tries += 1;
                    redrawn.fetch_add(1, Ordering::Relaxed);
                }
                Err(_) => {
                    return Err(UncertaintyError::Unsampleable {
                        component: model.space.components[m].name.clone(),
                    });
                }
            }
        }
    }
    Ok(out)
}

/// One sample's forward sweep: P(TE by T), the requested weights (path probability under this
/// sample's `h` times the start cell's expected visits up to `T − d`) and the curve.
#[allow(clippy::too_many_arguments)] // the parts of one request, kept apart for the hot loop
fn sweep(
    chain: &Chain<'_>,
    initial: &[(crate::space::Cell, f64)],
    event: usize,
    request: &UncertaintyRequest<'_>,
    terms: &[PathTerms],
    depth_of: &[usize],
    state_of: &[usize],
    transitions: &ConfigTransitions,
) -> Sample {
    let mission = request.mission_steps;
    let steps = mission.max(request.curve_steps);
    let in_event = |p: &[f64]| -> f64 {
        p.iter()
            .enumerate()
            .filter(|&(s, _)| chain.in_top_event(s, event))
            .map(|(_, x)| x)
            .sum()
    };
    let mut p = chain.distribution(initial);
    let mut next = vec![0.0; p.len()];
    let start = in_event(&p);
    let mut visits = vec![0.0; request.nodes.len()];
    let mut weights = vec![0.0; request.nodes.len()];
    let mut curve = Vec::with_capacity(request.curve_steps + 1);
    let mut top_event = 0.0;
    for t in 0..=steps {
        if t <= request.curve_steps {
            curve.push(in_event(&p));
        }
        if t == mission {
            top_event = in_event(&p) - start;
        }
        if t < mission {
            for (k, v) in visits.iter_mut().enumerate() {
                *v += p[state_of[k]];
                if mission - t == depth_of[k] {
                    weights[k] = terms[k].probability(transitions) * *v;
                }
            }
        }
        if t < steps {
            chain.forward_step(&p, &mut next);
            std::mem::swap(&mut p, &mut next);
        }
    }
    Sample {
        top_event,
        weights,
        curve,
    }
}
