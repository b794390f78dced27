//! The car's footprints (see `map::footprint`): per cell, the controller modes its sample
//! points visited, whether a brake force was asked for, whether the lane keeper steered, and
//! the clearances `c` and clearances per unit of forward speed `c / u` at which the guards of
//! the state machine were evaluated, over every RK4 stage of the step.
//!
//! Every parameter of the controller enters the step through one decision, so an edit leaves a
//! trajectory alone when every decision it enters came out the same:
//!
//! * a braking threshold: `c < threshold(u)` at every evaluation; for a distance `d → d'`
//!   no evaluated `c` lies in `[min, max)` of the two; for a time gap `g → g'` every evaluated
//!   `c / u` lies below both gaps or above both (with a relative margin of 1e-9 that covers
//!   the rounding of `g·u` and of `c / u`);
//! * the sensor range: `c <= range` likewise, on `(min, max]`;
//! * the following law's gap gain and standstill gap: only in vehicle following; its
//!   `time_gap` `h` only at a following evaluation where the law is not saturated (the gap
//!   law `(−u + λ(c − s0 − h u)) / h` above the speed law or the largest acceleration, or
//!   below the comfort deceleration, at the old `h` and at the new one: the gap law is
//!   monotone in `h`, so each evaluation has an interval of `h` around the old one on which
//!   the asked acceleration does not change, and the cell keeps the intersection of them,
//!   shrunk by margins far above the rounding of the law);
//!   the speed law (speed limit, speed gain, largest acceleration, comfort deceleration): only
//!   in lane tracking and following; a braking deceleration: only in its braking mode;
//! * a brake state's delivered fraction: only where that state holds and a brake force was
//!   asked for;
//! * the LQR weights: only where the lane keeper steered (off the lane centre or not straight);
//! * anything else (the vehicle, the RK4 step, the target position, which component is the
//!   brake): every cell.
//!
//! A state that is not finite or drives backwards (`u < 0`) is marked irregular and every
//! threshold edit reaches it.

use std::cell::Cell as Slot;

use super::Agv;
use super::controller::{ControllerParams, Decision, Mode, Tuning, commanded_force};
use super::threshold::Threshold;
use super::vehicle::{PSI, R, State, U, V, Y};
use crate::map::footprint::{EditReach, Footprint, Span};
use crate::system::SampleBatch;

/// Mark of each controller mode visited: bits 0 to 3 in `Mode::ALL` order.
pub fn mode_mark(mode: Mode) -> u64 {
    1 << Mode::ALL.iter().position(|&m| m == mode).unwrap_or(0)
}

/// A brake force was asked for (the delivered fraction was used).
pub const BRAKING: u64 = 1 << 4;
/// The lane keeper steered (its gains were used).
pub const STEERING: u64 = 1 << 5;
/// A state was not finite or had `u < 0`.
pub const IRREGULAR: u64 = 1 << 6;

/// Span of the clearances `c`, m.
pub const CLEARANCE: usize = 0;
/// Span of `c / u` over evaluations with `u > 0`, s.
pub const CLEARANCE_PER_SPEED: usize = 1;

/// Time gaps `h` of the following law at which every following evaluation stays saturated
/// as it was, kept inverted (`lo` the largest such `h`, `hi` the least) so that joining two
/// footprints intersects the intervals; an empty span allows every `h`.
pub const SATURATED_TIME_GAPS: usize = 2;

/// Relative margin of the time-gap comparison.
const GAP_MARGIN: f64 = 1e-9;

/// Below this a speed or a ratio is too close to the subnormal range for the rounding bound.
const TINY: f64 = 1e-300;

/// Something shown every decision of the controller along a step.
pub trait Observer {
    fn saw(&self, agv: &Agv, state: &State, decision: &Decision);
}

/// Shown nothing: the plain step.
pub struct Unobserved;

impl Observer for Unobserved {
    #[inline(always)]
    fn saw(&self, _: &Agv, _: &State, _: &Decision) {}
}

/// Records a footprint.
struct Recorder(Slot<Footprint>);

