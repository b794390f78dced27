//! The Backtracking Process Algorithm (semantics §5): a breadth-first search backwards from the
//! Top Event over the chain's predecessor lists, keeping every path whose probability is at least
//! the truncation `ε`, up to depth `K`; the ranked sequences; and the coverage of the
//! truncation against the exact total from backward products.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

mod levels;
pub use levels::{Candidate, Level, levels};

use crate::markov::Chain;
use crate::truncation::{Truncation, TruncationRule};

/// Parent of the depth-1 nodes: the Top Event itself.
pub const ROOT: u32 = u32::MAX;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BpaParams {
    /// Index of the Top Event in the model.
    pub event: usize,
    /// Search depth `K`, in time steps.
    pub depth: usize,
    /// The truncation: candidates whose figure falls below `ε` are pruned
    /// (`Truncation::NONE` keeps every path: exponential; tests).
    pub truncation: Truncation,
    /// Most nodes the tree may hold.
    pub node_cap: u64,
}

/// A node of the tree: a cell from which the Top Event is reached along the path to the root.
/// Its depth is that of the level holding it (`Tree::depth`): the nodes are stored level by
/// level, which keeps a node at 32 bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// Chain state of the cell.
    pub state: u32,
    /// Parent node, or `ROOT`.
    pub parent: u32,
    pub first_child: u32,
    pub child_count: u32,
    /// `q(parent's cell | this cell)`; for depth 1, the probability of entering the event.
    pub step_probability: f64,
    /// Product of step probabilities up to the root.
    pub path_probability: f64,
}

impl Node {
    /// A node without children yet.
    #[inline]
    fn new(state: u32, parent: u32, step: f64, path: f64) -> Self {
        Self {
            state,
            parent,
            first_child: 0,
            child_count: 0,
            step_probability: step,
            path_probability: path,
        }
    }

    pub fn children(&self) -> Range<usize> {
        self.first_child as usize..(self.first_child + self.child_count) as usize
    }
}

/// Why a search ended early.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stop {
    /// The tree reached the node cap while expanding depth `depth`.
    NodeCap {
        cap: u64,
        depth: usize,
    },
    Cancelled,
    /// A truncation by weight needs the cumulative visits of every depth, which would not fit.
    VisitsTooLarge {
        bytes: u64,
    },
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::NodeCap { cap, depth } => write!(
                f,
                "the search stopped at the node cap of {cap} nodes while expanding depth {depth}; the tree is incomplete (raise analysis.node_cap or the truncation)"
            ),
            Stop::Cancelled => f.write_str("the search was cancelled; the tree is incomplete"),
            Stop::VisitsTooLarge { bytes } => write!(
                f,
                "a truncation by weight reads the cumulative visits of every depth, about {} here, more than this process may use; the tree is empty (lower the depth, or truncate by path)",
                crate::resources::human_bytes(*bytes)
            ),
        }
    }
}

/// Total path probability at one depth: kept by the search, and exact (`ε = 0`); and, when
/// the search was given the cumulative visits, the weight of the candidates it pruned there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthCoverage {
    pub depth: usize,
    pub nodes: u64,
    pub kept: f64,
    pub exact: f64,
    /// Σ weight of the candidates pruned at this depth (whose parents were kept).
    pub pruned_weight: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    pub kept: f64,
    pub exact: f64,
    pub per_depth: Vec<DepthCoverage>,
}

