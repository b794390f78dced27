//! The planar four-wheel (two-track) vehicle: body-frame equations on the paper's six states,
//! load transfer, per-wheel Fiala tires with a friction ellipse, brake split, resistances.
//!
//! State order is the scenario's: `[u, v, r, x, y, psi]` (forward and side velocity in the
//! body frame, yaw rate, position in the road frame, yaw). Axes are ISO 8855: x forward, y to
//! the left, yaw counter-clockwise. Choices the issue leaves open, each documented at its use:
//!
//! * **Load transfer** is quasi-static: longitudinal from the acceleration the commanded forces
//!   would give (so there is no algebraic loop with the tire forces), lateral from `u·r`, split
//!   between the axles in proportion to their static load.
//! * **Longitudinal tire forces** are applied forces (no wheel-spin states, which would break
//!   the Markov property): traction on the front wheels, brake split front/rear, each wheel's
//!   force capped at `μ·Fz`; the friction ellipse leaves `sqrt((μFz)² − Fx²)` for the lateral
//!   force.
//! * **Stop rule**: brakes and rolling resistance resist forward motion and hold a stopped car
//!   (`u̇ = 0` when `u <= 0` and the net force points backwards); they never drive it
//!   backwards. `Vehicle::stop_rule` projects `u` back to 0 after each RK4 step.
//! * **Low speed**: below `low_speed_blend_start` the slip angles are not used; side velocity
//!   and yaw rate relax to the kinematic (no-slip) values with time constant
//!   `kinematic_relaxation_time`. Between start and end the two derivatives blend linearly.

use super::params::{GRAVITY, VehicleParams};
use super::tire::{fiala_lateral, lateral_capacity};

pub mod lanes;

pub const U: usize = 0;
pub const V: usize = 1;
pub const R: usize = 2;
pub const X: usize = 3;
pub const Y: usize = 4;
pub const PSI: usize = 5;

/// The six states in scenario order.
pub type State = [f64; 6];

/// What the controller asks of the vehicle over an instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Input {
    /// Road-wheel steer angle of the front wheels, rad (positive to the left).
    pub steer: f64,
    /// Traction force at the front wheels, N, >= 0.
    pub traction: f64,
    /// Brake force delivered (after any brake fault), N, >= 0, split front/rear.
    pub brake: f64,
}

/// The vehicle with its derived constants.
#[derive(Debug, Clone)]
pub struct Vehicle {
    pub params: VehicleParams,
    mass: f64,
    inv_mass: f64,
    inv_yaw_inertia: f64,
    /// CG to front and rear axle, m.
    a: f64,
    b: f64,
    wheelbase: f64,
    half_track_front: f64,
    half_track_rear: f64,
    /// Static axle loads, N.
    axle_load_front: f64,
    axle_load_rear: f64,
    /// Longitudinal transfer per unit acceleration, N/(m/s²): `m h / L`.
    transfer_longitudinal: f64,
    /// Lateral transfer per wheel per unit acceleration, N/(m/s²), per axle.
    transfer_lateral_front: f64,
    transfer_lateral_rear: f64,
    mu: f64,
    stiffness_front: f64,
    stiffness_rear: f64,
    /// `ρ Cd A / 2`, kg/m.
    drag: f64,
    rolling: f64,
    brake_front: f64,
    blend_start: f64,
    inv_blend_width: f64,
    inv_relaxation: f64,
    /// Least wheel speed used as the denominator of `tan α`, m/s.
    min_wheel_speed: f64,
}

