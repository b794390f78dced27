//! Non-uniform partitions end to end: the map on listed cells against exact fractions of the
//! drift system, `refine` as the list it stands for, the centre rule on unequal cells, the map's
//! identity telling partitions apart, the quadrature on listed cells (exact grid points, random
//! points inside a narrow cell), and the oracle that a list of exactly the uniform boundaries
//! gives the identical map and forward evolution on every shipped scenario.

use std::path::Path;

use ccmt_engine::map::{BuildControl, IdentityChange, Map, build_map};
use ccmt_engine::markov::Chain;
use ccmt_engine::model::Model;
use ccmt_engine::scenario;
use ccmt_engine::space::{Cell, ConfigId, Variable};

fn model(text: &str) -> Model {
    let parsed =
        scenario::parse("test.toml", text, Path::new(".")).unwrap_or_else(|e| panic!("{e}"));
    Model::from_parsed(&parsed).unwrap_or_else(|e| panic!("{e}"))
}

fn build(model: &Model) -> Map {
    build_map(&model.map_request(), &BuildControl::default(), None).expect("builds")
}

/// A drift of `velocity` per step along `x`, with `partition` as the variable's keys.
fn drift(partition: &str, velocity: f64, event: &str) -> String {
    format!(
        r#"
[system]
kind = "drift"
velocity = {{ x = {velocity} }}
[time]
dt = 1
[[variables]]
name = "x"
{partition}
[quadrature]
points = {{ x = 4 }}
[map]
extent = "full"
[initial]
cell = [1]
[top_event]
bounds = {{ x = {event} }}
[analysis]
depth = 2
truncation = 1e-9
"#
    )
}

fn g(model: &Model, map: &Map, from: u32, to: u32) -> f64 {
    let space = &model.space;
    map.g(
        Cell {
            region: space.region_of(&[from], &[]),
            config: ConfigId(0),
        },
        space.region_of(&[to], &[]),
    )
}

#[test]
fn a_drift_over_unequal_cells_moves_exact_fractions() {
    // Cells [0,1) [1,3) [3,4) [4,10) [10,12); four grid points per cell, each at
    // lo + (i + 1/2)/4 · width, moved by 1.
    let m = model(&drift("boundaries = [0, 1, 3, 4, 10, 12]", 1.0, "[11, 12]"));
    let map = build(&m);
    // [0,1): 0.125 … 0.875 → 1.125 … 1.875, all in [1,3).
    assert_eq!(g(&m, &map, 0, 1), 1.0);
    // [1,3): 1.25 1.75 2.25 2.75 → 2.25 2.75 in [1,3), 3.25 3.75 in [3,4).
    assert_eq!(g(&m, &map, 1, 1), 0.5);
    assert_eq!(g(&m, &map, 1, 2), 0.5);
    // [3,4): 3.125 … 3.875 → 4.125 … 4.875, all in [4,10).
    assert_eq!(g(&m, &map, 2, 3), 1.0);
    // [4,10): 4.75 6.25 7.75 9.25 → three stay, 10.25 enters [10,12), the Top Event.
    assert_eq!(g(&m, &map, 3, 3), 0.75);
    assert_eq!(g(&m, &map, 3, 4), 0.25);
    // The event holds the last cell only: its centre 11 is in [11, 12], 7 is not.
    assert_eq!(m.top_events[0].partitions, Some(vec![(4, 4)]));
}

#[test]
fn the_centre_rule_reads_each_cells_own_centre() {
    // Centres 0.5, 2, 3.5, 7, 11: [2, 7] holds the second to the fourth cell.
    let m = model(&drift("boundaries = [0, 1, 3, 4, 10, 12]", 1.0, "[2, 7]"));
    assert_eq!(m.top_events[0].partitions, Some(vec![(1, 3)]));
    // Just short of a centre leaves the cell out.
    let m = model(&drift(
        "boundaries = [0, 1, 3, 4, 10, 12]",
        1.0,
        "[2.01, 7]",
    ));
    assert_eq!(m.top_events[0].partitions, Some(vec![(2, 3)]));
}

