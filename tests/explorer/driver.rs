//! Drives the explorer without a terminal for the tests of its screens: open a scenario, feed
//! keys, let the background jobs finish, render the whole screen as text.
#![allow(dead_code)] // each test target uses its own part of the driver

use std::path::Path;
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use ccmt::tui::app::{App, AppEvent};
use ccmt::tui::keymap::Keymap;
use ccmt::tui::render::{self, Theme};
use ccmt_engine::scenario::ScenarioDocument;
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use ratatui::backend::TestBackend;

/// The explorer on a scenario file with the default keys, and the channel its jobs report on.
pub fn open(path: &Path) -> (App, Receiver<AppEvent>) {
    let (tx, rx) = mpsc::channel();
    let (doc, model) = ScenarioDocument::open(path).unwrap_or_else(|e| panic!("{e}"));
    (App::new(doc, model, Keymap::default_keys(), tx), rx)
}

/// Handles events until no job runs and none is waiting.
pub fn settle(app: &mut App, rx: &Receiver<AppEvent>) {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(e) => app.handle(e),
            Err(_) if !app.busy() => {
                app.handle(AppEvent::Tick);
                if !app.busy() {
                    return;
                }
            }
            Err(_) => {}
        }
        assert!(Instant::now() < deadline, "the jobs did not finish");
    }
}

pub fn key(code: KeyCode) -> AppEvent {
    AppEvent::Key(KeyEvent::new(code, KeyModifiers::NONE))
}

/// Types `text` one character at a time, letting the jobs each key starts finish.
pub fn keys(app: &mut App, rx: &Receiver<AppEvent>, text: &str) {
    for c in text.chars() {
        app.handle(key(KeyCode::Char(c)));
        settle(app, rx);
    }
}

pub fn press(app: &mut App, rx: &Receiver<AppEvent>, code: KeyCode) {
    app.handle(key(code));
    settle(app, rx);
}

/// The whole screen at `width` × `height`, without colour, one trimmed line per row.
pub fn screen(app: &mut App, width: u16, height: u16) -> String {
    let mut terminal = Terminal::new(TestBackend::new(width, height)).unwrap();
    terminal
        .draw(|f| render::draw(f, app, Theme { color: false }))
        .unwrap();
    let buffer = terminal.backend().buffer().clone();
    let mut out = String::new();
    for y in 0..buffer.area.height {
        let line: String = (0..buffer.area.width)
            .map(|x| buffer[(x, y)].symbol().to_string())
            .collect();
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}