impl Coverage {
    /// Share of the exact total that the truncated tree keeps.
    pub fn fraction(&self) -> f64 {
        if self.exact > 0.0 {
            self.kept / self.exact
        } else {
            1.0
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    pub params: BpaParams,
    pub nodes: Vec<Node>,
    /// The depth-1 nodes (children of the Top Event).
    pub roots: Range<usize>,
    /// The nodes of depth `d` are `levels[d - 1]`; the levels follow each other in `nodes`.
    pub levels: Vec<Range<usize>>,
    pub stop: Option<Stop>,
    /// Predecessor edges looked at.
    pub edges_examined: u64,
    /// Candidates dropped because their path probability fell below `ε`.
    pub pruned: u64,
    pub coverage: Coverage,
    pub seconds: f64,
}

/// Buffers a search can reuse: the node array of a finished tree (handed back with
/// `recycle`) and the scratch of the level expansion. Searching again into an arena skips
/// allocating, and the system zeroing, the memory of a new tree.
#[derive(Default)]
pub struct Arena {
    nodes: Vec<Node>,
    order: Vec<Parent>,
    buckets: Vec<u32>,
}

impl Arena {
    /// Takes back the node array of a tree no longer needed.
    pub fn recycle(&mut self, tree: Tree) {
        if tree.nodes.capacity() > self.nodes.capacity() {
            self.nodes = tree.nodes;
        }
    }
}

/// The cumulative visits of every depth (`Chain::cumulative_visits`): what turns a candidate's
/// path probability into its weight, `path × V_{T−d}(state)`.
pub type Visits = [Vec<f64>];

/// Runs the BPA by path probability. `cancel` is checked every 4096 nodes.
pub fn search(chain: &Chain<'_>, params: BpaParams, cancel: Option<&AtomicBool>) -> Tree {
    search_in(chain, params, None, cancel, &mut Arena::default())
}

/// The BPA with its buffers taken from `arena`. `visits` (one vector per depth, from
/// `Chain::cumulative_visits`) gives every candidate's weight: a truncation by weight needs
/// them; by path probability they only add the pruned weight per depth to the coverage.
pub fn search_in(
    chain: &Chain<'_>,
    params: BpaParams,
    visits: Option<&Visits>,
    cancel: Option<&AtomicBool>,
    arena: &mut Arena,
) -> Tree {
    let started = Instant::now();
    let truncation = params.truncation;
    let by_weight = truncation.rule() == TruncationRule::Weight;
    assert!(
        !by_weight || visits.is_some_and(|v| v.len() >= params.depth),
        "a truncation by weight needs the cumulative visits of every depth"
    );
    let keep = move |p: f64| truncation.keeps(p);
    // The weight of a candidate at depth d (1-based) in `state` with path probability `path`.
    let weight = move |d: usize, state: u32, path: f64| -> f64 {
        visits.map_or(0.0, |v| path * v[d - 1][state as usize])
    };
    // The figure the truncation reads.
    let figure = move |d: usize, state: u32, path: f64| -> f64 {
        if by_weight {
            weight(d, state, path)
        } else {
            path
        }
    };
    let mut pruned_weight = vec![0.0; params.depth];
    let exact_by_depth = chain.first_passage(params.event, params.depth);
    let ranked = chain.ranked_predecessors();
    let mut nodes = std::mem::take(&mut arena.nodes);
    nodes.clear();
    let mut stop = None;
    let mut pruned = 0u64;
    let mut edges = 0u64;
    let cap = params.node_cap;

    // Depth 1: every live cell that enters the event in one step.
    let first = &exact_by_depth[0];
    for (s, &p) in first.iter().enumerate() {
        if p > 0.0 && chain.is_live(s) {
            edges += 1;
            if keep(figure(1, s as u32, p)) {
                nodes.push(Node::new(s as u32, ROOT, p, p));
            } else {
                pruned += 1;
                pruned_weight[0] += weight(1, s as u32, p);
            }
        }
    }
    sort_siblings(&mut nodes);
    if nodes.len() as u64 > cap {
        nodes.truncate(cap as usize);
        stop = Some(Stop::NodeCap { cap, depth: 1 });
    }
    let roots = 0..nodes.len();
    let mut levels = vec![roots.clone()];
    // Nodes and path probability kept per depth, summed in the order of the node array.
    let mut kept = Kept::default();
    kept.add(1, &nodes);

    let mut current = roots.clone();
    let mut depth = 1;
    'levels: while depth < params.depth && stop.is_none() && !current.is_empty() {
        depth += 1;
        let next_start = nodes.len();
        // Expand the level's nodes in the order of their states, so that their predecessor
        // lists are read front to back rather than at random; each node's children still end up
        // together, so the order of the level does not change the tree.
        by_state(
            &nodes[current.clone()],
            current.start,
            chain.state_count(),
            &mut arena.buckets,
            &mut arena.order,
        );
        // Room for the next level at the branching seen so far, within the cap.
        let branching = nodes.len() as f64 / (nodes.len() - current.len()).max(1) as f64;
        let expect = (current.len() as f64 * branching.max(1.0)) as u64;
        nodes.reserve(expect.min(cap.saturating_sub(nodes.len() as u64)) as usize);
        for (done, parent) in arena.order.iter().enumerate() {
            let i = parent.index;
            if done % 4096 == 0 && cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                stop = Some(Stop::Cancelled);
                levels.push(next_start..nodes.len());
                break 'levels;
            }
            // The children go straight to the end of the array, in the order of the ranked
            // list: decreasing path probability, so by path the first one below `ε` ends the
            // list; by weight every candidate is weighed.
            let first = nodes.len();
            let (preds, qs) = ranked.of(parent.state as usize);
            let from = parent.path_probability;
            if by_weight {
                for (&pred, &q) in preds.iter().zip(qs) {
                    let w = weight(depth, pred, from * q);
                    if keep(w) {
                        nodes.push(Node::new(pred, i, q, from * q));
                    } else {
                        pruned += 1;
                        pruned_weight[depth - 1] += w;
                    }
                }
            } else {
                let children = qs.iter().take_while(|&&q| keep(from * q)).count();
                // Written in one pass over slices of known length: no capacity check per node.
                nodes.extend(
                    preds[..children]
                        .iter()
                        .zip(&qs[..children])
                        .map(|(&pred, &q)| Node::new(pred, i, q, from * q)),
                );
                pruned += (preds.len() - children) as u64;
                if visits.is_some() {
                    for (&pred, &q) in preds[children..].iter().zip(&qs[children..]) {
                        pruned_weight[depth - 1] += weight(depth, pred, from * q);
                    }
                }
            }
            edges += preds.len() as u64;
            // Two `q`s can give the same path probability after rounding; the tie then goes
            // to the lower state, which the list's order need not give.
            if !siblings_sorted(&nodes[first..]) {
                sort_siblings(&mut nodes[first..]);
            }
            let full = nodes.len() as u64 > cap;
            if full {
                nodes.truncate(cap as usize);
            }
            nodes[i as usize].first_child = first as u32;
            nodes[i as usize].child_count = (nodes.len() - first) as u32;
            kept.add(depth, &nodes[first..]);
            if full {
                stop = Some(Stop::NodeCap { cap, depth });
                levels.push(next_start..nodes.len());
                break 'levels;
            }
        }
        current = next_start..nodes.len();
        levels.push(current.clone());
    }
    // A last level that stayed empty is not a level of the tree.
    while levels.len() > 1 && levels.last().is_some_and(|l| l.is_empty()) {
        levels.pop();
    }

