//! CSV of a BPA run: one row per ranked sequence. Columns added later come last, so that a
//! script reading by position keeps working. Probabilities are written with 15 significant
//! digits, trailing zeros dropped (`1.625e-7`, not the `1.6249999999999998e-7` that the
//! arithmetic leaves): a spreadsheet reads the same value to 1 part in 10^15, which is all a
//! decimal of 15 digits can promise; the JSON report keeps every bit (the shortest text that
//! reads back as the same double).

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
            .map(|st| number(st.step_probability))
            .collect();
        w.write_record([
            s.rank.to_string(),
            number(s.path_probability),
            s.steps.len().to_string(),
            cells.first().copied().unwrap_or_default().to_string(),
            format!("{} > {}", cells.join(" > "), ctx.event_name()),
            probabilities.join(";"),
            s.events
                .iter()
                .map(|e| e.words(unit))
                .collect::<Vec<_>>()
                .join("; "),
            number(s.weight),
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

/// A probability in scientific notation with at most 15 significant digits.
pub fn number(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    let text = format!("{x:.14e}");
    let Some((mantissa, exponent)) = text.split_once('e') else {
        return text;
    };
    let mantissa = if mantissa.contains('.') {
        mantissa.trim_end_matches('0').trim_end_matches('.')
    } else {
        mantissa
    };
    format!("{mantissa}e{exponent}")
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn fifteen_significant_digits_without_trailing_zeros() {
        assert_eq!(number(1.6249999999999998e-7), "1.625e-7");
        assert_eq!(number(0.5), "5e-1");
        assert_eq!(number(1.0), "1e0");
        assert_eq!(number(0.0), "0e0");
        assert_eq!(number(0.1 + 0.2), "3e-1");
        assert_eq!(number(1.234_567_890_123_45e-300), "1.23456789012345e-300");
    }

    #[test]
    fn reads_back_within_one_part_in_ten_to_the_fifteen() {
        let mut x = 0.123_456_789_012_345_67_f64;
        for _ in 0..10_000 {
            x = (x * 7.31 + 0.017).fract() * 10f64.powi(-((x * 300.0) as i32));
            let back: f64 = number(x).parse().unwrap();
            assert!((back - x).abs() <= 5e-15 * x.abs(), "{x} → {}", number(x));
        }
    }
}
