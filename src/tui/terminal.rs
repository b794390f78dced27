//! The explorer's terminal: whether there is one it can draw on, and whether it is still there.
//! A terminal goes away when its tmux server is killed or its SSH connection drops; the tty is
//! then hung up (reads give nothing, writes fail with EIO, and poll reports POLLHUP at once),
//! and an explorer that kept polling it would spin. The reader thread checks for that on every
//! turn and the main loop ends when it is seen, as it does on a signal.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use crate::exit::ExitError;

/// Set when the terminal is found hung up.
pub static TERMINAL_LOST: AtomicBool = AtomicBool::new(false);

const HEADLESS_HINT: &str =
    "for scripts and pipes use the headless commands: ccmt check, map, run, forward (ccmt --help)";

/// Refuses to start without a terminal that can show a full-screen interface: standard input
/// and output must be terminals, and `TERM` must name one that moves the cursor (`dumb`, or no
/// `TERM` at all, is an editor's shell buffer or a plain log, where the escapes would be
/// printed as text).
pub fn check_usable() -> Result<(), ExitError> {
    if !std::io::stdout().is_terminal() || !std::io::stdin().is_terminal() {
        return Err(ExitError::Input(format!(
            "the explorer needs a terminal; {HEADLESS_HINT}"
        )));
    }
    match std::env::var("TERM") {
        Ok(term) if !term.is_empty() && term != "dumb" => Ok(()),
        _ => Err(ExitError::Input(format!(
            "the explorer needs a terminal that can draw a full screen (TERM is dumb or unset); {HEADLESS_HINT}"
        ))),
    }
}

/// Whether the terminal on standard input has been hung up (or closed).
pub fn hung_up() -> bool {
    #[cfg(unix)]
    {
        let mut fd = libc::pollfd {
            fd: 0,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd, no wait.
        let ready = unsafe { libc::poll(&mut fd, 1, 0) };
        ready > 0 && fd.revents & (libc::POLLHUP | libc::POLLERR | libc::POLLNVAL) != 0
    }
    #[cfg(not(unix))]
    {
        false
    }
}

/// Whether the main loop should end: a signal arrived or the terminal is gone.
pub fn should_end() -> bool {
    crate::interrupt::interrupted() || TERMINAL_LOST.load(Ordering::SeqCst)
}

/// `rx.recv_timeout(timeout)`, but looking at `should_end` every 50 ms, so that an idle
/// explorer still ends promptly after a signal or a hang-up.
pub fn recv_watching<T>(rx: &Receiver<T>, timeout: Duration) -> Result<T, RecvTimeoutError> {
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left.min(Duration::from_millis(50))) {
            Err(RecvTimeoutError::Timeout) if !left.is_zero() && !should_end() => continue,
            other => return other,
        }
    }
}
