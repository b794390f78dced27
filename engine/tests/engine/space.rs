//! The cell space on random partitions, equal and listed (widths over six decades): every cell's
//! id, vector and position round-trip; values on a boundary land in the upper cell; values at
//! `upper` land in the upper sink; binning by search over listed boundaries agrees with a count of
//! the boundaries and, on a list equal to a uniform grid, with the grid's arithmetic.

use ccmt_engine::space::{
    Cell, CellSpace, ConfigId, Discrete, Position, RegionId, RegionKind, Variable,
};
use proptest::prelude::*;

fn uniform() -> impl Strategy<Value = Variable> {
    (-1e3f64..1e3, 1e-3f64..1e3, 1u32..7)
        .prop_map(|(lower, width, cells)| Variable::uniform("v", lower, lower + width, cells))
}

/// Cells whose widths differ by up to six orders of magnitude.
fn listed() -> impl Strategy<Value = Variable> {
    (
        -1e3f64..1e3,
        prop::collection::vec((1e-3f64..1.0, 0i32..4), 1..8),
    )
        .prop_map(|(lower, gaps)| {
            let mut edges = vec![lower];
            for (mantissa, exp) in gaps {
                let last = *edges.last().unwrap();
                edges.push(last + mantissa * 10f64.powi(exp));
            }
            Variable::with_boundaries("v", edges).unwrap()
        })
}

fn variable() -> impl Strategy<Value = Variable> {
    prop_oneof![uniform(), listed()]
}

fn discrete(prefix: &'static str) -> impl Strategy<Value = Discrete> {
    (1usize..4).prop_map(move |n| Discrete {
        name: prefix.into(),
        label: prefix.into(),
        values: (0..n).map(|i| format!("{prefix}{i}")).collect(),
    })
}

fn space() -> impl Strategy<Value = CellSpace> {
    (
        prop::collection::vec(variable(), 1..4),
        prop::collection::vec(discrete("m"), 0..3),
        prop::collection::vec(discrete("c"), 0..3),
    )
        .prop_map(|(mut vars, modes, comps)| {
            for (i, v) in vars.iter_mut().enumerate() {
                v.name = format!("x{i}");
            }
            CellSpace::new(vars, modes, comps).unwrap()
        })
}

