//! The `[analysis]` table: search depth, truncation, node cap and the chart's horizon.

use super::Analysis;
use crate::scenario::doc::AnalysisDoc;
use crate::scenario::source::{KeyPath, Problem};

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

/// The BPA's truncation `ε`, checked: it must lie in (0, 1]. The message follows the value's
/// name ("truncation 0 must lie in (0, 1]").
pub fn check_truncation(eps: f64) -> Result<f64, String> {
    if eps > 0.0 && eps <= 1.0 {
        Ok(eps)
    } else {
        Err(format!("{eps} must lie in (0, 1]"))
    }
}

pub(super) fn analysis(doc: &AnalysisDoc) -> Result<Analysis, Problem> {
    let key = KeyPath::root().key("analysis");
    let depth =
        check_depth(doc.depth).map_err(|e| Problem::new(key.key("depth"), format!("depth {e}")))?;
    let eps = check_truncation(doc.truncation.value)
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
    Ok(Analysis {
        depth,
        truncation: eps,
        node_cap: cap as u64,
        horizon: horizon as usize,
    })
}
