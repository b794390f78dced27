//! The fatality map (semantics §12) against oracles that share none of its code: the drift
//! cart's `R_m` in closed form from its governor's speeds (cells, contour and crossings); a
//! table system whose every move is known, for the maximum over the collapsed states, their
//! count and the Top Event's cells; a hand-made step for the staircase contour; the CSV and
//! JSON read back by their parsers; the SVG read by an XML parser and the PNG's header read by
//! hand; and on the paper's refined car, the stopping distance at 25 % of the brake force from
//! the scenario's own parameters (doomed closer than it) and the farthest the chain can move in
//! the horizon (safe beyond it). Tolerances: 1e-12 relative for closed forms; the car's bounds
//! carry their margins in their comments.

use std::sync::OnceLock;

use ccmt_engine::components::{ConfigTransitions, StepMatrix};
use ccmt_engine::map::{BuildControl, Extent, Map, Quadrature, build_map};
use ccmt_engine::markov::Chain;
use ccmt_engine::model::Model;
use ccmt_engine::report::fatality::{
    Axes, Axis, CSV_HEADER, EventCover, FatalityError, FatalityMap, MapCell, PictureOptions,
    colour_of, render_png, render_svg, write_picture,
};
use ccmt_engine::space::{CellSpace, ConfigId, Discrete, Variable};
use ccmt_testkit::*;

fn binomial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

fn close12(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()) + 1e-300
}

/// The drift cart (scenarios/drift-analytic.toml): ten 1 m cells, the Top Event cells 8 and 9,
/// four points a cell. Nominal moves 0.5 m a step (half the points stay, half move one cell
/// on), Degraded 1 m (one cell), Failed 2 m (two cells). Held in a configuration, the governor
/// stays with `h(c → c)`: Nominal 1 − 1.1e-3, Degraded 1 − 1e-3, Failed 1.
fn drift_r(config: usize, j: usize, m: usize) -> f64 {
    if j >= 8 {
        return 1.0;
    }
    let need = 8 - j;
    match config {
        // The `need`-th move at step t: C(t − 1, need − 1) / 2^t, each step kept.
        0 => (need..=m)
            .map(|t| {
                binomial(t - 1, need - 1) / 2f64.powi(t as i32) * (1.0 - 1.1e-3f64).powi(t as i32)
            })
            .sum(),
        1 => {
            if need <= m {
                (1.0 - 1e-3f64).powi(need as i32)
            } else {
                0.0
            }
        }
        _ => f64::from(u8::from(need.div_ceil(2) <= m)),
    }
}

fn drift() -> (Model, Map) {
    let model = ccmt_engine::model::load(&repo("scenarios/drift-analytic.toml")).unwrap();
    let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    (model, map)
}

