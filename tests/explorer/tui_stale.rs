//! The results on screen always belong to the map they are read with. Every kind of edit
//! (dynamics, partition, failure probability, ε, K, a new reachable configuration) arrives
//! in every state of the jobs (idle, a map build running, the BPA running, a job finished
//! with its result not yet handled), with a deep node of the tree selected; after every
//! event the whole screen is drawn in each view (it must not panic), the Detail must decode
//! the selected node through the results' own map, stale results must say so, and once the
//! jobs settle the tree must equal the tree of a fresh explorer opened on the edited text.

use crate::driver::key;

use std::path::Path;
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use ccmt::tui::app::{App, AppEvent, Focus, View};
use ccmt::tui::keymap::Keymap;
use ccmt::tui::render::{self, Theme};
use ccmt_engine::scenario::ScenarioDocument;
use crossterm::event::KeyCode;
use ratatui::Terminal;
use ratatui::backend::TestBackend;

const DRIFT: &str = "scenarios/drift-analytic.toml";

fn open_text(text: &str) -> (App, Receiver<AppEvent>) {
    let (tx, rx) = mpsc::channel();
    let doc = ScenarioDocument::from_text(None, "drift", Path::new("scenarios"), text).unwrap();
    let model = doc.model().unwrap();
    (App::new(doc, model, Keymap::default_keys(), tx), rx)
}

fn screen(app: &mut App, width: u16, height: u16) -> String {
    let mut terminal = Terminal::new(TestBackend::new(width, height)).unwrap();
    terminal
        .draw(|f| render::draw(f, app, Theme { color: false }))
        .unwrap();
    let buffer = terminal.backend().buffer().clone();
    let mut out = String::new();
    for y in 0..buffer.area.height {
        for x in 0..buffer.area.width {
            out.push_str(buffer[(x, y)].symbol());
        }
        out.push('\n');
    }
    out
}

/// Checks the screen against the results: drawn in every view, the Detail decoding the
/// selected node through the results' map, stale results marked.
fn check_screen(app: &mut App, when: &str) {
    let view = app.view;
    for v in [View::Grid, View::Chart, View::Tree] {
        app.view = v;
        let s = screen(app, 120, 40);
        if app.results.is_some() && !app.analysis_is_current() {
            assert!(s.contains("STALE"), "{when}: stale results unmarked\n{s}");
        }
        if v == View::Tree
            && let (Some(r), Some(node)) = (&app.results, app.tree.selected_node())
            && node != ccmt_engine::bpa::ROOT
        {
            let n = &r.analysis.tree.nodes[node as usize];
            assert!((n.state as usize) < r.map.state_count(), "{when}");
            let cell = r.map.state_cell(n.state as usize);
            let vector = r.map.space().vector(cell).to_string();
            assert!(
                s.contains(&format!("Cell {vector}")),
                "{when}: the Detail does not decode {vector}\n{s}"
            );
        }
    }
    app.view = view;
}

/// Handles events one at a time, checking the screen after each, until no job runs.
fn settle_checking(app: &mut App, rx: &Receiver<AppEvent>, when: &str) {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(e) => {
                app.handle(e);
                check_screen(app, when);
            }
            Err(_) if !app.busy() => return,
            Err(_) => {}
        }
        assert!(Instant::now() < deadline, "{when}: the jobs did not finish");
    }
}

/// Types `value` into the field labelled `label`, handling no job event meanwhile.
fn type_value(app: &mut App, label: &str, value: &str) {
    let field = app
        .fields
        .iter()
        .position(|f| f.label == label)
        .unwrap_or_else(|| panic!("no field {label}"));
    app.focus = Focus::Editor;
    app.editor.selected = field;
    app.handle(key(KeyCode::Enter));
    for _ in 0..40 {
        app.handle(key(KeyCode::Backspace));
    }
    for c in value.chars() {
        app.handle(key(KeyCode::Char(c)));
    }
    app.handle(key(KeyCode::Enter));
    assert!(
        app.editor.editing.is_none(),
        "{label} = {value} refused: {:?}",
        app.editor.editing.as_ref().map(|e| &e.problem)
    );
    app.focus = Focus::Main;
}

/// The deepest row of the fully expanded tree, selected.
fn select_deep_node(app: &mut App, rx: &Receiver<AppEvent>) {
    app.focus = Focus::Main;
    app.view = View::Tree;
    app.handle(key(KeyCode::Char('*')));
    app.handle(key(KeyCode::Char('G')));
    check_screen(app, "deep node selected");
    let r = app.results.as_ref().unwrap();
    let node = app.tree.selected_node().unwrap();
    assert!(r.analysis.tree.depth(node) >= 3);
    // Nothing runs yet.
    assert!(rx.try_recv().is_err());
}

