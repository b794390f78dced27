//! The BPA's truncation (semantics §5, §8): a rule and a threshold `ε`. A candidate sequence is
//! kept when its figure under the rule is at least `ε`: its path probability (from its first
//! cell; the paper's rule) or its weight (from the initial state within the mission time).
//! One type for the rule, its check and the way it is shown, so that a front end, a report
//! and the search read the same thing.

use std::fmt;

/// Which figure of a candidate the threshold applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TruncationRule {
    /// The path probability: the probability of the sequence given a start in its first cell.
    #[default]
    Path,
    /// The weight: the probability that the system, started as the scenario says, enters the
    /// Top Event through exactly the sequence within the mission time.
    Weight,
}

impl TruncationRule {
    pub const ALL: [TruncationRule; 2] = [TruncationRule::Path, TruncationRule::Weight];

    /// The name scenarios and the command line use (`path`, `weight`).
    pub fn name(self) -> &'static str {
        match self {
            TruncationRule::Path => "path",
            TruncationRule::Weight => "weight",
        }
    }

    /// The rule a name stands for.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.name() == name)
    }

    /// The figure in words, for reports ("path probability", "weight").
    pub fn figure(self) -> &'static str {
        match self {
            TruncationRule::Path => "path probability",
            TruncationRule::Weight => "weight",
        }
    }
}

/// A checked truncation: a rule and a threshold in (0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truncation {
    rule: TruncationRule,
    threshold: f64,
}

impl Truncation {
    /// The truncation, or why the threshold is not valid (the message follows the value's
    /// name: "truncation 0 must lie in (0, 1]").
    pub fn new(rule: TruncationRule, threshold: f64) -> Result<Self, String> {
        if threshold > 0.0 && threshold <= 1.0 {
            Ok(Self { rule, threshold })
        } else {
            Err(format!("{threshold} must lie in (0, 1]"))
        }
    }

    /// The paper's rule, by path probability.
    pub fn by_path(threshold: f64) -> Result<Self, String> {
        Self::new(TruncationRule::Path, threshold)
    }

    /// No truncation at all: every path of positive probability is kept (exponential in the
    /// depth; for tests and exact oracles). Not a value a user can give.
    pub const NONE: Truncation = Truncation {
        rule: TruncationRule::Path,
        threshold: 0.0,
    };

    pub fn rule(&self) -> TruncationRule {
        self.rule
    }

    /// `ε`.
    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    /// The same rule with another threshold, checked.
    pub fn with_threshold(&self, threshold: f64) -> Result<Self, String> {
        Self::new(self.rule, threshold)
    }

    /// Whether a candidate of this figure (its path probability or its weight, as the rule
    /// says) is kept. A figure of 0 is never kept: it is no sequence.
    #[inline]
    pub fn keeps(&self, figure: f64) -> bool {
        figure > 0.0 && figure >= self.threshold
    }
}

/// `ε = 1e-8` by path probability, written as a user would read it.
impl fmt::Display for Truncation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "ε = {} by {}",
            crate::format::fmt_probability(self.threshold),
            self.rule.figure()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_outside_zero_one_are_refused_with_the_range() {
        for bad in [0.0, -1e-9, 1.5, f64::NAN, f64::INFINITY] {
            let e = Truncation::by_path(bad).unwrap_err();
            assert!(e.ends_with("must lie in (0, 1]"), "{e}");
        }
        assert_eq!(Truncation::by_path(1.0).unwrap().threshold(), 1.0);
    }

    #[test]
    fn a_figure_is_kept_from_the_threshold_on_and_zero_never() {
        let t = Truncation::new(TruncationRule::Weight, 1e-8).unwrap();
        assert!(t.keeps(1e-8));
        assert!(!t.keeps(0.99e-8));
        assert!(!Truncation::NONE.keeps(0.0));
        assert!(Truncation::NONE.keeps(f64::MIN_POSITIVE));
    }

    #[test]
    fn rules_read_back_from_their_names() {
        for r in TruncationRule::ALL {
            assert_eq!(TruncationRule::from_name(r.name()), Some(r));
        }
        assert_eq!(TruncationRule::from_name("weights"), None);
    }
}