#[test]
fn the_drift_carts_map_is_its_governors_closed_form() {
    let (model, map) = drift();
    let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
    let space = &model.space;
    // One variable: a strip by default, and no pair.
    assert_eq!(Axes::default_for(space).unwrap(), Axes { x: 0, y: None });
    let e = Axes::default_pair(space).unwrap_err();
    assert_eq!(
        e,
        FatalityError::TooFewVariables {
            names: vec!["x".into()]
        }
    );
    assert!(e.to_string().contains("only `x`"), "{e}");
    let names = ["Nominal", "Degraded", "Failed"];
    for (c, name) in names.iter().enumerate() {
        let config = space.config_of(&[c as u32]);
        for m in 0..=12 {
            let f = FatalityMap::for_model(&model, &chain, 0, config, m, None).unwrap();
            assert_eq!(f.config_name, format!("Governor: {name}"));
            assert_eq!(f.event_name, "End of track");
            assert_eq!(
                (f.steps, f.time(), f.time_unit.as_str()),
                (m, m as f64, "s")
            );
            assert_eq!(f.size(), (10, 1));
            assert_eq!(f.x.edges, (0..=10).map(f64::from).collect::<Vec<_>>());
            assert!(f.collapsed.is_empty());
            for j in 0..10 {
                let cell = f.cell(j, 0);
                if j >= 8 {
                    // The event's cells absorb: no live state, wholly in the event.
                    assert_eq!((cell.value, cell.states), (None, 0), "cell {j}");
                    assert_eq!(cell.event, EventCover::Whole);
                    continue;
                }
                assert_eq!(cell.event, EventCover::Outside);
                assert_eq!(cell.states, 1, "{name}, cell {j}");
                let value = cell.value.unwrap();
                let expected = drift_r(c, j, m);
                assert!(
                    close12(value, expected),
                    "R_{m}(cell {j}, {name}) = {value}, closed form {expected}"
                );
            }
            // The contour at 0.5: the first cell at or above it from the closed form, and one
            // vertical edge there when a cell below it has a value.
            let contour = f.contour(0.5).unwrap();
            let first = (0..8).find(|&j| drift_r(c, j, m) >= 0.5);
            assert_eq!(contour.crossings.len(), 1);
            assert_eq!(contour.crossings[0].cell, first, "{name}, m = {m}");
            assert_eq!(contour.crossings[0].x, first.map(|j| j as f64));
            let expected: Vec<[f64; 2]> = match first {
                Some(j) if j > 0 => vec![[j as f64, 0.0], [j as f64, 1.0]],
                _ => Vec::new(),
            };
            let got: Vec<[f64; 2]> = contour
                .segments
                .iter()
                .flat_map(|s| [s.from, s.to])
                .collect();
            assert_eq!(got, expected, "{name}, m = {m}");
        }
    }
    // Failed moves two cells a step, so its crossing is 8 − 2m; Degraded's 8 − m.
    let failed = FatalityMap::for_model(&model, &chain, 0, space.config_of(&[2]), 3, None).unwrap();
    assert_eq!(failed.contour(0.5).unwrap().crossings[0].x, Some(2.0));
    let degraded =
        FatalityMap::for_model(&model, &chain, 0, space.config_of(&[1]), 3, None).unwrap();
    assert_eq!(degraded.contour(0.5).unwrap().crossings[0].x, Some(5.0));
}

#[test]
fn a_map_is_refused_for_what_the_chain_does_not_have() {
    let (model, map) = drift();
    let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
    let strip = Axes { x: 0, y: None };
    let c = ConfigId(0);
    let e = FatalityMap::build(&chain, 1, c, 3, strip, 1.0, "s").unwrap_err();
    assert_eq!(e, FatalityError::NoSuchEvent { event: 1, count: 1 });
    let e = FatalityMap::build(&chain, 0, ConfigId(3), 3, strip, 1.0, "s").unwrap_err();
    assert_eq!(
        e,
        FatalityError::NoSuchConfig {
            config: 3,
            count: 3
        }
    );
    let e = FatalityMap::build(&chain, 0, c, 3, Axes { x: 1, y: None }, 1.0, "s").unwrap_err();
    assert_eq!(
        e,
        FatalityError::NoSuchVariable {
            variable: 1,
            count: 1
        }
    );
    let e = FatalityMap::build(&chain, 0, c, 3, Axes { x: 0, y: Some(0) }, 1.0, "s").unwrap_err();
    assert_eq!(e, FatalityError::SameVariable("x".into()));
    let e = FatalityMap::from_values(&chain, 0, c, 3, &[0.0; 3], strip, 1.0, "s").unwrap_err();
    assert!(
        matches!(e, FatalityError::WrongLength { given: 3, .. }),
        "{e}"
    );
    // A space without a variable of more than one cell has no map at all.
    let flat = CellSpace::new(vec![Variable::uniform("a", 0.0, 1.0, 1)], vec![], vec![]).unwrap();
    assert_eq!(
        Axes::default_for(&flat).unwrap_err(),
        FatalityError::TooFewVariables { names: vec![] }
    );
}

