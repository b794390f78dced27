//! Failure biasing against plain sampling on the holdup tank, where both are feasible: raised
//! and lowered failure rates, weighted by their likelihood ratios, must estimate the same
//! probabilities. The difference of two independent estimates must lie within the interval of
//! a difference, sqrt(h1² + h2²) for 95 % half-widths h1 and h2, widened to 99.9 % (× 3.29 /
//! 1.96) because 18 differences are looked at.

use ccmt_engine::model::Model;
use ccmt_engine::montecarlo::{Simulation, SimulationControl, SimulationRequest, Start, simulate};

fn run(model: &Model, start: &Start, seed: u64, bias: f64) -> Simulation {
    simulate(
        &SimulationRequest {
            model,
            start,
            runs: 30_000,
            seed,
            steps: 30,
            bias,
            checks_per_step: 1,
        },
        &SimulationControl::default(),
    )
    .unwrap()
}

#[test]
fn biased_and_plain_sampling_agree_on_the_tank() {
    let (model, start) = ccmt_testkit::tank_with_10_h_steps();
    let plain = run(&model, &start, 1, 1.0);
    for (bias, seed) in [(3.0, 2), (0.5, 3)] {
        let biased = run(&model, &start, seed, bias);
        assert!(biased.weighted() && !plain.weighted());
        for t in 0..3 {
            // At 100, 200 and 300 h.
            for k in [10, 20, 30] {
                let (a, b) = (
                    &plain.top_events[t].by_step[k],
                    &biased.top_events[t].by_step[k],
                );
                let half = |e: &ccmt_engine::montecarlo::Estimate| (e.high - e.low) / 2.0;
                let allowed = 3.29 / 1.96 * (half(a).powi(2) + half(b).powi(2)).sqrt();
                assert!(
                    (a.estimate - b.estimate).abs() <= allowed,
                    "bias {bias}, event {t}, {k}0 h: plain {a:?}, biased {b:?}"
                );
                assert!(b.hits >= 10, "{b:?}");
            }
        }
    }
}

#[test]
fn raising_the_rates_helps_where_failures_are_rare() {
    // Dry-out by 100 h needs three failures: plain sampling sees it in about 0.5 % of the runs;
    // with the rates tripled the weighted estimate is several times more precise.
    let (model, start) = ccmt_testkit::tank_with_10_h_steps();
    let plain = run(&model, &start, 4, 1.0);
    let biased = run(&model, &start, 5, 3.0);
    let (a, b) = (
        &plain.top_events[0].by_step[10],
        &biased.top_events[0].by_step[10],
    );
    assert!(b.hits > 5 * a.hits, "{a:?} {b:?}");
    assert!((b.high - b.low) * 1.8 < a.high - a.low, "{a:?} {b:?}");
    assert!(b.effective_runs > 3.0 * 30_000.0, "{b:?}");
}
