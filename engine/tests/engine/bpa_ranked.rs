//! The BPA reads ranked predecessor lists, stops at the first predecessor below `ε` and sorts
//! siblings only when the list's order is not theirs; nodes carry no depth (the level gives it)
//! and a search may reuse an arena. None of that may change a tree: each search here is
//! compared field by field with a plain one written in this file, which visits every
//! predecessor of the chain's unranked lists, filters by `ε` and sorts every sibling group.
//! Proptest on random multi-configuration chains with truncations and node caps, and on
//! synthetic chains: the same nodes bit for bit (32-byte nodes, the arena reused or not), the same
//! edge and pruning counts, every node's depth equal to its path length.

use ccmt_engine::bpa::{self, Arena, BpaParams, Node, ROOT, Tree};
use ccmt_engine::map::Extent;
use ccmt_engine::markov::Chain;
use ccmt_engine::synthetic::{SyntheticChain, SyntheticSpec};
use ccmt_engine::truncation::Truncation;
use ccmt_testkit::random::*;
use proptest::prelude::*;

/// A plain BPA: level by level, parents in the order of their states (ties by index), every
/// predecessor visited, the kept ones sorted by decreasing path probability then state.
/// Returns the nodes, the number of edges visited and of candidates pruned.
fn plain_search(chain: &Chain<'_>, p: BpaParams) -> (Vec<Node>, u64, u64) {
    let keep = |x: f64| p.truncation.keeps(x);
    let key = |n: &Node| (std::cmp::Reverse(n.path_probability.to_bits()), n.state);
    let node = |state: usize, parent: u32, step: f64, path: f64| Node {
        state: state as u32,
        parent,
        first_child: 0,
        child_count: 0,
        step_probability: step,
        path_probability: path,
    };
    let (mut edges, mut pruned) = (0u64, 0u64);
    let first = &chain.first_passage(p.event, 1)[0];
    let mut nodes: Vec<Node> = Vec::new();
    for (s, &f) in first.iter().enumerate() {
        if f > 0.0 && chain.is_live(s) {
            edges += 1;
            if keep(f) {
                nodes.push(node(s, ROOT, f, f));
            } else {
                pruned += 1;
            }
        }
    }
    nodes.sort_by_key(key);
    let mut full = nodes.len() as u64 > p.node_cap;
    nodes.truncate(p.node_cap as usize);
    let mut level = 0..nodes.len();
    for _ in 1..p.depth {
        if full || level.is_empty() {
            break;
        }
        let start = nodes.len();
        let mut order: Vec<usize> = level.clone().collect();
        order.sort_by_key(|&i| (nodes[i].state, i));
        for i in order {
            let from = nodes[i].path_probability;
            let mut children = Vec::new();
            edges += chain.for_each_predecessor(nodes[i].state as usize, |pred, q| {
                if keep(from * q) {
                    children.push(node(pred, i as u32, q, from * q));
                } else {
                    pruned += 1;
                }
            });
            children.sort_by_key(key);
            let first_child = nodes.len();
            nodes.extend(children);
            full = nodes.len() as u64 > p.node_cap;
            nodes.truncate(p.node_cap as usize);
            nodes[i].first_child = first_child as u32;
            nodes[i].child_count = (nodes.len() - first_child) as u32;
            if full {
                break;
            }
        }
        level = start..nodes.len();
    }
    (nodes, edges, pruned)
}

