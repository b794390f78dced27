//! Ctrl-C (SIGINT) and SIGTERM: one process-wide flag that every long computation of a command,
//! and the explorer's main loop, watches.

use std::sync::atomic::{AtomicBool, Ordering};

/// Set by Ctrl-C (SIGINT) or SIGTERM.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Routes SIGINT and SIGTERM to `INTERRUPTED` (once per process).
pub fn catch_interrupts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    });
}

/// Whether a signal has arrived.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}