/// A table system over `x` (4 unit cells) and `y` (3 unit cells, never moved), a mode of two
/// values and a component of two states that never changes. The Top Event is `x` cell 3 with
/// `y` in cells 0 and 1. Configuration 0: mode 0 moves one cell a step, mode 1 moves half its
/// points one cell on. Configuration 1: mode 0 stays, mode 1 moves half. Every cell outside
/// the event is mapped.
fn table_setup() -> Setup {
    let moves = |config: usize, mode: usize, j: u32| -> Vec<Target> {
        let on = |k: u32| {
            if k >= 4 {
                Target::Above
            } else {
                Target::Cell(k, mode as u32)
            }
        };
        match (config, mode) {
            (0, 0) => vec![on(j + 1), on(j + 1)],
            (1, 0) => vec![on(j), on(j)],
            _ => vec![on(j + 1), on(j)],
        }
    };
    let targets = (0..2)
        .map(|c| {
            (0..2)
                .map(|m| (0..4).map(|j| moves(c, m, j)).collect())
                .collect()
        })
        .collect();
    let modes = vec![Discrete {
        name: "gear".into(),
        label: "Gear".into(),
        values: vec!["fast".into(), "slow".into()],
    }];
    let table = TableSystem {
        cells: 4,
        samples: 2,
        modes: modes.clone(),
        targets,
        radix: vec![2],
    };
    let space = CellSpace::new(
        vec![unit_variable("x", 4), unit_variable("y", 3)],
        modes,
        vec![component("k", 2)],
    )
    .unwrap();
    let matrices = vec![StepMatrix::from_rows(&[vec![1.0, 0.0], vec![0.0, 1.0]], 2).unwrap()];
    let transitions = ConfigTransitions::new(&space, &matrices);
    let mut event = box_event(&space, 3, 3);
    event.partitions.as_mut().unwrap()[1] = (0, 1);
    let initial = vec![cell(&space, &[0, 0], &[0], &[0])];
    Setup {
        space,
        system: Box::new(table),
        quadrature: Quadrature::Grid { points: vec![2, 1] },
        matrices,
        transitions,
        top_events: vec![event],
        initial,
        extent: Extent::Full,
        dt: 0.5,
    }
}

/// R of one state of the table system: cell `i` must move `3 − i` cells (y below 2 only).
fn table_r(config: usize, mode: usize, i: usize, y: usize, m: usize) -> f64 {
    if y == 2 {
        return 0.0;
    }
    let need = 3 - i;
    match (config, mode) {
        (0, 0) => f64::from(u8::from(need <= m)),
        (1, 0) => 0.0,
        // At least `need` moves in m fair trials (the event absorbs the walk).
        _ => (need..=m).map(|k| binomial(m, k)).sum::<f64>() / 2f64.powi(m as i32),
    }
}

#[test]
fn each_cell_is_the_maximum_over_the_states_it_collapses() {
    let setup = table_setup();
    let map = setup.build();
    let chain = Chain::new(&map, &setup.transitions, &setup.top_events).unwrap();
    assert_eq!(
        Axes::default_pair(&setup.space).unwrap(),
        Axes { x: 0, y: Some(1) }
    );
    for config in 0..2 {
        for m in 0..5 {
            let c = ConfigId(config as u32);
            // Over x and y: the two modes collapse.
            let pair =
                FatalityMap::build(&chain, 0, c, m, Axes { x: 0, y: Some(1) }, 0.5, "s").unwrap();
            assert_eq!(pair.collapsed, ["gear"]);
            assert_eq!(pair.config_name, format!("k: k-s{config}"));
            assert_eq!(pair.time(), m as f64 * 0.5);
            for i in 0..4 {
                for y in 0..3 {
                    let got = pair.cell(i, y);
                    if i == 3 && y < 2 {
                        assert_eq!((got.value, got.states), (None, 0));
                        assert_eq!(got.event, EventCover::Whole);
                        continue;
                    }
                    assert_eq!(got.event, EventCover::Outside, "({i}, {y})");
                    assert_eq!(got.states, 2, "({i}, {y})");
                    let want = (0..2)
                        .map(|mode| table_r(config, mode, i, y, m))
                        .fold(0.0, f64::max);
                    assert!(
                        close12(got.value.unwrap(), want),
                        "config {config}, m {m}, ({i}, {y}): {:?} vs {want}",
                        got.value
                    );
                }
            }
            // Over x alone: y and the modes collapse, six states a cell; x cell 3 keeps only
            // y = 2 (two states, R = 0) and lies partly in the event.
            let strip =
                FatalityMap::build(&chain, 0, c, m, Axes { x: 0, y: None }, 0.5, "s").unwrap();
            assert_eq!(strip.collapsed, ["y", "gear"]);
            for i in 0..4 {
                let got = strip.cell(i, 0);
                let states = if i == 3 { 2 } else { 6 };
                assert_eq!(got.states, states, "strip cell {i}");
                let want = (0..3)
                    .flat_map(|y| (0..2).map(move |mode| (y, mode)))
                    .filter(|&(y, _)| i < 3 || y == 2)
                    .map(|(y, mode)| table_r(config, mode, i, y, m))
                    .fold(0.0, f64::max);
                assert!(
                    close12(got.value.unwrap(), want),
                    "strip {i}: {:?} vs {want}",
                    got.value
                );
                let cover = if i == 3 {
                    EventCover::Part
                } else {
                    EventCover::Outside
                };
                assert_eq!(got.event, cover);
            }
        }
    }
    // The two configurations differ where the oracle says: at m = 1 from x cell 2, the fast
    // mode of configuration 0 is sure to enter, configuration 1 enters with 1/2 at best.
    let at = |config: u32| {
        FatalityMap::build(
            &chain,
            0,
            ConfigId(config),
            1,
            Axes { x: 0, y: Some(1) },
            0.5,
            "s",
        )
        .unwrap()
        .cell(2, 0)
        .value
    };
    assert_eq!((at(0), at(1)), (Some(1.0), Some(0.5)));
}

