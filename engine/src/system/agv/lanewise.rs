//! The types and operations the car's lane kernels are written in: `LANES` numbers or flags
//! side by side (`F`, `M`), built lane by lane, selected by a mask, and the instruction set
//! the flow is compiled for. Plain arrays, which the compiler vectorises; no other module of
//! the car is needed here, so the controller's, the vehicle's and the step's lanes all build
//! on it.

/// Points advanced together.
pub const LANES: usize = 4;

/// The instruction set the flow is compiled for. With AVX, four `f64` lanes fit one
/// register (the baseline x86-64 has two); the arithmetic is the same IEEE operations either
/// way (no fused multiply-add: Rust never contracts `a * b + c`), so both give the same bits
/// (the tests run both).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    Avx,
}

impl Isa {
    /// The widest this CPU runs.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            return Isa::Avx;
        }
        Isa::Baseline
    }

    /// Every instruction set this CPU runs.
    #[cfg(test)]
    pub fn available() -> Vec<Self> {
        let mut all = vec![Isa::Baseline];
        if Self::detect() != Isa::Baseline {
            all.push(Self::detect());
        }
        all
    }
}

/// One number per lane.
pub type F = [f64; LANES];
/// One flag per lane.
pub type M = [bool; LANES];

#[inline(always)]
pub fn lanes<T>(f: impl FnMut(usize) -> T) -> [T; LANES] {
    std::array::from_fn(f)
}

/// `a` where `mask` is set, `b` elsewhere.
#[inline(always)]
pub fn select(mask: M, a: F, b: F) -> F {
    lanes(|l| if mask[l] { a[l] } else { b[l] })
}

/// `x.clamp(lo, hi)` without its check that `lo <= hi` (whose panic branch keeps the
/// compiler from vectorising a loop): the same result, NaN passing through, wherever the
/// check holds, as it does at every use here (constant bounds, or `±μ·Fz` with `Fz >= 0`
/// from a `max`).
#[inline(always)]
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    debug_assert!(lo <= hi);
    let x = if x < lo { lo } else { x };
    if x > hi { hi } else { x }
}

#[inline(always)]
pub fn all(mask: M) -> bool {
    mask.iter().all(|&m| m)
}

#[inline(always)]
pub fn any(mask: M) -> bool {
    mask.iter().any(|&m| m)
}