#[derive(Debug, Clone, Copy)]
enum JobState {
    Idle,
    MapRunning,
    BpaRunning,
    /// A map build finished, its result waiting unhandled.
    MapFinished,
}

/// Sorted (cell vectors of the sequence, path probability) of every node.
fn sequences(app: &App) -> Vec<(Vec<String>, f64)> {
    let r = app.results.as_ref().unwrap();
    let tree = &r.analysis.tree;
    let mut out: Vec<(Vec<String>, f64)> = (0..tree.nodes.len() as u32)
        .map(|i| {
            let cells = tree
                .path(i)
                .iter()
                .map(|&j| {
                    let c = r.map.state_cell(tree.nodes[j as usize].state as usize);
                    r.map.space().vector(c).to_string()
                })
                .collect();
            (cells, tree.nodes[i as usize].path_probability)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

const EDITS: [(&str, &str, &str); 6] = [
    ("dynamics", "velocity.x", "0.6"),
    ("partition, a smaller map", "cells", "5"),
    ("failure probability", "P Nominal → Degraded", "2e-3"),
    ("ε", "truncation", "1e-7"),
    ("K", "depth", "4"),
    (
        "a new reachable configuration",
        "P Degraded → Nominal",
        "1e-3",
    ),
];

fn run_case(edit: (&str, &str, &str), state: JobState) {
    let text = std::fs::read_to_string(DRIFT).unwrap();
    let (mut app, rx) = open_text(&text);
    settle_checking(&mut app, &rx, "start");
    select_deep_node(&mut app, &rx);
    match state {
        JobState::Idle => {}
        // The job was started and its result is not handled yet (its thread, on a map this
        // small, may already have ended: what matters is the event still to come).
        JobState::MapRunning => {
            type_value(&mut app, "velocity.x", "0.55");
            assert!(!app.map_is_current());
        }
        JobState::BpaRunning => {
            type_value(&mut app, "truncation", "1e-8");
            assert!(!app.analysis_is_current());
        }
        JobState::MapFinished => {
            type_value(&mut app, "cells", "20");
            let deadline = Instant::now() + Duration::from_secs(30);
            while app.jobs.iter().any(|j| !j.is_finished()) {
                std::thread::sleep(Duration::from_millis(5));
                assert!(Instant::now() < deadline);
            }
        }
    }
    let when = format!("{} during {state:?}", edit.0);
    check_screen(&mut app, &when);
    type_value(&mut app, edit.1, edit.2);
    check_screen(&mut app, &when);
    settle_checking(&mut app, &rx, &when);
    assert!(
        app.map_is_current() && app.analysis_is_current(),
        "{when}: not current"
    );
    // The same tree as a fresh explorer on the edited text.
    let (mut fresh, frx) = open_text(&app.document.text());
    settle_checking(&mut fresh, &frx, "fresh");
    let (a, b) = (sequences(&app), sequences(&fresh));
    assert_eq!(a.len(), b.len(), "{when}: node counts differ");
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.0, y.0, "{when}");
        assert!(
            (x.1 - y.1).abs() <= 1e-12 * y.1.abs(),
            "{when}: {x:?} vs {y:?}"
        );
    }
}

#[test]
fn every_edit_in_every_job_state_keeps_results_with_their_own_map() {
    for edit in EDITS {
        for state in [
            JobState::Idle,
            JobState::MapRunning,
            JobState::BpaRunning,
            JobState::MapFinished,
        ] {
            run_case(edit, state);
        }
    }
}

/// The bug this file guards against, in the terms of the report that found it: the map made
/// smaller under a selected deep node, the new map installed before its analysis.
#[test]
fn a_smaller_map_installed_before_its_analysis_leaves_the_old_tree_readable() {
    let text = std::fs::read_to_string(DRIFT).unwrap();
    let (mut app, rx) = open_text(&text);
    settle_checking(&mut app, &rx, "start");
    select_deep_node(&mut app, &rx);
    let old_states = app.results.as_ref().unwrap().map.state_count();
    type_value(&mut app, "cells", "5");
    // Handle only the map's event: the analysis of the new map has not landed.
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let e = rx.recv_timeout(Duration::from_secs(30)).unwrap();
        let map_done = matches!(e, AppEvent::MapDone { .. });
        app.handle(e);
        if map_done {
            break;
        }
        assert!(Instant::now() < deadline);
    }
    assert!(app.map.as_ref().unwrap().state_count() < old_states);
    assert_eq!(
        app.results.as_ref().unwrap().map.state_count(),
        old_states,
        "the tree on screen is read through its own map"
    );
    assert!(!app.analysis_is_current());
    check_screen(&mut app, "new map, old tree");
    settle_checking(&mut app, &rx, "analysis of the new map");
    assert!(app.analysis_is_current());
}
