//! Lane-keeping LQR: the linear single-track lateral model at a speed, the continuous algebraic
//! Riccati equation solved by the matrix sign function and polished by Newton-Kleinman, and a
//! speed-scheduled table of gains checked for closed-loop stability at build time.
//!
//! The lateral state is `[y, psi, v, r]` (offset from the lane centre, yaw, side velocity, yaw
//! rate) and the input the road-wheel steer angle; the gains follow the vehicle parameters, so
//! a different car re-derives them instead of keeping stale numbers.

use nalgebra::{DMatrix, Schur};

use super::params::VehicleParams;

/// The linear single-track lateral model at forward speed `speed` (m/s, > 0): `(A, B)` for
/// `d/dt [y, psi, v, r] = A x + B δ`, with the axle cornering stiffnesses at static load (the
/// small-slip limit of the two-track Fiala model).
pub fn lateral_model(p: &VehicleParams, speed: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (cf, cr) = p.axle_cornering_stiffness();
    let (a, b, m, iz, u) = (
        p.cg_to_front(),
        p.cg_to_rear(),
        p.mass,
        p.yaw_inertia,
        speed,
    );
    #[rustfmt::skip]
    let am = DMatrix::from_row_slice(4, 4, &[
        0.0, u,   1.0,                              0.0,
        0.0, 0.0, 0.0,                              1.0,
        0.0, 0.0, -(cf + cr) / (m * u),             -u - (a * cf - b * cr) / (m * u),
        0.0, 0.0, -(a * cf - b * cr) / (iz * u),    -(a * a * cf + b * b * cr) / (iz * u),
    ]);
    let bm = DMatrix::from_column_slice(4, 1, &[0.0, 0.0, cf / m, a * cf / iz]);
    (am, bm)
}

/// The stabilising solution `X` of `AᵀX + XA − X B R⁻¹ Bᵀ X + Q = 0`.
///
/// The matrix sign function of the Hamiltonian (with determinant scaling) gives the stable
/// invariant subspace `[I; X]`; two Newton-Kleinman steps then polish `X`. The result is
/// checked: symmetric, small residual, and `A − B R⁻¹ Bᵀ X` stable.
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, String> {
    let n = a.nrows();
    let r_inv = r
        .clone()
        .try_inverse()
        .ok_or("the input weight R is singular")?;
    let g = b * &r_inv * b.transpose();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));

    let mut z = h;
    let mut converged = false;
    for _ in 0..100 {
        let det = z.clone().lu().determinant().abs();
        let inv = z
            .clone()
            .try_inverse()
            .ok_or("the Hamiltonian has eigenvalues on the imaginary axis (is the pair (A, B) stabilisable?)")?;
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / (2 * n) as f64)
        } else {
            1.0
        };
        let next = (&z * c + inv / c) * 0.5;
        let change = (&next - &z).abs().sum();
        let size = next.abs().sum();
        z = next;
        if change <= 1e-12 * size {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err("the sign-function iteration did not converge".into());
    }
    let w11 = z.view((0, 0), (n, n)).into_owned();
    let w12 = z.view((0, n), (n, n)).into_owned();
    let w21 = z.view((n, 0), (n, n)).into_owned();
    let w22 = z.view((n, n), (n, n)).into_owned();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w12);
    lhs.view_mut((n, 0), (n, n)).copy_from(&(&w22 + &eye));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(&w11 + &eye)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-&w21));
    let mut x = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|e| format!("cannot extract the Riccati solution: {e}"))?;
    x = (&x + x.transpose()) * 0.5;

    // Newton-Kleinman: X_{k+1} solves (A - G X_k)ᵀ X + X (A - G X_k) = -(Q + X_k G X_k).
    for _ in 0..2 {
        let closed = a - &g * &x;
        let forcing = q + &x * &g * &x;
        let next = solve_lyapunov(&closed, &forcing)?;
        x = (&next + next.transpose()) * 0.5;
    }

    let residual = a.transpose() * &x + &x * a - &x * &g * &x + q;
    let scale = (a.transpose() * &x).abs().max() + q.abs().max() + (&x * &g * &x).abs().max();
    if residual.abs().max() > 1e-9 * scale.max(f64::MIN_POSITIVE) {
        return Err(format!(
            "the Riccati residual is {:.3e} (relative {:.3e}); the solution is not accurate",
            residual.abs().max(),
            residual.abs().max() / scale
        ));
    }
    let closed = a - &g * &x;
    let worst = max_real_eigenvalue(&closed)?;
    if worst >= 0.0 {
        return Err(format!(
            "the closed loop is not stable: an eigenvalue has real part {worst:.3e}"
        ));
    }
    Ok(x)
}

/// Solves `Aᵀ X + X A = -F` by its Kronecker form (small `n` only).
fn solve_lyapunov(a: &DMatrix<f64>, f: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let at = a.transpose();
    let op = eye.kronecker(&at) + at.kronecker(&eye);
    let rhs = DMatrix::from_column_slice(n * n, 1, (-f).as_slice());
    let vec = op
        .lu()
        .solve(&rhs)
        .ok_or("the Lyapunov equation of a Newton-Kleinman step is singular")?;
    Ok(DMatrix::from_column_slice(n, n, vec.as_slice()))
}

