//! Monte Carlo against answers known in closed form: a cart at x = 2.5 m stands until its
//! clutch slips (at an exponential time T, or at a step boundary with a fixed probability per
//! step), then drives at 1 m/s to the end of the track at 8 m, 5.5 m away. Checked at the step
//! boundaries, P(end by k) = P(T <= k - 5.5) = 1 - exp(-λ (k - 5.5)), or 1 - (1 - p)^(k - 6).
//! Plain and biased sampling (F = 3 and F = 0.4, with likelihood-ratio weights) must both cover
//! the truth; a biased bystander component leaves the answer alone; biasing narrows the interval
//! of a rare slip. The chain is exact for the per-step clutch; for the exponential one it holds
//! the discretization error the check is for (it is half a step late).

use ccmt_engine::map::{BuildControl, build_map};
use ccmt_engine::markov::Chain;
use ccmt_engine::model::Model;
use ccmt_engine::montecarlo::interval::wilson;
use ccmt_engine::montecarlo::{Simulation, SimulationControl, SimulationRequest, Start, simulate};
use ccmt_engine::scenario;

/// The cart: still while the clutch holds, 1 m/s once it slips; the end is x >= 8 m.
fn scenario_text(law: &str) -> String {
    format!(
        r#"
[system]
kind = "drift"
velocity = {{ x = 1.0 }}
speed_factor = {{ clutch = [0.0, 1.0] }}
[time]
dt = 1.0
[[variables]]
name = "x"
lower = 0
upper = 20
cells = 20
[[components]]
name = "clutch"
states = ["holds", "slips"]
{law}
[quadrature]
points = {{ x = 4 }}
[initial]
state = {{ x = 2.5 }}
[top_event]
name = "end"
bounds = {{ x = [8, 20] }}
[analysis]
depth = 20
truncation = 1e-9
"#
    )
}

const RATE: f64 = 0.1;
const PER_STEP: f64 = 0.08;

fn model(law: &str) -> (Model, Start) {
    let text = scenario_text(law);
    let parsed = scenario::parse("cart.toml", &text, std::path::Path::new(".")).unwrap();
    let model = Model::from_parsed(&parsed).unwrap();
    let start = Start::from_scenario(&parsed, &model);
    (model, start)
}

fn rates() -> (Model, Start) {
    model(&format!(
        "rate_unit = \"1/s\"\nrates = [[0, {RATE}], [0, 0]]"
    ))
}

fn per_step() -> (Model, Start) {
    model(&format!("per_step = [[\"rest\", {PER_STEP}], [0, 1]]"))
}

fn run(model: &Model, start: &Start, runs: u64, seed: u64, bias: f64) -> Simulation {
    simulate(
        &SimulationRequest {
            model,
            start,
            runs,
            seed,
            steps: 20,
            bias,
            checks_per_step: 1,
        },
        &SimulationControl::default(),
    )
    .unwrap()
}

fn exponential_truth(k: usize) -> f64 {
    let t = k as f64 - 5.5;
    if t <= 0.0 {
        0.0
    } else {
        1.0 - (-RATE * t).exp()
    }
}

fn geometric_truth(k: usize) -> f64 {
    if k <= 6 {
        0.0
    } else {
        1.0 - (1.0 - PER_STEP).powi(k as i32 - 6)
    }
}

/// The 95 % interval covers the truth at t = 10 and t = 20 s, and a 99.9 % Wilson interval
/// on the effective runs covers it at every step (21 correlated looks at one seed).
fn assert_covers(sim: &Simulation, truth: impl Fn(usize) -> f64, what: &str) {
    let curve = &sim.top_events[0].by_step;
    for k in [10, 20] {
        let e = &curve[k];
        assert!(
            e.low <= truth(k) && truth(k) <= e.high,
            "{what}: at {k} s the 95 % interval [{}, {}] misses {}",
            e.low,
            e.high,
            truth(k)
        );
    }
    for (k, e) in curve.iter().enumerate() {
        let (lo, hi) = wilson(e.estimate, e.effective_runs, 3.29);
        assert!(
            lo <= truth(k) && truth(k) <= hi,
            "{what}: at {k} s [{lo}, {hi}] misses {}",
            truth(k)
        );
        if truth(k) == 0.0 {
            assert_eq!(
                e.hits, 0,
                "{what}: a hit before the cart can arrive at {k} s"
            );
        }
    }
}

#[test]
fn an_exponential_failure_before_a_deadline() {
    let (model, start) = rates();
    let sim = run(&model, &start, 20_000, 11, 1.0);
    assert_covers(&sim, exponential_truth, "plain, rates");
    // The half-width at 20 s is about 1.96 sqrt(p (1 - p) / N) = 0.006.
    let e = &sim.top_events[0].by_step[20];
    assert!(e.high - e.low < 0.013, "{e:?}");
}

