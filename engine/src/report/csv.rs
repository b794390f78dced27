//! CSV of a BPA run: one row per ranked sequence.

use std::io::Write;

use super::{RunContext, for_each_ranked};

pub const HEADER: [&str; 7] = [
    "rank",
    "path_probability",
    "steps",
    "start_cell",
    "cells",
    "step_probabilities",
    "events",
];

pub fn write(ctx: &RunContext<'_>, out: &mut dyn Write) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record(HEADER)?;
    for_each_ranked(ctx.chain, ctx.tree, ctx.top, |s| {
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
        Ok(())
    })?;
    w.flush()
}
