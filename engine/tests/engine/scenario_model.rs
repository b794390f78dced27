//! Scenario files into models: rate conversion, `"rest"`, time units, the Top Event's centre
//! rule on the paper's bounds, several Top Events, several initial cells, sinks as events, and
//! the exactness oracle on the analytic drift scenario (`scenarios/drift-analytic.toml`). A map's
//! identity says what an edit invalidates: a failure probability changes nothing, a transition
//! that was impossible only the support, and `dt`, the cells, the dynamics or the event the map.

#![allow(clippy::needless_range_loop)] // parallel arrays indexed by depth and state

use std::collections::HashMap;
use std::path::Path;

use ccmt_engine::bpa::{self, BpaParams};
use ccmt_engine::map::{BuildControl, build_map};
use ccmt_engine::markov::Chain;
use ccmt_engine::model::Model;
use ccmt_engine::scenario;
use ccmt_engine::truncation::Truncation;

fn model(text: &str) -> Model {
    let parsed =
        scenario::parse("test.toml", text, Path::new(".")).unwrap_or_else(|e| panic!("{e}"));
    Model::from_parsed(&parsed).unwrap_or_else(|e| panic!("{e}"))
}

fn problem(text: &str) -> String {
    let parsed = match scenario::parse("test.toml", text, Path::new(".")) {
        Ok(p) => p,
        Err(e) => return e.to_string(),
    };
    Model::from_parsed(&parsed)
        .expect_err("invalid")
        .to_string()
}

