//! Weights of the BPA's sequences from the initial state (semantics §8): the probability that
//! the system, started as the scenario says, enters the Top Event within the mission time `T`
//! through exactly a node's sequence, and the coverage of the tree in the same currency.
//!
//! With the Top Event absorbing and `π_t` the forward distribution at step `t`, a node at depth
//! `d` whose sequence starts in cell `s` weighs `path_probability × Σ_{t=0}^{T−d} π_t(s)`: the
//! first entries at different steps are disjoint events. One forward sweep of `T` steps gives
//! every weight, the cumulative visits being read off at steps `T − K … T − 1`.
//!
//! The part of `P(TE by T)` that enters through a component change within the last `K` steps
//! (what the tree can list as fault sequences) is `Σ_d Σ_c V_{T−d}(c) e_d(c)`, where `e_d(c)` is
//! the probability of a component change on the step out of `c` followed by `d − 1` steps
//! into the event with none: backward products over the steps with and without a change.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::bpa::{ROOT, Tree};
use crate::components::ConfigTransitions;
use crate::markov::{Chain, ChainError};
use crate::space::{Cell, ConfigId};

/// The weights of a tree and its coverage from the initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    /// The mission time `T` in steps.
    pub mission_steps: usize,
    /// Weight of every node, by node index.
    pub node: Vec<f64>,
    /// Coverage in the currency of weights.
    pub coverage: WeightCoverage,
}

/// How much of the probability of the Top Event within `T` the tree holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightCoverage {
    /// Σ weight of the kept depth-1 nodes.
    pub kept: f64,
    /// `P(TE by T)` from forward evolution, less the initial mass already in the event.
    pub exact: f64,
    /// The part of `exact` entering through a sequence of at most `K` steps with a component
    /// change: what an untruncated tree lists as fault sequences.
    pub with_component_events: f64,
    /// The part of `with_component_events` the kept tree holds: Σ weight of the kept nodes
    /// whose own step is the sequence's last component change.
    pub kept_with_component_events: f64,
    /// The part of `exact` on histories with a component change at any time before the entry
    /// (from the start of the mission, not only within the last `K` steps).
    pub after_component_events: f64,
    /// Σ weight of the depth-1 candidates the truncation pruned (`kept + pruned = exact` up to
    /// rounding), when the search weighed its candidates (`bpa::search_in` with the visits).
    pub pruned: Option<f64>,
}

impl WeightCoverage {
    /// Share of `exact` the kept depth-1 nodes carry.
    pub fn fraction(&self) -> f64 {
        share(self.kept, self.exact)
    }

    /// Share of the fault sequences' weight the kept tree holds.
    pub fn component_events_fraction(&self) -> f64 {
        share(self.kept_with_component_events, self.with_component_events)
    }
}

fn share(part: f64, whole: f64) -> f64 {
    if whole > 0.0 { part / whole } else { 1.0 }
}

/// Why the weights were not computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightError {
    #[error("the weights were cancelled")]
    Cancelled,
    #[error("{0}")]
    Chain(#[from] ChainError),
}

