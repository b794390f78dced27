//! The explorer without a terminal: the app driven key by key, its jobs run for real, and the
//! whole screen rendered to ratatui's `TestBackend`, snapshotted with insta (start-up, a bad
//! value in the editor, a running job, the tree opened with its detail, the grid, help, a
//! terminal too small). State tests: an edit of `ε` or of a failure probability re-runs the BPA
//! without running the simulator; a new reachable configuration extends the map; a threshold
//! edit marks the map stale; cancel; quit during a job; unsaved edits; atomic save and the
//! changed-on-disk question; export; search; tree moves; reverse video and no colour under
//! `NO_COLOR`. The editor refuses bad values with the very words `ccmt check` prints for the
//! same edit in a file, and a simulator that panics fails the job with the cell, the sample and
//! the panic's words while the explorer stays up and caches nothing.

use crate::driver::{key, keys, open, press, screen, settle};

use std::path::Path;
use std::sync::mpsc::{self};
use std::time::{Duration, Instant};

use ccmt::tui::app::{App, AppEvent, Popup, View};
use ccmt::tui::keymap::Keymap;
use ccmt::tui::render::{self, Theme};
use ccmt_engine::scenario::ScenarioDocument;
use crossterm::event::KeyCode;
use ratatui::Terminal;
use ratatui::backend::TestBackend;

const DRIFT: &str = "scenarios/drift-analytic.toml";

/// Times and rates change from run to run; the snapshots hide them.
macro_rules! snapshot {
    ($name:expr, $text:expr) => {
        insta::with_settings!({filters => vec![
            (r"\d+\.\d+ s\b", "[s]"),
            (r"\d+ samples/s", "[rate]"),
        ]}, {
            insta::assert_snapshot!($name, $text);
        });
    };
}

#[test]
fn start_up_builds_the_map_and_shows_the_tree() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    assert!(app.map_is_current() && app.analysis_is_current());
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("◆ End of track (Top Event)"), "{s}");
    snapshot!("start_up", s);
}

#[test]
fn the_tree_expands_and_the_detail_decodes_the_node() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    // Ranked by path probability, the fourth depth-1 node is [8 1]: Nominal in [7, 8), half
    // its points cross 8 m.
    keys(&mut app, &rx, "sjjj");
    press(&mut app, &rx, KeyCode::Right);
    press(&mut app, &rx, KeyCode::Down);
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("▾ [8 1]  P=0.5  path=0.5"), "{s}");
    assert!(s.contains("Cell [7 1]  · 2 steps to End of track"), "{s}");
    assert!(s.contains("Position     [6, 7) m"), "{s}");
    assert!(s.contains("Governor     Nominal"), "{s}");
    assert!(
        s.contains("g = 0.5: 2 of 4 sample points land in the next cell in time, [8 1]"),
        "{s}"
    );
    assert!(s.contains("h = 0.9989: Governor stays Nominal"), "{s}");
    snapshot!("tree_and_detail", s);
}

#[test]
fn editing_truncation_reruns_the_bpa_without_rebuilding_the_map() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    let builds = app.counters;
    let samples = app.map.as_ref().unwrap().stats.samples;
    let before = app.analysis().unwrap().tree.nodes.len();
    // To the editor, last field (truncation), a decade up twice: 1e-9 → 1e-7.
    app.perform(ccmt::tui::keymap::Action::FocusPrev);
    keys(&mut app, &rx, "Gll");
    assert_eq!(app.model.analysis.truncation.threshold(), 1e-7);
    assert_eq!(app.counters.map_builds, builds.map_builds, "no map rebuild");
    assert_eq!(app.counters.map_resumes, builds.map_resumes);
    assert_eq!(app.counters.analyses, builds.analyses + 2);
    assert_eq!(
        app.map.as_ref().unwrap().stats.samples,
        samples,
        "the simulator did not run"
    );
    let after = app.analysis().unwrap().tree.nodes.len();
    assert!(after < before, "{after} nodes after, {before} before");
    assert!(app.analysis_is_current());
    assert!(app.document.is_dirty());
    assert!(app.document.text().contains("truncation = 1e-7"));
}

