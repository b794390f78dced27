//! Where a report goes: standard output, or a file written atomically (a temporary file in the
//! same directory, synced, then renamed), so a reader never sees half a report.

use std::io::Write;
use std::path::Path;

use crate::exit::ExitError;

/// A JSON value, pretty-printed, with a final newline.
pub fn pretty(value: &serde_json::Value) -> String {
    let mut s = serde_json::to_string_pretty(value).expect("JSON values serialize");
    s.push('\n');
    s
}

/// Writes to stdout, or atomically to a file: a temporary file in the same directory, then a
/// rename, so a reader never sees half a report and a failure leaves the old file as it was.
pub fn write_out(
    output: Option<&Path>,
    fill: &mut dyn FnMut(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), ExitError> {
    match output {
        None => {
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            fill(&mut out)
                .and_then(|()| out.flush())
                .or_else(|e| {
                    // A closed pipe (`ccmt run … | head`) is not a failure of ccmt.
                    if e.kind() == std::io::ErrorKind::BrokenPipe {
                        Ok(())
                    } else {
                        Err(e)
                    }
                })
                .map_err(|e| ExitError::Failure(format!("cannot write the output: {e}")))
        }
        Some(path) => ccmt_engine::fsutil::write_atomic_with(path, |w| fill(w))
            .map_err(|e| ExitError::Failure(format!("cannot write {}: {e}", path.display()))),
    }
}
