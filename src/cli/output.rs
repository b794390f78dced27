//! Where a report goes: standard output, or a file written atomically (a temporary file in the
//! same directory, synced, then renamed), so a reader never sees half a report.

use std::io::Write;
use std::path::Path;

use crate::exit::ExitError;
use crate::interrupt::interrupted;
use crate::printable::PrintableWriter;

/// A JSON value, pretty-printed, with a final newline.
pub fn pretty(value: &serde_json::Value) -> String {
    let mut s = serde_json::to_string_pretty(value).expect("JSON values serialize");
    s.push('\n');
    s
}

/// Writes to stdout, or atomically to a file: a temporary file in the same directory, then a
/// rename, so a reader never sees half a report and a failure leaves the old file as it was.
/// A device or FIFO given as the file (`/dev/stdout`, `/dev/null`) is written into, and a
/// symbolic link has its target replaced. Control characters a name may hold are escaped
/// (`crate::printable`). A signal stops the writing between two writes: the
/// old file stays, and the command ends with 130.
pub fn write_out(
    output: Option<&Path>,
    fill: &mut dyn FnMut(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), ExitError> {
    let result = match output {
        None => {
            let mut out = Watched(PrintableWriter::new(std::io::BufWriter::new(
                std::io::stdout().lock(),
            )));
            fill(&mut out).and_then(|()| out.flush())
        }
        Some(path) => ccmt_engine::fsutil::write_atomic_with(path, |w| {
            let mut out = Watched(PrintableWriter::new(w));
            fill(&mut out)?;
            out.flush()?;
            // The last moment to keep the old file: nothing is renamed after a signal.
            if interrupted() {
                return Err(std::io::Error::other(StoppedBySignal));
            }
            Ok(())
        }),
    };
    match result {
        Ok(()) => Ok(()),
        Err(e) if caused_by_signal(&e) => Err(ExitError::Interrupted),
        // A closed pipe (`ccmt run … | head`) is not a failure of ccmt, whichever writer (CSV,
        // JSON, text) met it first.
        Err(e) if output.is_none() && is_broken_pipe(&e) => Ok(()),
        Err(e) => Err(ExitError::Failure(match output {
            None => format!("cannot write the output: {e}"),
            Some(path) => format!("cannot write {}: {e}", path.display()),
        })),
    }
}

/// The error a write returns once a signal has arrived.
#[derive(Debug, thiserror::Error)]
#[error("interrupted")]
struct StoppedBySignal;

/// A writer that stops at the first write after a signal.
struct Watched<W>(W);

impl<W: Write> Write for Watched<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if interrupted() {
            return Err(std::io::Error::other(StoppedBySignal));
        }
        self.0.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

/// Every error in `e`'s chain of causes, `e` first.
fn causes<'a>(
    e: &'a (dyn std::error::Error + 'static),
) -> impl Iterator<Item = &'a (dyn std::error::Error + 'static)> {
    std::iter::successors(Some(e), |e| e.source())
}

fn caused_by_signal(e: &std::io::Error) -> bool {
    interrupted()
        || e.get_ref().is_some_and(|inner| {
            causes(inner).any(|c| c.downcast_ref::<StoppedBySignal>().is_some())
        })
}

/// Whether a broken pipe is behind an error, however many writers wrapped it.
fn is_broken_pipe(e: &std::io::Error) -> bool {
    causes(e).any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    }) || e.get_ref().is_some_and(|inner| {
        causes(inner).any(|c| {
            c.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
        })
    })
}
