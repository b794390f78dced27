//! A standstill cell on the paper's partition: with forward velocity cut at
//! [0, 0.5, 4, 8, 12, 16, 20] instead of five 4 m/s cells, a stopped car is no longer re-sampled
//! at up to 4 m/s, and the creep into the target that docs/reproduction.md measures on the
//! paper's cells stops. The expectations come from the kinematics of the light brake, not from
//! the program: a car braking at 0.3 g from speed u covers u·t − a t²/2 in a step (or u²/2a if
//! it stops), and the 16 × 16 grid puts the last x point 0.125 m short of its cell's boundary.
//! So 50 of the 256 points of the stopped car's cell move on each step on the paper's partition
//! and none with `u` ∈ [0, 0.5) (`g = 1` on every standstill cell between 480 and 500 m), and the
//! fault-free collision probability, which tends to 1 on the paper's cells, stays flat once the
//! car is at rest.

use ccmt_engine::map::{BuildControl, Map, build_map};
use ccmt_engine::markov::Chain;
use ccmt_engine::model::Model;
use ccmt_engine::scenario;
use ccmt_engine::space::{Cell, ConfigId};

const PAPER_U: &str = "lower = 0\nupper = 20\ncells = 5\n";
const STANDSTILL_U: &str = "boundaries = [0, 0.5, 4, 8, 12, 16, 20]\n";

/// The paper baseline with the brake faults switched off (the collision probability of the
/// continuous car is then exactly 0: whatever the chain gives is discretization), on the
/// forward-velocity partition `u`.
fn fault_free_baseline(u: &str) -> Model {
    let path = ccmt_testkit::repo(".").join("scenarios/paper-baseline.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.matches(PAPER_U).count(), 1, "the u table as expected");
    let text = text
        .replace(PAPER_U, u)
        .replace("[\"rest\", 2e-7, 2e-7]", "[\"rest\", 0, 0]");
    let parsed = scenario::parse("standstill.toml", &text, path.parent().unwrap())
        .unwrap_or_else(|e| panic!("{e}"));
    Model::from_parsed(&parsed).unwrap_or_else(|e| panic!("{e}"))
}

fn build(model: &Model) -> Map {
    build_map(&model.map_request(), &BuildControl::default(), None).expect("builds")
}

/// 0-based partitions of (u cell, x cell) with the lateral cells at 0, healthy brake.
fn cell(model: &Model, u: u32, x: u32) -> Cell {
    Cell {
        region: model.space.region_of(&[u, 0, 0, x, 0, 0], &[]),
        config: ConfigId(0),
    }
}

/// How many of the 16 × 16 grid points of the cell u ∈ [0, u_hi) × x ∈ [480, 484) end the
/// 2/3 s step in the next x cell when the car brakes at 0.3 g (it is 16 to 20 m from the
/// target: the light brake).
fn points_crossing_under_the_light_brake(u_hi: f64) -> u32 {
    let a: f64 = 0.3 * 9.80665;
    let dt: f64 = 2.0 / 3.0;
    let mut n = 0;
    for i in 0..16 {
        let u = (f64::from(i) + 0.5) / 16.0 * u_hi;
        let t = dt.min(u / a);
        let travel = u * t - 0.5 * a * t * t;
        for j in 0..16 {
            let x = 480.0 + (f64::from(j) + 0.5) / 16.0 * 4.0;
            if x + travel >= 484.0 {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn a_stopped_car_creeps_on_the_paper_cells_and_stays_in_a_standstill_cell() {
    // Paper cells: u ∈ [0, 4) is sampled up to 3.875 m/s, which brakes over 1.93 m in a step.
    let expected = points_crossing_under_the_light_brake(4.0);
    assert_eq!(expected, 50, "the kinematics above");
    let paper = fault_free_baseline(PAPER_U);
    let map = build(&paper);
    let stopped = cell(&paper, 0, 120);
    let next = paper.space.region_of(&[0, 0, 0, 121, 0, 0], &[]);
    let crossing = map.arrivals(stopped, next);
    // The model's own step adds drag, rolling resistance and the low-speed blend, which the
    // feed-forward brake force compensates; a few points on the edge may fall either side.
    assert!(
        crossing.abs_diff(expected) <= 4,
        "{crossing} of 256 points move on; the light brake alone gives {expected}"
    );

    // Standstill cell: sampled up to 0.484 m/s, which stops within 0.040 m, short of the
    // 0.125 m between the last point and the boundary: no point moves on, in any cell of the
    // braking zone 480-500 m that the map holds.
    assert_eq!(points_crossing_under_the_light_brake(0.5), 0);
    let standstill = fault_free_baseline(STANDSTILL_U);
    let map = build(&standstill);
    let mut held = 0;
    for x in 120..125 {
        let c = cell(&standstill, 0, x);
        if map.state_of(c).is_some_and(|s| {
            let (r, n) = map.split(s);
            map.is_simulated(r, n)
        }) {
            assert_eq!(map.g(c, c.region), 1.0, "x cell {}", x + 1);
            held += 1;
        }
    }
    assert!(
        held >= 1,
        "the cell where the car stops (480-484 m) is mapped"
    );
}

#[test]
fn without_the_creep_the_fault_free_collision_probability_stays_where_the_car_stops() {
    let p = |u: &str, steps: &[usize]| -> Vec<f64> {
        let model = fault_free_baseline(u);
        let map = build(&model);
        let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
        let forward = chain.forward(&model.initial, *steps.iter().max().unwrap());
        steps.iter().map(|&k| forward[k].top_events[0]).collect()
    };
    // Paper cells: every stopped cell short of the target leaks forward (a fifth of its
    // probability a step, above) and nothing else absorbs, so the chain's collision
    // probability tends to 1 although no fault can happen (docs/reproduction.md: 0.97 by 100 s).
    let paper = p(PAPER_U, &[150, 300]);
    assert!(paper[1] > 0.9, "paper cells, by 200 s: {}", paper[1]);
    // Standstill cell: once the probability has come to rest it stays; what reached the target
    // did so during the approach, on the 4 m/s cells above 0.5 m/s (1.6e-2, docs/reproduction.md).
    let standstill = p(STANDSTILL_U, &[150, 300]);
    assert!(
        (standstill[1] - standstill[0]).abs() <= 1e-12,
        "no growth from 100 s to 200 s: {standstill:?}"
    );
    assert!(
        standstill[1] < paper[1] / 10.0,
        "by 200 s: {} with the standstill cell, {} without",
        standstill[1],
        paper[1]
    );
}