#[test]
fn refine_stands_for_the_list_of_its_boundaries() {
    let list = [0.0, 2.0, 4.0, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5, 10.0];
    let written = Variable::with_boundaries("x", list.to_vec()).unwrap();
    for refine in [
        "refine = [{ lower = 6, upper = 10, width = 0.5 }]",
        "refine = [{ lower = 6, upper = 10, cells = 8 }]",
        "refine = [{ lower = 6, upper = 8, width = 0.5 }, { lower = 8, upper = 10, width = 0.5 }]",
        // In any order; the ends of the sub-ranges as expressions.
        "refine = [{ lower = \"16/2\", upper = 10, width = \"1/2\" }, { lower = 6, upper = 8, cells = 4 }]",
    ] {
        let m = model(&drift(
            &format!("lower = 0\nupper = 10\ncells = 5\n{refine}"),
            1.0,
            "[9.5, 10]",
        ));
        assert_eq!(m.space.variables[0], written, "{refine}");
    }
    // An empty list refines nothing.
    let m = model(&drift(
        "lower = 0\nupper = 10\ncells = 5\nrefine = []",
        1.0,
        "[9, 10]",
    ));
    assert!(m.space.variables[0].is_uniform());
}

#[test]
fn sub_range_ends_near_a_grid_boundary_are_that_boundary() {
    // Thirds of [0, 1): 1/3 is not a binary fraction; a decimal within 1e-9 of a cell width of
    // the grid's boundary is that boundary, and the grid's own number is used.
    let m = model(&drift(
        "lower = 0\nupper = 1\ncells = 3\nrefine = [{ lower = 0.3333333333, upper = \"2/3\", cells = 2 }]",
        0.1,
        "[0.8, 1]",
    ));
    let grid = Variable::uniform("x", 0.0, 1.0, 3);
    let v = &m.space.variables[0];
    assert_eq!(v.cells, 4);
    assert_eq!(v.boundary(1), grid.boundary(1));
    assert_eq!(v.boundary(3), grid.boundary(2));
    assert_eq!(
        v.boundary(2),
        grid.boundary(1) + (grid.boundary(2) - grid.boundary(1)) / 2.0
    );
}

#[test]
fn the_identity_tells_partitions_apart() {
    let uniform = model(&drift("lower = 0\nupper = 10\ncells = 5", 1.0, "[9, 10]"));
    let listed = model(&drift("boundaries = [0, 2, 4, 6, 8, 10]", 1.0, "[9, 10]"));
    let moved = model(&drift("boundaries = [0, 2, 4, 6, 8.5, 10]", 1.0, "[9, 10]"));
    let refined = model(&drift(
        "lower = 0\nupper = 10\ncells = 5\nrefine = [{ lower = 8, upper = 10, width = 1 }]",
        1.0,
        "[9, 10]",
    ));
    let ids = [&uniform, &listed, &moved, &refined].map(Model::map_identity);
    for (i, a) in ids.iter().enumerate() {
        for (j, b) in ids.iter().enumerate() {
            if i != j {
                assert_eq!(a.change_to(b), IdentityChange::Map, "{i} → {j}");
                assert_ne!(a.canonical_text(), b.canonical_text(), "{i} → {j}");
            }
        }
    }
    assert_eq!(
        ids[2].change_to(&moved.map_identity()),
        IdentityChange::None
    );
}