#[test]
fn editing_a_failure_probability_is_live_too() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    let builds = app.counters.map_builds;
    let field = app
        .fields
        .iter()
        .position(|f| f.label == "P Nominal → Degraded")
        .unwrap();
    app.editor.selected = field;
    app.perform(ccmt::tui::keymap::Action::FocusPrev);
    keys(&mut app, &rx, "h");
    assert_eq!(app.counters.map_builds, builds);
    let h = &app.model.components[0].matrix;
    assert_eq!(h.get(0, 1), 1e-4);
    assert!(app.analysis_is_current());
}

/// An uncertain entry, `{ value = 2e-7, error_factor = 3 }`: its value and its error factor
/// are live fields, and stepping the value keeps the table and its error factor.
#[test]
fn an_uncertain_failure_probability_is_a_live_field() {
    let (mut app, rx) = open(Path::new("scenarios/paper-baseline.toml"));
    settle(&mut app, &rx);
    let builds = app.counters.map_builds;
    let labels: Vec<&str> = app.fields.iter().map(|f| f.label.as_str()).collect();
    assert!(
        labels.contains(&"EF Normal → Minor Brake Fault"),
        "{labels:?}"
    );
    let field = app
        .fields
        .iter()
        .position(|f| f.label == "P Normal → Minor Brake Fault")
        .unwrap();
    app.editor.selected = field;
    app.perform(ccmt::tui::keymap::Action::FocusPrev);
    keys(&mut app, &rx, "l");
    assert_eq!(app.counters.map_builds, builds, "no map rebuild");
    assert_eq!(app.model.components[0].matrix.get(0, 1), 2e-6);
    assert!(app.analysis_is_current());
    let text = app.document.text();
    assert!(
        text.contains("{ value = 2e-6, error_factor = 3 }"),
        "{text}"
    );
    assert_eq!(app.model.components[0].uncertain.len(), 2);
}

#[test]
fn a_new_reachable_configuration_resumes_the_map() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    let cells = app.map.as_ref().unwrap().stats.cells_mapped;
    // Degraded → Nominal (a repair) was impossible; making it possible reaches no new cell
    // configuration here, so the resumed build simulates nothing new.
    let field = app
        .fields
        .iter()
        .position(|f| f.label == "P Degraded → Nominal")
        .unwrap();
    app.editor.selected = field;
    app.focus = ccmt::tui::app::Focus::Editor;
    app.handle(key(KeyCode::Enter));
    for _ in 0..3 {
        app.handle(key(KeyCode::Backspace));
    }
    keys(&mut app, &rx, "1e-3");
    // The row no longer sums to 1 unless "rest" absorbs it: it does ([0, "rest", 1e-3]).
    press(&mut app, &rx, KeyCode::Enter);
    assert!(
        app.editor.editing.is_none(),
        "{:?}",
        app.editor.editing.as_ref().map(|e| &e.problem)
    );
    assert_eq!(app.counters.map_resumes, 1);
    assert_eq!(app.counters.map_builds, 1);
    assert!(app.map_is_current());
    assert_eq!(app.map.as_ref().unwrap().stats.cells_mapped, cells);
    assert!(app.analysis_is_current());
}

#[test]
fn a_bad_value_is_explained_and_never_accepted() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    let before = app.document.text();
    let upper = app.fields.iter().position(|f| f.label == "upper").unwrap();
    app.editor.selected = upper;
    app.focus = ccmt::tui::app::Focus::Editor;
    app.handle(key(KeyCode::Enter));
    for _ in 0..4 {
        app.handle(key(KeyCode::Backspace));
    }
    keys(&mut app, &rx, "-5");
    let problem = app
        .editor
        .editing
        .as_ref()
        .unwrap()
        .problem
        .clone()
        .unwrap();
    assert!(
        problem.contains("upper (-5) must be greater than lower (0)"),
        "{problem}"
    );
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("✗ `variables[1].upper`:"), "{s}");
    snapshot!("editor_bad_value", s);
    press(&mut app, &rx, KeyCode::Enter);
    assert!(
        app.editor.editing.is_some(),
        "Enter keeps the editor open on a bad value"
    );
    press(&mut app, &rx, KeyCode::Esc);
    assert_eq!(app.document.text(), before, "nothing changed");
    // Text that is not a number at all.
    app.handle(key(KeyCode::Enter));
    keys(&mut app, &rx, "x");
    let problem = app
        .editor
        .editing
        .as_ref()
        .unwrap()
        .problem
        .clone()
        .unwrap();
    assert!(problem.contains("is not a number"), "{problem}");
}