#[test]
fn a_geometric_failure_before_a_deadline() {
    let (model, start) = per_step();
    let sim = run(&model, &start, 20_000, 12, 1.0);
    assert_covers(&sim, geometric_truth, "plain, per step");
}

#[test]
fn biased_sampling_covers_the_truth_with_weights() {
    // Raised (F = 3) and lowered (F = 0.4) failure laws, both with likelihood-ratio weights.
    for (bias, seed) in [(3.0, 13), (0.4, 14)] {
        let (model, start) = rates();
        let sim = run(&model, &start, 20_000, seed, bias);
        assert!(sim.weighted());
        assert_covers(&sim, exponential_truth, &format!("rates, bias {bias}"));
        let (model, start) = per_step();
        let sim = run(&model, &start, 20_000, seed, bias);
        assert_covers(&sim, geometric_truth, &format!("per step, bias {bias}"));
    }
}

#[test]
fn a_biased_bystander_leaves_the_answer_alone() {
    // A horn that fails at 0.3 /s and does nothing: biased too, its changes end segments and
    // may stop a run that has just arrived (checked just before the change). Each such stop
    // must carry the change's likelihood ratio, or the weighted mean is off by a few per cent.
    // (Mild factors: raising an irrelevant rate threefold would give weights of unbounded
    // variance, e^(0.6 t) for a horn that keeps sounding, and no interval to trust.)
    let (model, start) = model(&format!(
        "rate_unit = \"1/s\"\nrates = [[0, {RATE}], [0, 0]]\n\n[[components]]\nname = \"horn\"\nstates = [\"sounds\", \"silent\"]\nrate_unit = \"1/s\"\nrates = [[0, 0.3], [0, 0]]"
    ));
    for (bias, seed) in [(1.5, 17), (0.7, 18)] {
        let sim = run(&model, &start, 40_000, seed, bias);
        assert_covers(
            &sim,
            exponential_truth,
            &format!("with a bystander, bias {bias}"),
        );
    }
}

#[test]
fn biasing_narrows_the_interval_of_a_rare_event() {
    // A slip probability of 1e-4 per step: plain sampling of 4000 runs sees about 5 slips;
    // biased by 100 it sees hundreds, and its interval is several times narrower.
    let (model, start) = model("per_step = [[\"rest\", 1e-4], [0, 1]]");
    let truth = 1.0 - (1.0f64 - 1e-4).powi(14);
    let plain = run(&model, &start, 4000, 15, 1.0);
    let biased = run(&model, &start, 4000, 15, 100.0);
    let p = &plain.top_events[0].by_step[20];
    let b = &biased.top_events[0].by_step[20];
    assert!(b.low <= truth && truth <= b.high, "{b:?} misses {truth}");
    assert!(b.hits > 200, "{b:?}");
    assert!(
        (b.high - b.low) * 3.0 < p.high - p.low,
        "biased {b:?} against plain {p:?}"
    );
    // Every weight of the biased runs is a likelihood ratio near 1/100 (failures were made 100
    // times likelier; staying was made likelier by (1 - 1e-4) / (1 - 1e-2) per step).
    assert!(
        biased.max_weight < 0.01 * 1.0102f64.powi(20),
        "{}",
        biased.max_weight
    );
}

#[test]
fn with_per_step_failures_the_chain_is_exact_here() {
    // Grid points at 2.625 … 2.875 + whole steps: the drift moves each exactly one cell per
    // step, so the chain holds no discretization error and equals the closed form.
    let (model, _) = per_step();
    let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
    let forward = chain.forward(&model.initial, 20);
    for (k, step) in forward.iter().enumerate() {
        let truth = geometric_truth(k);
        assert!(
            (step.top_events[0] - truth).abs() < 1e-12,
            "k = {k}: {} against {truth}",
            step.top_events[0]
        );
    }
}

#[test]
fn with_rates_the_chain_lags_by_its_discretization() {
    // The chain starts anywhere in [2, 3) and lets a failure act at the next boundary: for it
    // the cart always arrives 6 whole steps after the boundary that follows the slip, so its
    // curve is exactly 1 - exp(-λ (k - 6)), half a step behind the true 1 - exp(-λ (k - 5.5)).
    let (model, start) = rates();
    let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
    let forward = chain.forward(&model.initial, 20);
    for (k, step) in forward.iter().enumerate() {
        let boundary = if k <= 6 {
            0.0
        } else {
            1.0 - (-RATE * (k as f64 - 6.0)).exp()
        };
        assert!(
            (step.top_events[0] - boundary).abs() < 1e-12,
            "k = {k}: {} against {boundary}",
            step.top_events[0]
        );
    }
    // The simulation sees the difference: at 10 s, 0.3624 against the chain's 0.3297, with
    // an interval of about ±0.0067 at 20 000 runs.
    let sim = run(&model, &start, 20_000, 16, 1.0);
    let e = &sim.top_events[0].by_step[10];
    assert!(e.low > forward[10].top_events[0], "{e:?}");
}
