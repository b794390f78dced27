//! Ctrl-C (SIGINT), SIGTERM and SIGHUP: one process-wide flag that every long computation of a
//! command, and the explorer's main loop, watches; and a backstop for the phases that cannot
//! look at it often enough (a sort of millions of sequences, one cell whose integration takes
//! seconds, freeing a large map). When the process has not ended `GRACE` after the signal, the
//! signal's thread ends it: temporary files are removed and no file is renamed into place, the
//! cache entries written by this run are removed, the terminal is restored, and the exit
//! status is 130, as when the computation stops by itself.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Set by Ctrl-C (SIGINT), SIGTERM or SIGHUP.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// How long a computation has to notice the flag before the process is ended for it.
pub const GRACE: Duration = Duration::from_millis(150);

/// What the process leaves behind that an interrupted run must not: cache entries written by
/// this run, and the terminal's state to restore.
static CLEANUP: Mutex<Cleanup> = Mutex::new(Cleanup {
    cache_entries: Vec::new(),
    restore_terminal: None,
});

struct Cleanup {
    cache_entries: Vec<PathBuf>,
    restore_terminal: Option<fn()>,
}

fn cleanup() -> std::sync::MutexGuard<'static, Cleanup> {
    CLEANUP
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Taken by whichever thread ends the process, and never given back: the message is printed
/// and the cleanup done once.
static ENDING: Mutex<()> = Mutex::new(());

/// Routes SIGINT, SIGTERM and SIGHUP to `INTERRUPTED` (once per process).
pub fn catch_interrupts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            INTERRUPTED.store(true, Ordering::SeqCst);
            std::thread::sleep(GRACE);
            end_interrupted();
        });
    });
}

/// Whether a signal has arrived.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// A cache entry this run wrote, to remove if the run is interrupted.
pub fn discard_if_interrupted(entry: PathBuf) {
    cleanup().cache_entries.push(entry);
}

/// How to give the terminal back, for an end the explorer's own code does not see.
pub fn restore_terminal_with(restore: Option<fn()>) {
    cleanup().restore_terminal = restore;
}

/// Ends an interrupted process with 130 now, leaving nothing behind: no output file, no cache
/// entry of this run, the terminal restored. When another thread is already ending the
/// process, waits for it.
pub fn end_interrupted() -> ! {
    let guard = ENDING
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    std::mem::forget(guard);
    ccmt_engine::fsutil::abandon_all();
    let cleanup = cleanup();
    for entry in &cleanup.cache_entries {
        let _ = std::fs::remove_file(entry);
    }
    if let Some(restore) = cleanup.restore_terminal {
        restore();
    }
    let _ = std::io::Write::write_all(
        &mut std::io::stderr(),
        format!("error: {}\n", crate::exit::ExitError::Interrupted).as_bytes(),
    );
    // Without unwinding or running exit handlers: other threads may be mid-computation, and
    // what stdout holds unflushed is half a report.
    // SAFETY: `_exit` ends the process; nothing runs after it.
    unsafe { libc::_exit(130) }
}
