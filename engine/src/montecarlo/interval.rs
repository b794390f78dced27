//! Confidence intervals of Monte Carlo probabilities: Wilson's score interval for plain
//! sampling, and the same interval on the effective number of runs for weighted sampling.
//!
//! With weights `w_i` (likelihood ratios; 0 for a run that misses the event) the estimate is
//! `p = Σ w_i / N` with variance `v = (Σ w_i² / N - p²) / N`. The effective number of runs is the
//! `n` for which a binomial proportion has that variance, `n = p (1 - p) / v` (Kish); the
//! interval is Wilson's at `p` and `n`. With every weight 1 this is exactly Wilson's interval
//! at `N`; with no hit at all it falls back to `N` (then the upper end is `z² / (N + z²)`).

use serde::Serialize;

/// The normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// A probability estimated by sampling, with its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    pub estimate: f64,
    pub low: f64,
    pub high: f64,
    /// Runs that contributed (hit the event).
    pub hits: u64,
    /// The number of plain runs the interval is worth.
    pub effective_runs: f64,
}

/// Wilson's score interval of a proportion `p` observed over `n` trials.
pub fn wilson(p: f64, n: f64, z: f64) -> (f64, f64) {
    if n <= 0.0 {
        return (0.0, 1.0);
    }
    let p = p.clamp(0.0, 1.0);
    let z2 = z * z;
    let denominator = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denominator;
    let half = z / denominator * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At p = 0 (p = 1) the lower (upper) end is 0 (1) exactly, not a rounding away from it.
    let low = if p == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let high = if p == 1.0 {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (low, high)
}

/// The estimate of plain sampling: `hits` of `runs`.
pub fn plain(hits: u64, runs: u64) -> Estimate {
    let n = runs as f64;
    let p = if runs == 0 { 0.0 } else { hits as f64 / n };
    let (low, high) = wilson(p, n, Z95);
    Estimate {
        estimate: p,
        low,
        high,
        hits,
        effective_runs: n,
    }
}

/// The estimate of weighted sampling from the sums of the weights and of their squares.
pub fn weighted(sum: f64, sum_squares: f64, hits: u64, runs: u64) -> Estimate {
    let n = runs as f64;
    if runs == 0 {
        return plain(0, 0);
    }
    let p = sum / n;
    let variance = ((sum_squares / n - p * p) / n).max(0.0);
    let q = p.clamp(0.0, 1.0);
    let effective = if hits == 0 || variance <= 0.0 || q * (1.0 - q) <= 0.0 {
        n
    } else {
        q * (1.0 - q) / variance
    };
    let (low, high) = wilson(p, effective, Z95);
    Estimate {
        estimate: p,
        low,
        high,
        hits,
        effective_runs: effective,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_a_worked_example() {
        // 10 of 100 at 95 %: [0.0552, 0.1744] (Wilson 1927; Newcombe 1998, table I).
        let (lo, hi) = wilson(0.1, 100.0, Z95);
        assert!((lo - 0.05523).abs() < 5e-5, "{lo}");
        assert!((hi - 0.17437).abs() < 5e-5, "{hi}");
        // 0 of 50: [0, 0.0714].
        let (lo, hi) = wilson(0.0, 50.0, Z95);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.07135).abs() < 5e-5, "{hi}");
    }

    #[test]
    fn unit_weights_give_the_plain_interval() {
        let a = plain(37, 1000);
        let b = weighted(37.0, 37.0, 37, 1000);
        assert!((a.low - b.low).abs() < 1e-12 && (a.high - b.high).abs() < 1e-12);
        assert!((b.effective_runs - 1000.0).abs() < 1e-6);
    }

    #[test]
    fn small_weights_narrow_the_interval() {
        // 100 hits of weight 1e-3 in 1000 runs: p = 1e-4, variance 1e-9 - 1e-11 per run.
        let e = weighted(0.1, 1e-4, 100, 1000);
        assert!((e.estimate - 1e-4).abs() < 1e-18);
        let sd = ((1e-7 - 1e-8) / 1000.0f64).sqrt();
        assert!(e.low > 1e-4 - 3.0 * sd && e.low < 1e-4 - 1.5 * sd, "{e:?}");
        assert!(
            e.high < 1e-4 + 3.0 * sd && e.high > 1e-4 + 1.5 * sd,
            "{e:?}"
        );
    }
}
