//! Weights of sequences from the initial state (semantics §8) on random small chains (proptest):
//! with `ε = 0` the depth-1 weights add up to the forward P(TE by T), every node's children weigh
//! at most the node, and weights are bounded by P(TE by T) and by `path × (T − d + 1)`; the part
//! entering through a component change, computed node by node through the tree and by a
//! decomposition over the time of the entry, agrees; truncation keeps a part of each figure. On
//! every shipped scenario the depth-1 weights add up to forward evolution to 1e-9. (A weight of
//! the drift scenario worked out by hand from a binomial position is in `tests/cli/cli.rs`.)

use ccmt_engine::bpa::{self, BpaParams};
use ccmt_engine::map::Extent;
use ccmt_engine::markov::Chain;
use ccmt_engine::truncation::{Truncation, TruncationRule};
use ccmt_engine::weight::weigh;
use ccmt_testkit::random::*;
use proptest::prelude::*;
use std::collections::BTreeSet;

/// `P(TE by T)` entering with no component change within the last `min(K, τ)` steps before
/// the entry at `τ`: the whole history when `τ <= K`, else the last `K` steps. Written from the
/// chain's primitives, over the time of the entry rather than over the tree.
fn entry_without_recent_change(
    chain: &Chain<'_>,
    initial: &[(ccmt_engine::space::Cell, f64)],
    depth: usize,
    mission: usize,
) -> f64 {
    // f_nc[d] = first passage at exactly d steps with no change.
    let mut f_nc = vec![chain.indicator(0)];
    for d in 1..=depth {
        let next = chain.backward_product(&f_nc[d - 1], |a, b| a == b);
        f_nc.push(next);
    }
    let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
    let mut p = chain.distribution(initial);
    let p0 = p.clone();
    let mut total = 0.0;
    for f in &f_nc[1..=depth.min(mission)] {
        total += dot(&p0, f);
    }
    // τ = K + 1 ..= T uses π_{τ−K}.
    let mut next = vec![0.0; p.len()];
    for _ in 1..=mission.saturating_sub(depth) {
        chain.forward_step(&p, &mut next);
        std::mem::swap(&mut p, &mut next);
        total += dot(&p, &f_nc[depth]);
    }
    total
}

