//! Seeded Monte Carlo is reproducible: the same seed gives the same figures, bit for bit, on
//! one thread and on two (with a number of runs that is not a multiple of the runs per
//! parallel task too); another seed gives other figures. Checked on the tank, plain and
//! biased, and on the biased car.

use ccmt_engine::montecarlo::{Simulation, SimulationControl, SimulationRequest, Start, simulate};

fn on_threads(threads: usize, request: &SimulationRequest<'_>) -> Simulation {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| simulate(request, &SimulationControl::default()).unwrap())
}

#[test]
fn the_tank_gives_the_same_figures_on_one_and_two_threads() {
    let (model, start) = ccmt_testkit::tank_with_10_h_steps();
    for (bias, runs) in [(1.0, 1500), (2.5, 1001)] {
        let request = SimulationRequest {
            model: &model,
            start: &start,
            runs,
            seed: 42,
            steps: 100,
            bias,
            checks_per_step: 1,
        };
        let one = on_threads(1, &request);
        let two = on_threads(2, &request);
        assert_eq!(one, two, "bias {bias}");
        // Something happened: both events were hit, and the figures are not trivial.
        let last = |s: &Simulation, t: usize| s.top_events[t].by_step[100];
        assert!(
            last(&one, 0).hits > 20 && last(&one, 1).hits > 200,
            "{:?}",
            last(&one, 1)
        );
        let other = on_threads(
            2,
            &SimulationRequest {
                seed: 43,
                ..request
            },
        );
        assert_ne!(last(&one, 1).estimate, last(&other, 1).estimate);
    }
}

#[test]
fn the_car_gives_the_same_figures_on_one_and_two_threads() {
    // Biased runs of the paper's car from a cell 40 m before the target, 12 steps.
    let model =
        ccmt_engine::model::load(&ccmt_testkit::repo("scenarios/paper-baseline.toml")).unwrap();
    let cell = model.space.parse_vector("[4 1 1 115 1 1 1]").unwrap();
    let start = Start::cell(&model, cell).unwrap();
    let request = SimulationRequest {
        model: &model,
        start: &start,
        runs: 96,
        seed: 5,
        steps: 12,
        bias: 1e5,
        checks_per_step: 1,
    };
    let one = on_threads(1, &request);
    let two = on_threads(2, &request);
    assert_eq!(one, two);
    assert!(one.top_events[0].by_step[12].hits > 0);
}