impl Vehicle {
    pub fn new(params: VehicleParams) -> Self {
        let p = &params;
        let a = p.cg_to_front();
        let b = p.cg_to_rear();
        let l = p.wheelbase;
        let weight = p.mass * GRAVITY;
        Self {
            mass: p.mass,
            inv_mass: 1.0 / p.mass,
            inv_yaw_inertia: 1.0 / p.yaw_inertia,
            a,
            b,
            wheelbase: l,
            half_track_front: 0.5 * p.track_front,
            half_track_rear: 0.5 * p.track_rear,
            axle_load_front: weight * b / l,
            axle_load_rear: weight * a / l,
            transfer_longitudinal: p.mass * p.cg_height / l,
            transfer_lateral_front: p.mass * p.cg_height * (b / l) / p.track_front,
            transfer_lateral_rear: p.mass * p.cg_height * (a / l) / p.track_rear,
            mu: p.mu,
            stiffness_front: p.cornering_stiffness_front,
            stiffness_rear: p.cornering_stiffness_rear,
            drag: 0.5 * p.air_density * p.drag_area,
            rolling: p.rolling_resistance,
            brake_front: p.brake_front_share,
            blend_start: p.low_speed_blend_start,
            inv_blend_width: 1.0 / (p.low_speed_blend_end - p.low_speed_blend_start),
            inv_relaxation: 1.0 / p.kinematic_relaxation_time,
            min_wheel_speed: 0.5 * p.low_speed_blend_start,
            params,
        }
    }

    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Drag plus rolling resistance at forward speed `u` on a level road, N (what a
    /// feed-forward adds to `m·a`).
    pub fn resistance(&self, u: f64) -> f64 {
        if u > 0.0 {
            self.drag * u * u + self.rolling * self.mass * GRAVITY
        } else {
            0.0
        }
    }

    /// Most traction force the powertrain gives at speed `u`, N: the power limit
    /// `η P / u`, capped at the first-gear force. Grip is applied per wheel in `derivative`.
    pub fn traction_limit(&self, u: f64) -> f64 {
        let p = &self.params;
        let power_limited = p.driveline_efficiency * p.engine_power / u.max(1e-9);
        power_limited.min(p.max_traction_force)
    }

    /// Fastest rate of the tire and relaxation dynamics the integrator must resolve, 1/s: the
    /// largest of the linear model's `(C_f + C_r)/(m u)` and `(a²C_f + b²C_r)/(I_z u)` at the
    /// end of the low-speed blend (where dynamic forces reach full weight at the lowest speed)
    /// and the kinematic relaxation rate.
    pub fn stiffest_rate(&self) -> f64 {
        let (cf, cr) = self.params.axle_cornering_stiffness();
        let u = self.params.low_speed_blend_end;
        let lateral = (cf + cr) * self.inv_mass / u;
        let yaw = (self.a * self.a * cf + self.b * self.b * cr) * self.inv_yaw_inertia / u;
        lateral.max(yaw).max(self.inv_relaxation)
    }

    /// `dx/dt` under `input`. Driving exactly straight (no side velocity, yaw rate, yaw or
    /// steer, as every sample of the paper's scenarios does) takes a shorter path that gives
    /// the same numbers: no tire slips, so no lateral force and no yaw moment.
    #[inline]
    pub fn derivative(&self, x: &State, input: &Input) -> State {
        if x[V] == 0.0 && x[R] == 0.0 && x[PSI] == 0.0 && input.steer == 0.0 {
            return self.straight_derivative(x[U], input);
        }
        self.general_derivative(x, input)
    }

    /// Aerodynamic drag and the longitudinal acceleration the commanded forces give, for the
    /// quasi-static load transfer; a car held at rest by its brakes has none.
    #[inline]
    fn drag_and_commanded_accel(&self, u: f64, input: &Input) -> (f64, f64) {
        let drag = self.drag * u * u.abs();
        let rolling_total = if u > 0.0 {
            self.rolling * self.mass * GRAVITY
        } else {
            0.0
        };
        let mut ax = (input.traction - input.brake - drag - rolling_total) * self.inv_mass;
        if u <= 0.0 {
            ax = ax.max(0.0);
        }
        (drag, ax)
    }

    /// `derivative` on a straight course: the general path's operations on the values that
    /// remain when `v = r = psi = steer = 0` (every slip is zero, so every lateral force is).
    #[inline]
    pub fn straight_derivative(&self, u: f64, input: &Input) -> State {
        let (drag, ax) = self.drag_and_commanded_accel(u, input);
        let front = (0.5 * (self.axle_load_front - self.transfer_longitudinal * ax)).max(0.0);
        let rear = (0.5 * (self.axle_load_rear + self.transfer_longitudinal * ax)).max(0.0);
        let brake_front = 0.5 * self.brake_front * input.brake;
        let brake_rear = 0.5 * (1.0 - self.brake_front) * input.brake;
        let rolling = if u > 0.0 { self.rolling } else { 0.0 };
        let grip_front = self.mu * front;
        let grip_rear = self.mu * rear;
        // Left and right wheels of an axle carry the same load and force.
        let fx_front =
            (0.5 * input.traction - brake_front - rolling * front).clamp(-grip_front, grip_front);
        let fx_rear = (-brake_rear - rolling * rear).clamp(-grip_rear, grip_rear);
        let w = ((u - self.blend_start) * self.inv_blend_width).clamp(0.0, 1.0);
        let mut du = 0.0;
        if w > 0.0 {
            let force_x = fx_front + fx_front + fx_rear + fx_rear - drag;
            du = w * (force_x * self.inv_mass + 0.0);
        }
        if w < 1.0 {
            let force_x = (fx_front + fx_front) + fx_rear + fx_rear - drag;
            du += (1.0 - w) * force_x * self.inv_mass;
        }
        if u <= 0.0 && du < 0.0 {
            du = 0.0;
        }
        [du, 0.0, 0.0, u, 0.0, 0.0]
    }

    /// `dx/dt` under `input`, in general.
    pub fn general_derivative(&self, x: &State, input: &Input) -> State {
        let (u, v, r, psi) = (x[U], x[V], x[R], x[PSI]);
        let (sd, cd) = sin_cos_small(input.steer);

        // Quasi-static load transfer.
        let (drag, ax) = self.drag_and_commanded_accel(u, input);
        let ay = u * r;
        let front = self.axle_load_front - self.transfer_longitudinal * ax;
        let rear = self.axle_load_rear + self.transfer_longitudinal * ax;
        let dzf = self.transfer_lateral_front * ay;
        let dzr = self.transfer_lateral_rear * ay;
        // Wheels: front left, front right, rear left, rear right.
        let fz = [
            (0.5 * front - dzf).max(0.0),
            (0.5 * front + dzf).max(0.0),
            (0.5 * rear - dzr).max(0.0),
            (0.5 * rear + dzr).max(0.0),
        ];

        // Longitudinal wheel forces: traction on the front, brake split, rolling resistance
        // per wheel, each resisting forward motion, capped by grip.
        let brake_front = 0.5 * self.brake_front * input.brake;
        let brake_rear = 0.5 * (1.0 - self.brake_front) * input.brake;
        let rolling = if u > 0.0 { self.rolling } else { 0.0 };
        let mut fx = [
            0.5 * input.traction - brake_front - rolling * fz[0],
            0.5 * input.traction - brake_front - rolling * fz[1],
            -brake_rear - rolling * fz[2],
            -brake_rear - rolling * fz[3],
        ];
        let mut grip = [0.0; 4];
        for i in 0..4 {
            grip[i] = self.mu * fz[i];
            fx[i] = fx[i].clamp(-grip[i], grip[i]);
        }

        let w = ((u - self.blend_start) * self.inv_blend_width).clamp(0.0, 1.0);
        let (mut du, mut dv, mut dr) = (0.0, 0.0, 0.0);
        if w > 0.0 {
            let (tf, tr) = (self.half_track_front, self.half_track_rear);
            // Body velocity at each wheel: (u - r y_i, v + r x_i).
            let (uf_l, uf_r) = (u - r * tf, u + r * tf);
            let (ur_l, ur_r) = (u - r * tr, u + r * tr);
            let vf = v + r * self.a;
            let vr = v - r * self.b;
            // Front wheels: rotate into the wheel frame by the steer angle.
            let mut fyb = [0.0; 4];
            let mut fxb = [0.0; 4];
            for (i, ub) in [(0, uf_l), (1, uf_r)] {
                let vx = cd * ub + sd * vf;
                let vy = -sd * ub + cd * vf;
                let tan_alpha = if vy == 0.0 {
                    0.0
                } else {
                    vy / vx.max(self.min_wheel_speed)
                };
                let cap = lateral_capacity(grip[i], fx[i]);
                let fy = fiala_lateral(tan_alpha, self.stiffness_front * fz[i], cap);
                fxb[i] = cd * fx[i] - sd * fy;
                fyb[i] = sd * fx[i] + cd * fy;
            }
            for (i, ub) in [(2, ur_l), (3, ur_r)] {
                let tan_alpha = if vr == 0.0 {
                    0.0
                } else {
                    vr / ub.max(self.min_wheel_speed)
                };
                let cap = lateral_capacity(grip[i], fx[i]);
                fxb[i] = fx[i];
                fyb[i] = fiala_lateral(tan_alpha, self.stiffness_rear * fz[i], cap);
            }
            let force_x = fxb[0] + fxb[1] + fxb[2] + fxb[3] - drag;
            let force_y = fyb[0] + fyb[1] + fyb[2] + fyb[3];
            let moment = self.a * (fyb[0] + fyb[1]) - self.b * (fyb[2] + fyb[3])
                + tf * (fxb[1] - fxb[0])
                + tr * (fxb[3] - fxb[2]);
            du = w * (force_x * self.inv_mass + v * r);
            dv = w * (force_y * self.inv_mass - u * r);
            dr = w * (moment * self.inv_yaw_inertia);
        }
        if w < 1.0 {
            // Kinematic: no side slip at the rear axle, yaw rate from the steer angle.
            let k = 1.0 - w;
            let force_x = cd * (fx[0] + fx[1]) + fx[2] + fx[3] - drag;
            let r_kin = u * sd / (cd * self.wheelbase);
            let v_kin = self.b * r_kin;
            du += k * force_x * self.inv_mass;
            dv += k * (v_kin - v) * self.inv_relaxation;
            dr += k * (r_kin - r) * self.inv_relaxation;
        }
        // Brakes and resistances hold a stopped car; they never push it backwards.
        if u <= 0.0 && du < 0.0 {
            du = 0.0;
        }
        let (sp, cp) = sin_cos_small(psi);
        [du, dv, dr, u * cp - v * sp, u * sp + v * cp, r]
    }

    /// The stop rule after an integration step: the car does not reverse.
    #[inline]
    pub fn stop_rule(x: &mut State) {
        if x[U] < 0.0 {
            x[U] = 0.0;
        }
    }
}

/// Taylor coefficients `(-1)^k / (2k+1)!` of `sin`, k = 1..9 (evaluated at compile time).
const SIN: [f64; 9] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
    -1.0 / 121_645_100_408_832_000.0,
];

