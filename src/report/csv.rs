//! CSV of a BPA run: one row per ranked sequence.

use super::{RunContext, ranked_sequences};

pub const HEADER: [&str; 7] = [
    "rank",
    "path_probability",
    "steps",
    "start_cell",
    "cells",
    "step_probabilities",
    "events",
];

pub fn run(ctx: &RunContext<'_>) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(HEADER)?;
    for s in ranked_sequences(ctx.chain, ctx.tree, ctx.top) {
        let cells: Vec<&str> = s.steps.iter().map(|st| st.vector_text.as_str()).collect();
        let probabilities: Vec<String> = s
            .steps
            .iter()
            .map(|st| format!("{:e}", st.step_probability))
            .collect();
        w.write_record([
            s.rank.to_string(),
            format!("{:e}", s.path_probability),
            s.steps.len().to_string(),
            cells.first().copied().unwrap_or_default().to_string(),
            format!("{} > {}", cells.join(" > "), ctx.event_name()),
            probabilities.join(";"),
            s.events.join("; "),
        ])?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8"))
}
