//! Cross-check against an independent implementation: the CommonRoad single-track model
//! (PyPI `commonroad-vehicle-models` 3.0.2), whose trajectories with our Lincoln parameters
//! are committed as CSV by `tests/reference/commonroad_reference.py`. No Python is needed here.
//!
//! Straight braking must agree to the millimetre; the steering ramp to a few centimetres (the
//! models differ: two tracks and Fiala tires here, one track and linear tires there).

use ccmt_engine::system::agv::controller::longitudinal_forces;
use ccmt_engine::system::agv::params::{GRAVITY, VehicleParams};
use ccmt_engine::system::agv::vehicle::{Input, PSI, R, State, U, Vehicle, X, Y};
use ccmt_engine::system::agv::{DEFAULT_STEP, integrate};

// The cases, as in commonroad_reference.py.
const V0: f64 = 15.0;
const BRAKE_DECEL: f64 = 0.8 * 9.80665;
const STEER_MAX: f64 = 0.005;
const RAMP_TIME: f64 = 0.5;
/// CommonRoad's single-track model uses g = 9.81.
const COMMONROAD_G: f64 = 9.81;

fn golden(name: &str) -> Vec<Vec<f64>> {
    let path = ccmt_testkit::repo(".").join("tests/reference").join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().expect("a number"))
                .collect()
        })
        .collect()
}

/// Our car as CommonRoad's single-track model sees it: one cornering stiffness per unit load
/// on both axles, at CommonRoad's g, and no resistances.
fn commonroad_like_car() -> Vehicle {
    let mut p = VehicleParams::lincoln_mks_2009().expect("built-in vehicle");
    let c = p.cornering_stiffness_front * COMMONROAD_G / GRAVITY;
    p.cornering_stiffness_front = c;
    p.cornering_stiffness_rear = c;
    p.drag_area = 0.0;
    p.rolling_resistance = 0.0;
    Vehicle::new(p)
}

/// Runs the car to each golden time and hands the state to `check`.
fn follow(
    car: &Vehicle,
    rows: &[Vec<f64>],
    control: impl Fn(f64, &State) -> Input,
    check: impl Fn(&[f64], &State),
) {
    let h = DEFAULT_STEP;
    let mut x: State = [V0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut t = 0.0;
    for row in rows {
        let steps = ((row[0] - t) / h).round() as u32;
        integrate(car, &mut x, t, h, steps, &control);
        t += f64::from(steps) * h;
        assert!(
            (t - row[0]).abs() < 1e-9,
            "the golden times are multiples of the RK4 step"
        );
        check(row, &x);
    }
}

#[test]
fn straight_braking_agrees_to_the_millimetre() {
    let car = commonroad_like_car();
    let rows = golden("commonroad_braking.csv");
    assert!(rows.len() > 40);
    let control = |_t: f64, s: &State| {
        let (traction, brake) = longitudinal_forces(&car, -BRAKE_DECEL, s[U], 1.0);
        Input {
            steer: 0.0,
            traction,
            brake,
        }
    };
    let worst = std::cell::Cell::new((0.0f64, 0.0f64));
    follow(&car, &rows, control, |row, x| {
        let (dx, du) = ((x[X] - row[1]).abs(), (x[U] - row[2]).abs());
        let w = worst.get();
        worst.set((w.0.max(dx), w.1.max(du)));
        assert!(
            dx < 1e-3,
            "t = {}: x {} vs CommonRoad {}",
            row[0],
            x[X],
            row[1]
        );
        assert!(
            du < 1e-3,
            "t = {}: u {} vs CommonRoad {}",
            row[0],
            x[U],
            row[2]
        );
    });
    let (dx, du) = worst.get();
    println!("braking: largest differences from CommonRoad ST: x {dx:.2e} m, speed {du:.2e} m/s");
}

#[test]
fn a_steering_ramp_agrees_to_a_few_centimetres() {
    let car = commonroad_like_car();
    let rows = golden("commonroad_steer_ramp.csv");
    assert!(rows.len() > 40);
    let m = car.mass();
    // CommonRoad holds the speed exactly under zero acceleration; hold u with stiff traction.
    let control = |t: f64, s: &State| Input {
        steer: STEER_MAX * (t / RAMP_TIME).min(1.0),
        traction: (m * 50.0 * (V0 - s[U])).max(0.0),
        brake: 0.0,
    };
    let worst = std::cell::Cell::new([0.0f64; 4]);
    follow(&car, &rows, control, |row, x| {
        let d = [
            (x[X] - row[1]).abs(),
            (x[Y] - row[2]).abs(),
            (x[PSI] - row[3]).abs(),
            (x[R] - row[4]).abs(),
        ];
        let mut w = worst.get();
        for i in 0..4 {
            w[i] = w[i].max(d[i]);
        }
        worst.set(w);
        assert!(
            d[0] < 0.03 && d[1] < 0.03,
            "t = {}: position off by ({}, {}) m",
            row[0],
            d[0],
            d[1]
        );
        assert!(d[2] < 1e-3, "t = {}: yaw off by {} rad", row[0], d[2]);
        assert!(
            d[3] < 1e-3,
            "t = {}: yaw rate off by {} rad/s",
            row[0],
            d[3]
        );
    });
    let w = worst.get();
    println!(
        "largest differences from CommonRoad ST: x {:.4} m, y {:.4} m, yaw {:.2e} rad, yaw rate {:.2e} rad/s",
        w[0], w[1], w[2], w[3]
    );
    let last = rows.last().expect("rows");
    assert!(
        last[2] > 1.0,
        "the ramp should move the car over a metre sideways"
    );
}