/// Taylor coefficients `(-1)^k / (2k)!` of `cos`, k = 1..10.
const COS: [f64; 10] = [
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
    -1.0 / 6_402_373_705_728_000.0,
    1.0 / 2_432_902_008_176_640_000.0,
];

/// `(sin x, cos x)` for `|x| <= 1` by their Taylor series to `x^19` and `x^20` (truncation
/// below 1e-19) in Horner form, cheaper than the general routines; larger angles fall back to
/// them. The steer angle is bounded by `max_steer <= 1 rad`, so the fallback never runs there.
#[inline]
pub fn sin_cos_small(x: f64) -> (f64, f64) {
    if x == 0.0 {
        return (x, 1.0);
    }
    if x.abs() > 1.0 {
        return x.sin_cos();
    }
    let z = x * x;
    let mut s = SIN[8];
    for &c in SIN[..8].iter().rev() {
        s = c + z * s;
    }
    let mut c = COS[9];
    for &k in COS[..9].iter().rev() {
        c = k + z * c;
    }
    (x + x * z * s, 1.0 + z * c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_angle_sin_cos_match_the_library() {
        for i in -1000..=1000 {
            let x = f64::from(i) * 1e-3;
            let (s, c) = sin_cos_small(x);
            assert!(
                (s - x.sin()).abs() <= 3.4e-16,
                "sin({x}): {s} vs {}",
                x.sin()
            );
            assert!(
                (c - x.cos()).abs() <= 3.4e-16,
                "cos({x}): {c} vs {}",
                x.cos()
            );
        }
    }

    #[test]
    fn the_straight_path_gives_the_general_numbers() {
        let car = Vehicle::new(VehicleParams::lincoln_mks_2009().unwrap());
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for i in 0..20_000 {
            // Speeds across the low-speed blend and a little below zero (RK4 stages), forces
            // from none to beyond grip.
            let u = match i % 4 {
                0 => next() * 1.2 - 0.1,
                1 => next() * 25.0,
                2 => 0.0,
                _ => car.blend_start + next() * (1.0 / car.inv_blend_width),
            };
            let input = Input {
                steer: 0.0,
                traction: if i % 3 == 0 { next() * 9000.0 } else { 0.0 },
                brake: if i % 3 == 1 { next() * 40_000.0 } else { 0.0 },
            };
            let x = [u, 0.0, 0.0, 123.0, 0.0, 0.0];
            let fast = car.straight_derivative(u, &input);
            let general = car.general_derivative(&x, &input);
            assert_eq!(
                fast[U].to_bits(),
                general[U].to_bits(),
                "du at u = {u}, {input:?}"
            );
            assert_eq!(fast[X].to_bits(), general[X].to_bits(), "dx at u = {u}");
            for k in [V, R, Y, PSI] {
                assert_eq!(general[k], 0.0, "component {k} at u = {u}");
                assert_eq!(fast[k], 0.0);
            }
        }
    }

    #[test]
    fn a_car_at_rest_with_brakes_on_stays_put() {
        let car = Vehicle::new(VehicleParams::lincoln_mks_2009().unwrap());
        let x = [0.0, 0.0, 0.0, 10.0, 0.0, 0.0];
        let d = car.derivative(
            &x,
            &Input {
                steer: 0.0,
                traction: 0.0,
                brake: 5000.0,
            },
        );
        assert_eq!(d, [0.0; 6]);
    }

    #[test]
    fn straight_running_is_symmetric() {
        let car = Vehicle::new(VehicleParams::lincoln_mks_2009().unwrap());
        let x = [15.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let d = car.derivative(
            &x,
            &Input {
                steer: 0.0,
                traction: 1000.0,
                brake: 0.0,
            },
        );
        assert_eq!((d[V], d[R], d[Y], d[PSI]), (0.0, 0.0, 0.0, 0.0));
        let expected = (1000.0 - car.resistance(15.0)) / car.mass();
        assert!((d[U] - expected).abs() < 1e-12);
    }
}
