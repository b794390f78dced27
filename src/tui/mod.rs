//! The interactive terminal explorer: edit the scenario, run map builds and the BPA in the
//! background, browse the sequence tree, see the cell grid and the forward curve. ratatui and
//! crossterm on std threads and channels: one thread reads the terminal, jobs run on their own
//! threads, and the main loop draws and hands every event to `App`.

pub mod app;
pub mod editor;
pub mod keymap;
pub mod render;
pub mod terminal;
pub mod tree;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, Sender};
use std::time::Duration;

use crossterm::event::{self, Event, KeyEventKind};

use crate::exit::ExitError;
use app::{App, AppEvent};
use ccmt_engine::scenario::ScenarioDocument;
use keymap::Keymap;

/// A test hook, in builds with debug assertions only (the test profile; never a release
/// build): set, it makes the explorer panic after its first frame, for the end-to-end test
/// that the terminal is restored on a panic (tests/e2e/tui.sh).
#[cfg(debug_assertions)]
pub const PANIC_TEST_VARIABLE: &str = "CCMT_TEST_PANIC";

/// Keymap files larger than this are refused before they are parsed.
pub const MAX_KEYMAP_BYTES: u64 = 1024 * 1024;

/// Where a user keymap is looked for when `--keymap` is not given.
pub fn user_keymap_path() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(base.join("ccmt").join("keymap.toml"))
}

/// The keymap: the default, with the user's file merged over it.
pub fn load_keymap(explicit: Option<&Path>) -> Result<Keymap, ExitError> {
    let path = match explicit {
        Some(p) => Some(p.to_path_buf()),
        None => user_keymap_path().filter(|p| p.exists()),
    };
    match path {
        None => Ok(Keymap::default_keys()),
        Some(p) => {
            let text = ccmt_engine::bounded::read_text(&p, MAX_KEYMAP_BYTES).map_err(|e| {
                ExitError::Input(format!("{}: cannot read the keymap: {e}", p.display()))
            })?;
            Keymap::with_user_file(&text, &p.display().to_string()).map_err(ExitError::Input)
        }
    }
}

/// The scenario the explorer opens: a file, or the embedded default.
pub fn open_document(
    path: Option<&Path>,
) -> Result<(ScenarioDocument, ccmt_engine::model::Model), ExitError> {
    match path {
        Some(p) => Ok(ScenarioDocument::open(p)?),
        None => {
            let document = ScenarioDocument::from_text(
                None,
                crate::EMBEDDED_SCENARIO_NAME,
                Path::new("."),
                crate::EMBEDDED_SCENARIO,
            )?;
            let model = document.model()?;
            Ok((document, model))
        }
    }
}

/// Runs the explorer until the user quits.
pub fn run(
    path: Option<&Path>,
    keymap_file: Option<&Path>,
    cache: Option<PathBuf>,
) -> Result<(), ExitError> {
    // The files first: a bad keymap or scenario is reported the same with or without a
    // terminal.
    let (document, model) = open_document(path)?;
    let keymap = load_keymap(keymap_file)?;
    terminal::check_usable()?;
    let (tx, rx) = mpsc::channel();
    let app = App::with_cache(document, model, keymap, tx.clone(), cache);
    let mut terminal = ratatui::try_init()
        .map_err(|e| ExitError::Failure(format!("cannot set up the terminal: {e}")))?;
    // A signal the loop does not see in time ends the process from its own thread, which
    // gives the terminal back first.
    crate::interrupt::restore_terminal_with(Some(ratatui::restore));
    let stop = Arc::new(AtomicBool::new(false));
    let reader = spawn_reader(tx, Arc::clone(&stop));
    let result = event_loop(&mut terminal, app, &rx);
    stop.store(true, Ordering::Relaxed);
    ratatui::restore();
    crate::interrupt::restore_terminal_with(None);
    let _ = reader.join();
    result
}

fn spawn_reader(tx: Sender<AppEvent>, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        while !stop.load(Ordering::Relaxed) {
            if terminal::hung_up() {
                terminal::TERMINAL_LOST.store(true, Ordering::SeqCst);
                // Wakes the main loop, which then sees the flag.
                let _ = tx.send(AppEvent::Tick);
                break;
            }
            match event::poll(Duration::from_millis(50)) {
                Ok(true) => {
                    let sent = match event::read() {
                        Ok(Event::Key(k)) if k.kind != KeyEventKind::Release => {
                            tx.send(AppEvent::Key(k))
                        }
                        Ok(Event::Resize(..)) => tx.send(AppEvent::Resize),
                        Ok(_) => Ok(()),
                        Err(_) => {
                            terminal::TERMINAL_LOST.store(true, Ordering::SeqCst);
                            let _ = tx.send(AppEvent::Tick);
                            break;
                        }
                    };
                    if sent.is_err() {
                        break;
                    }
                }
                Ok(false) => {}
                Err(_) => {
                    terminal::TERMINAL_LOST.store(true, Ordering::SeqCst);
                    let _ = tx.send(AppEvent::Tick);
                    break;
                }
            }
        }
    })
}

fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    mut app: App,
    rx: &mpsc::Receiver<AppEvent>,
) -> Result<(), ExitError> {
    let theme = render::Theme::from_env();
    #[cfg(debug_assertions)]
    let panic_test = std::env::var_os(PANIC_TEST_VARIABLE).is_some();
    #[cfg(not(debug_assertions))]
    let panic_test = false;
    loop {
        terminal
            .draw(|f| render::draw(f, &mut app, theme))
            .map_err(|e| ExitError::Failure(format!("cannot draw: {e}")))?;
        if panic_test {
            panic!("CCMT_TEST_PANIC is set: a forced panic to test that the terminal is restored");
        }
        // Redraw often while jobs run, for their progress.
        let timeout = if app.busy() {
            Duration::from_millis(100)
        } else {
            Duration::from_millis(500)
        };
        match terminal::recv_watching(rx, timeout) {
            Ok(event) => app.handle(event),
            Err(RecvTimeoutError::Timeout) => app.handle(AppEvent::Tick),
            Err(RecvTimeoutError::Disconnected) => break,
        }
        while let Ok(event) = rx.try_recv() {
            app.handle(event);
        }
        // SIGTERM, SIGHUP (or SIGINT from outside the terminal), or a terminal that went
        // away, ends the explorer at once.
        if app.quit || terminal::should_end() {
            break;
        }
    }
    app.shutdown(Duration::from_millis(200));
    if crate::interrupt::INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst) {
        return Err(ExitError::Interrupted);
    }
    if terminal::TERMINAL_LOST.load(Ordering::SeqCst) {
        return Err(ExitError::Failure(
            "the terminal went away (hung up)".into(),
        ));
    }
    Ok(())
}
