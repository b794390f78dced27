//! The holdup tank's chain against independent answers.
//!
//! 1. A closed-form bracket for P(dry-out) and P(overflow) at 100, 200, …, 1000 h (`either` is
//!    their sum). Dry-out needs both pumps stuck off and the valve stuck on; overflow needs a
//!    pump stuck on with the valve stuck off, or both pumps stuck on (the flows of
//!    `tank_dynamics`). Both sets of states only grow with further failures, and until a run
//!    enters one the level stays within [-1, 1] m (at +1 m the high command cannot fill, at -1 m
//!    the low one cannot drain). Once in, the level leaves the tank: dry-out falls 2 to 4 m at
//!    0.6 m/h (10/3 to 20/3 h), overflow rises 2 to 4 m at 0.6 or 1.2 m/h (5/3 to 20/3 h). So
//!    P(set by t - 20/3 h) <= P(event by t) <= P(set by t - 10/3 h or 5/3 h), where P(set by s)
//!    comes from the independent exponential components alone.
//! 2. Monte Carlo of the continuous system (`ccmt_engine::montecarlo`), 400 000 runs at 1000 h:
//!    the chain must lie in its interval widened by the discretization error that the
//!    convergence study of docs/validation.md measured at the scenario's partition: at most
//!    3.8e-5 from the extrapolated limit over every Top Event and every 100 h; the bound used is
//!    DISCRETIZATION = 5e-5. The interval is Wilson's at 99.9 % rather than the report's 95 %:
//!    the test looks at three events (and at ten times against the bracket), and one seed,
//!    fixed, must not fail one in ten correct runs.
//! 3. The Monte Carlo unchanged by a coarser check grid, and `ccmt run` listing failure
//!    sequences into each Top Event (dry-out among them).

use ccmt_engine::map::{BuildControl, build_map};
use ccmt_engine::markov::{Chain, ForwardStep};
use ccmt_engine::model::Model;
use ccmt_engine::montecarlo::interval::wilson;
use ccmt_engine::montecarlo::{Simulation, SimulationControl, SimulationRequest, Start, simulate};
use ccmt_engine::scenario;

const TANK: &str = "scenarios/holdup-tank.toml";
const DISCRETIZATION: f64 = 5e-5;
/// Total failure rates per hour of P1, P2, V.
const RATES: [f64; 3] = [1.0 / 219.0, 1.0 / 175.0, 1.0 / 320.0];

/// P(dry-out set by s), P(overflow set by s), from the components alone.
fn sets(s: f64) -> (f64, f64) {
    if s <= 0.0 {
        return (0.0, 0.0);
    }
    let failed = RATES.map(|r| 1.0 - (-r * s).exp());
    let (on, off) = (failed.map(|f| f / 2.0), failed.map(|f| f / 2.0));
    let dry = off[0] * off[1] * on[2];
    let any_pump_on = 1.0 - (1.0 - on[0]) * (1.0 - on[1]);
    let over = any_pump_on * off[2] + on[0] * on[1] * (1.0 - off[2]);
    (dry, over)
}

fn bracket(hours: f64) -> [(f64, f64); 2] {
    let lo = sets(hours - 20.0 / 3.0);
    [
        (lo.0, sets(hours - 10.0 / 3.0).0),
        (lo.1, sets(hours - 5.0 / 3.0).1),
    ]
}

fn forward(model: &Model, steps: usize) -> Vec<ForwardStep> {
    let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
    chain.forward(&model.initial, steps)
}

fn load(dt: Option<&str>) -> (Model, Start) {
    let mut text = std::fs::read_to_string(TANK).unwrap();
    if let Some(dt) = dt {
        text = text.replacen("dt = \"1/6\"", &format!("dt = {dt}"), 1);
    }
    let parsed = scenario::parse(TANK, &text, std::path::Path::new(".")).unwrap();
    let model = Model::from_parsed(&parsed).unwrap();
    let start = Start::from_scenario(&parsed, &model);
    (model, start)
}

fn monte_carlo(model: &Model, start: &Start, runs: u64, steps: usize) -> Simulation {
    simulate(
        &SimulationRequest {
            model,
            start,
            runs,
            seed: 2024,
            steps,
            bias: 1.0,
            checks_per_step: 1,
        },
        &SimulationControl::default(),
    )
    .unwrap()
}

