//! Order of convergence of the hand-written RK4: halving the step must shrink the change in
//! the end state sixteenfold (order 4), open-loop and under the closed-loop controller.

use ccmt_engine::system::agv::controller::ControllerParams;
use ccmt_engine::system::agv::params::VehicleParams;
use ccmt_engine::system::agv::vehicle::{Input, State, Vehicle};
use ccmt_engine::system::agv::{Agv, BrakeModel, integrate};

fn distance(a: &State, b: &State) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Estimated order from three runs at h, h/2, h/4: log2(|x_h − x_{h/2}| / |x_{h/2} − x_{h/4}|).
fn order(run: impl Fn(u32) -> State, coarse: u32) -> f64 {
    let (a, b, c) = (run(coarse), run(2 * coarse), run(4 * coarse));
    (distance(&a, &b) / distance(&b, &c)).log2()
}

#[test]
fn open_loop_step_steer_converges_at_fourth_order() {
    let car = Vehicle::new(VehicleParams::lincoln_mks_2009().expect("built-in vehicle"));
    let duration = 2.0 / 3.0;
    let run = |n: u32| {
        let mut x: State = [15.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let control = |_t: f64, _s: &State| Input {
            steer: 0.03,
            traction: 800.0,
            brake: 0.0,
        };
        integrate(&car, &mut x, 0.0, duration / f64::from(n), n, control);
        x
    };
    assert_fourth_order(run);
}

#[test]
fn closed_loop_lane_keeping_converges_at_fourth_order() {
    // Lane tracking 0.5 m off the centre at 13 m/s: the speed law and the LQR are smooth there
    // (no saturation, no mode change), so the closed loop is a smooth ODE.
    let run = |n: u32| {
        let duration = 2.0 / 3.0;
        let agv = Agv::new(
            VehicleParams::lincoln_mks_2009().expect("built-in vehicle"),
            ControllerParams::paper_baseline(),
            BrakeModel::perfect(),
            duration / f64::from(n),
        )
        .expect("controller design");
        let mut x: State = [13.0, 0.1, 0.0, 100.0, 0.5, 0.02];
        agv.advance(&mut x, duration, 1.0);
        x
    };
    assert_fourth_order(run);
}

/// The observed order from 15, 30, 60 and from 30, 60, 120 steps is 4 within 0.3.
fn assert_fourth_order(run: impl Fn(u32) -> State) {
    for coarse in [15, 30] {
        let p = order(&run, coarse);
        println!(
            "observed order {p:.3} from {coarse}, {}, {} steps",
            2 * coarse,
            4 * coarse
        );
        assert!(
            (3.7..4.3).contains(&p),
            "observed order {p} from {coarse} steps"
        );
    }
}
