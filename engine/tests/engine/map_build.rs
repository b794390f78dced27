//! Map building against exact answers: the quadrature on the drift system, whose `g` is known in
//! closed form (a shift by half a cell splits 1/2 and 1/2; a quarter with four points, 3/4 and
//! 1/4; in 2-D the product), rows of `g` summing to 1, sinks absorbing, NaN and infinite samples
//! counted into the numerical-failure sink, a simulator that panics on one sample failing the
//! build with the cell, the sample and the panic's words, the same map on 1 and 2 threads, cancel,
//! progress, and resuming a build after the component transitions grow.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ccmt_engine::components::{ConfigTransitions, StepMatrix};
use ccmt_engine::map::{BuildControl, Extent, Map, MapError, MapProgress, Quadrature, build_map};
use ccmt_engine::markov::Chain;
use ccmt_engine::model::Model;
use ccmt_engine::scenario;
use ccmt_engine::space::{Cell, CellSpace, ConfigId, RegionKind};
use ccmt_engine::system::System;
use ccmt_testkit::*;

/// A drift scenario in one or two variables, as a user would write it.
fn drift_model(velocity: &str, points: &str, extra_variable: bool, extent: &str) -> Model {
    let second = if extra_variable {
        "[[variables]]\nname = \"y\"\nlower = 0\nupper = 4\ncells = 4\n"
    } else {
        ""
    };
    let text = format!(
        r#"
[system]
kind = "drift"
velocity = {velocity}
speed_factor = {{ governor = [1.0, 2.0] }}
[time]
dt = 1
[[variables]]
name = "x"
lower = 0
upper = 10
cells = 10
{second}
[[components]]
name = "governor"
states = ["ok", "fast"]
per_step = [["rest", 0.01], [0, 1]]
[quadrature]
points = {points}
[map]
extent = "{extent}"
[initial]
cell = [{init}]
[top_event]
bounds = {{ x = [9, 10] }}
[analysis]
depth = 3
truncation = 1e-9
"#,
        init = if extra_variable { "1, 1" } else { "1" },
    );
    let parsed = scenario::parse("drift.toml", &text, Path::new(".")).expect("parses");
    Model::from_parsed(&parsed).expect("valid")
}

fn build(model: &Model) -> Map {
    build_map(&model.map_request(), &BuildControl::default(), None).expect("builds")
}

fn g(model: &Model, map: &Map, from: &[u32], config: u32, to: &[u32]) -> f64 {
    let space = &model.space;
    map.g(
        Cell {
            region: space.region_of(from, &[]),
            config: ConfigId(config),
        },
        space.region_of(to, &[]),
    )
}

#[test]
fn half_cell_shift_splits_one_half_one_half() {
    for points in ["{ x = 2 }", "{ x = 4 }", "{ x = 8 }"] {
        let model = drift_model("{ x = 0.5 }", points, false, "full");
        let map = build(&model);
        for j in 0..8 {
            assert_eq!(g(&model, &map, &[j], 0, &[j]), 0.5, "{points} cell {j}");
            assert_eq!(g(&model, &map, &[j], 0, &[j + 1]), 0.5, "{points} cell {j}");
            // Under the fast governor the shift is a whole cell.
            assert_eq!(g(&model, &map, &[j], 1, &[j + 1]), 1.0, "{points} cell {j}");
        }
    }
}

#[test]
fn quarter_shift_with_four_points_gives_three_quarters() {
    let model = drift_model("{ x = 0.25 }", "{ x = 4 }", false, "full");
    let map = build(&model);
    assert_eq!(g(&model, &map, &[3], 0, &[3]), 0.75);
    assert_eq!(g(&model, &map, &[3], 0, &[4]), 0.25);
}

#[test]
fn two_dimensional_shift_is_the_product() {
    let model = drift_model("{ x = 0.5, y = 0.25 }", "{ x = 4, y = 4 }", true, "full");
    let map = build(&model);
    assert_eq!(map.samples_per_cell(), 16);
    let cases = [
        ([2, 1], 0.5 * 0.75),
        ([3, 1], 0.5 * 0.75),
        ([2, 2], 0.5 * 0.25),
        ([3, 2], 0.5 * 0.25),
    ];
    for (to, expected) in cases {
        assert_eq!(g(&model, &map, &[2, 1], 0, &to), expected, "to {to:?}");
    }
}

