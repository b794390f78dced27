//! The car's step batched over sample points: `LANES` points advance together through the
//! controller, the four-wheel model and RK4, as structure of arrays (`[F; 6]`, one array per
//! state variable). Each lane does the scalar path's operations in the same order, its
//! branches turned into selects, so a point's end state is the scalar one bit for bit (the
//! tests compare them); plain arrays, which the compiler vectorises.
//!
//! A lane that comes to rest and is held stops where the scalar loop breaks: its state is kept
//! while the others go on. Over a batch the lanes take the points in turn
//! (`step_batch_lanes_observed`), a lane that has finished its point taking the next.

#![allow(clippy::needless_range_loop)] // lane `l` of several parallel arrays at once

use super::Agv;
use super::lanewise::{F, Isa, LANES, M, any, lanes, select};
use super::observer::{Observer, Unobserved};
use super::vehicle::{R, U, V};
use crate::system::SampleBatch;

impl Agv {
    /// `dx/dt` of each lane under the controller, its decision shown to `observer` in the
    /// lanes of `shown`: the controller and the vehicle, inlined into one function per
    /// instruction set.
    #[inline(always)]
    fn flow_lanes<O: Observer>(
        &self,
        isa: Isa,
        x: &[F; 6],
        delivery: f64,
        shown: M,
        observer: &O,
    ) -> [F; 6] {
        match isa {
            Isa::Baseline => self.flow_lanes_baseline(x, delivery, shown, observer),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Isa::detect` gives `Avx` only where the CPU has AVX.
            Isa::Avx => unsafe { self.flow_lanes_avx(x, delivery, shown, observer) },
        }
    }

    #[inline(never)]
    fn flow_lanes_baseline<O: Observer>(
        &self,
        x: &[F; 6],
        delivery: f64,
        shown: M,
        observer: &O,
    ) -> [F; 6] {
        self.flow_lanes_inline(x, delivery, shown, observer)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[inline(never)]
    fn flow_lanes_avx<O: Observer>(
        &self,
        x: &[F; 6],
        delivery: f64,
        shown: M,
        observer: &O,
    ) -> [F; 6] {
        self.flow_lanes_inline(x, delivery, shown, observer)
    }

    #[inline(always)]
    fn flow_lanes_inline<O: Observer>(
        &self,
        x: &[F; 6],
        delivery: f64,
        shown: M,
        observer: &O,
    ) -> [F; 6] {
        let d = self.controller.decide_lanes(&self.vehicle, x, delivery);
        if O::SEES {
            observer.saw_lanes(self, x, &d, shown);
        }
        self.vehicle.derivative_lanes(x, &d.input)
    }

    /// One RK4 step of `h`, as `rk4_step` takes it, then the stop rule, in the lanes of `live`
    /// (the others are left as they are).
    #[inline(always)]
    fn rk4_step_lanes<O: Observer>(
        &self,
        isa: Isa,
        x: &mut [F; 6],
        h: f64,
        delivery: f64,
        live: M,
        observer: &O,
    ) {
        let half = 0.5 * h;
        let sixth = h / 6.0;
        let k1 = self.flow_lanes(isa, x, delivery, live, observer);
        let y: [F; 6] = std::array::from_fn(|i| lanes(|l| x[i][l] + half * k1[i][l]));
        let k2 = self.flow_lanes(isa, &y, delivery, live, observer);
        let y: [F; 6] = std::array::from_fn(|i| lanes(|l| x[i][l] + half * k2[i][l]));
        let k3 = self.flow_lanes(isa, &y, delivery, live, observer);
        let y: [F; 6] = std::array::from_fn(|i| lanes(|l| x[i][l] + h * k3[i][l]));
        let k4 = self.flow_lanes(isa, &y, delivery, live, observer);
        for i in 0..6 {
            let next = lanes(|l| {
                let step = x[i][l] + sixth * (k1[i][l] + 2.0 * (k2[i][l] + k3[i][l]) + k4[i][l]);
                if i == U && step < 0.0 { 0.0 } else { step }
            });
            x[i] = select(live, next, x[i]);
        }
    }

    /// The lanes of `live` at rest and held after a step, where the scalar loop stops: the
    /// state is a fixed point of the flow (evaluated, as the scalar test does, only where `u`,
    /// `v` and `r` are zero).
    #[inline(always)]
    fn held_lanes<O: Observer>(
        &self,
        isa: Isa,
        x: &[F; 6],
        delivery: f64,
        live: M,
        observer: &O,
    ) -> M {
        let resting: M = lanes(|l| live[l] && x[U][l] == 0.0 && x[V][l] == 0.0 && x[R][l] == 0.0);
        if !any(resting) {
            return [false; LANES];
        }
        let d = self.flow_lanes(isa, x, delivery, resting, observer);
        lanes(|l| resting[l] && (0..6).all(|i| d[i][l] == 0.0))
    }

    /// The RK4 steps `advance` takes over `duration`, and their length.
    #[inline]
    fn substeps(&self, duration: f64) -> (u32, f64) {
        let count = (duration / self.step).round().max(1.0);
        (count as u32, duration / count)
    }

    /// `System::step_batch`: every point of the batch advanced by `dt` in lanes.
    pub fn step_batch_lanes(&self, dt: f64, batch: &mut SampleBatch, components: &[u32]) {
        self.step_batch_lanes_observed(Isa::detect(), dt, batch, components, &Unobserved);
    }

    /// `step_batch_lanes`, showing `observer` every decision of every point, as
    /// `advance_observed` shows them point by point.
    ///
    /// The lanes form a queue over the batch's points: a lane whose point has come to rest or
    /// taken all its steps hands its end state back and takes the next point, so no lane idles
    /// while points remain (points that brake to a stop after different numbers of steps would
    /// otherwise hold their group until the last of them stops). Each point sees the scalar
    /// operations whatever lane it runs in, so the end states do not depend on the order.
    pub(crate) fn step_batch_lanes_observed<O: Observer>(
        &self,
        isa: Isa,
        dt: f64,
        batch: &mut SampleBatch,
        components: &[u32],
        observer: &O,
    ) {
        let delivery = self.brake.delivery(components);
        let n = batch.lanes;
        if n == 0 {
            return;
        }
        let (count, h) = self.substeps(dt);
        let order = self.order;
        let load = |x: &mut [F; 6], l: usize, i: usize, state: &[f64]| {
            for (k, &d) in order.iter().enumerate() {
                x[k][l] = state[d * n + i];
            }
        };
        // Lanes without a point hold a copy of the first one and are never live.
        let mut x = [[0.0; LANES]; 6];
        let mut point: [Option<usize>; LANES] = [None; LANES];
        let mut left = [count; LANES];
        for l in 0..LANES {
            load(&mut x, l, l.min(n - 1), &batch.state);
            if l < n {
                point[l] = Some(l);
            }
        }
        let mut next = LANES.min(n);
        loop {
            let live: M = lanes(|l| point[l].is_some());
            if !any(live) {
                break;
            }
            self.rk4_step_lanes(isa, &mut x, h, delivery, live, observer);
            let held = self.held_lanes(isa, &x, delivery, live, observer);
            for l in 0..LANES {
                let Some(i) = point[l] else { continue };
                left[l] -= 1;
                if held[l] || left[l] == 0 {
                    for (k, &d) in order.iter().enumerate() {
                        batch.state[d * n + i] = x[k][l];
                    }
                    point[l] = (next < n).then_some(next);
                    if next < n {
                        load(&mut x, l, next, &batch.state);
                        left[l] = count;
                        next += 1;
                    }
                }
            }
        }
    }
}

/// The lanes against the scalar step: straight and lateral states, speeds across the
/// low-speed blend and at rest, every brake delivery, fixed and time-gap thresholds; lanes in
/// different modes that each cross a threshold within the step and lanes that stop after
/// different numbers of RK4 steps; a batch of 1 to 16 points in another variable order: every
/// end state bit for bit, with every instruction set the CPU runs (baseline and AVX).
#[cfg(test)]
mod tests {
    use super::super::controller::ControllerParams;
    use super::super::params::VehicleParams;
    use super::super::vehicle::{PSI, State, X, Y};
    use super::super::{BrakeModel, DEFAULT_STEP};
    use super::*;
    use crate::system::step_each;

    fn car(controller: ControllerParams) -> Agv {
        let brake = BrakeModel {
            component: Some(0),
            delivery: vec![1.0, 0.5, 0.25, 0.0],
        };
        Agv::new(
            VehicleParams::lincoln_mks_2009().unwrap(),
            controller,
            brake,
            DEFAULT_STEP,
        )
        .unwrap()
    }

    /// A seeded stream of numbers in [0, 1).
    fn stream(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The four states as one batch through the lanes against `advance` on each, bit for bit,
    /// with every instruction set the CPU runs, in brake state `component`.
    fn assert_lanes_match(agv: &Agv, states: &[State; LANES], dt: f64, component: u32) {
        let delivery = agv.brake.delivery(&[component]);
        for isa in Isa::available() {
            let mut batch = SampleBatch::new(6, 0, LANES);
            for (l, s) in states.iter().enumerate() {
                for (k, &d) in agv.order.iter().enumerate() {
                    batch.set(d, l, s[k]);
                }
            }
            agv.step_batch_lanes_observed(isa, dt, &mut batch, &[component], &Unobserved);
            for (l, s) in states.iter().enumerate() {
                let mut scalar = *s;
                agv.advance(&mut scalar, dt, delivery);
                let batched: State = std::array::from_fn(|k| batch.get(agv.order[k], l));
                assert_eq!(
                    scalar.map(f64::to_bits),
                    batched.map(f64::to_bits),
                    "{isa:?} lane {l} from {s:?}: scalar {scalar:?}, lanes {batched:?}"
                );
            }
        }
    }

    /// Straight and lateral states, speeds across the low-speed blend and at rest, clearances
    /// in every mode, every brake delivery, fixed and time-gap thresholds.
    #[test]
    fn lanes_give_the_scalar_end_states() {
        for design in [
            ControllerParams::paper_baseline(),
            ControllerParams::paper_modified().with_time_gap_thresholds(),
        ] {
            let agv = car(design);
            let mut next = stream(11);
            for round in 0..300 {
                let states: [State; LANES] = std::array::from_fn(|_| {
                    let lateral = round % 3 != 0 && next() < 0.7;
                    let u = match (next() * 5.0) as u32 {
                        0 => 0.0,
                        1 => next() * 1.5,
                        _ => next() * 25.0,
                    };
                    let mut s = [u, 0.0, 0.0, 500.0 - next() * 140.0, 0.0, 0.0];
                    if lateral {
                        s[V] = (next() - 0.5) * 0.6;
                        s[R] = (next() - 0.5) * 0.4;
                        s[Y] = (next() - 0.5) * 3.0;
                        s[PSI] = (next() - 0.5) * 0.3;
                    }
                    s
                });
                assert_lanes_match(&agv, &states, 2.0 / 3.0, (round % 4) as u32);
            }
        }
    }

    /// Lanes in different modes, each crossing a braking threshold within the step, and lanes
    /// that come to rest at different times while the others still move.
    #[test]
    fn lanes_switching_modes_and_stopping_apart_match_the_scalar_path() {
        let agv = car(ControllerParams::paper_baseline());
        let p = agv.controller.params;
        let mode = |s: &State| agv.controller.mode_at(s[U], p.target_x - s[X]);
        // Clearances just outside the sensor range and the two braking thresholds, at 15 m/s:
        // within 2/3 s each lane moves on by about 10 m, into the next mode.
        let states: [State; LANES] = [
            [15.0, 0.0, 0.0, p.target_x - 101.0, 0.0, 0.0],
            [15.0, 0.0, 0.0, p.target_x - 25.0, 0.0, 0.0],
            [12.0, 0.0, 0.0, p.target_x - 14.0, 0.1, 0.02],
            [15.0, 0.0, 0.0, p.target_x - 150.0, 0.0, 0.0],
        ];
        let before = states.map(|s| mode(&s));
        let mut after = states;
        for s in &mut after {
            agv.advance(s, 2.0 / 3.0, 1.0);
        }
        let after_modes = after.map(|s| mode(&s));
        assert!(
            (0..3).all(|l| before[l] != after_modes[l]),
            "{before:?} -> {after_modes:?}"
        );
        assert!(before[0] != before[1] && before[1] != before[2]);
        assert_lanes_match(&agv, &states, 2.0 / 3.0, 0);

        // Strong braking from different low speeds: the lanes stop after different numbers of
        // RK4 steps (one is at rest from the start).
        let slow: [State; LANES] =
            [0.4, 1.5, 3.0, 0.0].map(|u| [u, 0.0, 0.0, p.target_x - 3.0, 0.0, 0.0]);
        assert_lanes_match(&agv, &slow, 2.0 / 3.0, 0);
        assert_lanes_match(&agv, &slow, 2.0 / 3.0, 2);
        let mut stops = slow;
        for s in &mut stops {
            agv.advance(s, 2.0 / 3.0, 1.0);
        }
        assert!(stops[..3].iter().all(|s| s[U] == 0.0), "{stops:?}");
    }

    /// `step_batch` against `step_each` on a batch whose size is not a multiple of the lanes,
    /// with the variables in another order than the system's.
    #[test]
    fn the_batched_step_gives_the_one_by_one_step() {
        let mut agv = car(ControllerParams::paper_baseline().with_time_gap_thresholds());
        // Scenario order psi, y, x, r, v, u: the system's state k is variable order[k].
        agv.order = [5, 4, 3, 2, 1, 0];
        let mut next = stream(5);
        for n in [1, 3, 4, 7, 16] {
            let mut batch = SampleBatch::new(6, 0, n);
            for i in 0..n {
                let lateral = i % 2 == 1;
                let s = [
                    next() * 20.0,
                    if lateral { 0.2 } else { 0.0 },
                    if lateral { -0.1 } else { 0.0 },
                    500.0 - next() * 120.0,
                    if lateral { 0.5 } else { 0.0 },
                    0.0,
                ];
                for k in 0..6 {
                    batch.set(agv.order[k], i, s[k]);
                }
            }
            for isa in Isa::available() {
                let mut batch = batch.clone();
                let mut one_by_one = batch.clone();
                for component in 0..4 {
                    agv.step_batch_lanes_observed(
                        isa,
                        2.0 / 3.0,
                        &mut batch,
                        &[component],
                        &Unobserved,
                    );
                    step_each(&agv, 2.0 / 3.0, &mut one_by_one, &[component]);
                    assert_eq!(
                        batch.state.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                        one_by_one
                            .state
                            .iter()
                            .map(|x| x.to_bits())
                            .collect::<Vec<_>>(),
                        "{isa:?}, {n} points, brake state {component}"
                    );
                }
            }
        }
    }
}
