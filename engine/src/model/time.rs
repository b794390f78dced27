//! Units of time: the unit a scenario gives `dt` and rates in, and the checked time step.

use crate::scenario::doc::ScenarioDoc;
use crate::scenario::source::{KeyPath, Problem};

/// A unit of time that `dt` and rates may be given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TimeUnit {
    Second,
    Minute,
    Hour,
    Day,
    /// The Julian year, 365.25 days.
    Year,
}

impl TimeUnit {
    pub const ALL: [TimeUnit; 5] = [
        TimeUnit::Second,
        TimeUnit::Minute,
        TimeUnit::Hour,
        TimeUnit::Day,
        TimeUnit::Year,
    ];

    pub fn symbol(self) -> &'static str {
        match self {
            TimeUnit::Second => "s",
            TimeUnit::Minute => "min",
            TimeUnit::Hour => "h",
            TimeUnit::Day => "d",
            TimeUnit::Year => "yr",
        }
    }

    pub fn seconds(self) -> f64 {
        match self {
            TimeUnit::Second => 1.0,
            TimeUnit::Minute => 60.0,
            TimeUnit::Hour => 3600.0,
            TimeUnit::Day => 86_400.0,
            TimeUnit::Year => 365.25 * 86_400.0,
        }
    }

    pub fn parse(symbol: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|u| u.symbol() == symbol)
    }

    pub(super) fn valid_list(prefix: &str) -> String {
        Self::ALL
            .iter()
            .map(|u| format!("\"{prefix}{}\"", u.symbol()))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

pub(super) fn time_step(doc: &ScenarioDoc) -> Result<(f64, TimeUnit), Problem> {
    let key = KeyPath::root().key("time");
    let unit = match &doc.time.unit {
        None => TimeUnit::Second,
        Some(u) => TimeUnit::parse(u).ok_or_else(|| {
            Problem::new(
                key.key("unit"),
                format!(
                    "unknown time unit \"{u}\" (valid: {})",
                    TimeUnit::valid_list("")
                ),
            )
        })?,
    };
    let dt = doc.time.dt.value;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Problem::new(
            key.key("dt"),
            format!("the time step is {dt}; it must be a number > 0"),
        ));
    }
    Ok((dt * unit.seconds(), unit))
}

/// A span of time given as whole steps ("90") or as a time with its unit ("60 s", "1000 h",
/// "2/3 min"): the mission time of the weights, for instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Span {
    Steps(u64),
    /// Seconds.
    Time(f64),
}

impl Span {
    /// Reads a span: a whole number is steps; a number or expression followed by a unit symbol
    /// is a time.
    pub fn parse(text: &str) -> Result<Self, String> {
        let t = text.trim();
        if let Ok(steps) = t.replace('_', "").parse::<u64>() {
            return Ok(Span::Steps(steps));
        }
        let split = t
            .rfind(|c: char| c.is_ascii_digit() || c == '.' || c == ')' || c == ' ')
            .map_or(0, |i| i + 1);
        let (number, unit) = t.split_at(split);
        let Some(unit) = TimeUnit::parse(unit.trim()) else {
            return Err(format!(
                "`{text}` is neither whole steps (90) nor a time with its unit (\"60 s\"; units {})",
                TimeUnit::valid_list("")
            ));
        };
        let value = crate::scenario::de::parse_expression(number.trim())?;
        if !(value.is_finite() && value > 0.0) {
            return Err(format!("`{text}` must be a time > 0"));
        }
        Ok(Span::Time(value * unit.seconds()))
    }

    /// The span in whole steps of `dt` seconds: a time is rounded up to the next step (a hair
    /// of rounding is forgiven), so the span covers at least the time given.
    pub fn steps(self, dt: f64) -> u64 {
        match self {
            Span::Steps(n) => n,
            Span::Time(t) => {
                let steps = (t / dt * (1.0 - 1e-12)).ceil();
                if steps >= u64::MAX as f64 {
                    u64::MAX
                } else {
                    steps as u64
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_read_steps_and_times() {
        assert_eq!(Span::parse("90"), Ok(Span::Steps(90)));
        assert_eq!(Span::parse("60 s"), Ok(Span::Time(60.0)));
        assert_eq!(Span::parse("60s"), Ok(Span::Time(60.0)));
        assert_eq!(Span::parse("1000 h"), Ok(Span::Time(3.6e6)));
        assert_eq!(Span::parse("2/3 min"), Ok(Span::Time(40.0)));
        assert!(Span::parse("60.5").is_err(), "a time needs its unit");
        assert!(Span::parse("60 fortnights").is_err());
        assert!(Span::parse("0 s").is_err());
        // 60 s of 2/3 s steps is exactly 90 steps; 61 s rounds up to 92.
        assert_eq!(Span::Time(60.0).steps(2.0 / 3.0), 90);
        assert_eq!(Span::Time(61.0).steps(2.0 / 3.0), 92);
        assert_eq!(Span::Steps(7).steps(2.0 / 3.0), 7);
    }
}
