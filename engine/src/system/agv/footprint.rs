//! The car's footprints (see `system::footprint`): per cell, the controller modes its sample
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
use super::controller::lanes::DecisionLanes;
use super::controller::{ControllerParams, Decision, Mode, Tuning, commanded_force};
use super::lanewise::{F, Isa, LANES, M, any, lanes};
use super::observer::Observer;
use super::threshold::Threshold;
use super::vehicle::{PSI, R, State, U, V, Y};
use crate::system::footprint::{EditReach, Footprint, Span};
use crate::system::{SampleBatch, Stepping};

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

    /// `saw` of every lane of `shown` at once: the tests of `saw` lane by lane in plain loops
    /// without branches (which the compiler vectorises), each span's lane values reduced
    /// pairwise and then joined, and the marks or-ed as masks, which gives the footprint
    /// `saw` gives since joining is free of order (values are finite, −0 read as +0). The
    /// force test is the lane's `pulls`, the same force `commanded_force` gives (the lanes
    /// compute it with the same operations).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // lane `l` of several arrays at once
    fn saw_lanes(&self, agv: &Agv, x: &[F; 6], d: &DecisionLanes, shown: M) {
        let (u, c) = (&x[U], &d.clearance);
        let mut clearance_lo = [f64::INFINITY; LANES];
        let mut clearance_hi = [f64::NEG_INFINITY; LANES];
        let mut per_speed_lo = [f64::INFINITY; LANES];
        let mut per_speed_hi = [f64::NEG_INFINITY; LANES];
        let mut marks = [0u64; LANES];
        let mode_marks = Mode::ALL.map(mode_mark);
        let [tracking, following, light, strong] = mode_marks;
        for l in 0..LANES {
            let (u, c) = (u[l], c[l]);
            let regular = u.is_finite() & c.is_finite() & (u >= 0.0);
            let seen = shown[l] & regular;
            let v = c + 0.0;
            clearance_lo[l] = if seen { v } else { f64::INFINITY };
            clearance_hi[l] = if seen { v } else { f64::NEG_INFINITY };
            let moving = seen & (u > 0.0);
            let q = c / u;
            let tiny = (u < TINY) | ((q != 0.0) & (q.abs() < TINY));
            let counted = moving & !tiny;
            let q = q + 0.0;
            per_speed_lo[l] = if counted { q } else { f64::INFINITY };
            per_speed_hi[l] = if counted { q } else { f64::NEG_INFINITY };
            let irregular = !regular | (moving & tiny);
            let mode = if d.strong[l] {
                strong
            } else if d.light[l] {
                light
            } else if d.within_range[l] {
                following
            } else {
                tracking
            };
            let lane = mode
                | if irregular { IRREGULAR } else { 0 }
                | if d.pulls[l] { 0 } else { BRAKING }
                | if d.centred[l] { 0 } else { STEERING };
            marks[l] = if shown[l] { lane } else { 0 };
        }
        // Comparisons rather than `f64::min`: no NaN can be among these values.
        const _: () = assert!(LANES == 4, "the reductions below take four lanes");
        let lower = |a: f64, b: f64| if a < b { a } else { b };
        let upper = |a: f64, b: f64| if a > b { a } else { b };
        let least = |v: [f64; LANES]| lower(lower(v[0], v[1]), lower(v[2], v[3]));
        let most = |v: [f64; LANES]| upper(upper(v[0], v[1]), upper(v[2], v[3]));
        let mut f = self.0.get();
        f.marks |= (marks[0] | marks[1]) | (marks[2] | marks[3]);
        f.spans[CLEARANCE].join(&Span {
            lo: least(clearance_lo),
            hi: most(clearance_hi),
        });
        f.spans[CLEARANCE_PER_SPEED].join(&Span {
            lo: least(per_speed_lo),
            hi: most(per_speed_hi),
        });
        let follows: M = lanes(|l| shown[l] & !d.strong[l] & !d.light[l] & d.within_range[l]);
        if any(follows) {
            for l in 0..LANES {
                if follows[l] {
                    let (a, b) = saturated_time_gaps(&agv.controller.params, u[l], c[l]);
                    f.spans[SATURATED_TIME_GAPS].join(&Span { lo: b, hi: a });
                }
            }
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

/// `System::step` over a batch, recording the footprint of all its points: in lanes, or point
/// by point as `stepping` says. A footprint is a union of what each decision showed
/// (bits or-ed, spans widened), so the order of the decisions does not change it.
pub fn step_batch_traced(
    agv: &Agv,
    dt: f64,
    batch: &mut SampleBatch,
    components: &[u32],
    footprint: &mut Footprint,
    stepping: Stepping,
) {
    let recorder = Recorder(Slot::new(*footprint));
    if stepping == Stepping::Batched {
        agv.step_batch_lanes_observed(Isa::detect(), dt, batch, components, &recorder);
        *footprint = recorder.0.get();
        return;
    }
    step_batch_traced_each(agv, dt, batch, &recorder, components);
    *footprint = recorder.0.get();
}

/// `step_batch_traced` point by point.
fn step_batch_traced_each(
    agv: &Agv,
    dt: f64,
    batch: &mut SampleBatch,
    recorder: &Recorder,
    components: &[u32],
) {
    let delivery = agv.brake.delivery(components);
    for i in 0..batch.lanes {
        let mut x: State = [0.0; 6];
        for (slot, &d) in x.iter_mut().zip(&agv.order) {
            *slot = batch.get(d, i);
        }
        agv.advance_observed(&mut x, dt, delivery, recorder);
        for (&value, &d) in x.iter().zip(&agv.order) {
            batch.set(d, i, value);
        }
    }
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

/// The footprint the lanes record against the one recorded point by point, bit for bit, on
/// batches of 1 to 33 points that stop at different times, and the reach of each kind of edit.
#[cfg(test)]
mod tests {
    use super::super::controller::ControllerParams;
    use super::super::params::VehicleParams;
    use super::super::vehicle::X;
    use super::super::{BrakeModel, DEFAULT_STEP};
    use super::*;

    fn bits(f: &Footprint) -> (u64, [[u64; 2]; 3]) {
        (f.marks, f.spans.map(|s| [s.lo.to_bits(), s.hi.to_bits()]))
    }

    /// The lanes' queue over a batch against the points one by one: the same end states and
    /// the same footprint, bit for bit, on batches mixing straight and lateral points, every
    /// controller mode, and points that come to rest after different numbers of steps (so the
    /// lanes take new points at different times).
    #[test]
    fn lanes_record_the_footprint_of_the_points_one_by_one() {
        let mut seed = 3u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for design in [
            ControllerParams::paper_baseline(),
            ControllerParams::paper_modified().with_time_gap_thresholds(),
        ] {
            let brake = BrakeModel {
                component: Some(0),
                delivery: vec![1.0, 0.5, 0.25],
            };
            let agv = Agv::new(
                VehicleParams::lincoln_mks_2009().unwrap(),
                design,
                brake,
                DEFAULT_STEP,
            )
            .unwrap();
            let target = agv.controller.params.target_x;
            for (round, n) in [1, 2, 3, 4, 5, 7, 9, 16, 33].into_iter().enumerate() {
                let mut batch = SampleBatch::new(6, 0, n);
                for i in 0..n {
                    let near = next() < 0.5;
                    let mut s: State = if near {
                        // Slow and close: brakes to rest within the step, at a time of its own.
                        [
                            next() * 3.0,
                            0.0,
                            0.0,
                            target - 1.0 - next() * 8.0,
                            0.0,
                            0.0,
                        ]
                    } else {
                        [next() * 25.0, 0.0, 0.0, target - next() * 160.0, 0.0, 0.0]
                    };
                    if round % 2 == 1 && next() < 0.5 {
                        s[Y] = (next() - 0.5) * 2.0;
                        s[V] = (next() - 0.5) * 0.2;
                    }
                    if i == 0 {
                        s[U] = 0.0; // at rest from the start
                        s[X] = target - 4.0;
                    }
                    for (k, &d) in agv.order.iter().enumerate() {
                        batch.set(d, i, s[k]);
                    }
                }
                for (component, isa) in
                    (0..3).flat_map(|c| Isa::available().into_iter().map(move |i| (c, i)))
                {
                    let mut lanes = batch.clone();
                    let mut each = batch.clone();
                    let recorder = Recorder(Slot::new(Footprint::default()));
                    agv.step_batch_lanes_observed(
                        isa,
                        2.0 / 3.0,
                        &mut lanes,
                        &[component],
                        &recorder,
                    );
                    let from_lanes = recorder.0.get();
                    let recorder = Recorder(Slot::new(Footprint::default()));
                    step_batch_traced_each(&agv, 2.0 / 3.0, &mut each, &recorder, &[component]);
                    let from_each = recorder.0.get();
                    let states =
                        |b: &SampleBatch| b.state.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(
                        states(&lanes),
                        states(&each),
                        "{n} points, brake state {component}"
                    );
                    assert_eq!(
                        bits(&from_lanes),
                        bits(&from_each),
                        "{n} points, brake state {component}"
                    );
                    assert!(from_each.marks != 0);
                }
            }
        }
    }
}
