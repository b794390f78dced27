//! Steady-state cornering at small steer: the two-track Fiala model's yaw rate against the
//! linear single-track (bicycle) model with the same axle cornering stiffness,
//! `r = u δ / (L + K u²)` with the understeer gradient `K = (m/L)(b/C_f − a/C_r)`.

use ccmt_engine::system::agv::params::VehicleParams;
use ccmt_engine::system::agv::vehicle::{Input, R, State, U, Vehicle};
use ccmt_engine::system::agv::{DEFAULT_STEP, integrate};

fn steady_yaw_rate(car: &Vehicle, u0: f64, steer: f64) -> (f64, f64) {
    let mut x: State = [u0, 0.0, 0.0, 0.0, 0.0, 0.0];
    // Hold the speed with a stiff traction law so that the steady state is at u0.
    let m = car.mass();
    let control = |_t: f64, s: &State| Input {
        steer,
        traction: (m * 20.0 * (u0 - s[U])).max(0.0),
        brake: 0.0,
    };
    integrate(car, &mut x, 0.0, DEFAULT_STEP, 180 * 10, control);
    (x[R], x[U])
}

fn linear_yaw_rate(p: &VehicleParams, u: f64, steer: f64) -> f64 {
    let (cf, cr) = p.axle_cornering_stiffness();
    let k = p.mass / p.wheelbase * (p.cg_to_rear() / cf - p.cg_to_front() / cr);
    u * steer / (p.wheelbase + k * u * u)
}

#[test]
fn yaw_rate_matches_the_linear_single_track_model_within_two_percent() {
    let mut p = VehicleParams::lincoln_mks_2009().expect("built-in vehicle");
    p.drag_area = 0.0;
    p.rolling_resistance = 0.0;
    let car = Vehicle::new(p.clone());
    for u0 in [8.0, 12.0, 16.0, 20.0] {
        for steer in [0.002, -0.004] {
            let (r, u) = steady_yaw_rate(&car, u0, steer);
            let linear = linear_yaw_rate(&p, u, steer);
            let rel = (r - linear).abs() / linear.abs();
            println!(
                "u = {u0} m/s, steer {steer} rad: yaw rate {r:.6} vs linear {linear:.6} ({:+.3}%)",
                (r - linear) / linear * 100.0
            );
            assert!(
                rel < 0.02,
                "u = {u0} m/s, steer {steer} rad: yaw rate {r} vs linear {linear} ({:.2}%)",
                rel * 100.0
            );
            assert_eq!(r.signum(), steer.signum(), "the car turns the wrong way");
        }
    }
}

#[test]
fn the_car_understeers_as_its_parameters_say() {
    // With the Lincoln's stiffnesses (9 /rad front, 13 /rad rear per unit load) the yaw rate
    // per steer angle falls below the kinematic u/L as speed grows.
    let p = VehicleParams::lincoln_mks_2009().expect("built-in vehicle");
    let car = Vehicle::new(p.clone());
    let (r, u) = steady_yaw_rate(&car, 20.0, 0.002);
    let kinematic = u * 0.002 / p.wheelbase;
    assert!(r < 0.9 * kinematic, "yaw rate {r} vs kinematic {kinematic}");
}