/// Largest real part among the eigenvalues of `m`.
pub fn max_real_eigenvalue(m: &DMatrix<f64>) -> Result<f64, String> {
    let schur = Schur::try_new(m.clone(), f64::EPSILON, 10_000)
        .ok_or("the Schur decomposition did not converge")?;
    Ok(schur
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// Bryson's-rule weights: the offset, yaw and steer angle that each cost one unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrWeights {
    /// m
    pub offset: f64,
    /// rad
    pub yaw: f64,
    /// rad
    pub steer: f64,
}

/// Steering gains `δ = −K(u)·[y, psi, v, r]` tabulated over forward speed, linearly
/// interpolated, and held constant outside the table.
#[derive(Debug, Clone, PartialEq)]
pub struct GainSchedule {
    first: f64,
    spacing: f64,
    inv_spacing: f64,
    gains: Vec<[f64; 4]>,
    /// Largest closed-loop real part over the table, 1/s (negative).
    pub slowest_pole: f64,
}

impl GainSchedule {
    /// Solves the LQR at `speeds = first, first + spacing, …, last` (m/s).
    pub fn design(
        p: &VehicleParams,
        weights: LqrWeights,
        first: f64,
        last: f64,
        spacing: f64,
    ) -> Result<Self, String> {
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&[
            1.0 / (weights.offset * weights.offset),
            1.0 / (weights.yaw * weights.yaw),
            0.0,
            0.0,
        ]));
        let r = DMatrix::from_element(1, 1, 1.0 / (weights.steer * weights.steer));
        let count = ((last - first) / spacing).round() as usize + 1;
        let mut gains = Vec::with_capacity(count);
        let mut slowest = f64::NEG_INFINITY;
        for i in 0..count {
            let speed = first + spacing * i as f64;
            let (a, b) = lateral_model(p, speed);
            let x = solve_care(&a, &b, &q, &r).map_err(|e| format!("LQR at {speed} m/s: {e}"))?;
            let k = r.clone().try_inverse().ok_or("R is singular")? * b.transpose() * &x;
            let closed = &a - &b * &k;
            slowest = slowest.max(max_real_eigenvalue(&closed)?);
            gains.push([k[(0, 0)], k[(0, 1)], k[(0, 2)], k[(0, 3)]]);
        }
        Ok(Self {
            first,
            spacing,
            inv_spacing: 1.0 / spacing,
            gains,
            slowest_pole: slowest,
        })
    }

    /// The gain row at forward speed `u`.
    #[inline]
    pub fn gain(&self, u: f64) -> [f64; 4] {
        let last = self.gains.len() - 1;
        let f = ((u - self.first) * self.inv_spacing).clamp(0.0, last as f64);
        let i = (f as usize).min(last.saturating_sub(1));
        if last == 0 {
            return self.gains[0];
        }
        let t = f - i as f64;
        let (g0, g1) = (&self.gains[i], &self.gains[i + 1]);
        [
            g0[0] + t * (g1[0] - g0[0]),
            g0[1] + t * (g1[1] - g0[1]),
            g0[2] + t * (g1[2] - g0[2]),
            g0[3] + t * (g1[3] - g0[3]),
        ]
    }

    /// The speeds and gains of the table.
    pub fn table(&self) -> impl Iterator<Item = (f64, [f64; 4])> + '_ {
        self.gains
            .iter()
            .enumerate()
            .map(|(i, g)| (self.first + self.spacing * i as f64, *g))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_riccati_has_the_closed_form() {
        // a x + x a - x² b²/r + q = 0  =>  x = r (a + sqrt(a² + b² q / r)) / b².
        let (a, b, q, r) = (0.7, 2.0, 3.0, 0.5);
        let x = solve_care(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            &DMatrix::from_element(1, 1, q),
            &DMatrix::from_element(1, 1, r),
        )
        .unwrap();
        let exact = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        assert!((x[(0, 0)] - exact).abs() < 1e-12 * exact);
    }

    #[test]
    fn double_integrator_matches_the_known_solution() {
        // A = [[0,1],[0,0]], B = [0;1], Q = I, R = 1: X = [[√3, 1], [1, √3]].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_column_slice(2, 1, &[0.0, 1.0]);
        let x = solve_care(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap();
        let s = 3f64.sqrt();
        let expected = DMatrix::from_row_slice(2, 2, &[s, 1.0, 1.0, s]);
        assert!((x - expected).abs().max() < 1e-12);
    }

    #[test]
    fn the_lincoln_lane_keeper_is_stable_at_every_scheduled_speed() {
        let p = VehicleParams::lincoln_mks_2009().unwrap();
        let w = LqrWeights {
            offset: 0.5,
            yaw: 0.1,
            steer: 0.05,
        };
        let s = GainSchedule::design(&p, w, 1.0, 30.0, 1.0).unwrap();
        assert!(s.slowest_pole < 0.0);
        let k = s.gain(15.0);
        assert!(k[0] > 0.0, "positive offset must steer right: {k:?}");
        let (mid, lo, hi) = (s.gain(15.5), s.gain(15.0), s.gain(16.0));
        for ((m, l), h) in mid.iter().zip(lo).zip(hi) {
            assert!((m - 0.5 * (l + h)).abs() < 1e-12);
        }
    }
}