/// A map made by hand: `nx × ny` cells on non-uniform edges.
fn hand_map(values: &[Vec<Option<f64>>], x_edges: &[f64], y_edges: &[f64]) -> FatalityMap {
    let axis = |name: &str, edges: &[f64]| Axis {
        variable: 0,
        name: name.into(),
        label: name.to_uppercase(),
        unit: "m".into(),
        edges: edges.to_vec(),
    };
    FatalityMap {
        event: 0,
        event_name: "Hit".into(),
        config: ConfigId(0),
        config_name: "Brake: Broken".into(),
        steps: 6,
        dt: 0.5,
        time_unit: "s".into(),
        x: axis("a", x_edges),
        y: Some(axis("b", y_edges)),
        cells: values
            .iter()
            .flatten()
            .map(|&value| MapCell {
                value,
                states: 3,
                event: EventCover::Outside,
            })
            .collect(),
        collapsed: vec!["c".into()],
    }
}

/// A step: row j is at or above the level from column k(j) = 2, 3, 3, 5 on (of 6), with a hole
/// without a value inside the upper part and one in the lower part.
fn step_map() -> FatalityMap {
    let k = [2, 3, 3, 5];
    let values: Vec<Vec<Option<f64>>> = (0..4)
        .map(|j| {
            (0..6)
                .map(|i| {
                    if (i, j) == (5, 0) || (i, j) == (0, 3) {
                        None
                    } else if i >= k[j] {
                        Some(0.5 + 0.1 * i as f64 / 6.0)
                    } else {
                        Some(0.49 * i as f64 / 6.0)
                    }
                })
                .collect()
        })
        .collect();
    hand_map(
        &values,
        &[0.0, 1.0, 3.0, 3.5, 7.0, 8.0, 10.0],
        &[-2.0, -1.0, 0.0, 4.0, 4.5],
    )
}