/// The weights of `tree`'s nodes from `initial` over a mission of `mission_steps` steps. The
/// sweep checks `cancel` every step.
pub fn weigh(
    chain: &Chain<'_>,
    tree: &Tree,
    initial: &[(Cell, f64)],
    mission_steps: usize,
    cancel: Option<&AtomicBool>,
) -> Result<Weights, WeightError> {
    let event = tree.params.event;
    let depth = tree.params.depth;
    let states = chain.state_count();
    let cancelled = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let same = |a: ConfigId, b: ConfigId| a == b;
    let differ = |a: ConfigId, b: ConfigId| a != b;

    // e_d for d = 1..=K: a change out of the cell, then d − 1 steps in with none.
    let mut unchanged = chain.indicator(event);
    let mut change_then_in = Vec::with_capacity(depth);
    for d in 1..=depth {
        if cancelled() {
            return Err(WeightError::Cancelled);
        }
        change_then_in.push(chain.backward_product(&unchanged, differ));
        if d < depth {
            unchanged = chain.backward_product(&unchanged, same);
        }
    }

    // Nodes by depth, and the part of each node's step that is its sequence's last component
    // change (the rest of the path to the event keeping the configuration).
    let mut by_depth: Vec<Vec<u32>> = vec![Vec::new(); depth + 1];
    for (d, level) in tree.levels.iter().enumerate() {
        by_depth[d + 1].extend(level.start as u32..level.end as u32);
    }
    let last_change = last_change_probability(chain, tree);
    let mut node = vec![0.0; tree.nodes.len()];
    let mut p = chain.distribution(initial);
    let mut next = vec![0.0; states];
    let mut visits = vec![0.0; states];
    let start_in_event: f64 = in_event(chain, &p, event);
    let mut with_component_events = 0.0;
    let mut kept_with_component_events = 0.0;
    for t in 0..mission_steps {
        if cancelled() {
            return Err(WeightError::Cancelled);
        }
        for (v, &x) in visits.iter_mut().zip(&p) {
            *v += x;
        }
        // Nodes at depth d = T − t read their visits up to step T − d now.
        let d = mission_steps - t;
        if d <= depth {
            for &i in &by_depth[d] {
                let n = &tree.nodes[i as usize];
                let v = visits[n.state as usize];
                node[i as usize] = n.path_probability * v;
                kept_with_component_events += last_change[i as usize] * v;
            }
            with_component_events += dot_live(chain, &visits, &change_then_in[d - 1]);
        }
        chain.forward_step(&p, &mut next);
        std::mem::swap(&mut p, &mut next);
    }
    let exact = in_event(chain, &p, event) - start_in_event;
    let kept = tree.nodes[tree.roots.clone()]
        .iter()
        .zip(&node[tree.roots.clone()])
        .map(|(_, w)| w)
        .sum();
    let after_component_events =
        exact - unchanged_probability(chain, initial, event, mission_steps)?;
    Ok(Weights {
        mission_steps,
        node,
        coverage: WeightCoverage {
            kept,
            exact,
            with_component_events,
            kept_with_component_events,
            after_component_events,
            pruned: tree
                .coverage
                .per_depth
                .first()
                .and_then(|d| d.pruned_weight),
        },
    })
}

/// `Σ_e q(e | s)` over the event's cells `e` reached without a component change.
fn unchanged_entry(chain: &Chain<'_>, state: usize, event: usize) -> f64 {
    let (region, config) = chain.split(state);
    let h = chain.transitions.probability(config, config);
    if h == 0.0 {
        return 0.0;
    }
    chain
        .map
        .row(region, config)
        .entries()
        .filter(|&(t, _)| chain.in_top_event(chain.state(t, config), event))
        .map(|(_, count)| chain.q(count, h))
        .sum()
}

/// Per node, the probability of following its path into the event with its own step the last
/// component change: for a depth-1 node the changing part of its entry; deeper, its step when it
/// changes the configuration, times the parent's path without any change (0 when its step
/// keeps the configuration).
fn last_change_probability(chain: &Chain<'_>, tree: &Tree) -> Vec<f64> {
    let event = tree.params.event;
    // The probability of each node's path with no change at all; parents precede children.
    let mut clear = vec![0.0; tree.nodes.len()];
    let mut last = vec![0.0; tree.nodes.len()];
    for (i, n) in tree.nodes.iter().enumerate() {
        let state = n.state as usize;
        if n.parent == ROOT {
            clear[i] = unchanged_entry(chain, state, event);
            last[i] = (n.step_probability - clear[i]).max(0.0);
            continue;
        }
        let parent = &tree.nodes[n.parent as usize];
        let changes = chain.cell(state).config != chain.cell(parent.state as usize).config;
        if changes {
            last[i] = n.step_probability * clear[n.parent as usize];
        } else {
            clear[i] = n.step_probability * clear[n.parent as usize];
        }
    }
    last
}

/// Probability in Top Event `event`.
fn in_event(chain: &Chain<'_>, p: &[f64], event: usize) -> f64 {
    p.iter()
        .enumerate()
        .filter(|&(s, _)| chain.in_top_event(s, event))
        .map(|(_, x)| x)
        .sum()
}

/// `Σ_s a(s) b(s)` over live states.
fn dot_live(chain: &Chain<'_>, a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .enumerate()
        .filter(|&(s, _)| chain.is_live(s))
        .map(|(_, (x, y))| x * y)
        .sum()
}

/// `P(TE by T)` on histories without any component change: forward evolution under only the
/// steps that keep the configuration (a substochastic `h`).
fn unchanged_probability(
    chain: &Chain<'_>,
    initial: &[(Cell, f64)],
    event: usize,
    steps: usize,
) -> Result<f64, ChainError> {
    let diagonal: ConfigTransitions = chain.transitions.filtered(|a, b| a == b);
    let unchanged = chain.with_transitions(&diagonal)?;
    let mut p = unchanged.distribution(initial);
    let start = in_event(&unchanged, &p, event);
    let mut next = vec![0.0; p.len()];
    for _ in 0..steps {
        unchanged.forward_step(&p, &mut next);
        std::mem::swap(&mut p, &mut next);
    }
    Ok(in_event(&unchanged, &p, event) - start)
}