impl Observer for Recorder {
    #[inline]
    fn saw(&self, agv: &Agv, x: &State, d: &Decision) {
        let mut f = self.0.get();
        f.marks |= mode_mark(d.mode);
        let u = x[U];
        let c = d.clearance;
        if !(u.is_finite() && c.is_finite()) || u < 0.0 {
            f.marks |= IRREGULAR;
        } else {
            f.spans[CLEARANCE].see(c);
            if u > 0.0 {
                let q = c / u;
                if u < TINY || (q != 0.0 && q.abs() < TINY) {
                    f.marks |= IRREGULAR;
                } else {
                    f.spans[CLEARANCE_PER_SPEED].see(q);
                }
            }
        }
        // The same test `longitudinal_forces` makes before it applies the delivered fraction.
        let force = commanded_force(&agv.vehicle, d.accel, u);
        if force.is_nan() || force < 0.0 {
            f.marks |= BRAKING;
        }
        if !(x[Y] == 0.0 && x[PSI] == 0.0 && x[V] == 0.0 && x[R] == 0.0) {
            f.marks |= STEERING;
        }
        if d.mode == Mode::Following {
            let (a, b) = saturated_time_gaps(&agv.controller.params, u, c);
            f.spans[SATURATED_TIME_GAPS].join(&Span { lo: b, hi: a });
        }
        self.0.set(f);
    }
}

/// No time gap: the interval `saturated_time_gaps` gives when the law is not saturated.
const NO_GAPS: (f64, f64) = (f64::INFINITY, f64::NEG_INFINITY);

/// The interval of time gaps `h` around the design's on which the following law, evaluated
/// at speed `u` and clearance `c`, gives the acceleration it gives now: where the gap law
/// `g(h) = k / h − λu` (`k = −u + λ(c − s0)`) stays at or above `min(speed law, largest
/// acceleration)`, or at or below minus the comfort deceleration, as it is now. The bounds
/// are met with an absolute margin of 1e-9 times the size of the terms (the rounding of `g`
/// is about 1e-16 of it) and shrunk by a relative 1e-9; `NO_GAPS` when the law is not
/// saturated or the margins cannot be met.
fn saturated_time_gaps(p: &ControllerParams, u: f64, c: f64) -> (f64, f64) {
    let t = &p.tuning;
    let (lambda, s0, h0) = (t.follow_gap_gain, t.standstill_gap, p.time_gap);
    if !(u.is_finite() && c.is_finite()) {
        return NO_GAPS;
    }
    let hold = t.speed_gain * (p.speed_limit - u);
    let top = hold.min(t.accel_max);
    let bottom = -t.comfort_decel;
    // As `Controller::accel` computes it.
    let g0 = (-u + lambda * (c - s0 - h0 * u)) / h0;
    let k = -u + lambda * (c - s0);
    let scale = u.abs() + lambda * (c.abs() + s0) + top.abs() + bottom.abs() + 1.0;
    if k.abs() < 1e-6 * scale {
        return NO_GAPS;
    }
    let pad = 1e-9 * scale;
    // h > 0 with k / h >= m, or with k / h <= m.
    let at_least = |m: f64| -> (f64, f64) {
        match (k > 0.0, m > 0.0) {
            (true, false) => (0.0, f64::INFINITY),
            (true, true) => (0.0, k / m),
            (false, false) if m < 0.0 => (k / m, f64::INFINITY),
            (false, _) => NO_GAPS,
        }
    };
    let at_most = |m: f64| -> (f64, f64) {
        match (k > 0.0, m > 0.0) {
            (true, true) => (k / m, f64::INFINITY),
            (true, false) => NO_GAPS,
            (false, false) if m < 0.0 => (0.0, k / m),
            (false, _) => (0.0, f64::INFINITY),
        }
    };
    let (a, b) = if g0 >= top {
        at_least(top + pad + lambda * u)
    } else if g0 <= bottom {
        at_most(bottom - pad + lambda * u)
    } else {
        return NO_GAPS;
    };
    let (a, b) = (a * (1.0 + GAP_MARGIN), b * (1.0 - GAP_MARGIN));
    if a < h0 && h0 < b { (a, b) } else { NO_GAPS }
}

/// `System::step` point by point over a batch, recording the footprint of all its points.
pub fn step_batch_traced(
    agv: &Agv,
    dt: f64,
    batch: &mut SampleBatch,
    components: &[u32],
    footprint: &mut Footprint,
) {
    let recorder = Recorder(Slot::new(*footprint));
    let delivery = agv.brake.delivery(components);
    for i in 0..batch.lanes {
        let mut x: State = [0.0; 6];
        for (slot, &d) in x.iter_mut().zip(&agv.order) {
            *slot = batch.get(d, i);
        }
        agv.advance_observed(&mut x, dt, delivery, &recorder);
        for (&value, &d) in x.iter().zip(&agv.order) {
            batch.set(d, i, value);
        }
    }
    *footprint = recorder.0.get();
}