#[test]
fn the_chain_lies_in_the_closed_form_bracket() {
    let (model, _) = load(None);
    assert_eq!(model.dt, 600.0, "the scenario's step is 1/6 h");
    let evolution = forward(&model, 6000);
    for hours in (100..=1000).step_by(100) {
        let step = &evolution[hours * 6];
        let [dry, over] = bracket(hours as f64);
        let (d, o, e) = (step.top_events[0], step.top_events[1], step.top_events[2]);
        assert!(
            dry.0 <= d && d <= dry.1,
            "{hours} h: dry-out {d} outside {dry:?}"
        );
        assert!(
            over.0 <= o && o <= over.1,
            "{hours} h: overflow {o} outside {over:?}"
        );
        // The two events never share a run: `either` is their sum.
        assert!((e - d - o).abs() < 1e-12, "{hours} h: {e} != {d} + {o}");
        assert!((step.total - 1.0).abs() < 1e-12);
    }
}

#[test]
fn the_chain_lies_in_the_monte_carlo_interval_at_1000_hours() {
    // The Monte Carlo checks on a 10 h grid: the same trajectories (failure times are drawn
    // exactly, the flow is exact) with fewer checks; neither event can be left, so P(by 1000 h)
    // is the same (`the_check_grid_does_not_change_the_answer`).
    let (chain_model, _) = load(None);
    let at_1000 = forward(&chain_model, 6000).pop().unwrap();
    let (model, start) = load(Some("10"));
    let sim = monte_carlo(&model, &start, 400_000, 100);
    for (t, name) in ["dry-out", "overflow", "either"].iter().enumerate() {
        let e = &sim.top_events[t].by_step[100];
        let (low, high) = wilson(e.estimate, e.effective_runs, 3.29);
        let p = at_1000.top_events[t];
        assert!(
            low - DISCRETIZATION <= p && p <= high + DISCRETIZATION,
            "{name}: the chain's {p} lies outside the Monte Carlo's [{low}, {high}] ± {DISCRETIZATION}"
        );
        // The interval is narrow enough for the check to mean something.
        assert!(high - low < 0.0055, "{name}: [{low}, {high}]");
    }
    // The Monte Carlo agrees with the bracket too (99.9 % at every 100 h).
    for hours in (100..=1000).step_by(100) {
        let [dry, over] = bracket(hours as f64);
        for (t, (lo, hi)) in [dry, over].into_iter().enumerate() {
            let e = &sim.top_events[t].by_step[hours / 10];
            let (low, high) = wilson(e.estimate, e.effective_runs, 3.29);
            assert!(
                low <= hi && lo <= high,
                "{hours} h, event {t}: [{low}, {high}] vs [{lo}, {hi}]"
            );
        }
    }
}

#[test]
fn the_check_grid_does_not_change_the_answer() {
    let (fine, fine_start) = load(None);
    let (coarse, coarse_start) = load(Some("10"));
    let a = monte_carlo(&fine, &fine_start, 400, 6000);
    let b = monte_carlo(&coarse, &coarse_start, 400, 100);
    for t in 0..3 {
        for hours in (100..=1000).step_by(100) {
            let (x, y) = (
                &a.top_events[t].by_step[hours * 6],
                &b.top_events[t].by_step[hours / 10],
            );
            assert_eq!(x.hits, y.hits, "event {t} at {hours} h");
        }
    }
    assert!(a.top_events[2].by_step[6000].hits > 150);
}

#[test]
fn run_lists_failure_sequences_to_each_top_event() {
    let out = assert_cmd::Command::cargo_bin("ccmt")
        .unwrap()
        .args(["run", TANK, "--format", "json", "--top-event"])
        .arg("dry-out")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["top_event"], "dry-out");
    let sequences = v["sequences"].as_array().unwrap();
    // Into dry-out, the last failure is a pump sticking off or the valve sticking on.
    let with_events: Vec<&serde_json::Value> = sequences
        .iter()
        .filter(|s| !s["events"].as_array().unwrap().is_empty())
        .collect();
    assert!(!with_events.is_empty());
    let first = with_events[0]["events"][0].as_str().unwrap();
    assert!(
        first.contains("stuck off") || first.contains("stuck on"),
        "{first}"
    );
    for s in sequences {
        let last = s["steps"].as_array().unwrap().last().unwrap();
        assert_eq!(last["components"]["P1"], "stuck off", "{s}");
    }
}
