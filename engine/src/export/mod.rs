//! The mapped chain for other model checkers: `q` with the Top Event and sinks absorbing,
//! written as UMB (the binary format Storm and PRISM read), Storm's DRN text format, or PRISM's
//! explicit `.tra`/`.lab`/`.sta` files. Labels: `init`, `top_event` (the chosen event), one per
//! Top Event and one per sink; the cell vector of every state is its valuation.

pub mod drn;
pub mod prism;
pub mod umb;

use std::collections::HashMap;

use crate::markov::{Chain, StateClass};
use crate::space::{Cell, RegionKind, sink_name};

/// The chain as plain arrays, states numbered densely from 0.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportedChain {
    /// Chain state of each exported state.
    pub states: Vec<usize>,
    /// Row `i` is `ptr[i]..ptr[i+1]` of `target` and `probability`, targets ascending.
    pub ptr: Vec<u64>,
    pub target: Vec<u64>,
    pub probability: Vec<f64>,
    pub initial: Vec<bool>,
    /// `(label, which states carry it)`; label names are lowercase, digits and `_`.
    pub labels: Vec<(String, Vec<bool>)>,
    /// Names of the valuation fields: the variables, the modes, the components, then `sink`.
    pub fields: Vec<String>,
    /// 1-based partitions, modes and component states per state; `sink` is 0 for a regular
    /// cell and `1 + sink number` for a sink (whose partitions and modes are then 0).
    pub valuations: Vec<Vec<u64>>,
}

/// A label name as model checkers accept it: lowercase letters, digits and `_`.
pub fn label_name(text: &str) -> String {
    let mut out: String = text
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, '_');
    }
    out
}

impl ExportedChain {
    /// The states that matter: live ones, every state they reach, and the initial ones.
    /// `event` is the Top Event labelled `top_event`.
    pub fn new(chain: &Chain<'_>, initial: &[Cell], event: usize) -> Self {
        let map = chain.map;
        let space = map.space();
        let n = chain.state_count();
        let mut keep = vec![false; n];
        for s in 0..n {
            if chain.class(s) != StateClass::Live {
                continue;
            }
            keep[s] = true;
            let (region, config) = chain.split(s);
            for &t in map.row(region, config).targets {
                for step in chain.transitions.successors(config) {
                    keep[chain.state(t, step.config)] = true;
                }
            }
        }
        let initial_states: Vec<usize> = initial
            .iter()
            .filter_map(|&cell| chain.state_of(cell))
            .collect();
        for &s in &initial_states {
            keep[s] = true;
        }
        let states: Vec<usize> = (0..n).filter(|&s| keep[s]).collect();
        let index: HashMap<usize, u64> = states
            .iter()
            .enumerate()
            .map(|(i, &s)| (s, i as u64))
            .collect();
        let mut ptr = Vec::with_capacity(states.len() + 1);
        let mut target = Vec::new();
        let mut probability = Vec::new();
        ptr.push(0);
        let mut row: Vec<(u64, f64)> = Vec::new();
        for &s in &states {
            row.clear();
            if chain.class(s) == StateClass::Live {
                let (region, config) = chain.split(s);
                let r = map.row(region, config);
                for (t, c) in r.entries() {
                    for step in chain.transitions.successors(config) {
                        let to = chain.state(t, step.config);
                        row.push((index[&to], chain.q(c, step.probability)));
                    }
                }
                row.sort_by_key(|&(t, _)| t);
            } else {
                // Top Event cells and sinks are absorbing.
                row.push((index[&s], 1.0));
            }
            for &(t, p) in &row {
                target.push(t);
                probability.push(p);
            }
            ptr.push(target.len() as u64);
        }
        let mut initial = vec![false; states.len()];
        for s in initial_states {
            initial[index[&s] as usize] = true;
        }
        let mut labels = vec![(
            "top_event".to_string(),
            states
                .iter()
                .map(|&s| chain.in_top_event(s, event))
                .collect(),
        )];
        for (t, e) in chain.top_events.iter().enumerate() {
            labels.push((
                format!("event_{}", label_name(&e.name)),
                states.iter().map(|&s| chain.in_top_event(s, t)).collect(),
            ));
        }
        for sink in space.sink_regions() {
            let name = sink_name(space, space.region_kind(sink)).unwrap_or_default();
            labels.push((
                label_name(&name),
                states
                    .iter()
                    .map(|&s| chain.cell(s).region == sink)
                    .collect(),
            ));
        }
        let mut fields: Vec<String> = space
            .variables
            .iter()
            .map(|v| v.name.clone())
            .chain(space.modes.iter().map(|m| m.name.clone()))
            .chain(space.components.iter().map(|c| c.name.clone()))
            .collect();
        fields.push("sink".to_string());
        let sink_base = space.regular_regions();
        let valuations = states
            .iter()
            .map(|&s| {
                let cell = chain.cell(s);
                let d = space.describe(cell);
                let mut v: Vec<u64> = if d.kind == RegionKind::Regular {
                    d.partitions
                        .iter()
                        .chain(&d.modes)
                        .map(|&i| u64::from(i) + 1)
                        .collect()
                } else {
                    vec![0; space.variables.len() + space.modes.len()]
                };
                v.extend(d.components.iter().map(|&i| u64::from(i) + 1));
                v.push(if d.kind == RegionKind::Regular {
                    0
                } else {
                    cell.region.0 - sink_base + 1
                });
                v
            })
            .collect();
        Self {
            states,
            ptr,
            target,
            probability,
            initial,
            labels,
            fields,
            valuations,
        }
    }

    pub fn state_count(&self) -> usize {
        self.states.len()
    }

    pub fn transition_count(&self) -> usize {
        self.target.len()
    }

    /// The exported index of a chain state, if it was exported.
    pub fn index_of(&self, chain_state: usize) -> Option<usize> {
        self.states.binary_search(&chain_state).ok()
    }

    /// `P(F<=k top_event)` in every exported state, from the chain's first-passage products:
    /// 1 in the event, the sum of the first-passage probabilities of steps 1..=k elsewhere.
    pub fn bounded_reachability(&self, chain: &Chain<'_>, event: usize, k: usize) -> Vec<f64> {
        let passage = chain.first_passage(event, k);
        self.states
            .iter()
            .map(|&s| {
                if chain.in_top_event(s, event) {
                    1.0
                } else {
                    passage.iter().map(|f| f[s]).sum()
                }
            })
            .collect()
    }
}

/// The formats `ccmt export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Umb,
    Drn,
    /// PRISM's explicit files: `PATH.tra`, `PATH.lab`, `PATH.sta`.
    Prism,
}
