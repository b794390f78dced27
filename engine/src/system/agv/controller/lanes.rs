//! `Controller::decide` over `LANES` states at once: the mode of each lane from its clearance
//! and speed, the acceleration of that mode, the feed-forward forces and the lane keeper's
//! steer, each with the scalar operations in their order (branches as selects), so that lanes
//! in different modes, or switching modes within a step, get the scalar inputs bit for bit.

use super::super::lanewise::{F, LANES, M, clamp, lanes};
use super::super::params::GRAVITY;
use super::super::threshold::Threshold;
use super::super::vehicle::lanes::InputLanes;
use super::super::vehicle::{PSI, R, U, V, Vehicle, X, Y};
use super::Controller;

/// `Decision` per lane.
#[derive(Debug, Clone, Copy)]
pub struct DecisionLanes {
    pub clearance: F,
    pub accel: F,
    pub strong: M,
    pub light: M,
    pub within_range: M,
    /// The feed-forward force is traction (`>= 0`); elsewhere a brake force was asked for.
    pub pulls: M,
    /// On the lane centre, heading straight: the lane keeper did not steer.
    pub centred: M,
    pub input: InputLanes,
}

impl Controller {
    /// What `decide` gives in each lane's state. Written as plain loops over the lanes with
    /// every branch a select (both arms computed, non-short-circuit `&`), which the compiler
    /// turns into vector instructions; the threshold's kind is matched once, outside them.
    #[inline(always)]
    pub fn decide_lanes(&self, vehicle: &Vehicle, x: &[F; 6], delivery: f64) -> DecisionLanes {
        let p = &self.params;
        let t = &p.tuning;
        let u = &x[U];
        let strong_at = threshold_lanes(p.strong_brake, u);
        let light_at = threshold_lanes(p.light_brake, u);
        let mut clearance = [0.0; LANES];
        let mut strong = [false; LANES];
        let mut light = [false; LANES];
        let mut within_range = [false; LANES];
        let mut accel = [0.0; LANES];
        for l in 0..LANES {
            let (u, c) = (u[l], p.target_x - x[X][l]);
            clearance[l] = c;
            strong[l] = c < strong_at[l];
            light[l] = c < light_at[l];
            within_range[l] = c <= p.sensor_range;
            let hold_speed = t.speed_gain * (p.speed_limit - u);
            let tracking = clamp(hold_speed, -t.comfort_decel, t.accel_max);
            let delta = c - t.standstill_gap - p.time_gap * u;
            let gap = (-u + t.follow_gap_gain * delta) / p.time_gap;
            let following = clamp(gap.min(hold_speed), -t.comfort_decel, t.accel_max);
            let unbraked = if within_range[l] { following } else { tracking };
            let braked = if strong[l] {
                -p.strong_brake_decel
            } else {
                -p.light_brake_decel
            };
            accel[l] = if strong[l] | light[l] {
                braked
            } else {
                unbraked
            };
        }
        // `longitudinal_forces`, with `resistance` and `traction_limit` written out.
        let v = &vehicle.params;
        let mass = vehicle.mass();
        let rolling_weight = v.rolling_resistance * mass * GRAVITY;
        let drag = 0.5 * v.air_density * v.drag_area;
        let power = v.driveline_efficiency * v.engine_power;
        // `max` and `min` written as comparisons: the same results here (`u.max(1e-9)` is 1e-9
        // for a NaN `u` either way, and the limit is never NaN), and the compiler vectorises
        // them where `f64::max`'s NaN handling made it branch lane by lane.
        let mut traction = [0.0; LANES];
        let mut brake = [0.0; LANES];
        let mut pulls = [false; LANES];
        for l in 0..LANES {
            let u = u[l];
            let resistance = if u > 0.0 {
                drag * u * u + rolling_weight
            } else {
                0.0
            };
            let force = mass * accel[l] + resistance;
            let power_limited = power / if u > 1e-9 { u } else { 1e-9 };
            let limit = if power_limited < v.max_traction_force {
                power_limited
            } else {
                v.max_traction_force
            };
            pulls[l] = force >= 0.0;
            let pulled = if force < limit { force } else { limit };
            traction[l] = if pulls[l] { pulled } else { 0.0 };
            brake[l] = if pulls[l] { 0.0 } else { -force * delivery };
        }
        // The lane keeper, where a lane is off the lane centre or not heading straight.
        let mut centred = [false; LANES];
        for l in 0..LANES {
            centred[l] =
                (x[Y][l] == 0.0) & (x[PSI][l] == 0.0) & (x[V][l] == 0.0) & (x[R][l] == 0.0);
        }
        let mut steer = [0.0; LANES];
        if !centred.iter().all(|&c| c) {
            for l in 0..LANES {
                if !centred[l] {
                    let k = self.schedule.gain(u[l]);
                    steer[l] = clamp(
                        -(k[0] * x[Y][l] + k[1] * x[PSI][l] + k[2] * x[V][l] + k[3] * x[R][l]),
                        -self.max_steer,
                        self.max_steer,
                    );
                }
            }
        }
        DecisionLanes {
            clearance,
            accel,
            strong,
            light,
            within_range,
            pulls,
            centred,
            input: InputLanes {
                steer,
                traction,
                brake,
            },
        }
    }
}

/// `Threshold::at` of each lane's speed.
#[inline(always)]
fn threshold_lanes(threshold: Threshold, u: &F) -> F {
    match threshold {
        Threshold::Distance(d) => [d; LANES],
        Threshold::TimeGap(gap) => lanes(|l| gap * u[l]),
    }
}
