//! `Vehicle::derivative` over `LANES` states at once (structure of arrays): every operation of
//! the scalar path, in the same order, lane by lane, with its branches turned into selects, so
//! each lane's result has the scalar result's bits. Everything here is inlined into the two
//! compiled versions of the flow (`lanes::Isa`). The straight-ahead path runs alone when
//! every lane drives straight, the general one alone when none does, both (then selected)
//! when the lanes differ.

use super::super::lanewise::{F, LANES, M, all, any, clamp, lanes, select};
use super::super::params::GRAVITY;
use super::{COS, PSI, R, SIN, U, V, Vehicle, sin_cos_small};

/// `Input` per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputLanes {
    pub steer: F,
    pub traction: F,
    pub brake: F,
}

impl Vehicle {
    /// `derivative` of each lane.
    #[inline(always)]
    pub fn derivative_lanes(&self, x: &[F; 6], input: &InputLanes) -> [F; 6] {
        let straight: M = lanes(|l| {
            x[V][l] == 0.0 && x[R][l] == 0.0 && x[PSI][l] == 0.0 && input.steer[l] == 0.0
        });
        if all(straight) {
            return self.straight_lanes(&x[U], input);
        }
        let general = self.general_lanes(x, input);
        if !any(straight) {
            return general;
        }
        let fast = self.straight_lanes(&x[U], input);
        std::array::from_fn(|k| select(straight, fast[k], general[k]))
    }

    #[inline(always)]
    fn drag_and_commanded_accel_lanes(&self, u: &F, input: &InputLanes) -> (F, F) {
        let rolling_weight = self.rolling * self.mass * GRAVITY;
        let drag = lanes(|l| self.drag * u[l] * u[l].abs());
        let ax = lanes(|l| {
            let rolling_total = if u[l] > 0.0 { rolling_weight } else { 0.0 };
            let ax = (input.traction[l] - input.brake[l] - drag[l] - rolling_total) * self.inv_mass;
            if u[l] <= 0.0 { ax.max(0.0) } else { ax }
        });
        (drag, ax)
    }

    /// `straight_derivative` of each lane.
    #[inline(always)]
    fn straight_lanes(&self, u: &F, input: &InputLanes) -> [F; 6] {
        let (drag, ax) = self.drag_and_commanded_accel_lanes(u, input);
        let mut du = [0.0; LANES];
        for l in 0..LANES {
            let u = u[l];
            let ax = ax[l];
            let (traction, brake) = (input.traction[l], input.brake[l]);
            let front = (0.5 * (self.axle_load_front - self.transfer_longitudinal * ax)).max(0.0);
            let rear = (0.5 * (self.axle_load_rear + self.transfer_longitudinal * ax)).max(0.0);
            let brake_front = 0.5 * self.brake_front * brake;
            let brake_rear = 0.5 * (1.0 - self.brake_front) * brake;
            let rolling = if u > 0.0 { self.rolling } else { 0.0 };
            let grip_front = self.mu * front;
            let grip_rear = self.mu * rear;
            let fx_front = clamp(
                0.5 * traction - brake_front - rolling * front,
                -grip_front,
                grip_front,
            );
            let fx_rear = clamp(-brake_rear - rolling * rear, -grip_rear, grip_rear);
            let w = clamp((u - self.blend_start) * self.inv_blend_width, 0.0, 1.0);
            let force_x = fx_front + fx_front + fx_rear + fx_rear - drag[l];
            let dynamic = w * (force_x * self.inv_mass + 0.0);
            let mut du_l = if w > 0.0 { dynamic } else { 0.0 };
            let kinematic = du_l + (1.0 - w) * force_x * self.inv_mass;
            if w < 1.0 {
                du_l = kinematic;
            }
            du[l] = if u <= 0.0 && du_l < 0.0 { 0.0 } else { du_l };
        }
        [
            du,
            [0.0; LANES],
            [0.0; LANES],
            *u,
            [0.0; LANES],
            [0.0; LANES],
        ]
    }