#[test]
fn the_contour_of_a_step_is_its_staircase() {
    let map = step_map();
    let c = map.contour(0.5).unwrap();
    // Vertical edges where a row crosses, then horizontal ones where k changes between rows.
    let x = &map.x.edges;
    let y = &map.y.as_ref().unwrap().edges;
    let expected = vec![
        ([x[2], y[0]], [x[2], y[1]]),
        ([x[3], y[1]], [x[3], y[2]]),
        ([x[3], y[2]], [x[3], y[3]]),
        ([x[5], y[3]], [x[5], y[4]]),
        ([x[2], y[1]], [x[3], y[1]]),
        ([x[3], y[3]], [x[4], y[3]]),
        ([x[4], y[3]], [x[5], y[3]]),
    ];
    let got: Vec<_> = c.segments.iter().map(|s| (s.from, s.to)).collect();
    assert_eq!(got, expected);
    assert_eq!(
        c.polylines,
        vec![vec![
            [2, 0],
            [2, 1],
            [3, 1],
            [3, 2],
            [3, 3],
            [4, 3],
            [5, 3],
            [5, 4]
        ]]
    );
    let crossings: Vec<_> = c.crossings.iter().map(|r| (r.cell, r.x, r.y)).collect();
    assert_eq!(
        crossings,
        vec![
            (Some(2), Some(3.0), (-2.0, -1.0)),
            (Some(3), Some(3.5), (-1.0, 0.0)),
            (Some(3), Some(3.5), (0.0, 4.0)),
            (Some(5), Some(8.0), (4.0, 4.5)),
        ]
    );
    // A value exactly at the level counts as reached.
    let at = hand_map(
        &[vec![Some(0.25), Some(0.5)]],
        &[0.0, 1.0, 2.0],
        &[0.0, 1.0],
    );
    assert_eq!(at.contour(0.5).unwrap().segments.len(), 1);
    assert_eq!(at.contour(0.500001).unwrap().segments.len(), 0);
    for level in [0.0, 1.0, 1.5, f64::NAN] {
        let e = map.contour(level).unwrap_err();
        assert!(
            matches!(e, FatalityError::BadLevel(l) if l.to_bits() == level.to_bits()),
            "{e}"
        );
    }
}

#[test]
fn the_csv_and_the_json_read_back_as_the_map() {
    let (model, map) = drift();
    let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
    let strip = FatalityMap::for_model(&model, &chain, 0, ConfigId(0), 11, None).unwrap();
    for f in [step_map(), strip] {
        let mut csv_bytes = Vec::new();
        f.write_csv(&mut csv_bytes).unwrap();
        let mut reader = csv::Reader::from_reader(csv_bytes.as_slice());
        assert_eq!(reader.headers().unwrap(), CSV_HEADER.as_slice());
        let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        let (nx, ny) = f.size();
        assert_eq!(rows.len(), nx * ny);
        let num = |s: &str| s.parse::<f64>().unwrap();
        for (k, row) in rows.iter().enumerate() {
            let (i, j) = (k % nx, k / nx);
            assert_eq!(
                (row[0].parse::<usize>().unwrap(), row[1].parse().unwrap()),
                (i, j)
            );
            assert_eq!((num(&row[2]), num(&row[3])), f.x.range(i));
            match &f.y {
                Some(a) => assert_eq!((num(&row[4]), num(&row[5])), a.range(j)),
                None => assert_eq!((&row[4], &row[5]), ("", "")),
            }
            let cell = f.cell(i, j);
            let value = (!row[6].is_empty()).then(|| num(&row[6]));
            assert_eq!(
                value.map(f64::to_bits),
                cell.value.map(f64::to_bits),
                "row {k}"
            );
            assert_eq!(row[7].parse::<u32>().unwrap(), cell.states);
            assert_eq!(&row[8], cell.event.name());
        }

        let contour = f.contour(0.5).unwrap();
        let mut json_bytes = Vec::new();
        f.write_json(&contour, &mut json_bytes).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&json_bytes).unwrap();
        assert_eq!(v["configuration"], f.config_name.as_str());
        assert_eq!(v["top_event"], f.event_name.as_str());
        assert_eq!(v["horizon"]["steps"], f.steps);
        assert_eq!(v["horizon"]["time"].as_f64().unwrap(), f.time());
        let edges = |e: &serde_json::Value| -> Vec<f64> {
            e.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        assert_eq!(edges(&v["x"]["edges"]), f.x.edges);
        assert_eq!(v["x"]["variable"], f.x.name.as_str());
        match &f.y {
            Some(a) => assert_eq!(edges(&v["y"]["edges"]), a.edges),
            None => assert!(v["y"].is_null()),
        }
        for j in 0..ny {
            for i in 0..nx {
                let cell = f.cell(i, j);
                // serde_json's reader may be a unit in the last place off the shortest
                // text its writer gives (no `float_roundtrip`); the CSV above is read exactly.
                let read = v["values"][j][i].as_f64();
                assert_eq!(read.is_some(), cell.value.is_some());
                if let (Some(a), Some(b)) = (read, cell.value) {
                    assert!((a - b).abs() <= 2.0 * f64::EPSILON * b.abs(), "{a} vs {b}");
                }
                assert_eq!(v["states"][j][i], cell.states);
                assert_eq!(v["in_top_event"][j][i], cell.event.name());
            }
        }
        let c = &v["contour"];
        assert_eq!(c["level"], 0.5);
        let segments = c["segments"].as_array().unwrap();
        assert_eq!(segments.len(), contour.segments.len());
        for (s, want) in segments.iter().zip(&contour.segments) {
            assert_eq!(edges(&s["from"]), want.from);
            assert_eq!(edges(&s["to"]), want.to);
        }
        let crossings = c["crossings"].as_array().unwrap();
        for (r, want) in crossings.iter().zip(&contour.crossings) {
            assert_eq!(r["x"].as_f64(), want.x);
            assert_eq!(r["cell"].as_u64().map(|c| c as usize), want.cell);
        }
    }
}

