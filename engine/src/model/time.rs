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
