//! Straight-line braking of the two-track vehicle against the closed form: with drag and
//! rolling resistance off, braking at `a` delivered at fraction `f` stops in `v²/(2 f a)`
//! metres and `v/(f a)` seconds, for the paper's two decelerations (-0.3 g and -0.8 g) and
//! three brake states.

use ccmt_engine::system::agv::controller::longitudinal_forces;
use ccmt_engine::system::agv::params::{GRAVITY, VehicleParams};
use ccmt_engine::system::agv::vehicle::{Input, State, U, Vehicle, X};
use ccmt_engine::system::agv::{DEFAULT_STEP, integrate};

fn car_without_resistances() -> Vehicle {
    let mut p = VehicleParams::lincoln_mks_2009().expect("built-in vehicle");
    p.drag_area = 0.0;
    p.rolling_resistance = 0.0;
    Vehicle::new(p)
}

/// Brakes from `v0` at `decel` (m/s²) with a brake delivering `delivery`, RK4 steps of
/// 1/180 s, until the car stands; returns (distance, time). The stopping time is the last
/// moving instant plus the time the last step's deceleration needs to take the remaining
/// speed to zero (measured from the run, not from the closed form).
fn stop(car: &Vehicle, v0: f64, decel: f64, delivery: f64) -> (f64, f64) {
    let h = DEFAULT_STEP;
    let mut x: State = [v0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let control = |_t: f64, s: &State| {
        let (traction, brake) = longitudinal_forces(car, -decel, s[U], delivery);
        Input {
            steer: 0.0,
            traction,
            brake,
        }
    };
    let mut t = 0.0;
    let mut previous_speed = v0;
    for _ in 0..1_000_000 {
        let before = x[U];
        integrate(car, &mut x, t, h, 1, control);
        if x[U] == 0.0 {
            let rate = (previous_speed - before) / h;
            let rate = if rate > 0.0 { rate } else { before / h };
            return (x[X], t + before / rate);
        }
        previous_speed = before;
        t += h;
    }
    panic!("the car did not stop");
}

#[test]
fn stopping_distance_and_time_match_the_closed_form() {
    let car = car_without_resistances();
    for g in [0.3, 0.8] {
        for (state, delivery) in [("Normal", 1.0), ("Minor", 0.5), ("Major", 0.25)] {
            for v0 in [15.0, 20.0] {
                let a = g * GRAVITY * delivery;
                let (distance, time) = stop(&car, v0, g * GRAVITY, delivery);
                let exact_d = v0 * v0 / (2.0 * a);
                let exact_t = v0 / a;
                let ed = (distance - exact_d).abs() / exact_d;
                let et = (time - exact_t).abs() / exact_t;
                println!(
                    "{g} g, {state:6} brake, {v0} m/s: {distance:.4} m ({:+.4}%), {time:.4} s ({:+.4}%)",
                    (distance - exact_d) / exact_d * 100.0,
                    (time - exact_t) / exact_t * 100.0
                );
                assert!(
                    ed < 0.005,
                    "{g} g, {state} brake, {v0} m/s: distance {distance} m vs {exact_d} m ({:.3}%)",
                    ed * 100.0
                );
                assert!(
                    et < 0.005,
                    "{g} g, {state} brake, {v0} m/s: time {time} s vs {exact_t} s ({:.3}%)",
                    et * 100.0
                );
            }
        }
    }
}

#[test]
fn the_stopped_car_stays_stopped_and_never_reverses() {
    let car = car_without_resistances();
    let mut x: State = [3.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let control = |_t: f64, s: &State| {
        let (traction, brake) = longitudinal_forces(&car, -0.8 * GRAVITY, s[U], 1.0);
        Input {
            steer: 0.0,
            traction,
            brake,
        }
    };
    integrate(&car, &mut x, 0.0, DEFAULT_STEP, 360, control);
    let rest = x;
    assert_eq!(rest[U], 0.0);
    integrate(&car, &mut x, 2.0, DEFAULT_STEP, 3600, control);
    assert_eq!(x, rest, "a car held by its brakes moved");
    let exact = 9.0 / (2.0 * 0.8 * GRAVITY);
    assert!(
        (rest[X] - exact).abs() < 1e-3,
        "stopped at {} m, closed form {exact} m",
        rest[X]
    );
}

#[test]
fn brakes_at_0_8_g_stay_within_grip_at_every_wheel() {
    // 0.8 g needs 0.8 of the weight in brake force; with μ = 0.9 and the brake split near
    // ideal, no wheel reaches μ·Fz, so the delivered deceleration is exactly the command.
    let car = car_without_resistances();
    let (traction, brake) = longitudinal_forces(&car, -0.8 * GRAVITY, 15.0, 1.0);
    assert_eq!(traction, 0.0);
    let x: State = [15.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let d = car.derivative(
        &x,
        &Input {
            steer: 0.0,
            traction,
            brake,
        },
    );
    assert!((d[U] + 0.8 * GRAVITY).abs() < 1e-12, "decel {}", -d[U]);
}

#[test]
fn with_resistances_the_feed_forward_still_delivers_the_command() {
    // The brake force is m·a minus drag and rolling resistance, so a healthy brake gives the
    // commanded deceleration at any speed, and a faulty one delivers its fraction of the brake
    // force only: the resistances are not scaled by the fault.
    let car = Vehicle::new(VehicleParams::lincoln_mks_2009().expect("built-in vehicle"));
    for u in [4.0, 10.0, 15.0] {
        for delivery in [1.0, 0.5, 0.25] {
            let a = 0.3 * GRAVITY;
            let (_, brake) = longitudinal_forces(&car, -a, u, delivery);
            let x: State = [u, 0.0, 0.0, 0.0, 0.0, 0.0];
            let d = car.derivative(
                &x,
                &Input {
                    steer: 0.0,
                    traction: 0.0,
                    brake,
                },
            );
            let expected =
                -(delivery * (car.mass() * a - car.resistance(u)) + car.resistance(u)) / car.mass();
            assert!(
                (d[U] - expected).abs() < 1e-12,
                "u = {u}, delivery {delivery}: {} vs {expected}",
                d[U]
            );
        }
    }
}
