//! `Controller::decide` over `LANES` states at once: the mode of each lane from its clearance
//! and speed, the acceleration of that mode, the feed-forward forces and the lane keeper's
//! steer, each with the scalar operations in their order (branches as selects), so that lanes
//! in different modes, or switching modes within a step, get the scalar inputs bit for bit.

use super::super::lanes::{F, LANES, clamp, lanes};
use super::super::params::GRAVITY;
use super::super::vehicle::lanes::InputLanes;
use super::super::vehicle::{PSI, R, U, V, Vehicle, X, Y};
use super::Controller;

impl Controller {
    /// The inputs `decide` gives in each lane's state.
    #[inline]
    pub fn input_lanes(&self, vehicle: &Vehicle, x: &[F; 6], delivery: f64) -> InputLanes {
        let p = &self.params;
        let t = &p.tuning;
        let u = &x[U];
        let clearance = lanes(|l| p.target_x - x[X][l]);
        let strong = lanes(|l| clearance[l] < p.strong_brake.at(u[l]));
        let light = lanes(|l| clearance[l] < p.light_brake.at(u[l]));
        let accel = lanes(|l| {
            let (u, c) = (u[l], clearance[l]);
            let hold_speed = t.speed_gain * (p.speed_limit - u);
            let tracking = clamp(hold_speed, -t.comfort_decel, t.accel_max);
            let delta = c - t.standstill_gap - p.time_gap * u;
            let gap = (-u + t.follow_gap_gain * delta) / p.time_gap;
            let following = clamp(gap.min(hold_speed), -t.comfort_decel, t.accel_max);
            if strong[l] {
                -p.strong_brake_decel
            } else if light[l] {
                -p.light_brake_decel
            } else if c <= p.sensor_range {
                following
            } else {
                tracking
            }
        });
        // `longitudinal_forces`, with `resistance` and `traction_limit` written out.
        let v = &vehicle.params;
        let mass = vehicle.mass();
        let rolling_weight = v.rolling_resistance * mass * GRAVITY;
        let drag = 0.5 * v.air_density * v.drag_area;
        let power = v.driveline_efficiency * v.engine_power;
        let mut traction = [0.0; LANES];
        let mut brake = [0.0; LANES];
        for l in 0..LANES {
            let u = u[l];
            let resistance = if u > 0.0 {
                drag * u * u + rolling_weight
            } else {
                0.0
            };
            let force = mass * accel[l] + resistance;
            let limit = (power / u.max(1e-9)).min(v.max_traction_force);
            let pulls = force >= 0.0;
            traction[l] = if pulls { force.min(limit) } else { 0.0 };
            brake[l] = if pulls { 0.0 } else { -force * delivery };
        }
        // The lane keeper, where a lane is off the lane centre or not heading straight.
        let centred =
            lanes(|l| x[Y][l] == 0.0 && x[PSI][l] == 0.0 && x[V][l] == 0.0 && x[R][l] == 0.0);
        let mut steer = [0.0; LANES];
        if !centred.iter().all(|&c| c) {
            for l in 0..LANES {
                if !centred[l] {
                    let k = self.schedule.gain(u[l]);
                    steer[l] =
                        -(k[0] * x[Y][l] + k[1] * x[PSI][l] + k[2] * x[V][l] + k[3] * x[R][l]);
                }
            }
        }
        InputLanes {
            steer: lanes(|l| clamp(steer[l], -self.max_steer, self.max_steer)),
            traction,
            brake,
        }
    }
}