/// The search's tree against the plain one: every node, the counts, the depth of every node
/// against the length of its path to the Top Event.
fn assert_same(chain: &Chain<'_>, tree: &Tree, p: BpaParams) -> Result<(), TestCaseError> {
    let (nodes, edges, pruned) = plain_search(chain, p);
    prop_assert_eq!(tree.nodes.len(), nodes.len());
    for (i, (a, b)) in tree.nodes.iter().zip(&nodes).enumerate() {
        prop_assert_eq!(a.state, b.state, "node {}", i);
        prop_assert_eq!(a.parent, b.parent, "node {}", i);
        prop_assert_eq!(a.first_child, b.first_child, "node {}", i);
        prop_assert_eq!(a.child_count, b.child_count, "node {}", i);
        prop_assert_eq!(a.step_probability.to_bits(), b.step_probability.to_bits());
        prop_assert_eq!(a.path_probability.to_bits(), b.path_probability.to_bits());
    }
    prop_assert_eq!(tree.edges_examined, edges);
    prop_assert_eq!(tree.pruned, pruned);
    prop_assert_eq!(tree.roots.clone(), tree.levels[0].clone());
    for i in 0..tree.nodes.len() as u32 {
        let hops = tree.path(i).len();
        prop_assert_eq!(tree.depth(i), hops, "node {}", i);
        prop_assert!(tree.depth(i) <= p.depth);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Random chains with several configurations (a state's list merges the predecessors of
    /// every configuration step), truncations from none to most, and node caps that cut the
    /// search off mid-level.
    #[test]
    fn the_ranked_search_builds_the_plain_tree(
        spec in random_chain(),
        truncation in prop_oneof![Just(0.0), 1e-12..1e-1f64],
        cap in prop_oneof![Just(u64::MAX), 1u64..400],
    ) {
        let b = build(&spec, Extent::Full);
        let map = b.setup.build();
        let chain = Chain::new(&map, &b.setup.transitions, &b.setup.top_events).unwrap();
        let truncation = if truncation == 0.0 { Truncation::NONE } else { Truncation::by_path(truncation).unwrap() };
        let p = BpaParams { event: 0, depth: spec.depth + 2, truncation, node_cap: cap };
        let tree = bpa::search(&chain, p, None);
        assert_same(&chain, &tree, p)?;
    }

    /// The synthetic chain, where thousands of states share predecessors.
    #[test]
    fn the_ranked_search_builds_the_plain_tree_on_the_synthetic_chain(
        seed in 0u64..1000,
        depth in 1usize..5,
        truncation in prop_oneof![Just(0.0), 1e-9..1e-3f64],
    ) {
        let spec = SyntheticSpec { states: 3000, per_row: 6, band: 40, event_every: 97, seed, shuffle: seed % 2 == 0 };
        let synthetic = SyntheticChain::generate(spec).unwrap();
        let chain = synthetic.chain().unwrap();
        let truncation = if truncation == 0.0 { Truncation::NONE } else { Truncation::by_path(truncation).unwrap() };
        let p = BpaParams { event: 0, depth, truncation, node_cap: 2_000_000 };
        let tree = bpa::search(&chain, p, None);
        prop_assert!(tree.is_complete());
        assert_same(&chain, &tree, p)?;
    }
}

/// A tree searched into an arena that held a larger tree is the tree a fresh search gives.
#[test]
fn a_recycled_arena_gives_the_fresh_tree() {
    let spec = SyntheticSpec {
        states: 20_000,
        per_row: 8,
        band: 100,
        event_every: 101,
        seed: 3,
        shuffle: false,
    };
    let synthetic = SyntheticChain::generate(spec).unwrap();
    let chain = synthetic.chain().unwrap();
    let deep = BpaParams {
        event: 0,
        depth: 4,
        truncation: Truncation::by_path(1e-12).unwrap(),
        node_cap: 10_000_000,
    };
    let shallow = BpaParams {
        depth: 3,
        truncation: Truncation::by_path(1e-6).unwrap(),
        ..deep
    };
    let mut arena = Arena::default();
    let big = bpa::search_in(&chain, deep, None, None, &mut arena);
    let big_len = big.nodes.len();
    arena.recycle(big);
    let small = bpa::search_in(&chain, shallow, None, None, &mut arena);
    assert!(small.nodes.len() < big_len, "the second tree is smaller");
    let fresh = bpa::search(&chain, shallow, None);
    assert_eq!(small.nodes, fresh.nodes);
    assert_eq!(small.levels, fresh.levels);
    assert_eq!(small.coverage, fresh.coverage);
    assert_eq!(
        (small.edges_examined, small.pruned),
        (fresh.edges_examined, fresh.pruned)
    );
}

/// A node is 32 bytes: what makes the unpruned search faster than with the depth stored.
#[test]
fn a_node_takes_32_bytes() {
    assert_eq!(std::mem::size_of::<Node>(), 32);
}