proptest! {
    #[test]
    fn every_cell_round_trips(space in space()) {
        let l = space.variables.len();
        let mut partitions = vec![0; l];
        let mut modes = vec![0; space.modes.len()];
        for config in 0..space.configs() {
            for r in 0..space.regular_regions() {
                let region = RegionId(r);
                space.decode_region(region, &mut partitions, &mut modes);
                prop_assert_eq!(space.region_of(&partitions, &modes), region);
                let cell = Cell { region, config: ConfigId(config) };
                prop_assert_eq!(space.cell_from_id(space.cell_id(cell)), cell);
                let text = space.vector(cell).to_string();
                prop_assert_eq!(space.parse_vector(&text).unwrap(), cell);
                // The centre and the lower corner of the box lie in the cell.
                let centre = space.centre(&partitions);
                prop_assert_eq!(space.locate(&centre, &modes), region);
                let corner: Vec<f64> = space.variables.iter().zip(&partitions).map(|(v, &j)| v.range(j).0).collect();
                prop_assert_eq!(space.locate(&corner, &modes), region);
                // The vector is 1-based and in range.
                let d = space.describe(cell);
                for (v, &j) in space.variables.iter().zip(&d.partitions) {
                    prop_assert!(j < v.cells);
                }
                prop_assert_eq!(d.one_based().len(), l + space.modes.len() + space.components.len());
            }
        }
        let mut states = vec![0; space.components.len()];
        for config in 0..space.configs() {
            space.decode_config(ConfigId(config), &mut states);
            prop_assert_eq!(space.config_of(&states), ConfigId(config));
        }
    }

    #[test]
    fn boundaries_go_up_and_upper_goes_to_the_sink(space in space()) {
        for (l, v) in space.variables.iter().enumerate() {
            for k in 0..v.cells {
                prop_assert_eq!(v.position(v.boundary(k)), Position::Cell(k));
                // Just below a boundary is the cell below.
                if k > 0 {
                    prop_assert_eq!(v.position(v.boundary(k).next_down()), Position::Cell(k - 1));
                }
            }
            prop_assert_eq!(v.position(v.upper), Position::Above);
            prop_assert_eq!(v.position(v.upper.next_down()), Position::Cell(v.cells - 1));
            prop_assert_eq!(v.position(v.lower.next_down()), Position::Below);
            let mut point: Vec<f64> = space.variables.iter().map(|w| w.centre(0)).collect();
            let modes = vec![0; space.modes.len()];
            point[l] = v.upper;
            prop_assert_eq!(space.region_kind(space.locate(&point, &modes)), RegionKind::Sink { variable: l, above: true });
            point[l] = v.lower.next_down();
            prop_assert_eq!(space.region_kind(space.locate(&point, &modes)), RegionKind::Sink { variable: l, above: false });
            point[l] = f64::INFINITY;
            prop_assert_eq!(space.region_kind(space.locate(&point, &modes)), RegionKind::NumericalFailure);
        }
        // Every sink has a name that finds it again.
        for r in space.sink_regions() {
            let name = ccmt_engine::space::sink_name(&space, space.region_kind(r)).unwrap();
            prop_assert_eq!(space.sink_by_name(&name), Some(r));
        }
    }

    #[test]
    fn search_agrees_with_counting_boundaries(v in listed(), xs in prop::collection::vec(0f64..1.0, 1..50)) {
        let edges = v.listed_boundaries().unwrap().to_vec();
        prop_assert_eq!(edges.len() as u32, v.cells + 1);
        let span = v.upper - v.lower;
        // Points spread over the bounds, every boundary and its neighbours.
        let mut points: Vec<f64> = xs.iter().map(|&t| v.lower + t * span).collect();
        for &b in &edges {
            points.extend([b, b.next_down(), b.next_up()]);
        }
        for x in points {
            let count = edges.iter().filter(|&&b| b <= x).count();
            let expected = if x < v.lower {
                Position::Below
            } else if x >= v.upper {
                Position::Above
            } else {
                Position::Cell(count as u32 - 1)
            };
            prop_assert_eq!(v.position(x), expected, "x = {}", x);
            if let Position::Cell(j) = expected {
                let (lo, hi) = v.range(j);
                prop_assert!(lo <= x && x < hi);
            }
        }
    }

    #[test]
    fn a_list_of_the_uniform_boundaries_bins_as_the_grid(grid in uniform(), xs in prop::collection::vec(-0.1f64..1.1, 1..50)) {
        let edges: Vec<f64> = (0..=grid.cells).map(|k| grid.boundary(k)).collect();
        let listed = Variable::with_boundaries("v", edges).unwrap();
        prop_assert_eq!(listed.cells, grid.cells);
        let span = grid.upper - grid.lower;
        let mut points: Vec<f64> = xs.iter().map(|&t| grid.lower + t * span).collect();
        for k in 0..=grid.cells {
            let b = grid.boundary(k);
            points.extend([b, b.next_down(), b.next_up()]);
        }
        for x in points {
            prop_assert_eq!(listed.position(x), grid.position(x), "x = {}", x);
        }
        for j in 0..grid.cells {
            prop_assert_eq!(listed.range(j), grid.range(j));
            prop_assert_eq!(listed.centre(j), grid.centre(j));
        }
    }
}

#[test]
fn the_paper_cell_counts() {
    // Table III: [5, 1, 1, 150, 1, 1] partitions and 3 brake states.
    let var = |cells| Variable::uniform("v", 0.0, 1.0, cells);
    let brake = Discrete {
        name: "brake".into(),
        label: "Brake State".into(),
        values: vec!["Normal".into(), "Minor".into(), "Major".into()],
    };
    let space = CellSpace::new(
        [5, 1, 1, 150, 1, 1].into_iter().map(var).collect(),
        vec![],
        vec![brake],
    )
    .unwrap();
    assert_eq!(space.regular_cells(), 5 * 150 * 3);
    assert_eq!(space.sink_count(), 13);
}

#[test]
fn overflowing_spaces_are_refused() {
    let var = |cells| Variable::uniform("v", 0.0, 1.0, cells);
    assert!(
        CellSpace::new(
            vec![var(u32::MAX), var(u32::MAX), var(u32::MAX)],
            vec![],
            vec![]
        )
        .is_err()
    );
}