#[test]
fn leaving_the_bounds_lands_in_the_sink_and_stays() {
    // A drift backwards leaves through the lower bound.
    let back = drift_model("{ x = -0.5 }", "{ x = 4 }", false, "full");
    let map = build(&back);
    let below = back.space.sink_region(RegionKind::Sink {
        variable: 0,
        above: false,
    });
    let first = Cell {
        region: back.space.region_of(&[0], &[]),
        config: ConfigId(0),
    };
    assert_eq!(map.g(first, below), 0.5);
    let chain = Chain::new(&map, &back.transitions, &back.top_events).unwrap();
    let steps = chain.forward(&back.initial, 40);
    let names = chain.sink_names();
    let at = names.iter().position(|n| n == "x.below").unwrap();
    for w in steps.windows(2) {
        assert!(
            w[1].sinks[at] >= w[0].sinks[at],
            "a sink never loses probability"
        );
    }
    let last = steps.last().unwrap();
    assert!(
        (last.sinks[at] - 1.0).abs() < 1e-12,
        "all mass ends in the sink: {}",
        last.sinks[at]
    );
    assert!((last.total - 1.0).abs() < 1e-12);
}

#[test]
fn rows_of_g_sum_to_one() {
    let model = drift_model("{ x = 0.37, y = -0.61 }", "{ x = 3, y = 5 }", true, "full");
    let map = build(&model);
    assert!(map.stats.cells_mapped > 0);
    for (region, config) in map.simulated_cells() {
        let row = map.row(region, config);
        let sum: f64 = row
            .counts()
            .map(|c| f64::from(c) / f64::from(map.samples_per_cell()))
            .sum();
        assert!((sum - 1.0).abs() < 1e-12, "row sums to {sum}");
    }
}

/// Same region table, same rows, entry by entry.
fn assert_same_map(a: &Map, b: &Map) {
    assert_eq!(a.region_count(), b.region_count());
    for i in 0..a.region_count() as u32 {
        assert_eq!(a.region(i), b.region(i));
    }
    let sa: Vec<_> = a.simulated_cells().collect();
    let sb: Vec<_> = b.simulated_cells().collect();
    assert_eq!(sa, sb);
    for (region, config) in sa {
        let (ra, rb) = (a.row(region, config), b.row(region, config));
        assert_eq!(ra.targets, rb.targets);
        assert!(ra.counts().eq(rb.counts()));
    }
}

fn random_drift_with_decay() -> Model {
    let text = r#"
[system]
kind = "drift"
velocity = { x = 2.3, y = -0.7 }
decay = { x = 0.05, y = 0.02 }
speed_factor = { governor = [1.0, 0.4, 1.7] }
[time]
dt = 0.5
[[variables]]
name = "x"
lower = -20
upper = 60
cells = 97
[[variables]]
name = "y"
lower = -30
upper = 30
cells = 41
[[components]]
name = "governor"
states = ["a", "b", "c"]
per_step = [["rest", 0.01, 0.02], [0, "rest", 0.05], [0.1, 0, "rest"]]
[quadrature]
random = 37
seed = 11
[initial]
state = { x = 0.3, y = 0.1 }
[top_event]
bounds = { x = [50, 60] }
[analysis]
depth = 3
truncation = 1e-9
"#;
    let parsed = scenario::parse("det.toml", text, Path::new(".")).unwrap();
    Model::from_parsed(&parsed).unwrap()
}

#[test]
fn map_is_the_same_on_one_and_two_threads() {
    let model = random_drift_with_decay();
    let maps: Vec<Map> = [1, 2]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| build(&model))
        })
        .collect();
    assert!(maps[0].stats.cells_mapped > 100, "a map worth comparing");
    assert_eq!(maps[0].stats.threads, 1);
    assert_eq!(maps[1].stats.threads, 2);
    assert_same_map(&maps[0], &maps[1]);
}

/// Sleeps on every sample: a build of it takes minutes unless cancelled.
struct Slow;

impl System for Slow {
    fn kind(&self) -> &'static str {
        "slow"
    }
    fn fingerprint(&self) -> String {
        // No parameters: the kind says everything.
        String::new()
    }
    fn step(&self, _dt: f64, state: &mut [f64], _modes: &mut [u32], _components: &[u32]) {
        std::thread::sleep(Duration::from_millis(1));
        state[0] += 0.5;
    }
}

