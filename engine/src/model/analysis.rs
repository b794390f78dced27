//! The `[analysis]` table: search depth, truncation, node cap and the chart's horizon.

use super::Analysis;
use super::time::{Span, TimeUnit};
use crate::scenario::de::SpanText;
use crate::scenario::doc::AnalysisDoc;
use crate::scenario::source::{KeyPath, Problem};
use crate::truncation::{Truncation, TruncationRule};

/// Default cap on BPA tree nodes.
pub const DEFAULT_NODE_CAP: u64 = 10_000_000;
/// Steps of forward evolution in the explorer's chart when a scenario gives none: 60 s for the
/// paper's car (2/3 s steps), long enough for it to reach the target from the start.
pub const DEFAULT_HORIZON: usize = 90;
/// The longest chart: forward evolution keeps one row of figures per step.
pub const MAX_HORIZON: usize = 1_000_000;

/// The BPA's search depth, checked: a whole number of steps from 1 to 65 535. The message
/// follows the value's name ("depth 0 is not valid; …").
pub fn check_depth(depth: i64) -> Result<usize, String> {
    if (1..=i64::from(u16::MAX)).contains(&depth) {
        Ok(depth as usize)
    } else {
        Err(format!(
            "{depth} is not valid; the search depth is a whole number of steps from 1 to {}",
            u16::MAX
        ))
    }
}

/// The rule of the truncation, by its name, checked. The message follows the value's name
/// ("truncate_by `weights` is not a rule; …").
pub fn check_truncation_rule(name: &str) -> Result<TruncationRule, String> {
    TruncationRule::from_name(name).ok_or_else(|| {
        format!(
            "`{name}` is not a rule; give \"path\" (path probability from the sequence's first cell) or \"weight\" (weight from the initial state within the mission time)"
        )
    })
}

/// The mission time in whole steps of `dt` seconds, checked: from 1 to `MAX_HORIZON` steps.
/// `unit` names the scenario's unit in the message. The message follows the value's name.
pub fn check_mission(span: Span, dt: f64, unit: TimeUnit) -> Result<usize, String> {
    let steps = span.steps(dt);
    if (1..=MAX_HORIZON as u64).contains(&steps) {
        return Ok(steps as usize);
    }
    let shown = match span {
        Span::Steps(n) => format!("{n} steps"),
        Span::Time(t) => format!(
            "{} {} ({steps} steps)",
            crate::format::fmt_time(t / unit.seconds()),
            unit.symbol()
        ),
    };
    Err(format!(
        "{shown} is not valid; the mission time is from 1 to {MAX_HORIZON} steps of {} {}",
        crate::format::fmt_number(dt / unit.seconds()),
        unit.symbol()
    ))
}

pub(super) fn analysis(doc: &AnalysisDoc, dt: f64, unit: TimeUnit) -> Result<Analysis, Problem> {
    let key = KeyPath::root().key("analysis");
    let depth =
        check_depth(doc.depth).map_err(|e| Problem::new(key.key("depth"), format!("depth {e}")))?;
    let rule = match &doc.truncate_by {
        None => TruncationRule::Path,
        Some(name) => check_truncation_rule(name)
            .map_err(|e| Problem::new(key.key("truncate_by"), format!("truncate_by {e}")))?,
    };
    let truncation = Truncation::new(rule, doc.truncation.value)
        .map_err(|e| Problem::new(key.key("truncation"), format!("truncation {e}")))?;
    let cap = doc.node_cap.unwrap_or(DEFAULT_NODE_CAP as i64);
    if cap < 1 {
        return Err(Problem::new(
            key.key("node_cap"),
            format!("node_cap {cap} must be a whole number >= 1"),
        ));
    }
    let horizon = doc.horizon.unwrap_or(DEFAULT_HORIZON as i64);
    if !(1..=MAX_HORIZON as i64).contains(&horizon) {
        return Err(Problem::new(
            key.key("horizon"),
            format!(
                "horizon {horizon} is not valid; the chart's horizon is a whole number of steps from 1 to {MAX_HORIZON}"
            ),
        ));
    }
    let mission_steps = match &doc.mission_time {
        None => horizon as usize,
        Some(given) => {
            let k = key.key("mission_time");
            let span = match given {
                SpanText::Steps(n) => Span::Steps(u64::try_from(*n).unwrap_or(0)),
                SpanText::Text(text) => {
                    Span::parse(text).map_err(|e| Problem::new(k.clone(), e))?
                }
            };
            check_mission(span, dt, unit)
                .map_err(|e| Problem::new(k, format!("mission_time {e}")))?
        }
    };
    Ok(Analysis {
        depth,
        truncation,
        node_cap: cap as u64,
        horizon: horizon as usize,
        mission_steps,
    })
}
