//! The heaviest member sequences of a scenario class, found exactly (semantics §11). A member
//! of a class is a cell `x` of its region whose step changes the configuration by the class's
//! label (the last component change), then a path with no change into the Top Event; within
//! the class it weighs `path × Σ_k π_k(x)` over the window's steps `k` with `k + d ≤ T` (`d`
//! the member's steps, the change's included).
//!
//! A tree truncated by weight would find them, but on fine cells a class's mass spreads over
//! millions of sequences of forty steps and more, and the tree must hold every partial path
//! heavier than the tenth member. Instead, a backward dynamic programme gives, for every state
//! of the configuration after the change and every depth, the weight of the heaviest member
//! that continues it (`H`, a max-product version of the backward products); a best-first
//! search from the Top Event, each partial path ranked by its product times `H` (an exact
//! bound, so the search never expands a path that cannot beat what it has), then pops the
//! members in decreasing weight and stops after the `k` heaviest. Rounding can swap two members
//! whose weights agree to the last bits; their order is then by state.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use crate::decompose::ChangeLabels;
use crate::markov::Chain;

/// One class as the search sees it.
pub struct ClassTarget<'a> {
    pub label: usize,
    /// The window's steps `k`, inclusive.
    pub first_step: usize,
    pub last_step: usize,
    /// Whether a state lies in the class's region.
    pub in_region: &'a (dyn Fn(usize) -> bool + Sync),
}

/// A member found: its states from the change on and its weight within the class.
#[derive(Debug, Clone, PartialEq)]
pub struct FoundMember {
    pub states: Vec<u32>,
    pub weight: f64,
}

/// What one class's search gave.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassSearch {
    pub members: Vec<FoundMember>,
    /// Partial paths taken off the queue.
    pub popped: u64,
    /// The search stopped at its budget of pops before it had `k` members.
    pub stopped: bool,
}

/// `π_k(x)` for `k = 0 .. T − 1` of every live state whose configuration some change leaves:
/// what a member's weight reads.
pub struct Occupancy {
    steps: usize,
    /// `slot[state]`: the row of the state, or `u32::MAX`.
    slot: Vec<u32>,
    pi: Vec<f64>,
}

impl Occupancy {
    pub fn new(
        chain: &Chain<'_>,
        initial: &[(crate::space::Cell, f64)],
        labels: &ChangeLabels,
        steps: usize,
    ) -> Self {
        let n = chain.state_count();
        let mut slot = vec![u32::MAX; n];
        let mut rows = 0u32;
        for (s, slot) in slot.iter_mut().enumerate() {
            if chain.is_live(s) && !labels.leaving(chain.cell(s).config).is_empty() {
                *slot = rows;
                rows += 1;
            }
        }
        let mut pi = vec![0.0; rows as usize * steps];
        let mut p = chain.distribution(initial);
        let mut next = vec![0.0; n];
        for k in 0..steps {
            for (s, &row) in slot.iter().enumerate() {
                if row != u32::MAX {
                    pi[row as usize * steps + k] = p[s];
                }
            }
            if k + 1 < steps {
                chain.forward_step(&p, &mut next);
                std::mem::swap(&mut p, &mut next);
            }
        }
        Self { steps, slot, pi }
    }

    /// The bytes it would take for a chain.
    pub fn bytes(chain: &Chain<'_>, steps: usize) -> u64 {
        (chain.state_count() as u64).saturating_mul(steps as u64 * 8 + 4)
    }

    /// `Σ π_k(x)` over `k` in `first ..= last`, in increasing `k`.
    fn window_sum(&self, state: usize, first: usize, last: usize) -> f64 {
        let row = self.slot[state];
        if row == u32::MAX || first > last {
            return 0.0;
        }
        let base = row as usize * self.steps;
        self.pi[base + first..=base + last.min(self.steps - 1)]
            .iter()
            .sum()
    }
}

/// The states' weights for members starting there: `A(x, d) = Σ π_k(x)` over the window's `k`
/// with `k ≤ T − d`, for every depth `d = 1 ..= T` (element `d − 1`), 0 outside the class.
fn start_weights(
    chain: &Chain<'_>,
    labels: &ChangeLabels,
    occupancy: &Occupancy,
    target: &ClassTarget<'_>,
    mission: usize,
) -> Vec<Vec<(u32, f64)>> {
    let candidates: Vec<usize> = (0..chain.state_count())
        .filter(|&s| {
            chain.is_live(s)
                && (target.in_region)(s)
                && labels
                    .leaving(chain.cell(s).config)
                    .iter()
                    .any(|l| l.label == target.label)
        })
        .collect();
    (1..=mission)
        .map(|d| {
            let last = (mission - d).min(target.last_step);
            candidates
                .iter()
                .map(|&x| (x as u32, occupancy.window_sum(x, target.first_step, last)))
                .filter(|&(_, a)| a > 0.0)
                .collect()
        })
        .collect()
}

/// A node of the search: a partial path from `state` (at `depth` steps from the event) into
/// the event, with no change (a chain) or starting with the class's change (a member).
#[derive(Clone, Copy)]
struct Partial {
    state: u32,
    depth: u32,
    parent: u32,
    path: f64,
    member: bool,
}

const NONE: u32 = u32::MAX;

#[derive(PartialEq)]
struct Queued {
    priority: f64,
    id: u32,
}

impl Eq for Queued {}

impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Queued {
    fn cmp(&self, other: &Self) -> Ordering {
        self.priority
            .total_cmp(&other.priority)
            .then(other.id.cmp(&self.id))
    }
}

/// The `k` heaviest members of a class (fewer when it has fewer), in decreasing weight;
/// `budget` bounds the partial paths taken off the queue.
#[allow(clippy::too_many_arguments)] // one class's search over one chain
pub fn heaviest(
    chain: &Chain<'_>,
    labels: &ChangeLabels,
    occupancy: &Occupancy,
    event: usize,
    mission: usize,
    target: &ClassTarget<'_>,
    k: usize,
    budget: u64,
) -> ClassSearch {
    let n = chain.state_count();
    let a = start_weights(chain, labels, occupancy, target, mission);
    // A as a dense lookup per depth for the programme: a(d)[x].
    let dense = |d: usize| -> Vec<f64> {
        let mut v = vec![0.0; n];
        if d >= 1 && d <= mission {
            for &(x, w) in &a[d - 1] {
                v[x as usize] = w;
            }
        }
        v
    };
    let changes_into = |from: usize, to: usize| -> bool {
        let (cf, ct) = (chain.cell(from).config, chain.cell(to).config);
        cf != ct && labels.label_of(cf, ct) == Some(target.label)
    };
    let ranked = chain.ranked_predecessors();
    // H[j − 1][s]: the heaviest member continuing a chain at `s` at depth j (the product of its
    // steps before `s` times A), from j = T down to 1.
    let mut h: Vec<Vec<f64>> = vec![Vec::new(); mission];
    let mut above = vec![0.0; n];
    for j in (1..=mission).rev() {
        let a_next = dense(j + 1);
        let current: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|s| {
                if !chain.is_live(s) {
                    return 0.0;
                }
                let (preds, qs) = ranked.of(s);
                let config = chain.cell(s).config;
                let mut best: f64 = 0.0;
                for (&p, &q) in preds.iter().zip(qs) {
                    let p = p as usize;
                    let value = if chain.cell(p).config == config {
                        q * above[p]
                    } else if changes_into(p, s) {
                        q * a_next[p]
                    } else {
                        0.0
                    };
                    best = best.max(value);
                }
                best
            })
            .collect();
        above.clone_from(&current);
        h[j - 1] = current;
    }

    // The search, from the event's entries.
    let mut nodes: Vec<Partial> = Vec::new();
    let mut queue: BinaryHeap<Queued> = BinaryHeap::new();
    let push =
        |nodes: &mut Vec<Partial>, queue: &mut BinaryHeap<Queued>, node: Partial, priority: f64| {
            if priority > 0.0 {
                let id = nodes.len() as u32;
                nodes.push(node);
                queue.push(Queued { priority, id });
            }
        };
    let a1 = dense(1);
    for s in 0..n {
        if !chain.is_live(s) {
            continue;
        }
        let (region, config) = chain.split(s);
        let mut same = 0.0;
        let mut change = 0.0;
        for (t, count) in chain.map.row(region, config).entries() {
            for step in chain.transitions.successors(config) {
                let target_state = chain.state(t, step.config);
                if !chain.in_top_event(target_state, event) {
                    continue;
                }
                let q = chain.q(count, step.probability);
                if step.config == config {
                    same += q;
                } else if labels.label_of(config, step.config) == Some(target.label) {
                    change += q;
                }
            }
        }
        if same > 0.0 && mission >= 1 {
            let node = Partial {
                state: s as u32,
                depth: 1,
                parent: NONE,
                path: same,
                member: false,
            };
            push(&mut nodes, &mut queue, node, same * h[0][s]);
        }
        if change > 0.0 && a1[s] > 0.0 {
            let node = Partial {
                state: s as u32,
                depth: 1,
                parent: NONE,
                path: change,
                member: true,
            };
            push(&mut nodes, &mut queue, node, change * a1[s]);
        }
    }
    let mut out = ClassSearch {
        members: Vec::new(),
        popped: 0,
        stopped: false,
    };
    while let Some(Queued { priority, id }) = queue.pop() {
        if out.members.len() >= k {
            break;
        }
        out.popped += 1;
        if out.popped > budget {
            out.stopped = true;
            break;
        }
        let node = nodes[id as usize];
        if node.member {
            let mut states = vec![node.state];
            let mut at = node.parent;
            while at != NONE {
                states.push(nodes[at as usize].state);
                at = nodes[at as usize].parent;
            }
            out.members.push(FoundMember {
                states,
                weight: priority,
            });
            continue;
        }
        let j = node.depth as usize;
        if j >= mission {
            continue;
        }
        let s = node.state as usize;
        let config = chain.cell(s).config;
        let (preds, qs) = ranked.of(s);
        for (&p, &q) in preds.iter().zip(qs) {
            let pu = p as usize;
            let path = node.path * q;
            if chain.cell(pu).config == config {
                let bound = path * h[j][pu];
                let child = Partial {
                    state: p,
                    depth: j as u32 + 1,
                    parent: id,
                    path,
                    member: false,
                };
                push(&mut nodes, &mut queue, child, bound);
            } else if changes_into(pu, s) {
                let weight = a[j]
                    .binary_search_by_key(&p, |&(x, _)| x)
                    .map_or(0.0, |i| path * a[j][i].1);
                let child = Partial {
                    state: p,
                    depth: j as u32 + 1,
                    parent: id,
                    path,
                    member: true,
                };
                push(&mut nodes, &mut queue, child, weight);
            }
        }
    }
    out
}