fn hex(c: plotters::style::RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

#[test]
fn the_svg_is_xml_with_the_contour_and_the_colour_bar() {
    let map = step_map();
    let options = PictureOptions::default();
    let svg = render_svg(&map, &options).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(root.attribute("width"), Some("960"));
    assert_eq!(root.attribute("height"), Some("640"));
    // The contour: one polyline of the step's eight vertices in red (with its white halo).
    let red: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some("#D7191C"))
        .collect();
    assert_eq!(red.len(), 1, "{svg}");
    let points = red[0]
        .attribute("points")
        .unwrap()
        .split_whitespace()
        .count();
    assert_eq!(points, 8);
    // The colour bar: 128 bands in one column, from the colour of 0 at the bottom to that of 1
    // at the top.
    let fills: Vec<(String, i64, i64)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("rect"))
        .filter_map(|n| {
            Some((
                n.attribute("fill")?.to_string(),
                n.attribute("x")?.parse().ok()?,
                n.attribute("y")?.parse().ok()?,
            ))
        })
        .collect();
    let lowest = hex(colour_of(0.5 / 128.0));
    let highest = hex(colour_of(127.5 / 128.0));
    let bar_x = fills.iter().find(|f| f.0 == lowest).map(|f| f.1).unwrap();
    let column: Vec<_> = fills.iter().filter(|f| f.1 == bar_x).collect();
    assert!(
        column.len() >= 128,
        "{} rects in the bar's column",
        column.len()
    );
    let low_y = column.iter().find(|f| f.0 == lowest).unwrap().2;
    let high_y = column.iter().find(|f| f.0 == highest).unwrap().2;
    assert!(high_y < low_y, "1 at the top");
    // Grey for the two cells without a value, and the words.
    assert!(fills.iter().any(|f| f.0 == "#DDDDDD"));
    let text: String = doc
        .descendants()
        .filter(|n| n.is_text())
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join("\n");
    for words in [
        "Brake: Broken: P(Hit within 3 s (6 steps)",
        "A [m]",
        "B [m]",
        "no live state",
        "R = 0.5",
        "up to 3 chain states it holds, over c.",
    ] {
        assert!(text.contains(words), "`{words}` in\n{text}");
    }
}

