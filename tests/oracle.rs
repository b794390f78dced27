//! The exactness oracle of semantics §5 on random small chains: with `ε = 0`, the BPA's path
//! probabilities of the depth-`d` nodes of each cell sum to the probability of first entering
//! the Top Event at exactly step `d`. Three computations must agree: the BPA tree, the chain's
//! backward products, and a dense computation written here from the table that defines the
//! system (it never looks at the map). Forward evolution from a cell gives the same numbers as
//! differences of the absorbed probability.

#![allow(clippy::needless_range_loop)] // parallel arrays indexed by depth and state

mod common;

use std::collections::HashMap;

use ccmt_engine::bpa::{self, BpaParams};
use ccmt_engine::components::{ConfigTransitions, StepMatrix};
use ccmt_engine::map::{Extent, Quadrature};
use ccmt_engine::markov::Chain;
use ccmt_engine::space::{Cell, CellSpace, ConfigId, Discrete, RegionId};
use common::*;
use proptest::prelude::*;

/// A small deterministic generator for the table's contents.
struct Gen(u64);

impl Gen {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

#[derive(Debug, Clone)]
struct RandomChain {
    cells: u32,
    samples: u32,
    mode_values: u32,
    component_states: Vec<u32>,
    te: (u32, u32),
    te_configs: Vec<Vec<bool>>,
    te_modes: Vec<bool>,
    above_in_te: bool,
    depth: usize,
    seed: u64,
}

fn random_chain() -> impl Strategy<Value = RandomChain> {
    (
        2u32..6,
        1u32..5,
        1u32..3,
        prop::collection::vec(2u32..4, 1..3),
        1usize..5,
        any::<u64>(),
        any::<bool>(),
    )
        .prop_flat_map(|(cells, samples, modes, comps, depth, seed, above)| {
            let te = (0..cells).prop_flat_map(move |a| (Just(a), a..cells));
            let configs: Vec<_> = comps
                .iter()
                .map(|&n| prop::collection::vec(any::<bool>(), n as usize))
                .collect();
            let te_modes = prop::collection::vec(any::<bool>(), modes as usize);
            (
                Just((cells, samples, modes, comps, depth, seed, above)),
                te,
                configs,
                te_modes,
            )
        })
        .prop_map(
            |(
                (cells, samples, modes, comps, depth, seed, above),
                te,
                mut configs,
                mut te_modes,
            )| {
                // Every allowed set needs at least one member.
                for c in &mut configs {
                    if !c.iter().any(|&b| b) {
                        c[0] = true;
                    }
                }
                if !te_modes.iter().any(|&b| b) {
                    te_modes[0] = true;
                }
                RandomChain {
                    cells,
                    samples,
                    mode_values: modes,
                    component_states: comps,
                    te,
                    te_configs: configs,
                    te_modes,
                    above_in_te: above,
                    depth,
                    seed,
                }
            },
        )
}

struct Built {
    setup: Setup,
    table: TableSystem,
    h: Vec<Vec<f64>>,
}

fn build(spec: &RandomChain, extent: Extent) -> Built {
    let mut g = Gen(spec.seed);
    let configs: u32 = spec.component_states.iter().product();
    let modes = if spec.mode_values > 1 {
        vec![Discrete {
            name: "mode".into(),
            label: "mode".into(),
            values: (0..spec.mode_values).map(|m| format!("m{m}")).collect(),
        }]
    } else {
        Vec::new()
    };
    let targets: Vec<Vec<Vec<Vec<Target>>>> = (0..configs)
        .map(|_| {
            (0..spec.mode_values)
                .map(|_| {
                    (0..spec.cells)
                        .map(|_| {
                            (0..spec.samples)
                                .map(|_| match g.below(20) {
                                    0 => Target::Below,
                                    1 => Target::Above,
                                    2 => Target::NotANumber,
                                    _ => Target::Cell(
                                        g.below(u64::from(spec.cells)) as u32,
                                        g.below(u64::from(spec.mode_values)) as u32,
                                    ),
                                })
                                .collect()
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let table = TableSystem {
        cells: spec.cells,
        samples: spec.samples,
        modes: modes.clone(),
        targets,
        radix: spec.component_states.clone(),
    };
    let components: Vec<Discrete> = spec
        .component_states
        .iter()
        .enumerate()
        .map(|(i, &n)| component(&format!("c{i}"), n as usize))
        .collect();
    let matrices: Vec<StepMatrix> = spec
        .component_states
        .iter()
        .map(|&n| {
            let n = n as usize;
            let rows: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    let mut w: Vec<f64> = (0..n).map(|_| g.below(3) as f64).collect();
                    w[i] += 1.0 + g.below(5) as f64 * 10.0;
                    let s: f64 = w.iter().sum();
                    w.iter().map(|x| x / s).collect()
                })
                .collect();
            StepMatrix::from_rows(&rows, n).expect("rows are normalised")
        })
        .collect();
    let space = CellSpace::new(vec![unit_variable("x", spec.cells)], modes, components).unwrap();
    let transitions = ConfigTransitions::new(&space, &matrices);
    // Dense h over configurations, from the matrices directly.
    let h: Vec<Vec<f64>> = (0..configs)
        .map(|from| {
            let fs = space.config_states(ConfigId(from));
            (0..configs)
                .map(|to| {
                    let ts = space.config_states(ConfigId(to));
                    matrices
                        .iter()
                        .zip(fs.iter().zip(&ts))
                        .map(|(m, (&a, &b))| m.get(a as usize, b as usize))
                        .product()
                })
                .collect()
        })
        .collect();
    let mut event = box_event(&space, spec.te.0, spec.te.1);
    event.components = spec.te_configs.clone();
    if spec.mode_values > 1 {
        event.modes = vec![spec.te_modes.clone()];
    }
    if spec.above_in_te {
        event.sinks = vec![space.sink_region(ccmt_engine::space::RegionKind::Sink {
            variable: 0,
            above: true,
        })];
    }
    // Start where the Top Event is not, if such a cell exists.
    let mut initial = cell(
        &space,
        &[0],
        &vec![0; space.modes.len()],
        &vec![0; space.components.len()],
    );
    for j in 0..spec.cells {
        let c = cell(
            &space,
            &[j],
            &vec![0; space.modes.len()],
            &vec![0; space.components.len()],
        );
        if !event.contains(&space, c) {
            initial = c;
            break;
        }
    }
    Built {
        setup: Setup {
            space,
            system: Box::new(table.clone()),
            quadrature: Quadrature::Grid {
                points: vec![spec.samples],
            },
            matrices,
            transitions,
            top_events: vec![event],
            initial: vec![initial],
            extent,
            dt: 1.0,
        },
        table,
        h,
    }
}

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
        let tree = bpa::search(&chain, BpaParams { event: 0, depth: spec.depth, truncation: 0.0, node_cap: 3_000_000 }, None);
        prop_assume!(tree.is_complete());
        let mut sums: HashMap<(usize, u64), f64> = HashMap::new();
        for n in &tree.nodes {
            *sums.entry((n.depth as usize, n.state)).or_default() += n.path_probability;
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