    /// `general_derivative` of each lane.
    #[inline(always)]
    fn general_lanes(&self, x: &[F; 6], input: &InputLanes) -> [F; 6] {
        let (sd, cd) = sin_cos_lanes(&input.steer);
        let (drag, ax) = self.drag_and_commanded_accel_lanes(&x[U], input);
        let (sp, cp) = sin_cos_lanes(&x[PSI]);
        let mut out = [[0.0; LANES]; 6];
        for l in 0..LANES {
            let (u, v, r) = (x[U][l], x[V][l], x[R][l]);
            let (sd, cd, ax) = (sd[l], cd[l], ax[l]);
            let (traction, brake) = (input.traction[l], input.brake[l]);
            let ay = u * r;
            let front = self.axle_load_front - self.transfer_longitudinal * ax;
            let rear = self.axle_load_rear + self.transfer_longitudinal * ax;
            let dzf = self.transfer_lateral_front * ay;
            let dzr = self.transfer_lateral_rear * ay;
            let fz = [
                (0.5 * front - dzf).max(0.0),
                (0.5 * front + dzf).max(0.0),
                (0.5 * rear - dzr).max(0.0),
                (0.5 * rear + dzr).max(0.0),
            ];
            let brake_front = 0.5 * self.brake_front * brake;
            let brake_rear = 0.5 * (1.0 - self.brake_front) * brake;
            let rolling = if u > 0.0 { self.rolling } else { 0.0 };
            let mut fx = [
                0.5 * traction - brake_front - rolling * fz[0],
                0.5 * traction - brake_front - rolling * fz[1],
                -brake_rear - rolling * fz[2],
                -brake_rear - rolling * fz[3],
            ];
            let mut grip = [0.0; 4];
            for i in 0..4 {
                grip[i] = self.mu * fz[i];
                fx[i] = clamp(fx[i], -grip[i], grip[i]);
            }
            let w = clamp((u - self.blend_start) * self.inv_blend_width, 0.0, 1.0);
            let (tf, tr) = (self.half_track_front, self.half_track_rear);
            // The dynamic part, kept where the blend uses it.
            let (uf_l, uf_r) = (u - r * tf, u + r * tf);
            let (ur_l, ur_r) = (u - r * tr, u + r * tr);
            let vf = v + r * self.a;
            let vr = v - r * self.b;
            let mut fyb = [0.0; 4];
            let mut fxb = [0.0; 4];
            for (i, ub) in [(0, uf_l), (1, uf_r)] {
                let vx = cd * ub + sd * vf;
                let vy = -sd * ub + cd * vf;
                let ratio = vy / vx.max(self.min_wheel_speed);
                let tan_alpha = if vy == 0.0 { 0.0 } else { ratio };
                let cap = lateral_capacity(grip[i], fx[i]);
                let fy = fiala(tan_alpha, self.stiffness_front * fz[i], cap);
                fxb[i] = cd * fx[i] - sd * fy;
                fyb[i] = sd * fx[i] + cd * fy;
            }
            for (i, ub) in [(2, ur_l), (3, ur_r)] {
                let ratio = vr / ub.max(self.min_wheel_speed);
                let tan_alpha = if vr == 0.0 { 0.0 } else { ratio };
                let cap = lateral_capacity(grip[i], fx[i]);
                fxb[i] = fx[i];
                fyb[i] = fiala(tan_alpha, self.stiffness_rear * fz[i], cap);
            }
            let force_x = fxb[0] + fxb[1] + fxb[2] + fxb[3] - drag[l];
            let force_y = fyb[0] + fyb[1] + fyb[2] + fyb[3];
            let moment = self.a * (fyb[0] + fyb[1]) - self.b * (fyb[2] + fyb[3])
                + tf * (fxb[1] - fxb[0])
                + tr * (fxb[3] - fxb[2]);
            let dynamic = w > 0.0;
            let mut du = if dynamic {
                w * (force_x * self.inv_mass + v * r)
            } else {
                0.0
            };
            let mut dv = if dynamic {
                w * (force_y * self.inv_mass - u * r)
            } else {
                0.0
            };
            let mut dr = if dynamic {
                w * (moment * self.inv_yaw_inertia)
            } else {
                0.0
            };
            // The kinematic part.
            let k = 1.0 - w;
            let force_x = cd * (fx[0] + fx[1]) + fx[2] + fx[3] - drag[l];
            let r_kin = u * sd / (cd * self.wheelbase);
            let v_kin = self.b * r_kin;
            if w < 1.0 {
                du += k * force_x * self.inv_mass;
                dv += k * (v_kin - v) * self.inv_relaxation;
                dr += k * (r_kin - r) * self.inv_relaxation;
            }
            if u <= 0.0 && du < 0.0 {
                du = 0.0;
            }
            let (sp, cp) = (sp[l], cp[l]);
            out[U][l] = du;
            out[V][l] = dv;
            out[R][l] = dr;
            out[super::X][l] = u * cp - v * sp;
            out[super::Y][l] = u * sp + v * cp;
            out[PSI][l] = r;
        }
        out
    }
}

/// `tire::fiala_lateral` with its early returns as selects (the same result).
#[inline(always)]
fn fiala(tan_alpha: f64, stiffness: f64, capacity: f64) -> f64 {
    let z = stiffness * tan_alpha;
    let az = z.abs();
    let inv = 1.0 / capacity;
    let sliding = -capacity.copysign(tan_alpha);
    let brush = -(z - z * az * inv / 3.0 + z * z * z * inv * inv / 27.0);
    let force = if az >= 3.0 * capacity { sliding } else { brush };
    if capacity <= 0.0 || tan_alpha == 0.0 {
        0.0
    } else {
        force
    }
}

/// `tire::lateral_capacity` with the square root taken in every case (the same result).
#[inline(always)]
fn lateral_capacity(mu_fz: f64, fx: f64) -> f64 {
    let left = (mu_fz * mu_fz - fx * fx).max(0.0).sqrt();
    if fx == 0.0 { mu_fz } else { left }
}

/// `sin_cos_small` of each lane: the series in every lane, then the lanes at 0 and those
/// beyond 1 rad (never a steer angle) replaced as the scalar function does.
#[inline(always)]
pub fn sin_cos_lanes(x: &F) -> (F, F) {
    let mut s = [0.0; LANES];
    let mut c = [0.0; LANES];
    let mut wide = false;
    for l in 0..LANES {
        let x = x[l];
        let z = x * x;
        let mut sp = SIN[8];
        for &k in SIN[..8].iter().rev() {
            sp = k + z * sp;
        }
        let mut cp = COS[9];
        for &k in COS[..9].iter().rev() {
            cp = k + z * cp;
        }
        let zero = x == 0.0;
        s[l] = if zero { x } else { x + x * z * sp };
        c[l] = if zero { 1.0 } else { 1.0 + z * cp };
        wide |= x.abs() > 1.0;
    }
    if wide {
        for l in 0..LANES {
            if x[l].abs() > 1.0 {
                (s[l], c[l]) = sin_cos_small(x[l]);
            }
        }
    }
    (s, c)
}
