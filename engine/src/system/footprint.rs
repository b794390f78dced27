//! The footprint a system records while its sample points are stepped: the vocabulary of
//! marks and guard ranges a system writes (`Footprint`, `Span`) and the reach of an edit over
//! them (`EditReach`). The map stores the footprints of its cells (`map::footprint`); what the
//! marks mean is the system's own.
//!
//! A footprint is a set of marks (bits whose meaning the system defines: controller modes
//! visited, branches taken) and ranges of the values its guards compared against a parameter
//! (a clearance, a clearance per unit of speed). The step is a pure function of the state and
//! the parameters; if every decision an edited parameter enters came out the same along a
//! cell's old trajectories, those trajectories are the new ones, step for step, and the cell's
//! row is unchanged. A system tells which footprints an edit reaches (`System::edit_reach`);
//! it must err on the side of "reached".

/// Guard-value ranges a footprint holds.
pub const SPANS: usize = 3;

/// The closed range of the values a guard saw; empty until the first value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    pub lo: f64,
    pub hi: f64,
}

impl Span {
    pub const EMPTY: Span = Span {
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
    };

    pub fn is_empty(&self) -> bool {
        self.lo.is_nan() || self.hi.is_nan() || self.lo > self.hi
    }

    /// Widens the range to `value` (NaN is ignored; −0 is read as +0, so that the range does
    /// not depend on the order values arrive in).
    #[inline]
    pub fn see(&mut self, value: f64) {
        let v = value + 0.0;
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
    }

    pub fn join(&mut self, other: &Span) {
        self.lo = self.lo.min(other.lo);
        self.hi = self.hi.max(other.hi);
    }

    /// Whether no value of the range lies in `[a, b)`, the values where `v < a` and `v < b`
    /// disagree (for `a <= b`).
    pub fn misses_half_open(&self, a: f64, b: f64) -> bool {
        self.is_empty() || self.hi < a || self.lo >= b
    }

    /// Whether no value of the range lies in `(a, b]`, where `v <= a` and `v <= b` disagree.
    pub fn misses_open_closed(&self, a: f64, b: f64) -> bool {
        self.is_empty() || self.hi <= a || self.lo > b
    }
}

impl Default for Span {
    fn default() -> Self {
        Span::EMPTY
    }
}

/// What the sample points of one cell touched in one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Footprint {
    /// Bits the system sets.
    pub marks: u64,
    /// Guard values, per guard the system declares.
    pub spans: [Span; SPANS],
}

impl Footprint {
    /// The footprint of a step that could not be traced: every edit reaches it.
    pub const UNKNOWN: Footprint = Footprint {
        marks: u64::MAX,
        spans: [Span {
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
        }; SPANS],
    };

    pub fn join(&mut self, other: &Footprint) {
        self.marks |= other.marks;
        for (a, b) in self.spans.iter_mut().zip(&other.spans) {
            a.join(b);
        }
    }
}

/// Which cells an edit of a system's parameters can change: true for a footprint (under the
/// cell's component states) whose trajectories the edit may alter.
pub type EditReach = Box<dyn Fn(&Footprint, &[u32]) -> bool + Send + Sync>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_span_misses_exactly_the_values_outside_it() {
        let mut s = Span::EMPTY;
        assert!(s.misses_half_open(f64::NEG_INFINITY, f64::INFINITY));
        for v in [3.0, 1.0, f64::NAN, 2.0] {
            s.see(v);
        }
        assert_eq!((s.lo, s.hi), (1.0, 3.0));
        // v < a and v < b disagree for v in [a, b).
        assert!(s.misses_half_open(3.5, 9.0));
        assert!(!s.misses_half_open(3.0, 9.0));
        assert!(s.misses_half_open(0.0, 1.0));
        assert!(!s.misses_half_open(0.0, 1.5));
        // v <= a and v <= b disagree for v in (a, b].
        assert!(s.misses_open_closed(3.0, 9.0));
        assert!(!s.misses_open_closed(2.9, 9.0));
        assert!(s.misses_open_closed(0.0, 0.9));
        assert!(!s.misses_open_closed(0.0, 1.0));
    }

    #[test]
    fn negative_zero_reads_as_zero() {
        let mut a = Span::EMPTY;
        a.see(-0.0);
        let mut b = Span::EMPTY;
        b.see(0.0);
        assert_eq!(a.lo.to_bits(), b.lo.to_bits());
    }

    #[test]
    fn the_unknown_footprint_is_absorbing() {
        let mut f = Footprint::default();
        f.join(&Footprint::UNKNOWN);
        assert_eq!(f, Footprint::UNKNOWN);
        assert!(!f.spans[0].misses_half_open(0.0, 1.0));
    }
}