#[test]
fn the_png_has_its_signature_and_the_size_asked_for() {
    let map = step_map();
    let options = PictureOptions {
        width: 800,
        height: 500,
        ..PictureOptions::default()
    };
    let png = render_png(&map, &options).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&png[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    assert_eq!((be(&png[16..20]), be(&png[20..24])), (800, 500));
    assert_eq!((png[24], png[25]), (8, 2), "8-bit RGB");
    // Too small or too large, and a file type by its extension.
    for (w, h) in [(100, 500), (800, 9000)] {
        let o = PictureOptions {
            width: w,
            height: h,
            ..PictureOptions::default()
        };
        assert_eq!(
            render_png(&map, &o).unwrap_err(),
            FatalityError::BadSize(w, h)
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let e = write_picture(&map, &dir.path().join("map.jpg"), &options).unwrap_err();
    assert!(e.to_string().contains(".svg or .png"), "{e}");
    assert!(files_under(dir.path()).is_empty(), "nothing written");
}

/// The paper's refined baseline, its map built once for the tests that need it.
fn car() -> &'static (Model, Map) {
    static CAR: OnceLock<(Model, Map)> = OnceLock::new();
    CAR.get_or_init(|| {
        let model =
            ccmt_engine::model::load(&repo("scenarios/paper-baseline-refined.toml")).unwrap();
        let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
        (model, map)
    })
}

#[test]
fn the_car_with_a_major_fault_is_doomed_inside_its_stopping_distance_and_safe_far_away() {
    let (model, map) = car();
    let chain = Chain::new(map, &model.transitions, &model.top_events).unwrap();
    let space = &model.space;
    let doc: toml::Table =
        toml::from_str(&repo_text("scenarios/paper-baseline-refined.toml")).unwrap();
    let system = doc["system"].as_table().unwrap();
    let param = |k: &str| system[k].as_float().unwrap();
    let (strong_g, limit, target) = (
        param("strong_brake_g"),
        param("speed_limit"),
        param("target_x"),
    );
    let delivery: Vec<f64> = system["brake_delivery"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_float().unwrap())
        .collect();
    assert_eq!(delivery, [1.0, 0.5, 0.25]);
    let axes = Axes::default_pair(space).unwrap();
    let dt = model.dt_in_unit();
    let mission = model.analysis.mission_steps;
    let maps: Vec<FatalityMap> = (0..3)
        .map(|s| {
            FatalityMap::for_model(model, &chain, 0, space.config_of(&[s]), mission, Some(axes))
                .unwrap()
        })
        .collect();
    let major = &maps[2];
    assert_eq!(
        (
            major.x.name.as_str(),
            major.y.as_ref().unwrap().name.as_str()
        ),
        ("x", "u")
    );
    assert_eq!(major.config_name, "Brake State: Major Brake Fault");
    assert_eq!(maps[1].config_name, "Brake State: Minor Brake Fault");
    let u = major.y.clone().unwrap();

    // Doomed: the strongest deceleration the controller asks for (strong_brake_g) delivered at
    // the fault's fraction, plus 0.5 m/s² for drag and rolling resistance (about 0.23 m/s² at
    // 20 m/s for this car): no car of that configuration stops in less than u²/(2a). A cell is
    // checked when even its slowest speed, from its farthest point, needs 2 m more than the
    // clearance (the chain moves a state anywhere within its cell, so the border is smeared
    // over a cell or two). Each fault over its own reachable cells (the map is built from the
    // initial state, so a configuration's map holds only the cells its car can be in: the
    // Minor fault's car never comes inside its own stopping distance, the Major fault's does).
    let doomed_cells = |f: &FatalityMap, fraction: f64| -> Vec<(usize, usize)> {
        let a_max = strong_g * 9.81 * fraction + 0.5;
        let mut out = Vec::new();
        for j in 0..u.cells() {
            let u_lo = u.range(j).0;
            for i in 0..f.x.cells() {
                let clearance = target - f.x.range(i).0;
                if clearance > 0.0
                    && f.cell(i, j).value.is_some()
                    && u_lo * u_lo / (2.0 * a_max) > clearance + 2.0
                {
                    out.push((i, j));
                }
            }
        }
        out
    };
    let cells = doomed_cells(major, delivery[2]);
    assert!(cells.len() >= 20, "{} cells checked", cells.len());
    for &(i, j) in &cells {
        let r = major.cell(i, j).value.unwrap();
        let (x, v) = (major.x.range(i).0, u.range(j).0);
        assert!(r > 0.95, "x from {x}, u from {v}: R = {r}, doomed");
    }
    // The Minor fault brakes twice as hard: in some of the Major fault's doomed cells its car
    // stops (a map read for the wrong configuration fails here or above).
    let minor_stops = cells
        .iter()
        .filter(|&&(i, j)| maps[1].cell(i, j).value.is_some_and(|r| r < 0.5))
        .count();
    assert!(
        minor_stops >= 5,
        "{minor_stops} cells where the Minor fault stops"
    );
    // The working brake's car never comes this close this fast.
    assert!(
        cells
            .iter()
            .all(|&(i, j)| maps[0].cell(i, j).value.is_none())
    );

    // Safe: in m steps the chain moves a state by at most m (v dt + w) m, v the fastest speed
    // (the speed limit's cell's upper edge, or the cell's own, plus 1 m/s) and w the widest x
    // cell. A cell whose far edge stays short of the obstacle by that has R_m = 0 exactly.
    let m = 15;
    let safe_map =
        FatalityMap::for_model(model, &chain, 0, space.config_of(&[2]), m, Some(axes)).unwrap();
    let limit_top = u.range(u.cell_of(limit).unwrap()).1;
    let widest = safe_map
        .x
        .edges
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(0.0, f64::max);
    let mut safe = 0;
    for j in 0..u.cells() {
        let v = u.range(j).1.max(limit_top) + 1.0;
        for i in 0..safe_map.x.cells() {
            let x_hi = safe_map.x.range(i).1;
            if x_hi + m as f64 * (v * dt + widest) < target {
                let r = safe_map.cell(i, j).value;
                assert!(
                    r.is_none_or(|r| r == 0.0),
                    "x to {x_hi}, u cell {j}: R_{m} = {r:?}"
                );
                safe += usize::from(r.is_some());
            }
        }
    }
    assert!(safe >= 40, "{safe} cells checked safe");
    // and the same horizon does see the obstacle from close by.
    let near = safe_map.x.cell_of(target - 1.0).unwrap();
    let fast = u.cell_of(limit - 0.5).unwrap();
    assert!(safe_map.cell(near, fast).value.unwrap() > 0.95);
}

#[test]
fn the_pictures_of_the_refined_baseline_are_written() {
    let (model, map) = car();
    let chain = Chain::new(map, &model.transitions, &model.top_events).unwrap();
    let major = model.space.config_of(&[2]);
    let steps = (60.0 / model.dt_in_unit()).round() as usize;
    let f = FatalityMap::for_model(model, &chain, 0, major, steps, None).unwrap();
    assert_eq!(f.horizon_text(), "60 s (90 steps)");
    let dir = tempfile::tempdir().unwrap();
    let options = PictureOptions::default();
    for name in ["major.svg", "major.png"] {
        let path = dir.path().join(name);
        write_picture(&f, &path, &options).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.len() > 1000, "{name}: {} bytes", bytes.len());
    }
    let svg = std::fs::read_to_string(dir.path().join("major.svg")).unwrap();
    roxmltree::Document::parse(&svg).unwrap();
    assert!(svg.contains("Brake State: Major Brake Fault"));
}

/// Regenerates the pictures in docs/reproduction: both refined designs, the Minor and the Major
/// fault, over the whole mission, and their PNGs into target/fatality-preview to look at (`cargo test -p ccmt-engine --test engine -- --ignored
/// regenerate_the_docs_fatality_maps`).
#[test]
#[ignore = "regenerates the docs' pictures"]
fn regenerate_the_docs_fatality_maps() {
    for design in ["baseline", "modified"] {
        let model =
            ccmt_engine::model::load(&repo(&format!("scenarios/paper-{design}-refined.toml")))
                .unwrap();
        let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
        let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
        let steps = model.analysis.mission_steps;
        for (state, fault) in [(1, "minor"), (2, "major")] {
            let config = model.space.config_of(&[state]);
            let f = FatalityMap::for_model(&model, &chain, 0, config, steps, None).unwrap();
            let name = format!("fatality-{design}-{fault}");
            let svg = repo(&format!("docs/reproduction/{name}.svg"));
            // The obstacle's neighbourhood, where the map changes; farther back only the
            // cruise at the speed limit is reachable.
            let options = PictureOptions {
                x_range: Some((360.0, 520.0)),
                ..PictureOptions::default()
            };
            write_picture(&f, &svg, &options).unwrap();
            // The PNG, to look at, beside the build.
            let preview = repo("target/fatality-preview");
            std::fs::create_dir_all(&preview).unwrap();
            let png = preview.join(format!("{name}.png"));
            write_picture(&f, &png, &options).unwrap();
            eprintln!("{} and {}", svg.display(), png.display());
        }
    }
}
