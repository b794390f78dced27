//! The exactness oracle of semantics §5 on random small chains (proptest): with `ε = 0`, the BPA's
//! path probabilities of the depth-`d` nodes of each cell sum to the probability of first entering
//! the Top Event at exactly step `d`. Three computations must agree to 1e-12 relative: the BPA
//! tree, the chain's backward products, and a dense computation written here from the table that
//! defines the system (it never looks at the map). Forward evolution from every cell gives the
//! same numbers as differences of the absorbed probability. The reachable map equals the full map
//! restricted to the reachable cells.

#![allow(clippy::needless_range_loop)] // parallel arrays indexed by depth and state

use std::collections::HashMap;

use ccmt_engine::bpa::{self, BpaParams};
use ccmt_engine::truncation::Truncation;

use ccmt_engine::map::Extent;
use ccmt_engine::markov::Chain;
use ccmt_engine::space::{Cell, CellSpace, ConfigId, RegionId};
use ccmt_testkit::random::*;
use ccmt_testkit::*;
use proptest::prelude::*;

/// First passage computed densely from the table: `f[d][(j, m, n)]`.
fn dense_first_passage(b: &Built, spec: &RandomChain) -> Vec<HashMap<(u32, u32, u32), f64>> {
    let space = &b.setup.space;
    let event = &b.setup.top_events[0];
    let configs = b.h.len() as u32;
    let s = f64::from(spec.samples);
    let region = |j: u32, m: u32| -> RegionId {
        let modes: Vec<u32> = if space.modes.is_empty() {
            vec![]
        } else {
            vec![m]
        };
        space.region_of(&[j], &modes)
    };
    let in_te_regular = |j: u32, m: u32, n: u32| {
        event.contains(
            space,
            Cell {
                region: region(j, m),
                config: ConfigId(n),
            },
        )
    };
    let in_te_above = |n: u32| {
        spec.above_in_te
            && space
                .config_states(ConfigId(n))
                .iter()
                .zip(&spec.te_configs)
                .all(|(&st, allowed)| allowed[st as usize])
    };
    let mut out: Vec<HashMap<(u32, u32, u32), f64>> = Vec::new();
    let mut prev: HashMap<(u32, u32, u32), f64> = HashMap::new();
    for d in 0..spec.depth {
        let mut f = HashMap::new();
        for n0 in 0..configs {
            for m0 in 0..spec.mode_values {
                for j0 in 0..spec.cells {
                    if in_te_regular(j0, m0, n0) {
                        continue;
                    }
                    let mut sum = 0.0;
                    for i in 0..spec.samples as usize {
                        let t = b.table.targets[n0 as usize][m0 as usize][j0 as usize][i];
                        for n in 0..configs {
                            let q = b.h[n0 as usize][n as usize] / s;
                            if q == 0.0 {
                                continue;
                            }
                            let value = match t {
                                Target::Cell(j, m) => {
                                    if d == 0 {
                                        f64::from(u8::from(in_te_regular(j, m, n)))
                                    } else {
                                        prev.get(&(j, m, n)).copied().unwrap_or(0.0)
                                    }
                                }
                                Target::Above => f64::from(u8::from(d == 0 && in_te_above(n))),
                                Target::Below | Target::NotANumber => 0.0,
                            };
                            sum += q * value;
                        }
                    }
                    f.insert((j0, m0, n0), sum);
                }
            }
        }
        prev = f.clone();
        out.push(f);
    }
    out
}

fn decode(space: &CellSpace, c: Cell) -> (u32, u32, u32) {
    let d = space.describe(c);
    (
        d.partitions[0],
        d.modes.first().copied().unwrap_or(0),
        c.config.0,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn bpa_backward_dense_and_forward_agree(spec in random_chain()) {
        let b = build(&spec, Extent::Full);
        let map = b.setup.build();
        // Every row of g sums to the number of samples: nothing is dropped.
        for (region, config) in map.simulated_cells() {
            let row = map.row(region, config);
            prop_assert_eq!(row.counts().sum::<u32>(), spec.samples);
        }
        let chain = Chain::new(&map, &b.setup.transitions, &b.setup.top_events).unwrap();
        let backward = chain.first_passage(0, spec.depth);
        let dense = dense_first_passage(&b, &spec);
        let space = &b.setup.space;
        for d in 0..spec.depth {
            for (s, &value) in backward[d].iter().enumerate() {
                if !chain.is_live(s) {
                    prop_assert_eq!(value, 0.0);
                    continue;
                }
                let key = decode(space, chain.cell(s));
                let expected = dense[d][&key];
                prop_assert!(close(value, expected, 1e-12), "d={} cell {:?}: {} vs dense {}", d + 1, key, value, expected);
            }
        }
        let tree = bpa::search(&chain, BpaParams { event: 0, depth: spec.depth, truncation: Truncation::NONE, node_cap: 3_000_000 }, None);
        prop_assume!(tree.is_complete());
        let mut sums: HashMap<(usize, u64), f64> = HashMap::new();
        for (i, n) in tree.nodes.iter().enumerate() {
            let depth = tree.depth(i as u32);
            *sums.entry((depth, u64::from(n.state))).or_default() += n.path_probability;
        }
        for d in 0..spec.depth {
            for (s, &value) in backward[d].iter().enumerate() {
                let kept = sums.get(&(d + 1, s as u64)).copied().unwrap_or(0.0);
                prop_assert!(close(kept, value, 1e-12), "d={} state {}: BPA {} vs backward {}", d + 1, s, kept, value);
            }
        }
        prop_assert!(close(tree.coverage.kept, tree.coverage.exact, 1e-12));
        // Forward evolution from every live cell: first passage is the increment of the
        // absorbed probability.
        for s in (0..chain.state_count()).filter(|&s| chain.is_live(s)) {
            let steps = chain.forward(&[(chain.cell(s), 1.0)], spec.depth);
            for d in 1..=spec.depth {
                let increment = steps[d].top_events[0] - steps[d - 1].top_events[0];
                let f = backward[d - 1][s];
                prop_assert!((increment - f).abs() <= 1e-12 * steps[d].top_events[0].max(1e-300) + 1e-300,
                    "d={} state {}: forward {} vs backward {}", d, s, increment, f);
            }
            let total = steps[spec.depth].total;
            prop_assert!((total - 1.0).abs() < 1e-12, "probability leaked: {}", total);
        }
    }

    #[test]
    fn reachable_map_is_the_full_map_restricted(spec in random_chain()) {
        let full_setup = build(&spec, Extent::Full);
        let reach_setup = build(&spec, Extent::Reachable);
        let full = full_setup.setup.build();
        let reach = reach_setup.setup.build();
        let rows = |m: &ccmt_engine::map::Map, region: RegionId, config: ConfigId| -> Option<Vec<(RegionId, u32)>> {
            let i = m.index_of(region)?;
            if !m.is_simulated(i, config) { return None; }
            let row = m.row(i, config);
            Some(row.targets.iter().map(|&t| m.region(t)).zip(row.counts()).collect())
        };
        prop_assert!(reach.stats.cells_mapped <= full.stats.cells_mapped);
        for (i, config) in reach.simulated_cells() {
            let region = reach.region(i);
            prop_assert_eq!(rows(&reach, region, config), rows(&full, region, config));
        }
        // And the reachable set is closed: the chain over it builds.
        prop_assert!(Chain::new(&reach, &reach_setup.setup.transitions, &reach_setup.setup.top_events).is_ok());
    }
}
