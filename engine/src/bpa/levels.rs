//! The BPA one depth at a time, for teaching: each level's candidates (every predecessor of a
//! kept cell of the level before, one step further back in time from the Top Event), which are
//! kept and which pruned by the truncation, and the exact total per depth. Computed apart from
//! the search's own loop, from the chain's predecessor lists, so that the two can be held
//! against each other: the kept candidates of all levels are exactly the nodes of the tree
//! (a test checks it bit for bit).

use super::{BpaParams, Visits};
use crate::markov::Chain;
use crate::truncation::TruncationRule;

/// One candidate of a level: a cell one step before a kept cell of the level before.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The chain state of the cell.
    pub state: u64,
    /// The kept candidate of the level before it steps into (`None` at depth 1: the event).
    pub parent: Option<u32>,
    /// Step probability `q` towards the parent (into the event at depth 1).
    pub step: f64,
    /// Path probability: the parent's times `q`.
    pub path: f64,
    /// Weight from the initial state within the mission time, when the visits were given.
    pub weight: Option<f64>,
    /// Whether the truncation keeps it (its path probability or weight at least `ε`, and
    /// above 0), so the search goes on from it.
    pub kept: bool,
}

/// One depth of the search.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    pub depth: usize,
    /// Every candidate, in decreasing path probability (ties by state).
    pub candidates: Vec<Candidate>,
    /// Indices into `candidates` of the kept ones, in the order of the level after's parents.
    pub kept: Vec<u32>,
    /// Σ path probability of the kept candidates.
    pub kept_probability: f64,
    /// Σ path probability over every sequence of this depth (`ε = 0`): first passage.
    pub exact: f64,
}

impl Level {
    pub fn pruned(&self) -> usize {
        self.candidates.len() - self.kept.len()
    }

    /// Σ path probability of the pruned candidates: what ε costs at this depth.
    pub fn pruned_probability(&self) -> f64 {
        self.candidates
            .iter()
            .filter(|c| !c.kept)
            .map(|c| c.path)
            .sum()
    }
}

/// Every level of the search of `params`, to its depth; `None` when it would look at more
/// than `edge_limit` predecessor edges. `visits` (as `search_in` takes them) give each
/// candidate's weight; a truncation by weight needs them.
pub fn levels(
    chain: &Chain<'_>,
    params: BpaParams,
    visits: Option<&Visits>,
    edge_limit: u64,
) -> Option<Vec<Level>> {
    let (event, depth) = (params.event, params.depth);
    let by_weight = params.truncation.rule() == TruncationRule::Weight;
    assert!(
        !by_weight || visits.is_some(),
        "a truncation by weight needs the visits"
    );
    let weight = |d: usize, state: usize, path: f64| visits.map(|v| path * v[d - 1][state]);
    let keep = |d: usize, state: usize, path: f64| {
        params.truncation.keeps(if by_weight {
            weight(d, state, path).unwrap_or(0.0)
        } else {
            path
        })
    };
    let exact: Vec<f64> = chain
        .first_passage(event, depth)
        .iter()
        .map(|f| {
            f.iter()
                .enumerate()
                .filter(|&(s, _)| chain.is_live(s))
                .map(|(_, p)| p)
                .sum()
        })
        .collect();
    let mut edges = 0u64;
    let mut out: Vec<Level> = Vec::new();
    for d in 1..=depth {
        let mut candidates = Vec::new();
        match out.last() {
            None => {
                let first = chain.first_passage(event, 1);
                for (s, &p) in first[0].iter().enumerate() {
                    if p > 0.0 && chain.is_live(s) {
                        candidates.push(Candidate {
                            state: s as u64,
                            parent: None,
                            step: p,
                            path: p,
                            weight: weight(1, s, p),
                            kept: keep(1, s, p),
                        });
                    }
                }
            }
            Some(before) => {
                for &k in &before.kept {
                    let parent = before.candidates[k as usize];
                    edges += chain.for_each_predecessor(parent.state as usize, |pred, q| {
                        let path = parent.path * q;
                        candidates.push(Candidate {
                            state: pred as u64,
                            parent: Some(k),
                            step: q,
                            path,
                            weight: weight(d, pred, path),
                            kept: keep(d, pred, path),
                        });
                    });
                    if edges > edge_limit {
                        return None;
                    }
                }
            }
        }
        if candidates.is_empty() {
            break;
        }
        candidates.sort_by(|a, b| b.path.total_cmp(&a.path).then(a.state.cmp(&b.state)));
        let kept: Vec<u32> = (0..candidates.len() as u32)
            .filter(|&i| candidates[i as usize].kept)
            .collect();
        let kept_probability = kept.iter().map(|&i| candidates[i as usize].path).sum();
        let done = kept.is_empty();
        out.push(Level {
            depth: d,
            candidates,
            kept,
            kept_probability,
            exact: exact[d - 1],
        });
        if done {
            break;
        }
    }
    Some(out)
}
