//! CSV of a BPA run: one row per ranked sequence. Columns added later come last, so that a
//! script reading by position keeps working.

use std::io::Write;

use super::{RunContext, for_each_ranked};

pub const HEADER: [&str; 8] = [
    "rank",
    "path_probability",
    "steps",
    "start_cell",
    "cells",
    "step_probabilities",
    "events",
    "weight",
];

pub fn write(ctx: &RunContext<'_>, out: &mut dyn Write) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record(HEADER).map_err(io_error)?;
    let unit = ctx.time_unit();
    for_each_ranked(ctx, |s| {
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
            s.events
                .iter()
                .map(|e| e.words(unit))
                .collect::<Vec<_>>()
                .join("; "),
            format!("{:e}", s.weight),
        ])
        .map_err(io_error)?;
        Ok(())
    })?;
    w.flush()
}

/// The I/O error behind a CSV error, as it is: a closed pipe stays a `BrokenPipe` that the
/// caller can recognise, instead of an opaque "other" error.
fn io_error(e: csv::Error) -> std::io::Error {
    if !matches!(e.kind(), csv::ErrorKind::Io(_)) {
        return std::io::Error::other(e);
    }
    match e.into_kind() {
        csv::ErrorKind::Io(e) => e,
        _ => unreachable!("checked above"),
    }
}
