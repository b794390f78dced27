//! The fixed-step classical Runge-Kutta integrator on plain arrays (no allocation), and the
//! rule that its step divides the Markov time step exactly.
//!
//! `dt` must be a whole number of RK4 steps: a chain step of 2/3 s is 120 steps of 1/180 s.

/// How many RK4 steps make one chain step, and their exact length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Substeps {
    pub count: u32,
    /// `dt / count`, s.
    pub h: f64,
}

/// Relative tolerance within which `dt / step` must be a whole number.
const WHOLE_TOLERANCE: f64 = 1e-9;

/// Most RK4 steps in one chain step.
pub const MAX_SUBSTEPS: u32 = 10_000_000;

impl Substeps {
    /// The substeps of `dt` for a requested `step`; an error says why `step` does not divide
    /// `dt`. The returned `h` is `dt / count`, so the steps add up to `dt` exactly.
    pub fn dividing(dt: f64, step: f64) -> Result<Self, String> {
        if !(step.is_finite() && step > 0.0) {
            return Err(format!("the RK4 step is {step} s; it must be a number > 0"));
        }
        if step > dt * (1.0 + WHOLE_TOLERANCE) {
            return Err(format!(
                "the RK4 step ({step} s) is longer than the time step dt = {dt} s"
            ));
        }
        let ratio = dt / step;
        let count = ratio.round();
        if (ratio - count).abs() > WHOLE_TOLERANCE * ratio {
            return Err(format!(
                "the RK4 step ({step} s) does not divide dt = {dt} s: dt is {ratio:.6} steps; choose a step that divides dt exactly, e.g. {} s ({} steps)",
                dt / count.max(1.0),
                count.max(1.0)
            ));
        }
        if count > f64::from(MAX_SUBSTEPS) {
            return Err(format!(
                "dt = {dt} s is {count} RK4 steps of {step} s; at most {MAX_SUBSTEPS} are allowed"
            ));
        }
        let count = count as u32;
        Ok(Self {
            count,
            h: dt / f64::from(count),
        })
    }
}

/// One classical RK4 step of `dx/dt = f(t, x)` from `(t, x)` over `h`, in place.
#[inline]
pub fn rk4_step<const N: usize, F>(f: &F, t: f64, x: &mut [f64; N], h: f64)
where
    F: Fn(f64, &[f64; N]) -> [f64; N],
{
    let half = 0.5 * h;
    let k1 = f(t, x);
    let mut y = [0.0; N];
    for i in 0..N {
        y[i] = x[i] + half * k1[i];
    }
    let k2 = f(t + half, &y);
    for i in 0..N {
        y[i] = x[i] + half * k2[i];
    }
    let k3 = f(t + half, &y);
    for i in 0..N {
        y[i] = x[i] + h * k3[i];
    }
    let k4 = f(t + h, &y);
    let sixth = h / 6.0;
    for i in 0..N {
        x[i] += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_step_is_120_substeps() {
        let s = Substeps::dividing(2.0 / 3.0, 1.0 / 180.0).unwrap();
        assert_eq!(s.count, 120);
        assert_eq!(s.h * 120.0, 2.0 / 3.0);
        assert!(Substeps::dividing(0.5, 0.3).is_err());
        assert!(Substeps::dividing(0.5, 1.0).is_err());
        assert!(Substeps::dividing(0.5, 0.0).is_err());
    }

    #[test]
    fn fourth_order_on_a_harmonic_oscillator() {
        let f = |_t: f64, x: &[f64; 2]| [x[1], -x[0]];
        let run = |n: u32| {
            let mut x = [1.0, 0.0];
            let h = 1.0 / f64::from(n);
            for i in 0..n {
                rk4_step(&f, f64::from(i) * h, &mut x, h);
            }
            (x[0] - 1f64.cos()).abs()
        };
        let ratio = run(20) / run(40);
        assert!((ratio - 16.0).abs() < 1.0, "error ratio {ratio}");
    }
}
