//! `ccmt bench decompose SCENARIO`: the time of the exact decomposition of P(TE within T) by the
//! last component change (semantics §11) on a scenario's chain, the map built once outside the
//! timing, with scenario classes by change label and window of steps.

use std::path::Path;
use std::time::Instant;

use serde_json::{Value, json};

use crate::exit::ExitError;
use crate::interrupt::{INTERRUPTED, interrupted};
use ccmt_engine::decompose::{
    ChangeLabels, DecomposeError, DecomposeRequest, decompose, decomposition_bytes,
};
use ccmt_engine::map::{BuildControl, build_map};
use ccmt_engine::markov::Chain;

/// Medians of `repeats` decompositions of the scenario's first Top Event over its mission
/// time, with `windows` windows of steps per label as the classes.
pub fn run(scenario: &Path, repeats: usize, windows: usize) -> Result<Value, ExitError> {
    let model = ccmt_engine::model::load(scenario)?;
    let map = build_map(&model.map_request(), &BuildControl::default(), None)
        .map_err(|e| ExitError::Failure(e.to_string()))?;
    let chain = Chain::new(&map, &model.transitions, &model.top_events)
        .map_err(|e| ExitError::Failure(e.to_string()))?;
    let labels = ChangeLabels::of(&chain);
    let t = model.analysis.mission_steps;
    let windows = windows.clamp(1, t.max(1));
    let request = DecomposeRequest {
        initial: &model.initial,
        event: 0,
        mission_steps: t,
    };
    let classify = |term: ccmt_engine::decompose::FaultTerm| {
        Some(term.label * windows + term.step * windows / t.max(1))
    };
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let started = Instant::now();
        let d = decompose(
            &chain,
            &request,
            &labels,
            labels.len() * windows,
            classify,
            Some(&INTERRUPTED),
        )
        .map_err(|e| match e {
            DecomposeError::Cancelled => ExitError::Interrupted,
            e => ExitError::Failure(e.to_string()),
        })?;
        times.push(started.elapsed().as_secs_f64());
        if interrupted() {
            return Err(ExitError::Interrupted);
        }
        last = Some(d);
    }
    let d = last.expect("at least one repeat");
    times.sort_by(f64::total_cmp);
    Ok(json!({
        "benchmark": "decompose",
        "scenario": model.name,
        "threads": rayon::current_num_threads(),
        "repeats": repeats.max(1),
        "mission_steps": t,
        "chain_states": chain.state_count(),
        "labels": labels.len(),
        "classes": labels.len() * windows,
        "kept_bytes": decomposition_bytes(&chain, &labels, t, labels.len() * windows),
        "p_top_event": d.total,
        "residual": d.residual(),
        "seconds_median": times[times.len() / 2],
    }))
}
