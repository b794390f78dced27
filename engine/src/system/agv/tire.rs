//! The Fiala brush tire with a friction ellipse: lateral force from the tangent of the slip
//! angle, with the lateral capacity that the longitudinal force leaves, `sqrt((μFz)² − Fx²)`.
//!
//! The model takes `tan α` directly (the ratio of the wheel's lateral to longitudinal
//! velocity), so no arctangent is evaluated per wheel: the brush model is a polynomial in
//! `tan α` up to full sliding at `tan α_sl = 3 F_max / C_α`.

/// Lateral force of a Fiala brush tire, N.
///
/// `tan_alpha` is `v_lateral / v_longitudinal` in the wheel frame (positive when the wheel
/// slides to its left); the force opposes it. `stiffness` is the cornering stiffness `C_α`
/// (N/rad) and `capacity` the friction available for lateral force (N). Below full sliding
/// `F = −(z − z|z|/(3F) + z³/(27F²))` with `z = C_α tan α`; above it `F = −F_max sgn(tan α)`.
#[inline]
pub fn fiala_lateral(tan_alpha: f64, stiffness: f64, capacity: f64) -> f64 {
    if capacity <= 0.0 || tan_alpha == 0.0 {
        return 0.0;
    }
    let z = stiffness * tan_alpha;
    let az = z.abs();
    if az >= 3.0 * capacity {
        return -capacity.copysign(tan_alpha);
    }
    let inv = 1.0 / capacity;
    -(z - z * az * inv / 3.0 + z * z * z * inv * inv / 27.0)
}

/// The lateral capacity a longitudinal force `fx` leaves on a friction ellipse (here a circle,
/// the same μ in both directions) of radius `mu_fz`, N. `fx` must already be capped at
/// `mu_fz`.
#[inline]
pub fn lateral_capacity(mu_fz: f64, fx: f64) -> f64 {
    if fx == 0.0 {
        mu_fz
    } else {
        (mu_fz * mu_fz - fx * fx).max(0.0).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_for_small_slip_and_saturated_beyond_sliding() {
        let (c, f) = (80_000.0, 4000.0);
        // The first correction is relative C·t/(3 F_max): 6.7e-9 here.
        let t = 1e-9;
        assert!((fiala_lateral(t, c, f) + c * t).abs() < 1e-8 * c * t);
        let sliding = 3.0 * f / c;
        assert!((fiala_lateral(sliding * 0.999_999, c, f) + f).abs() < 1e-6 * f);
        assert_eq!(fiala_lateral(sliding * 2.0, c, f), -f);
        assert_eq!(fiala_lateral(-sliding * 2.0, c, f), f);
        assert_eq!(fiala_lateral(0.3, c, 0.0), 0.0);
    }

    #[test]
    fn odd_and_monotone() {
        let (c, f) = (60_000.0, 5000.0);
        let mut last = 0.0;
        for i in 1..=400 {
            let t = f64::from(i) * 1e-3;
            let y = fiala_lateral(t, c, f);
            assert_eq!(y, -fiala_lateral(-t, c, f));
            assert!(y <= last + 1e-9, "not monotone at {t}");
            last = y;
        }
    }

    #[test]
    fn the_ellipse_leaves_what_longitudinal_force_does_not_use() {
        assert_eq!(lateral_capacity(5000.0, 0.0), 5000.0);
        assert!((lateral_capacity(5000.0, 3000.0) - 4000.0).abs() < 1e-9);
        assert_eq!(lateral_capacity(5000.0, 5000.0), 0.0);
    }
}