/// Which footprints the edit from `before` to `after` reaches; `None` when it may reach every
/// cell.
pub fn edit_reach(before: &Agv, after: &Agv) -> Option<EditReach> {
    if before.vehicle.params != after.vehicle.params
        || before.step != after.step
        || before.order != after.order
        || before.brake.component != after.brake.component
        || before.brake.delivery.len() != after.brake.delivery.len()
    {
        return None;
    }
    let (p, q) = (&before.controller.params, &after.controller.params);
    if p.target_x != q.target_x {
        return None;
    }
    let modes = mode_marks(p, q);
    // A changed time gap reaches the following evaluations it moves out of saturation.
    let time_gap = (p.time_gap != q.time_gap).then_some(q.time_gap);
    let steering = p.tuning.lqr != q.tuning.lqr;
    let thresholds = [
        (p.light_brake, q.light_brake),
        (p.strong_brake, q.strong_brake),
    ];
    let sensor = (p.sensor_range, q.sensor_range);
    let brake = before.brake.component;
    let delivery: Vec<bool> = before
        .brake
        .delivery
        .iter()
        .zip(&after.brake.delivery)
        .map(|(a, b)| a.to_bits() != b.to_bits())
        .collect();
    Some(Box::new(move |f: &Footprint, components: &[u32]| {
        if f.marks & modes != 0 || (steering && f.marks & STEERING != 0) {
            return true;
        }
        if let Some(h) = time_gap
            && f.marks & mode_mark(Mode::Following) != 0
        {
            // Inverted: `hi` is the least time gap allowed, `lo` the largest.
            let allowed = f.spans[SATURATED_TIME_GAPS];
            if f.marks & IRREGULAR != 0 || !(allowed.hi < h && h < allowed.lo) {
                return true;
            }
        }
        if let Some(m) = brake
            && f.marks & BRAKING != 0
            && components
                .get(m)
                .is_none_or(|&s| delivery.get(s as usize).copied().unwrap_or(true))
        {
            return true;
        }
        let guards_same = thresholds.iter().all(|&(a, b)| threshold_same(f, a, b))
            && (sensor.0 == sensor.1
                || (f.marks & IRREGULAR == 0
                    && f.spans[CLEARANCE]
                        .misses_open_closed(sensor.0.min(sensor.1), sensor.0.max(sensor.1))));
        !guards_same
    }))
}

/// The modes in which a changed speed or gap law or braking deceleration acts.
fn mode_marks(p: &ControllerParams, q: &ControllerParams) -> u64 {
    let (s, t): (&Tuning, &Tuning) = (&p.tuning, &q.tuning);
    let mut marks = 0;
    if p.speed_limit != q.speed_limit
        || s.speed_gain != t.speed_gain
        || s.accel_max != t.accel_max
        || s.comfort_decel != t.comfort_decel
    {
        marks |= mode_mark(Mode::LaneTracking) | mode_mark(Mode::Following);
    }
    if s.follow_gap_gain != t.follow_gap_gain || s.standstill_gap != t.standstill_gap {
        marks |= mode_mark(Mode::Following);
    }
    if p.light_brake_decel != q.light_brake_decel {
        marks |= mode_mark(Mode::LightBrake);
    }
    if p.strong_brake_decel != q.strong_brake_decel {
        marks |= mode_mark(Mode::StrongBrake);
    }
    marks
}

/// Whether `c < threshold(u)` came out the same under `a` and `b` at every evaluation the
/// footprint covers.
fn threshold_same(f: &Footprint, a: Threshold, b: Threshold) -> bool {
    if a == b {
        return true;
    }
    if f.marks & IRREGULAR != 0 {
        return false;
    }
    match (a, b) {
        (Threshold::Distance(a), Threshold::Distance(b)) => {
            f.spans[CLEARANCE].misses_half_open(a.min(b), a.max(b))
        }
        (Threshold::TimeGap(a), Threshold::TimeGap(b)) => {
            let (lo, hi) = (a.min(b), a.max(b));
            if !(lo > 0.0 && hi.is_finite()) {
                return false;
            }
            let s: Span = f.spans[CLEARANCE_PER_SPEED];
            s.is_empty() || s.hi < lo * (1.0 - GAP_MARGIN) || s.lo > hi * (1.0 + GAP_MARGIN)
        }
        _ => false,
    }
}