fn one_variable_setup(system: Box<dyn System>, cells: u32, samples: u32, extent: Extent) -> Setup {
    let space = CellSpace::new(
        vec![unit_variable("x", cells)],
        vec![],
        vec![component("c", 2)],
    )
    .unwrap();
    let matrices = vec![StepMatrix::from_rows(&[vec![0.9, 0.1], vec![0.0, 1.0]], 2).unwrap()];
    let transitions = ConfigTransitions::new(&space, &matrices);
    let top_events = vec![box_event(&space, cells - 1, cells - 1)];
    let initial = vec![cell(&space, &[0], &[], &[0])];
    Setup {
        space,
        system,
        quadrature: Quadrature::Grid {
            points: vec![samples],
        },
        matrices,
        transitions,
        top_events,
        initial,
        extent,
        dt: 1.0,
    }
}

#[test]
fn cancel_stops_a_build() {
    let setup = one_variable_setup(Box::new(Slow), 400, 256, Extent::Full);
    let cancel = AtomicBool::new(false);
    let cancelled_at = Mutex::new(None);
    let result = std::thread::scope(|s| {
        s.spawn(|| {
            std::thread::sleep(Duration::from_millis(200));
            *cancelled_at.lock().unwrap() = Some(Instant::now());
            cancel.store(true, Ordering::Relaxed);
        });
        build_map(
            &setup.request(),
            &BuildControl {
                cancel: Some(&cancel),
                ..Default::default()
            },
            None,
        )
    });
    let stopped = Instant::now();
    assert_eq!(result.unwrap_err(), MapError::Cancelled);
    // The full build is 400 × 2 × 256 samples of 1 ms: minutes. A cancel is seen at the next
    // batch of 64 samples (64 ms here) on every worker.
    let waited = stopped - cancelled_at.lock().unwrap().expect("cancel was set");
    assert!(
        waited < Duration::from_secs(5),
        "the build went on for {waited:?} after the cancel"
    );
}

/// NaN beyond x = 3: those samples go to the numerical-failure sink and are counted.
struct BlowsUp;

impl System for BlowsUp {
    fn kind(&self) -> &'static str {
        "blows-up"
    }
    fn fingerprint(&self) -> String {
        // No parameters: the kind says everything.
        String::new()
    }
    fn step(&self, _dt: f64, state: &mut [f64], _modes: &mut [u32], _components: &[u32]) {
        state[0] = if state[0] > 3.0 {
            f64::NAN
        } else {
            state[0] + 0.5
        };
    }
}

#[test]
fn nan_samples_go_to_the_numerical_failure_sink_and_are_counted() {
    let setup = one_variable_setup(Box::new(BlowsUp), 8, 4, Extent::Full);
    let map = setup.build();
    let space = &setup.space;
    let failure = space.sink_region(RegionKind::NumericalFailure);
    // Cells 4..7 (1-based) lie above 3; cell 8 is the Top Event and is never simulated:
    // 4 cells, 2 configurations, 4 samples each.
    assert_eq!(map.stats.numerical_failures, 4 * 2 * 4);
    let c = Cell {
        region: space.region_of(&[5], &[]),
        config: ConfigId(0),
    };
    assert_eq!(map.g(c, failure), 1.0);
    let chain = Chain::new(&map, &setup.transitions, &setup.top_events).unwrap();
    let steps = chain.forward(&[(c, 1.0)], 3);
    let names = chain.sink_names();
    let at = names.iter().position(|n| n == "numerical_failure").unwrap();
    assert_eq!(steps[1].sinks[at], 1.0);
    assert_eq!(steps[3].sinks[at], 1.0);
}

/// Panics on one point: x in [2.5, 2.75).
struct Panics;

impl System for Panics {
    fn kind(&self) -> &'static str {
        "panics"
    }
    fn fingerprint(&self) -> String {
        // No parameters: the kind says everything.
        String::new()
    }
    fn step(&self, _dt: f64, state: &mut [f64], _modes: &mut [u32], _components: &[u32]) {
        if (2.5..2.75).contains(&state[0]) {
            panic!("model blew up at x = {}", state[0]);
        }
        state[0] += 0.5;
    }
}