fn relative_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()) + 1e-300
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn weights_add_up_to_the_forward_probability(spec in random_chain(), mission in 0usize..9) {
        let b = build(&spec, Extent::Reachable);
        let map = b.setup.build();
        let chain = Chain::new(&map, &b.setup.transitions, &b.setup.top_events).unwrap();
        let start = vec![(b.setup.initial[0], 1.0)];
        let params = BpaParams { event: 0, depth: spec.depth, truncation: Truncation::NONE, node_cap: 3_000_000 };
        let tree = bpa::search(&chain, params, None);
        prop_assume!(tree.is_complete());
        let w = weigh(&chain, &tree, &start, mission, None).unwrap();
        let c = w.coverage;
        // Forward evolution, independently of the sweep.
        let steps = chain.forward(&start, mission);
        let exact = steps[mission].top_events[0] - steps[0].top_events[0];
        prop_assert!(relative_close(c.exact, exact, 1e-12), "{} vs forward {}", c.exact, exact);
        // Σ weight of the depth-1 nodes with ε = 0 is P(TE by T).
        prop_assert!(relative_close(c.kept, c.exact, 1e-9), "kept {} vs exact {}", c.kept, c.exact);
        for (i, n) in tree.nodes.iter().enumerate() {
            let weight = w.node[i];
            prop_assert!(weight >= 0.0);
            prop_assert!(weight <= c.exact * (1.0 + 1e-9) + 1e-300, "node {i}: {weight} > {}", c.exact);
            let bound = n.path_probability * (mission as f64 - tree.depth(i as u32) as f64 + 1.0).max(0.0);
            prop_assert!(weight <= bound * (1.0 + 1e-9) + 1e-300, "node {i}: {weight} > {bound}");
            let children: f64 = n.children().map(|k| w.node[k]).sum();
            prop_assert!(children <= weight * (1.0 + 1e-9) + 1e-300, "node {i}: children {children} > {weight}");
        }
        // Fault sequences: through the tree node by node, and over the entry's time.
        prop_assert!(relative_close(c.kept_with_component_events, c.with_component_events, 1e-9),
            "tree {} vs backward {}", c.kept_with_component_events, c.with_component_events);
        let recent = exact - entry_without_recent_change(&chain, &start, spec.depth, mission);
        prop_assert!((c.with_component_events - recent).abs() <= 1e-12 * exact.max(1e-300) + 1e-15,
            "with events {} vs decomposition {}", c.with_component_events, recent);
        prop_assert!(c.after_component_events >= c.with_component_events - 1e-12 * exact - 1e-15);
        prop_assert!(c.after_component_events <= exact + 1e-12 * exact + 1e-15);
    }

    #[test]
    fn truncation_keeps_a_part_of_each_figure(spec in random_chain(), mission in 1usize..9) {
        let b = build(&spec, Extent::Reachable);
        let map = b.setup.build();
        let chain = Chain::new(&map, &b.setup.transitions, &b.setup.top_events).unwrap();
        let start = vec![(b.setup.initial[0], 1.0)];
        let full = bpa::search(&chain, BpaParams { event: 0, depth: spec.depth, truncation: Truncation::NONE, node_cap: 3_000_000 }, None);
        prop_assume!(full.is_complete());
        let cut = bpa::search(&chain, BpaParams { event: 0, depth: spec.depth, truncation: Truncation::by_path(0.2).unwrap(), node_cap: 3_000_000 }, None);
        let all = weigh(&chain, &full, &start, mission, None).unwrap().coverage;
        let kept = weigh(&chain, &cut, &start, mission, None).unwrap().coverage;
        prop_assert_eq!(all.exact, kept.exact);
        prop_assert_eq!(all.with_component_events, kept.with_component_events);
        prop_assert!(kept.kept <= all.kept * (1.0 + 1e-12) + 1e-300);
        prop_assert!(kept.kept_with_component_events <= all.kept_with_component_events * (1.0 + 1e-12) + 1e-300);
    }

    /// A truncation by weight keeps exactly the sequences whose weight is at least `ε` (a
    /// node's children weigh at most what it weighs, so no kept sequence hangs under a pruned
    /// one), and under either rule the pruned weight is what the kept depth-1 nodes leave of
    /// the exact total. The oracle is the untruncated tree, each node weighed by `weigh`.
    #[test]
    fn truncation_by_weight_keeps_exactly_the_sequences_above_epsilon(
        spec in random_chain(),
        mission in 1usize..9,
        exponent in 1u32..12,
    ) {
        let b = build(&spec, Extent::Reachable);
        let map = b.setup.build();
        let chain = Chain::new(&map, &b.setup.transitions, &b.setup.top_events).unwrap();
        let start = vec![(b.setup.initial[0], 1.0)];
        let params = |truncation| BpaParams { event: 0, depth: spec.depth, truncation, node_cap: 3_000_000 };
        let full = bpa::search(&chain, params(Truncation::NONE), None);
        prop_assume!(full.is_complete());
        let all = weigh(&chain, &full, &start, mission, None).unwrap();
        let visits = chain.cumulative_visits(&start, mission, spec.depth, None).unwrap();
        let eps = 10f64.powi(-(exponent as i32));
        // The sequences of the full tree, as their states from the first cell on, by weight.
        let key = |tree: &bpa::Tree, n: u32| -> Vec<u32> {
            tree.path(n).iter().map(|&i| tree.nodes[i as usize].state).collect()
        };
        let above: BTreeSet<Vec<u32>> = (0..full.nodes.len() as u32)
            .filter(|&n| all.node[n as usize] >= eps && all.node[n as usize] > 0.0)
            .map(|n| key(&full, n))
            .collect();
        for rule in [TruncationRule::Weight, TruncationRule::Path] {
            let t = Truncation::new(rule, eps).unwrap();
            let tree = bpa::search_in(&chain, params(t), Some(&visits), None, &mut bpa::Arena::default());
            prop_assert!(tree.is_complete());
            let w = weigh(&chain, &tree, &start, mission, None).unwrap();
            let c = w.coverage;
            let pruned = c.pruned.expect("the visits were given");
            prop_assert!((c.kept + pruned - c.exact).abs() <= 1e-12 * c.exact.max(1e-300) + 1e-300,
                "{rule:?}: kept {} + pruned {} vs exact {}", c.kept, pruned, c.exact);
            if rule == TruncationRule::Weight {
                let kept: BTreeSet<Vec<u32>> = (0..tree.nodes.len() as u32).map(|n| key(&tree, n)).collect();
                prop_assert_eq!(&kept, &above, "ε = {}", eps);
                for n in 0..tree.nodes.len() {
                    prop_assert!(w.node[n] >= eps);
                }
            }
        }
    }
}

/// On every shipped scenario, with nothing pruned, the depth-1 weights add up to the forward
/// probability of the Top Event within the mission time, and the fault sequences node by node
/// to their total from backward products.
#[test]
fn every_shipped_scenario_weights_add_up() {
    use ccmt_engine::map::{BuildControl, build_map};
    let mut seen = 0;
    for entry in std::fs::read_dir(ccmt_testkit::repo("scenarios")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let model = ccmt_engine::model::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
        let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
        for event in 0..model.top_events.len() {
            let params = BpaParams {
                event,
                depth: model.analysis.depth.min(2),
                truncation: Truncation::NONE,
                node_cap: 50_000_000,
            };
            let tree = bpa::search(&chain, params, None);
            assert!(tree.is_complete(), "{}", path.display());
            let mission = model.analysis.mission_steps;
            let w = weigh(&chain, &tree, &model.initial, mission, None).unwrap();
            let c = w.coverage;
            let name = format!("{} / {}", path.display(), model.top_events[event].name);
            assert!(
                relative_close(c.kept, c.exact, 1e-9),
                "{name}: kept {} vs exact {}",
                c.kept,
                c.exact
            );
            assert!(
                relative_close(c.kept_with_component_events, c.with_component_events, 1e-9),
                "{name}: {} vs {}",
                c.kept_with_component_events,
                c.with_component_events
            );
            let forward = chain.forward(&model.initial, mission);
            let exact = forward[mission].top_events[event] - forward[0].top_events[event];
            assert!(
                relative_close(c.exact, exact, 1e-12),
                "{name}: {} vs {exact}",
                c.exact
            );
        }
        seen += 1;
    }
    assert!(seen >= 5, "the shipped scenarios were found");
}