#[test]
fn a_threshold_edit_marks_the_map_stale() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    app.auto_rebuild = false;
    let velocity = app
        .fields
        .iter()
        .position(|f| f.label == "velocity.x")
        .unwrap();
    app.editor.selected = velocity;
    app.focus = ccmt::tui::app::Focus::Editor;
    keys(&mut app, &rx, "l");
    assert!(!app.map_is_current());
    assert!(!app.analysis_is_current());
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("map STALE"), "{s}");
    assert!(s.contains("results STALE"), "{s}");
    assert!(s.contains("STALE: settings changed"), "{s}");
    // With auto-rebuild on, the map is rebuilt and the results are current again.
    let builds = app.counters.map_builds;
    app.perform(ccmt::tui::keymap::Action::ToggleAutoRebuild);
    settle(&mut app, &rx);
    assert_eq!(app.counters.map_builds, builds + 1);
    assert!(app.map_is_current() && app.analysis_is_current());
}

#[test]
fn cancel_stops_a_job_and_the_screen_shows_it_running() {
    let dir = tempfile::tempdir().unwrap();
    let (mut app, rx) = open(&ccmt_testkit::slow_scenario(dir.path()));
    std::thread::sleep(Duration::from_millis(300));
    app.handle(AppEvent::Tick);
    assert!(app.busy());
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("map build"), "{s}");
    // The whole build is bounded by every cell of the space, as the editor's size line counts.
    let cells = app.model.space.regular_cells();
    assert!(s.contains(&format!("{cells} cells ·")), "{s}");
    assert!(s.contains(&format!("mapped of at most {cells}")), "{s}");
    assert!(!s.contains("ETA"), "{s}");
    insta::with_settings!({filters => vec![
        (r"(?m)^ map build .*$", " map build [bar, cells, rate, elapsed, ETA]"),
        (r"/\S*/slow\.toml", "[dir]/slow.toml"),
    ]}, {
        insta::assert_snapshot!("running_job", s);
    });
    let started = Instant::now();
    app.handle(key(KeyCode::Char('c')));
    settle(&mut app, &rx);
    assert!(started.elapsed() < Duration::from_secs(5));
    assert!(!app.busy());
    assert_eq!(app.status, "map build cancelled");
    assert!(app.map.is_none());
}

#[test]
fn quitting_during_a_job_ends_it() {
    let dir = tempfile::tempdir().unwrap();
    let (mut app, rx) = open(&ccmt_testkit::slow_scenario(dir.path()));
    std::thread::sleep(Duration::from_millis(200));
    assert!(app.busy());
    app.handle(key(KeyCode::Char('q')));
    assert!(app.quit, "no unsaved edits: q quits at once");
    let asked = Instant::now();
    // The requirement is 200 ms; the margin is for a loaded test machine. The time it took is
    // printed (`--nocapture`) and recorded in docs/performance.md.
    assert!(app.shutdown(Duration::from_millis(2000)), "the job ended");
    eprintln!("the map job ended {:?} after the quit", asked.elapsed());
    assert!(!app.busy());
    drop(rx);
}

#[test]
fn quitting_with_unsaved_edits_asks_first() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    app.focus = ccmt::tui::app::Focus::Editor;
    keys(&mut app, &rx, "Gl");
    keys(&mut app, &rx, "q");
    assert!(!app.quit);
    assert!(matches!(app.popup, Some(Popup::Confirm { .. })));
    keys(&mut app, &rx, "n");
    assert!(!app.quit && app.popup.is_none());
    keys(&mut app, &rx, "q");
    keys(&mut app, &rx, "y");
    assert!(app.quit);
}