fn scenario_with(component: &str, time: &str) -> String {
    format!(
        r#"
[system]
kind = "drift"
velocity = {{ x = 0.5 }}
[time]
{time}
[[variables]]
name = "x"
lower = 0
upper = 10
cells = 10
[[components]]
name = "pump"
states = ["working", "stuck on", "stuck off"]
{component}
[quadrature]
points = [4]
[initial]
state = {{ x = 0.5 }}
[top_event]
bounds = {{ x = [8, 10] }}
[analysis]
depth = 2
truncation = 1e-9
"#
    )
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-14 * a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn rates_are_converted_exactly_over_dt() {
    // 0.36 per hour each way out of `working`, dt = 2 s.
    let m = model(&scenario_with(
        "rate_unit = \"1/h\"\nrates = [[0, 0.36, 0.36], [0, 0, 0], [0, 0, 0]]",
        "dt = 2\nunit = \"s\"",
    ));
    let h = &m.components[0].matrix;
    let x: f64 = 0.72 * 2.0 / 3600.0;
    assert!(close(h.get(0, 0), (-x).exp()));
    assert!(close(h.get(0, 1), 0.5 * -(-x).exp_m1()));
    assert!(close(h.get(0, 2), 0.5 * -(-x).exp_m1()));
    assert_eq!(h.row(1), &[0.0, 1.0, 0.0]);
    // The tank's unit: rates per hour with dt in hours.
    let m = model(&scenario_with(
        "rate_unit = \"1/h\"\nrates = [[0, 0.002283105, 0.002283105], [0, 0, 0], [0, 0, 0]]",
        "dt = 1\nunit = \"h\"",
    ));
    assert_eq!(m.dt, 3600.0);
    assert!(close(
        m.components[0].matrix.get(0, 0),
        (-0.00456621f64).exp()
    ));
    // Per minute, per day, per year.
    for (unit, seconds) in [
        ("1/min", 60.0f64),
        ("1/d", 86_400.0),
        ("1/yr", 365.25 * 86_400.0),
    ] {
        let m = model(&scenario_with(
            &format!("rate_unit = \"{unit}\"\nrates = [[0, 1, 0], [0, 0, 0], [0, 0, 0]]"),
            "dt = 30\nunit = \"s\"",
        ));
        assert!(
            close(m.components[0].matrix.get(0, 0), (-30.0 / seconds).exp()),
            "{unit}"
        );
    }
}

#[test]
fn rest_is_one_minus_the_row() {
    let m = model(&scenario_with(
        "per_step = [[\"rest\", 2e-7, 2e-7], [0, 1, 0], [0, 0, 1]]",
        "dt = \"2/3\"",
    ));
    assert_eq!(m.components[0].matrix.get(0, 0), 1.0 - 4e-7);
    assert_eq!(m.dt, 2.0 / 3.0);
}

#[test]
fn per_step_probabilities_are_used_as_given() {
    let m = model(&scenario_with(
        "per_step = [[0.9999996, 2e-7, 2e-7], [0, 1, 0], [0, 0, 1]]",
        "dt = 1",
    ));
    assert_eq!(m.components[0].matrix.get(0, 1), 2e-7);
    assert_eq!(
        m.transitions
            .successors(ccmt_engine::space::ConfigId(0))
            .len(),
        3
    );
}

/// The paper's Table III bounds on a drift system with the same six variables.
fn paper_like(extra_event: &str) -> String {
    format!(
        r#"
[system]
kind = "drift"
velocity = {{ x = 10 }}
[time]
dt = "2/3"
[[variables]]
name = "u"
lower = 0
upper = 20
cells = 5
[[variables]]
name = "v"
lower = -5
upper = 5
cells = 1
[[variables]]
name = "r"
lower = -0.5
upper = 0.5
cells = 1
[[variables]]
name = "x"
lower = 0
upper = 600
cells = 150
[[variables]]
name = "y"
lower = -6
upper = 6
cells = 1
[[variables]]
name = "psi"
lower = "-pi/3"
upper = "pi/3"
cells = 1
[[components]]
name = "brake"
states = ["Normal", "Minor Brake Fault", "Major Brake Fault"]
per_step = [["rest", 2e-7, 2e-7], [0, 1, 0], [0, 0, 1]]
[quadrature]
points = {{ x = 2 }}
[initial]
state = {{ u = 15, v = 0, r = 0, x = 0, y = 0, psi = 0 }}
[top_event]
name = "Collision"
bounds = {{ u = [0, 20], v = [-0.5, 0.5], r = [-0.5, 0.5], x = [500, 600], y = [-6, 6], psi = ["-pi/3", "pi/3"] }}
{extra_event}
[analysis]
depth = 2
truncation = 1e-8
"#
    )
}

#[test]
fn the_centre_rule_selects_the_cells_beyond_500_m() {
    let m = paper_like("");
    let m = model(&m);
    let e = &m.top_events[0];
    // Centres 502, 506, ..., 598: x cells 126..150, under every u cell and brake state. The
    // side-velocity bounds [-0.5, 0.5] hold the centre 0 of the single cell [-5, 5).
    assert_eq!(e.partitions.as_ref().unwrap()[3], (125, 149));
    assert_eq!(e.regular_cell_count(), 25 * 5 * 3);
    assert_eq!(
        m.space.vector(m.initial[0].0).to_string(),
        "[4 1 1 1 1 1 1]"
    );
}

#[test]
fn allowed_configurations_restrict_the_event() {
    let m = model(&paper_like("components = { brake = [\"Normal\"] }"));
    assert_eq!(m.top_events[0].regular_cell_count(), 25 * 5);
}

#[test]
fn several_top_events_are_all_absorbing_and_add_up() {
    let text = r#"
[system]
kind = "drift"
velocity = { x = 0.5 }
speed_factor = { dir = [1.0, -1.0] }
[time]
dt = 1
[[variables]]
name = "x"
lower = -5
upper = 5
cells = 10
[[components]]
name = "dir"
states = ["right", "left"]
per_step = [["rest", 0.2], [0.3, "rest"]]
[quadrature]
points = [4]
[[initial]]
state = { x = 0.1 }
[[initial]]
state = { x = -0.1 }
components = { dir = "left" }
[[top_event]]
name = "low"
sinks = ["x.below"]
[[top_event]]
name = "high"
sinks = ["x.above"]
[[top_event]]
name = "either"
sinks = ["x.below", "x.above"]
[analysis]
depth = 8
truncation = 1e-9
"#;
    let m = model(text);
    assert_eq!(m.initial.len(), 2);
    assert_eq!(m.initial[0].1, 0.5);
    let map = build_map(&m.map_request(), &BuildControl::default(), None).unwrap();
    let chain = Chain::new(&map, &m.transitions, &m.top_events).unwrap();
    let steps = chain.forward(&m.initial, 60);
    for s in &steps {
        assert!(
            close(s.top_events[2], s.top_events[0] + s.top_events[1]) || s.top_events[2] == 0.0
        );
        assert!((s.total - 1.0).abs() < 1e-12);
    }
    let last = steps.last().unwrap();
    assert!(last.top_events[0] > 0.1 && last.top_events[1] > 0.1);
    // First passage into "either" is the sum of the two.
    let f: Vec<Vec<Vec<f64>>> = (0..3).map(|t| chain.first_passage(t, 8)).collect();
    for d in 0..8 {
        for s in 0..chain.state_count() {
            let sum = f[0][d][s] + f[1][d][s];
            assert!(
                (f[2][d][s] - sum).abs() <= 1e-15 * sum.max(1e-300),
                "d {d} state {s}"
            );
        }
    }
}

#[test]
fn an_initial_cell_in_the_event_is_absorbed_at_step_zero() {
    let text = scenario_with("per_step = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "dt = 1")
        .replace("state = { x = 0.5 }", "state = { x = 8.5 }");
    let m = model(&text);
    let map = build_map(&m.map_request(), &BuildControl::default(), None).unwrap();
    assert_eq!(map.stats.cells_mapped, 0);
    let chain = Chain::new(&map, &m.transitions, &m.top_events).unwrap();
    let steps = chain.forward(&m.initial, 3);
    assert_eq!(steps[0].top_events[0], 1.0);
    assert_eq!(steps[3].top_events[0], 1.0);
}

#[test]
fn bpa_with_zero_truncation_matches_forward_on_the_drift_scenario() {
    let text = ccmt_testkit::repo_text("scenarios/drift-analytic.toml");
    let m = model(&text);
    let map = build_map(&m.map_request(), &BuildControl::default(), None).unwrap();
    let chain = Chain::new(&map, &m.transitions, &m.top_events).unwrap();
    let depth = 6;
    let tree = bpa::search(
        &chain,
        BpaParams {
            event: 0,
            depth,
            truncation: Truncation::NONE,
            node_cap: 10_000_000,
        },
        None,
    );
    assert!(tree.is_complete());
    let mut sums: HashMap<(usize, u64), f64> = HashMap::new();
    for (i, n) in tree.nodes.iter().enumerate() {
        let depth = tree.depth(i as u32);
        *sums.entry((depth, u64::from(n.state))).or_default() += n.path_probability;
    }
    let mut compared = 0;
    for s in (0..chain.state_count()).filter(|&s| chain.is_live(s)) {
        let steps = chain.forward(&[(chain.cell(s), 1.0)], depth);
        for d in 1..=depth {
            let first = steps[d].top_events[0] - steps[d - 1].top_events[0];
            let kept = sums.get(&(d, s as u64)).copied().unwrap_or(0.0);
            assert!(
                (kept - first).abs() <= 1e-12 * steps[d].top_events[0].max(1e-300),
                "state {s} depth {d}: BPA {kept} vs forward {first}"
            );
            compared += usize::from(first > 0.0);
        }
    }
    assert!(
        compared > 20,
        "the oracle compared {compared} non-zero values"
    );
    // The truncated run keeps less, and says how much.
    let cut = bpa::search(
        &chain,
        BpaParams {
            event: 0,
            depth,
            truncation: Truncation::by_path(1e-5).unwrap(),
            node_cap: 10_000_000,
        },
        None,
    );
    assert!((cut.coverage.exact - tree.coverage.exact).abs() <= 1e-12 * tree.coverage.exact);
    assert!(cut.coverage.kept < cut.coverage.exact);
    assert!(cut.nodes.iter().all(|n| n.path_probability >= 1e-5));
    assert!(cut.pruned > 0);
}

#[test]
fn problems_are_placed_at_their_keys() {
    let base = scenario_with("per_step = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "dt = 1");
    let cases = [
        (
            "points = [4]",
            "points = [4, 2]",
            "`quadrature.points`: gives 2 counts; there are 1 variables (`x`)",
        ),
        (
            "state = { x = 0.5 }",
            "state = { x = 0.5, z = 1 }",
            "`initial.state.z`: no variable is named `z`",
        ),
        (
            "state = { x = 0.5 }",
            "cell = [11]",
            "`initial.cell[1]`: variable `x` has cells 1 to 10; the vector gives 11",
        ),
        (
            "state = { x = 0.5 }",
            "state = { x = 0.5 }\ncell = [1]",
            "`initial.cell`: give `state` (a point) or `cell`",
        ),
        ("[analysis]", "[map]\nextent = \"full\"\n[analysis]", ""),
        (
            "depth = 2",
            "depth = 2\nnode_cap = 0",
            "`analysis.node_cap`: node_cap 0 must be a whole number >= 1",
        ),
        (
            "dt = 1",
            "dt = 1\nunit = \"fortnight\"",
            "`time.unit`: unknown time unit \"fortnight\"",
        ),
        (
            "lower = 0",
            "lower = \"pi/0\"",
            "`variables[1].lower`: `pi/0` is not a finite number",
        ),
    ];
    for (from, to, expected) in cases {
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        if expected.is_empty() {
            model(&text);
            continue;
        }
        let message = problem(&text);
        assert!(message.contains(expected), "{to}: {message}");
        assert!(message.starts_with("test.toml:"), "{message}");
    }
}

/// A map's identity changes with what determines `g`, and only with that: a failure
/// probability changes nothing, a transition that was impossible changes only the support, a
/// time step or a partition changes the map.
#[test]
fn the_map_identity_says_what_an_edit_invalidates() {
    use ccmt_engine::map::IdentityChange;
    let text = ccmt_testkit::repo_text("scenarios/drift-analytic.toml");
    let edit = |from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        model(&text.replace(from, to)).map_identity()
    };
    let base = model(&text).map_identity();
    assert_eq!(base, model(&text).map_identity());
    let rate = edit(r#"["rest", 1e-3, 1e-4]"#, r#"["rest", 2e-3, 1e-4]"#);
    assert_eq!(base.change_to(&rate), IdentityChange::None);
    let repair = edit(r#"[0, "rest", 1e-3]"#, r#"[1e-3, "rest", 1e-3]"#);
    assert_eq!(base.change_to(&repair), IdentityChange::Support);
    assert_eq!(repair.change_to(&base), IdentityChange::Support);
    let dt = edit("dt = 1.0", "dt = 0.5");
    assert_eq!(base.change_to(&dt), IdentityChange::Map);
    let cells = edit("cells = 10", "cells = 20");
    assert_eq!(base.change_to(&cells), IdentityChange::Map);
    let speed = edit("velocity = { x = 0.5 }", "velocity = { x = 0.6 }");
    assert_eq!(base.change_to(&speed), IdentityChange::Map);
    let event = edit("bounds = { x = [8, 10] }", "bounds = { x = [7, 10] }");
    assert_eq!(base.change_to(&event), IdentityChange::Map);
}
