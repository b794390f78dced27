//! Random small chains for the property tests: a table system of a few cells, modes and
//! components whose every sample's target is drawn from a seed, with random component matrices
//! and a random Top Event, and the dense `h` over configurations written from the matrices.

use ccmt_engine::components::{ConfigTransitions, StepMatrix};
use ccmt_engine::map::{Extent, Quadrature};
use ccmt_engine::space::{CellSpace, ConfigId, Discrete};
use proptest::prelude::*;

use super::*;

/// A small deterministic generator for the table's contents.
pub struct Gen(pub u64);

impl Gen {
    pub fn draw(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.draw() % n
    }
}

#[derive(Debug, Clone)]
pub struct RandomChain {
    pub cells: u32,
    pub samples: u32,
    pub mode_values: u32,
    pub component_states: Vec<u32>,
    pub te: (u32, u32),
    pub te_configs: Vec<Vec<bool>>,
    pub te_modes: Vec<bool>,
    pub above_in_te: bool,
    pub depth: usize,
    pub seed: u64,
}

pub fn random_chain() -> impl Strategy<Value = RandomChain> {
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

pub struct Built {
    pub setup: Setup,
    pub table: TableSystem,
    pub h: Vec<Vec<f64>>,
}

pub fn build(spec: &RandomChain, extent: Extent) -> Built {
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