#[test]
fn saving_is_atomic_and_asks_before_overwriting_a_changed_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cart.toml");
    std::fs::copy(DRIFT, &path).unwrap();
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    app.focus = ccmt::tui::app::Focus::Editor;
    keys(&mut app, &rx, "Gl");
    keys(&mut app, &rx, "w");
    let saved = std::fs::read_to_string(&path).unwrap();
    assert!(saved.contains("truncation = 1e-8"), "{saved}");
    assert!(
        saved.starts_with("# An analytic scenario"),
        "comments are kept"
    );
    assert!(!app.document.is_dirty());
    // The saved file reads back as the same scenario.
    let (reread, _) = ScenarioDocument::open(&path).unwrap();
    assert_eq!(reread.text(), app.document.text());
    // Someone else changes the file; the next save asks, and "n" leaves their version.
    std::fs::write(&path, saved.replace("depth = 6", "depth = 5")).unwrap();
    keys(&mut app, &rx, "l");
    keys(&mut app, &rx, "w");
    assert!(
        matches!(app.popup, Some(Popup::Confirm { .. })),
        "{:?}",
        app.popup
    );
    keys(&mut app, &rx, "n");
    assert!(
        std::fs::read_to_string(&path)
            .unwrap()
            .contains("depth = 5")
    );
    keys(&mut app, &rx, "w");
    keys(&mut app, &rx, "y");
    let now = std::fs::read_to_string(&path).unwrap();
    assert!(
        now.contains("depth = 6") && now.contains("truncation = 1e-7"),
        "{now}"
    );
    // No temporary files are left beside it.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn export_writes_the_tree() {
    let dir = tempfile::tempdir().unwrap();
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    let out = dir.path().join("tree.csv");
    keys(&mut app, &rx, "e");
    let Some(Popup::Prompt { .. }) = &app.popup else {
        panic!("a prompt for the file name")
    };
    // Replace the proposed name.
    for _ in 0..40 {
        app.handle(key(KeyCode::Backspace));
    }
    keys(&mut app, &rx, out.to_str().unwrap());
    press(&mut app, &rx, KeyCode::Enter);
    let csv = std::fs::read_to_string(&out).unwrap();
    assert!(csv.starts_with("rank,path_probability"));
    assert_eq!(
        csv.lines().count(),
        1 + app.analysis().unwrap().tree.nodes.len()
    );
}

#[test]
fn search_finds_cells_and_states() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    keys(&mut app, &rx, "/");
    keys(&mut app, &rx, "[3 1]");
    press(&mut app, &rx, KeyCode::Enter);
    assert!(
        app.status.ends_with("nodes match `[3 1]`"),
        "{}",
        app.status
    );
    let node = app.tree.selected_node().unwrap();
    let a = app.analysis().cloned().unwrap();
    let map = app.results.as_ref().unwrap().map.clone();
    let cell = map.state_cell(a.tree.nodes[node as usize].state as usize);
    assert_eq!(map.space().vector(cell).to_string(), "[3 1]");
    keys(&mut app, &rx, "/");
    keys(&mut app, &rx, "failed");
    press(&mut app, &rx, KeyCode::Enter);
    let node = app.tree.selected_node().unwrap();
    let cell = map.state_cell(a.tree.nodes[node as usize].state as usize);
    assert_eq!(cell.config.0, 2, "a Failed cell");
}

#[test]
fn tree_moves_parent_sibling_and_sort() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    let a = app.analysis().cloned().unwrap();
    keys(&mut app, &rx, "l");
    let first = app.tree.selected_node().unwrap();
    keys(&mut app, &rx, "l");
    // Into the first child.
    let child = app.tree.selected_node().unwrap();
    assert_eq!(a.tree.nodes[child as usize].parent, first);
    keys(&mut app, &rx, "J");
    let sibling = app.tree.selected_node().unwrap();
    assert_eq!(a.tree.nodes[sibling as usize].parent, first);
    assert_ne!(sibling, child);
    keys(&mut app, &rx, "K");
    assert_eq!(app.tree.selected_node(), Some(child));
    keys(&mut app, &rx, "p");
    assert_eq!(app.tree.selected_node(), Some(first));
    keys(&mut app, &rx, "h");
    // Weight (the default), path probability, cell, and round again.
    keys(&mut app, &rx, "s");
    assert!(
        app.status.contains("ranked by path probability"),
        "{}",
        app.status
    );
    keys(&mut app, &rx, "s");
    assert!(app.status.contains("ranked by cell"), "{}", app.status);
    keys(&mut app, &rx, "s");
    assert!(app.status.contains("ranked by weight"), "{}", app.status);
    keys(&mut app, &rx, "g");
    assert_eq!(app.tree.selected, 0);
}