/// The scenario with every `[[variables]]` table's equal cells replaced by the list of the
/// grid's boundaries, written so that each reads back as the same `f64`.
fn listed_text(text: &str, uniform: &Model) -> String {
    let mut out = String::new();
    let mut variable = 0;
    let mut in_variable = false;
    for line in text.lines() {
        let key = line.split('=').next().unwrap_or("").trim();
        if line.trim_start().starts_with('[') {
            in_variable = line.trim() == "[[variables]]";
        }
        if in_variable && matches!(key, "lower" | "upper" | "cells") {
            if key == "cells" {
                let v = &uniform.space.variables[variable];
                let edges: Vec<String> = (0..=v.cells)
                    .map(|k| format!("{:?}", v.boundary(k)))
                    .collect();
                out.push_str(&format!("boundaries = [{}]\n", edges.join(", ")));
                variable += 1;
            }
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    assert_eq!(
        variable,
        uniform.space.variables.len(),
        "every variable listed"
    );
    out
}

#[test]
fn the_uniform_boundaries_listed_give_the_identical_map() {
    for name in [
        "drift-analytic",
        "holdup-tank",
        "paper-baseline",
        "paper-modified",
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"));
        let text = std::fs::read_to_string(&path).unwrap();
        // The car's map with 4 × 4 points per cell instead of 16 × 16: the same partition, a
        // sixteenth of the simulation.
        let text = text.replace("points = { u = 16, x = 16 }", "points = { u = 4, x = 4 }");
        let base = path.parent().unwrap();
        let load = |t: &str| {
            let parsed = scenario::parse(name, t, base).unwrap_or_else(|e| panic!("{e}"));
            Model::from_parsed(&parsed).unwrap_or_else(|e| panic!("{e}"))
        };
        let uniform = load(&text);
        let listed = load(&listed_text(&text, &uniform));
        assert!(uniform.space.variables.iter().all(Variable::is_uniform));
        assert!(listed.space.variables.iter().all(|v| !v.is_uniform()));
        assert_eq!(listed.initial, uniform.initial, "{name}");
        assert_eq!(listed.top_events, uniform.top_events, "{name}");

        let (a, b) = (build(&uniform), build(&listed));
        assert_eq!(a.region_count(), b.region_count(), "{name}");
        for i in 0..a.region_count() as u32 {
            assert_eq!(a.region(i), b.region(i), "{name}: region {i}");
        }
        for c in 0..a.configs() as u32 {
            assert!(
                a.config_rows(ConfigId(c)) == b.config_rows(ConfigId(c)),
                "{name}: rows of configuration {c}"
            );
        }
        assert_eq!(a.stats.transitions, b.stats.transitions);
        assert_eq!(a.stats.sink_arrivals, b.stats.sink_arrivals);

        let steps = 40;
        let fa = Chain::new(&a, &uniform.transitions, &uniform.top_events)
            .unwrap()
            .forward(&uniform.initial, steps);
        let fb = Chain::new(&b, &listed.transitions, &listed.top_events)
            .unwrap()
            .forward(&listed.initial, steps);
        for (x, y) in fa.iter().zip(&fb) {
            assert_eq!(x.top_events, y.top_events, "{name}: step {}", x.k);
            assert_eq!(x.sinks, y.sinks, "{name}: step {}", x.k);
        }
    }
}

#[test]
fn a_monte_carlo_start_spreads_over_the_cells_own_bounds() {
    use ccmt_engine::montecarlo::Start;
    use ccmt_engine::montecarlo::stream::Stream;
    let m = model(&drift("boundaries = [0, 1, 3, 4, 10, 12]", 1.0, "[11, 12]"));
    let start = Start::cell(&m, cell_of(&m, 3)).unwrap();
    let n = 10_000;
    let mut sum = 0.0;
    for run in 0..n {
        let x = start.sample(&m, &mut Stream::new(5, run)).state[0];
        assert!((4.0..10.0).contains(&x), "run {run}: {x}");
        sum += x;
    }
    // Uniform over [4, 10): mean 7, standard error 6/√12/√n = 0.017.
    let mean = sum / n as f64;
    assert!((mean - 7.0).abs() < 0.07, "mean {mean}");
}

fn cell_of(model: &Model, j: u32) -> Cell {
    Cell {
        region: model.space.region_of(&[j], &[]),
        config: ConfigId(0),
    }
}

#[test]
fn check_describes_unequal_cells_and_counts_them() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenarios/paper-baseline.toml").unwrap();
    let refined = text.replace(
        "upper = 600\ncells = 150\n",
        "upper = 600\ncells = 150\nrefine = [{ lower = 440, upper = 500, width = 1 }]\n",
    );
    let standstill = text.replace(
        "lower = 0\nupper = 20\ncells = 5\n",
        "boundaries = [0, 0.5, 4, 8, 12, 16, 20]\n",
    );
    // (scenario, the line of the variable, cells of the whole space, the Top Event's x cells)
    let cases = [
        (
            refined,
            // 110 cells of 4 m below 440 m, 60 of 1 m, 25 of 4 m from 500 m.
            "x-Pos            [0, 600) m in 195 cells of 1 to 4: [0, 440) by 4, [440, 500) by 1, [500, 600) by 4",
            5 * 195 * 3,
            "cells 171..195 ([500, 600))",
        ),
        (
            standstill,
            "Fwd Vel.         [0, 20) m/s in 6 cells of 0.5 to 4: [0, 0.5) by 0.5, [0.5, 4) by 3.5, [4, 20) by 4",
            6 * 150 * 3,
            "cells 126..150 ([500, 600))",
        ),
    ];
    for (text, line, cells, event) in cases {
        let path = dir.path().join("s.toml");
        std::fs::write(&path, text).unwrap();
        let out = assert_cmd::Command::cargo_bin("ccmt")
            .unwrap()
            .arg("check")
            .arg(&path)
            .output()
            .unwrap();
        assert!(out.status.success());
        let report = String::from_utf8(out.stdout).unwrap();
        assert!(report.contains(line), "{report}");
        assert!(report.contains(&format!("({cells} cells,")), "{report}");
        assert!(
            report.contains(&format!("Cells        {cells} regular cells")),
            "{report}"
        );
        assert!(report.contains(event), "{report}");
    }
}