    let mut coverage = coverage(chain, &kept, &exact_by_depth);
    if visits.is_some() {
        for d in &mut coverage.per_depth {
            d.pruned_weight = Some(pruned_weight[d.depth - 1]);
        }
    }
    Tree {
        params,
        nodes,
        roots,
        levels,
        stop,
        edges_examined: edges,
        pruned,
        coverage,
        seconds: started.elapsed().as_secs_f64(),
    }
}

/// A node of the level being expanded, copied out so that the expansion reads the level
/// front to back instead of fetching each parent from the node array at random.
#[derive(Clone, Copy)]
struct Parent {
    index: u32,
    state: u32,
    path_probability: f64,
}

/// A level's nodes (`first + k`) ordered by state into `out`: a counting sort over the states
/// when the level is large next to the state space, a comparison sort otherwise.
fn by_state(
    level: &[Node],
    first: usize,
    states: usize,
    buckets: &mut Vec<u32>,
    out: &mut Vec<Parent>,
) {
    let parent = |k: usize, n: &Node| Parent {
        index: (first + k) as u32,
        state: n.state,
        path_probability: n.path_probability,
    };
    out.clear();
    if level.len() < states / 8 {
        out.extend(level.iter().enumerate().map(|(k, n)| parent(k, n)));
        out.sort_unstable_by_key(|p| (p.state, p.index));
        return;
    }
    buckets.clear();
    buckets.resize(states + 1, 0);
    for n in level {
        buckets[n.state as usize + 1] += 1;
    }
    for s in 0..states {
        buckets[s + 1] += buckets[s];
    }
    let empty = Parent {
        index: 0,
        state: 0,
        path_probability: 0.0,
    };
    out.resize(level.len(), empty);
    for (k, n) in level.iter().enumerate() {
        let slot = &mut buckets[n.state as usize];
        out[*slot as usize] = parent(k, n);
        *slot += 1;
    }
}

/// Nodes and path probability kept, per depth.
#[derive(Default)]
struct Kept {
    nodes: Vec<u64>,
    probability: Vec<f64>,
}

impl Kept {
    fn add(&mut self, depth: usize, nodes: &[Node]) {
        if self.nodes.len() < depth {
            self.nodes.resize(depth, 0);
            self.probability.resize(depth, 0.0);
        }
        self.nodes[depth - 1] += nodes.len() as u64;
        let sum = &mut self.probability[depth - 1];
        for n in nodes {
            *sum += n.path_probability;
        }
    }
}