#[test]
fn grid_chart_help_and_small_terminal() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    keys(&mut app, &rx, "2");
    assert_eq!(app.view, View::Grid);
    let s = screen(&mut app, 120, 36);
    assert!(
        s.contains("Cell grid · Position across, configuration down"),
        "{s}"
    );
    snapshot!("grid", s);
    keys(&mut app, &rx, "3");
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("P(End of track by step k)"), "{s}");
    keys(&mut app, &rx, "?");
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("Help"), "{s}");
    snapshot!("help", s);
    press(&mut app, &rx, KeyCode::Esc);
    assert!(app.popup.is_none());
    let s = screen(&mut app, 60, 20);
    assert!(
        s.contains("The terminal is 60×20; ccmt needs at least 80×24."),
        "{s}"
    );
    snapshot!("too_small", s);
}

#[test]
fn popups_take_their_keys_from_the_keymap() {
    let (tx, rx) = mpsc::channel();
    let (doc, model) = ScenarioDocument::open(Path::new(DRIFT)).unwrap();
    let user = "[confirm]\nyes = [\"o\"]\nno = [\"x\"]\n[popup]\nclose = [\"z\"]\n[input]\ndiscard = [\"f2\"]\n";
    let keymap = Keymap::with_user_file(user, "test").unwrap();
    let mut app = App::new(doc, model, keymap, tx);
    settle(&mut app, &rx);
    // Help closes with the remapped key only, and lists the popup keys.
    keys(&mut app, &rx, "?");
    let s = screen(&mut app, 120, 120);
    assert!(s.contains("Help · z closes"), "{s}");
    assert!(s.contains("answer yes"), "{s}");
    keys(&mut app, &rx, "q");
    assert!(
        matches!(app.popup, Some(Popup::Help { .. })),
        "q no longer closes help"
    );
    keys(&mut app, &rx, "z");
    assert!(app.popup.is_none());
    // The question takes o and x, not y and n.
    app.focus = ccmt::tui::app::Focus::Editor;
    keys(&mut app, &rx, "Gl");
    keys(&mut app, &rx, "q");
    assert!(screen(&mut app, 120, 36).contains("Confirm · o/x"));
    keys(&mut app, &rx, "y");
    assert!(!app.quit && matches!(app.popup, Some(Popup::Confirm { .. })));
    keys(&mut app, &rx, "x");
    assert!(!app.quit && app.popup.is_none());
    // Typing: Esc is text-less now; F2 drops the value.
    press(&mut app, &rx, KeyCode::Enter);
    assert!(app.editor.editing.is_some());
    press(&mut app, &rx, KeyCode::Esc);
    assert!(
        app.editor.editing.is_some(),
        "Esc is no longer bound to discard"
    );
    press(&mut app, &rx, KeyCode::F(2));
    assert!(app.editor.editing.is_none());
    keys(&mut app, &rx, "q");
    keys(&mut app, &rx, "o");
    assert!(app.quit);
}

#[test]
fn the_help_lists_every_key_of_the_live_keymap() {
    let (tx, _rx) = mpsc::channel();
    let (doc, model) = ScenarioDocument::open(Path::new(DRIFT)).unwrap();
    let keymap = Keymap::with_user_file("[global]\nhelp = [\"f1\"]\n", "test").unwrap();
    let mut app = App::new(doc, model, keymap, tx);
    app.handle(key(KeyCode::F(1)));
    let s = screen(&mut app, 120, 60);
    assert!(s.contains("F1"), "{s}");
    assert!(s.contains("this help"), "{s}");
    app.shutdown(Duration::from_secs(5));
}

#[test]
fn selection_is_reverse_video_not_colour_alone() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    let mut terminal = Terminal::new(TestBackend::new(120, 36)).unwrap();
    terminal
        .draw(|f| render::draw(f, &mut app, Theme { color: false }))
        .unwrap();
    let buffer = terminal.backend().buffer();
    // The selected row is the first depth-1 node, row 5 of the screen (under the header,
    // the pane's border, the tree's summary line, the legend and the Top Event).
    let reversed = (0..120u16).any(|x| {
        buffer[(x, 5)]
            .modifier
            .contains(ratatui::style::Modifier::REVERSED)
    });
    assert!(reversed);
    // And no cell has a colour under NO_COLOR.
    for y in 0..36u16 {
        for x in 0..120u16 {
            assert_eq!(
                buffer[(x, y)].fg,
                ratatui::style::Color::Reset,
                "({x}, {y})"
            );
        }
    }
}

