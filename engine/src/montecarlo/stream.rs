//! The random numbers of one Monte Carlo run: SplitMix64 in counter form over the seed, the run
//! index and the draw number, so run `i` draws the same numbers on any thread count.
//!
//! The generator is the project's own (`crate::random`), shared with the quadrature.

use crate::random::{GAMMA, splitmix64, unit, unit_open};

/// Separates these streams from the quadrature's, which mixes the same kind of numbers.
const DOMAIN: u64 = 0x6D6F_6E74_6563_6172;

/// The stream of run `run` under `seed`: draw `n` is a pure function of the three numbers.
#[derive(Debug, Clone)]
pub struct Stream {
    key: u64,
    counter: u64,
}

impl Stream {
    pub fn new(seed: u64, run: u64) -> Self {
        Self {
            key: splitmix64(splitmix64(seed ^ DOMAIN) ^ run),
            counter: 0,
        }
    }

    pub fn next_u64(&mut self) -> u64 {
        let z = self.key.wrapping_add(self.counter.wrapping_mul(GAMMA));
        self.counter += 1;
        splitmix64(z)
    }

    /// Uniform in `[0, 1)`, from the top 53 bits.
    pub fn uniform(&mut self) -> f64 {
        unit(self.next_u64())
    }

    /// Uniform in `(0, 1]`: never 0, so its logarithm is finite.
    pub fn uniform_open(&mut self) -> f64 {
        unit_open(self.next_u64())
    }

    /// A standard normal number (Box-Muller from two uniforms; the second normal of the pair
    /// is not kept, so each call costs two draws and the stream stays a pure function of the
    /// draw number).
    pub fn normal(&mut self) -> f64 {
        let r = (-2.0 * self.uniform_open().ln()).sqrt();
        r * (std::f64::consts::TAU * self.uniform()).cos()
    }

    /// An exponential time of rate `rate` (infinite for a rate of 0).
    pub fn exponential(&mut self, rate: f64) -> f64 {
        if rate > 0.0 {
            -self.uniform_open().ln() / rate
        } else {
            f64::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_repeat_and_differ() {
        let a: Vec<u64> = {
            let mut s = Stream::new(7, 3);
            (0..5).map(|_| s.next_u64()).collect()
        };
        let b: Vec<u64> = {
            let mut s = Stream::new(7, 3);
            (0..5).map(|_| s.next_u64()).collect()
        };
        let c: Vec<u64> = {
            let mut s = Stream::new(7, 4);
            (0..5).map(|_| s.next_u64()).collect()
        };
        assert_eq!(a, b);
        assert!(a.iter().zip(&c).all(|(x, y)| x != y));
    }

    #[test]
    fn uniforms_have_the_right_moments() {
        let mut s = Stream::new(1, 0);
        let n = 200_000;
        let (mut sum, mut sq) = (0.0, 0.0);
        for _ in 0..n {
            let u = s.uniform();
            assert!((0.0..1.0).contains(&u));
            sum += u;
            sq += u * u;
        }
        let mean = sum / f64::from(n);
        let var = sq / f64::from(n) - mean * mean;
        // Standard errors: 0.00065 for the mean, 0.0002 for the variance.
        assert!((mean - 0.5).abs() < 0.003, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.001, "variance {var}");
        let mut g = Stream::new(3, 0);
        let normals: Vec<f64> = (0..n).map(|_| g.normal()).collect();
        let m = normals.iter().sum::<f64>() / f64::from(n);
        let v = normals.iter().map(|z| (z - m) * (z - m)).sum::<f64>() / f64::from(n);
        // Standard errors 0.0022 and 0.0032; and the 95 % point near 1.645.
        assert!(m.abs() < 0.01, "normal mean {m}");
        assert!((v - 1.0).abs() < 0.015, "normal variance {v}");
        let above = normals.iter().filter(|&&z| z > 1.644_853_6).count() as f64 / f64::from(n);
        assert!((above - 0.05).abs() < 0.003, "P(z > 1.645) = {above}");
        let mut e = Stream::new(2, 0);
        let m: f64 = (0..n).map(|_| e.exponential(2.0)).sum::<f64>() / f64::from(n);
        assert!((m - 0.5).abs() < 0.006, "exponential mean {m}");
    }
}