#[test]
fn a_panicking_simulator_fails_the_build_naming_cell_and_sample() {
    let setup = one_variable_setup(Box::new(Panics), 8, 4, Extent::Full);
    let err = build_map(&setup.request(), &BuildControl::default(), None).unwrap_err();
    match err {
        MapError::SimulatorPanicked {
            cell,
            sample,
            samples,
            state,
            message,
        } => {
            // Cell 3 (1-based) holds [2, 3); its third grid point of four sits at 2.625.
            assert!(cell.starts_with("[3 "), "{cell}");
            assert_eq!((sample, samples), (3, 4));
            assert_eq!(state, vec![2.625]);
            assert!(message.contains("model blew up at x = 2.625"), "{message}");
        }
        other => panic!("expected a panic report, got {other:?}"),
    }
}

#[test]
fn progress_reports_the_final_counts() {
    let model = random_drift_with_decay();
    let last: Mutex<Option<MapProgress>> = Mutex::new(None);
    let calls = AtomicU64::new(0);
    let report = |p: &MapProgress| {
        calls.fetch_add(1, Ordering::Relaxed);
        *last.lock().unwrap() = Some(*p);
    };
    let map = build_map(
        &model.map_request(),
        &BuildControl {
            progress: Some(&report),
            ..Default::default()
        },
        None,
    )
    .unwrap();
    let p = last.lock().unwrap().expect("progress was reported");
    assert!(calls.load(Ordering::Relaxed) >= 1);
    assert_eq!(p.cells_done, map.stats.cells_mapped);
    assert_eq!(p.cells_known, map.stats.cells_mapped);
    assert_eq!(p.samples_done, map.stats.samples);
    assert_eq!(map.stats.samples, map.stats.cells_mapped * 37);
}

#[test]
fn a_build_resumes_when_new_configurations_become_reachable() {
    // First with a component that never fails, then with one that can.
    let mut setup = one_variable_setup(
        Box::new(ccmt_engine::system::drift::Drift::new(
            vec![0.5],
            vec![0.0],
            vec![vec![1.0, 2.0]],
        )),
        12,
        4,
        Extent::Reachable,
    );
    setup.matrices = vec![StepMatrix::identity(2)];
    setup.transitions = ConfigTransitions::new(&setup.space, &setup.matrices);
    let first = setup.build();
    assert!(first.simulated_cells().all(|(_, n)| n == ConfigId(0)));
    let cells_before = first.stats.cells_mapped;

    let grown = StepMatrix::from_rows(&[vec![0.9, 0.1], vec![0.0, 1.0]], 2).unwrap();
    setup.matrices = vec![grown];
    setup.transitions = ConfigTransitions::new(&setup.space, &setup.matrices);
    assert!(
        Chain::new(&first, &setup.transitions, &setup.top_events).is_err(),
        "the old map is incomplete for the new transitions"
    );
    let resumed = build_map(&setup.request(), &BuildControl::default(), Some(first)).unwrap();
    let fresh = setup.build();
    // Only the new cells were simulated.
    assert_eq!(resumed.stats.cells_mapped, fresh.stats.cells_mapped);
    assert_eq!(
        resumed.stats.samples,
        (fresh.stats.cells_mapped - cells_before) * 4
    );
    // Same rows as a fresh build, region by region.
    for (i, config) in fresh.simulated_cells() {
        let region = fresh.region(i);
        let j = resumed.index_of(region).expect("region present");
        assert!(resumed.is_simulated(j, config));
        let (a, b) = (fresh.row(i, config), resumed.row(j, config));
        let a: Vec<_> = a
            .targets
            .iter()
            .map(|&t| fresh.region(t))
            .zip(a.counts())
            .collect();
        let b: Vec<_> = b
            .targets
            .iter()
            .map(|&t| resumed.region(t))
            .zip(b.counts())
            .collect();
        assert_eq!(a, b);
    }
    assert!(Chain::new(&resumed, &setup.transitions, &setup.top_events).is_ok());
}

#[test]
fn thread_pools_share_no_state_between_builds() {
    // Two builds at once on the global pool give the same maps as one at a time.
    let model = Arc::new(random_drift_with_decay());
    let alone = build(&model);
    let (a, b) = rayon::join(|| build(&model), || build(&model));
    assert_same_map(&alone, &a);
    assert_same_map(&alone, &b);
}