/// Types `value` into the editor field at `key` and returns what the editor says about it.
fn editor_problem(app: &mut App, key_path: &str, value: &str) -> String {
    let at = app
        .fields
        .iter()
        .position(|f| f.key.to_string() == key_path)
        .unwrap_or_else(|| panic!("no editor field `{key_path}`"));
    app.editor.selected = at;
    app.focus = ccmt::tui::app::Focus::Editor;
    app.handle(key(KeyCode::Enter));
    for _ in 0..40 {
        app.handle(key(KeyCode::Backspace));
    }
    for c in value.chars() {
        app.handle(key(KeyCode::Char(c)));
    }
    let problem = app.editor.editing.as_ref().unwrap().problem.clone();
    app.handle(key(KeyCode::Esc));
    problem.unwrap_or_else(|| panic!("`{key_path}` = {value} was accepted"))
}

/// What `ccmt check` says about a file, without its `file:line:col: ` prefix.
fn check_message(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("edited.toml");
    std::fs::write(&path, text).unwrap();
    let out = assert_cmd::Command::cargo_bin("ccmt")
        .unwrap()
        .arg("check")
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr).trim().to_string();
    let at = stderr.find('`').unwrap_or_else(|| panic!("{stderr}"));
    stderr[at..].to_string()
}

#[test]
fn the_editor_refuses_with_the_same_words_as_the_command_line() {
    // (scenario, field, typed value, the same edit made to the file's text)
    let cases = [
        (
            DRIFT,
            "variables[1].upper",
            "-5",
            ("upper = 10", "upper = -5"),
        ),
        (
            DRIFT,
            "variables[1].cells",
            "0",
            ("cells = 10", "cells = 0"),
        ),
        (DRIFT, "time.dt", "0", ("dt = 1.0 ", "dt = 0 ")),
        (
            DRIFT,
            "analysis.truncation",
            "2",
            ("truncation = 1e-9", "truncation = 2"),
        ),
        (DRIFT, "analysis.depth", "0", ("depth = 6", "depth = 0")),
        (
            DRIFT,
            "components[1].per_step[1][2]",
            "-0.1",
            ("[\"rest\", 1e-3, 1e-4]", "[\"rest\", -0.1, 1e-4]"),
        ),
        (
            DRIFT,
            "components[1].per_step[3][3]",
            "0.5",
            ("[0, 0, 1],", "[0, 0, 0.5],"),
        ),
        (
            "scenarios/paper-baseline.toml",
            "system.strong_brake_clearance",
            "30",
            (
                "strong_brake_clearance = 10.0",
                "strong_brake_clearance = 30",
            ),
        ),
        (
            "scenarios/paper-baseline.toml",
            "system.speed_limit",
            "-15",
            ("speed_limit = 15.0", "speed_limit = -15"),
        ),
    ];
    for (scenario, field, value, (from, to)) in cases {
        let (mut app, _rx) = open(Path::new(scenario));
        let in_editor = editor_problem(&mut app, field, value);
        let text = std::fs::read_to_string(scenario).unwrap();
        assert_eq!(text.matches(from).count(), 1, "`{from}` in {scenario}");
        let on_command_line = check_message(&text.replace(from, to));
        assert_eq!(in_editor, on_command_line, "{scenario}: {field} = {value}");
        assert!(app.shutdown(Duration::from_secs(5)));
    }
}

/// The drift system, except that it panics on the points of one cell.
struct PanicsInCell3(std::sync::Arc<dyn ccmt_engine::system::System>);

impl ccmt_engine::system::System for PanicsInCell3 {
    fn kind(&self) -> &'static str {
        self.0.kind()
    }
    fn fingerprint(&self) -> String {
        self.0.fingerprint()
    }
    fn step(&self, dt: f64, state: &mut [f64], modes: &mut [u32], components: &[u32]) {
        if (2.0..3.0).contains(&state[0]) {
            panic!("the model gave up at x = {}", state[0]);
        }
        self.0.step(dt, state, modes, components);
    }
}