/// Siblings in decreasing path probability; ties by state (siblings' states differ), so the
/// order is reproducible.
fn sort_siblings(nodes: &mut [Node]) {
    // Path probabilities are positive and finite, so their bits order like the numbers: one
    // integer key compares faster than `total_cmp` and then the state.
    nodes.sort_unstable_by_key(sibling_key);
}

#[inline]
fn sibling_key(n: &Node) -> u128 {
    debug_assert!(n.path_probability > 0.0 && n.path_probability.is_finite());
    (u128::from(!n.path_probability.to_bits()) << 64) | u128::from(n.state)
}

/// Whether siblings are already in the order `sort_siblings` gives.
#[inline]
fn siblings_sorted(nodes: &[Node]) -> bool {
    nodes
        .windows(2)
        .all(|w| sibling_key(&w[0]) < sibling_key(&w[1]))
}

fn coverage(chain: &Chain<'_>, kept: &Kept, exact_by_depth: &[Vec<f64>]) -> Coverage {
    let per_depth: Vec<DepthCoverage> = exact_by_depth
        .iter()
        .enumerate()
        .map(|(d, f)| DepthCoverage {
            depth: d + 1,
            nodes: kept.nodes.get(d).copied().unwrap_or(0),
            kept: kept.probability.get(d).copied().unwrap_or(0.0),
            pruned_weight: None,
            exact: f
                .iter()
                .enumerate()
                .filter(|&(s, _)| chain.is_live(s))
                .map(|(_, p)| p)
                .sum(),
        })
        .collect();
    Coverage {
        kept: per_depth.iter().map(|d| d.kept).sum(),
        exact: per_depth.iter().map(|d| d.exact).sum(),
        per_depth,
    }
}

impl Tree {
    /// A tree without nodes, its search stopped before it began (why: `stop`).
    pub fn stopped(params: BpaParams, stop: Stop) -> Self {
        Tree {
            params,
            nodes: Vec::new(),
            roots: 0..0,
            levels: std::iter::once(0..0).collect(),
            stop: Some(stop),
            edges_examined: 0,
            pruned: 0,
            coverage: Coverage {
                kept: 0.0,
                exact: 0.0,
                per_depth: Vec::new(),
            },
            seconds: 0.0,
        }
    }

    /// Node indices ranked by path probability (highest first); ties by depth, then by the
    /// sequence's states from its start cell on, so the ranking depends only on the tree's
    /// content, not on the order the search built it in.
    pub fn ranked(&self) -> Vec<u32> {
        self.ranked_with(None)
    }

    /// Node indices ranked by `key` (one figure per node, highest first, such as the weights),
    /// ties broken as `ranked` orders them.
    pub fn ranked_by(&self, key: &[f64]) -> Vec<u32> {
        assert_eq!(key.len(), self.nodes.len(), "one key per node");
        self.ranked_with(Some(key))
    }

    fn ranked_with(&self, key: Option<&[f64]>) -> Vec<u32> {
        let mut order: Vec<u32> = (0..self.nodes.len() as u32).collect();
        let states_from = |mut i: u32| {
            std::iter::from_fn(move || {
                (i != ROOT).then(|| {
                    let n = &self.nodes[i as usize];
                    i = n.parent;
                    n.state
                })
            })
        };
        let primary = |i: u32| key.map_or(0.0, |k| k[i as usize]);
        order.sort_by(|&a, &b| {
            let (na, nb) = (&self.nodes[a as usize], &self.nodes[b as usize]);
            primary(b)
                .total_cmp(&primary(a))
                .then(nb.path_probability.total_cmp(&na.path_probability))
                .then(self.depth(a).cmp(&self.depth(b)))
                .then_with(|| states_from(a).cmp(states_from(b)))
        });
        order
    }

    /// The nodes of a sequence, from its start cell (the node) up to the depth-1 node.
    pub fn path(&self, node: u32) -> Vec<u32> {
        let mut out = Vec::with_capacity(self.depth(node));
        let mut at = node;
        while at != ROOT {
            out.push(at);
            at = self.nodes[at as usize].parent;
        }
        out
    }

    /// Steps from node `node` to the Top Event (1 for a depth-1 node): the level holding it.
    #[inline]
    pub fn depth(&self, node: u32) -> usize {
        self.levels.partition_point(|l| l.end <= node as usize) + 1
    }

    pub fn is_complete(&self) -> bool {
        self.stop.is_none()
    }
}
