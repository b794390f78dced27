//! `ccmt bench scenarios SCENARIO`: the time of the scenario classes with the heaviest member
//! sequences of every class holding at least 1 % of P(TE within T) (semantics §11), the map
//! built once outside the timing; and the process's peak memory after it.

use std::path::Path;
use std::time::Instant;

use serde_json::{Value, json};

use crate::exit::ExitError;
use crate::interrupt::{INTERRUPTED, interrupted};
use ccmt_engine::analysis::Pipeline;
use ccmt_engine::classes::MemberSettings;
use ccmt_engine::map::{BuildControl, build_map};

/// Medians of `repeats` computations of the classes of the scenario's first Top Event over its
/// mission time, with `sequences` member sequences for each class over 1 %.
pub fn run(scenario: &Path, repeats: usize, sequences: usize) -> Result<Value, ExitError> {
    let model = ccmt_engine::model::load(scenario)?;
    let map = build_map(&model.map_request(), &BuildControl::default(), None)
        .map_err(|e| ExitError::Failure(e.to_string()))?;
    let mission = model.analysis.mission_steps;
    let pipeline = Pipeline::new(&model, &map, model.bpa_params(0), mission)
        .map_err(|e| ExitError::Failure(e.to_string()))?;
    let failure = |e: ccmt_engine::classes::ClassError| ExitError::Failure(e.to_string());
    // How many classes hold at least 1 %: those get their sequences in the timed runs.
    let plain = pipeline
        .classes(None, Some(&INTERRUPTED))
        .map_err(failure)?;
    let over = plain.classes.iter().filter(|c| c.share >= 0.01).count();
    let settings = MemberSettings {
        per_class: sequences,
        classes: over,
        ..MemberSettings::default()
    };
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let started = Instant::now();
        let r = pipeline
            .classes(Some(settings), Some(&INTERRUPTED))
            .map_err(failure)?;
        times.push(started.elapsed().as_secs_f64());
        if interrupted() {
            return Err(ExitError::Interrupted);
        }
        last = Some(r);
    }
    let r = last.expect("at least one repeat");
    times.sort_by(f64::total_cmp);
    let listed: Vec<usize> = r
        .classes
        .iter()
        .take(over)
        .map(|c| c.members.listed.len())
        .collect();
    Ok(json!({
        "benchmark": "scenarios",
        "scenario": model.name,
        "threads": rayon::current_num_threads(),
        "repeats": repeats.max(1),
        "mission_steps": mission,
        "chain_states": pipeline.chain.state_count(),
        "classes": r.classes.len(),
        "classes_over_1_percent": over,
        "sequences_per_class": sequences,
        "fewest_sequences_listed": listed.iter().min().copied().unwrap_or(0),
        "complete": r.classes.iter().take(over).all(|c| !c.members.incomplete),
        "seconds_median": times[times.len() / 2],
        "peak_memory_bytes": peak_memory(),
    }))
}

/// The process's peak resident memory so far, where the system says (Linux: kilobytes).
fn peak_memory() -> Option<u64> {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage fills the struct it is given; RUSAGE_SELF is always valid.
    let ok = unsafe { libc::getrusage(libc::RUSAGE_SELF, usage.as_mut_ptr()) } == 0;
    // SAFETY: filled by the successful call above.
    ok.then(|| unsafe { usage.assume_init() }.ru_maxrss as u64 * 1024)
}