#[test]
fn a_simulator_panic_fails_the_job_keeps_the_explorer_up_and_caches_nothing() {
    let cache = tempfile::tempdir().unwrap();
    let (tx, rx) = mpsc::channel();
    let (doc, mut model) = ScenarioDocument::open(Path::new(DRIFT)).unwrap();
    model.system = std::sync::Arc::new(PanicsInCell3(model.system.clone()));
    let mut app = App::with_cache(
        doc,
        model,
        Keymap::default_keys(),
        tx,
        Some(cache.path().to_path_buf()),
    );
    settle(&mut app, &rx);
    assert_eq!(app.status, "the map build failed");
    assert!(app.map.is_none() && app.results.is_none());
    let Some(Popup::Message { text, .. }) = &app.popup else {
        panic!("no message: {:?}", app.popup);
    };
    // The cell (1-based, as the paper prints it), the sample and the panic's own words.
    assert!(text.contains("in cell [3 "), "{text}");
    assert!(text.contains("sample 1 of 4"), "{text}");
    assert!(text.contains("the model gave up at x = 2.125"), "{text}");
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("Map build failed"), "{s}");
    // Nothing was cached, so the next open cannot trust a map of a failed build.
    let cached = ccmt_testkit::files_under(cache.path());
    assert!(cached.is_empty(), "{cached:?}");
    // The explorer still answers: the message closes and the help opens.
    press(&mut app, &rx, KeyCode::Esc);
    assert!(app.popup.is_none());
    press(&mut app, &rx, KeyCode::Char('?'));
    assert!(app.popup.is_some());
    assert!(!app.quit);
}

#[test]
fn a_failure_rate_written_as_an_expression_is_an_editable_live_field() {
    let (mut app, rx) = open(Path::new("scenarios/holdup-tank.toml"));
    settle(&mut app, &rx);
    let builds = app.counters.map_builds;
    let field = app
        .fields
        .iter()
        .position(|f| f.group == "Component P1" && f.label == "rate working → stuck on")
        .unwrap_or_else(|| {
            panic!(
                "{:?}",
                app.fields.iter().map(|f| &f.label).collect::<Vec<_>>()
            )
        });
    assert!(app.fields[field].live);
    app.editor.selected = field;
    app.focus = ccmt::tui::app::Focus::Editor;
    press(&mut app, &rx, KeyCode::Enter);
    assert_eq!(app.editor.editing.as_ref().unwrap().input.value(), "1/438");
    for _ in 0..5 {
        app.handle(key(KeyCode::Backspace));
    }
    keys(&mut app, &rx, "1/219");
    press(&mut app, &rx, KeyCode::Enter);
    assert!(app.editor.editing.is_none(), "accepted");
    assert_eq!(
        app.counters.map_builds, builds,
        "a rate never re-runs the simulator"
    );
    assert!(app.analysis_is_current());
    // Permanent failures from `working` at total rate Λ over dt: P(→ stuck on) is
    // λ_on / Λ · (1 - e^{-Λ dt}) (semantics §2), with dt = 1/6 h.
    let (on, off, dt) = (1.0 / 219.0, 1.0 / 438.0, 1.0 / 6.0);
    let expected = on / (on + off) * (1.0 - f64::exp(-(on + off) * dt));
    let p = app.model.components[0].matrix.get(0, 1);
    assert!((p - expected).abs() < 1e-15, "{p} vs {expected}");
    assert!(
        app.document
            .text()
            .contains(r#"rates = [[0, "1/219", "1/438"]"#)
    );
}

#[test]
fn the_chart_horizon_is_a_live_field() {
    let (mut app, rx) = open(Path::new("scenarios/holdup-tank.toml"));
    settle(&mut app, &rx);
    let steps = |app: &App| ccmt::tui::app::curve(app.analysis().unwrap()).len();
    assert_eq!(
        steps(&app),
        6001,
        "the tank's chart runs 6000 steps, to 1000 h"
    );
    let builds = app.counters.map_builds;
    let field = app
        .fields
        .iter()
        .position(|f| f.key.to_string() == "analysis.horizon")
        .unwrap();
    app.editor.selected = field;
    app.focus = ccmt::tui::app::Focus::Editor;
    press(&mut app, &rx, KeyCode::Enter);
    for _ in 0..4 {
        app.handle(key(KeyCode::Backspace));
    }
    keys(&mut app, &rx, "120");
    press(&mut app, &rx, KeyCode::Enter);
    assert_eq!(app.counters.map_builds, builds, "the map stays");
    assert!(app.analysis_is_current());
    assert_eq!(steps(&app), 121);
}
