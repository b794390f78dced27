//! The explorer's comparison and reading aids, driven key by key without a terminal: the
//! pinned reference design, edits named in the header and in exports, typing into the editor,
//! search (ranked, counted, by component change), fault sequences, deep trees, the Top Event
//! selector, the chart's cursor, grid zoom and the help's end.

use crate::driver::{key, keys, open, press, screen, settle};

use std::path::Path;
use std::sync::mpsc::{self, Receiver};

use ccmt::tui::app::{App, AppEvent, Focus, View};
use ccmt::tui::keymap::Keymap;
use ccmt_engine::bpa::ROOT;
use ccmt_engine::report::fmt_probability;
use ccmt_engine::scenario::ScenarioDocument;
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

const DRIFT: &str = "scenarios/drift-analytic.toml";
const TANK: &str = "scenarios/holdup-tank.toml";

fn select_field(app: &mut App, label: &str) {
    app.editor.selected = app
        .fields
        .iter()
        .position(|f| f.label == label)
        .unwrap_or_else(|| panic!("no field {label}"));
    app.focus = Focus::Editor;
}

/// Types a value into a field: the first character starts the edit.
fn type_into(app: &mut App, rx: &Receiver<AppEvent>, label: &str, value: &str) {
    select_field(app, label);
    press(app, rx, KeyCode::Enter);
    for _ in 0..40 {
        app.handle(key(KeyCode::Backspace));
    }
    keys(app, rx, value);
    press(app, rx, KeyCode::Enter);
    assert!(app.editor.editing.is_none(), "{label} = {value} refused");
    app.focus = Focus::Main;
}

#[test]
fn a_pinned_reference_stays_while_the_design_changes() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    let before = app.results.as_ref().unwrap().figures.clone();
    keys(&mut app, &rx, "P");
    assert!(
        app.status.starts_with("pinned as the reference"),
        "{}",
        app.status
    );
    // Re-running with no edit leaves the reference as it was (it is not "the last run").
    keys(&mut app, &rx, "r");
    type_into(&mut app, &rx, "truncation", "1e-5");
    let after = app.results.as_ref().unwrap().figures.clone();
    assert!(after.nodes < before.nodes);
    keys(&mut app, &rx, "r");
    let r = app.reference.as_ref().unwrap();
    assert_eq!(*r.figures, *before);
    assert!(r.label.ends_with("Drifting cart (analytic)"), "{}", r.label);
    // The tree's title puts the reference beside the current figures.
    let s = screen(&mut app, 160, 40);
    assert!(
        s.contains(&format!("· reference {} nodes", before.nodes)),
        "{s}"
    );
    // The chart's legend shows at 80 and at 120 columns, and the table compares the figures.
    keys(&mut app, &rx, "3");
    for (w, h) in [(80, 24), (120, 36)] {
        let s = screen(&mut app, w, h);
        assert!(s.contains("current: "), "{w}x{h}\n{s}");
        assert!(s.contains("reference: "), "{w}x{h}\n{s}");
    }
    let s = screen(&mut app, 120, 40);
    let nodes = s
        .lines()
        .find(|l| l.contains("nodes ") && l.contains('≠'))
        .unwrap_or_else(|| panic!("no nodes row\n{s}"));
    assert!(nodes.contains(&before.nodes.to_string()), "{nodes}");
    assert!(nodes.contains(&after.nodes.to_string()), "{nodes}");
    assert!(s.contains("ε"), "{s}");
    // Pinning the same results again unpins.
    type_into(&mut app, &rx, "truncation", "1e-9");
    assert_eq!(
        app.results.as_ref().unwrap().figures.nodes,
        before.nodes,
        "the same design again"
    );
    keys(&mut app, &rx, "P");
    assert!(
        app.reference.is_none(),
        "the results on screen are the pinned ones"
    );
    keys(&mut app, &rx, "P");
    assert!(app.reference.is_some());
}

#[test]
fn digits_in_the_editor_are_typed_not_taken_as_view_keys() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    select_field(&mut app, "velocity.x");
    keys(&mut app, &rx, "2");
    assert_eq!(app.view, View::Tree, "2 did not switch to the grid");
    let typed = app
        .editor
        .editing
        .as_ref()
        .map(|e| e.input.value().to_string());
    assert_eq!(typed.as_deref(), Some("2"));
    keys(&mut app, &rx, ".0");
    press(&mut app, &rx, KeyCode::Enter);
    let field = app.fields[app.editor.selected].key.clone();
    assert_eq!(
        ccmt_engine::scenario::document::value_number(&app.document.doc, &field),
        Some(2.0)
    );
    assert_eq!(app.view, View::Tree);
    // Outside the editor the digits still pick the view.
    app.focus = Focus::Main;
    keys(&mut app, &rx, "2");
    assert_eq!(app.view, View::Grid);
}

#[test]
fn edits_are_named_in_the_header_and_recorded_in_exports() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("drift.toml");
    std::fs::copy(DRIFT, &path).unwrap();
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    type_into(&mut app, &rx, "velocity.x", "0.6");
    type_into(&mut app, &rx, "truncation", "1e-7");
    let s = screen(&mut app, 160, 40);
    assert!(
        s.contains("modified: velocity.x 0.6, truncation 1e-7"),
        "{s}"
    );
    // JSON: the edits and the edited text in an `explorer` object.
    let json = dir.path().join("tree.json");
    keys(&mut app, &rx, "e");
    for _ in 0..60 {
        app.handle(key(KeyCode::Backspace));
    }
    keys(&mut app, &rx, json.to_str().unwrap());
    press(&mut app, &rx, KeyCode::Enter);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let e = &v["explorer"];
    assert_eq!(e["edits"][0]["field"], "velocity.x");
    assert_eq!(e["edits"][0]["value"], "0.6");
    assert_eq!(e["edits"][1]["field"], "truncation");
    let text = e["scenario_text"].as_str().unwrap();
    let reread = ScenarioDocument::from_text(None, "export", dir.path(), text)
        .unwrap()
        .model()
        .unwrap();
    assert_eq!(reread.analysis.truncation.threshold(), 1e-7);
    assert_eq!(v["truncation"], 1e-7);
    // CSV: the edited scenario beside it.
    let csv = dir.path().join("tree.csv");
    keys(&mut app, &rx, "e");
    for _ in 0..60 {
        app.handle(key(KeyCode::Backspace));
    }
    keys(&mut app, &rx, csv.to_str().unwrap());
    press(&mut app, &rx, KeyCode::Enter);
    let copy = std::fs::read_to_string(dir.path().join("tree.csv.scenario.toml")).unwrap();
    assert_eq!(copy, app.document.text());
    // After saving there is nothing modified to name.
    app.handle(AppEvent::Key(KeyEvent::new(
        KeyCode::Char('s'),
        KeyModifiers::CONTROL,
    )));
    settle(&mut app, &rx);
    let s = screen(&mut app, 160, 40);
    assert!(!s.contains("modified"), "{s}");
}

#[test]
fn search_counts_ranks_and_finds_component_changes() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    keys(&mut app, &rx, "/");
    keys(&mut app, &rx, "failed");
    press(&mut app, &rx, KeyCode::Enter);
    let r = app.results.clone().unwrap();
    let tree = &r.analysis.tree;
    let search = app.tree.search.clone().unwrap();
    let n = search.matches.len();
    assert!(n > 2);
    // Highest path probability first.
    for w in search.matches.windows(2) {
        assert!(
            tree.nodes[w[0] as usize].path_probability
                >= tree.nodes[w[1] as usize].path_probability
        );
    }
    assert_eq!(app.tree.selected_node(), Some(search.matches[0]));
    let s = screen(&mut app, 160, 40);
    assert!(s.contains(&format!("match 1 of {n}")), "{s}");
    // Under NO_COLOR a match carries a glyph.
    let first = r
        .map
        .state_cell(tree.nodes[search.matches[0] as usize].state as usize);
    assert!(
        s.contains(&format!("»{}", r.map.space().vector(first))),
        "{s}"
    );
    keys(&mut app, &rx, "n");
    let s = screen(&mut app, 160, 40);
    assert!(s.contains(&format!("match 2 of {n}")), "{s}");
    // change: every node whose step changes a component's configuration, counted apart.
    keys(&mut app, &rx, "/");
    keys(&mut app, &rx, "change:");
    press(&mut app, &rx, KeyCode::Enter);
    let config = |i: u32| {
        r.map
            .state_cell(tree.nodes[i as usize].state as usize)
            .config
    };
    let expected: Vec<u32> = (0..tree.nodes.len() as u32)
        .filter(|&i| {
            let p = tree.nodes[i as usize].parent;
            p != ROOT && config(i) != config(p)
        })
        .collect();
    let mut found = app.tree.search.clone().unwrap().matches;
    assert!(!found.is_empty());
    found.sort_unstable();
    assert_eq!(found, expected);
    // Those steps carry the glyph in the tree.
    let s = screen(&mut app, 160, 40);
    let selected = s
        .lines()
        .find(|l| l.contains('»'))
        .unwrap_or_else(|| panic!("{s}"));
    assert!(selected.contains('↯'), "{selected}");
    // Into one state only.
    keys(&mut app, &rx, "/");
    keys(&mut app, &rx, "change: failed");
    press(&mut app, &rx, KeyCode::Enter);
    let space = r.map.space();
    for &i in &app.tree.search.clone().unwrap().matches {
        let to = space.config_states(config(tree.nodes[i as usize].parent));
        let from = space.config_states(config(i));
        assert!(
            space
                .components
                .iter()
                .enumerate()
                .any(|(m, c)| from[m] != to[m] && c.values[to[m] as usize] == "Failed")
        );
    }
}

#[test]
fn fault_sequences_are_what_the_command_line_lists_with_events() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    let r = app.results.clone().unwrap();
    let tree = &r.analysis.tree;
    let chain =
        ccmt_engine::markov::Chain::new(&r.map, &r.model.transitions, &r.model.top_events).unwrap();
    let filter = ccmt_engine::report::SequenceFilter {
        with_events: true,
        ..Default::default()
    };
    let listed = (0..tree.nodes.len() as u32)
        .filter(|&i| filter.accepts(&chain, tree, i))
        .count();
    assert_eq!(r.figures.fault_sequences, listed);
    assert_eq!(
        r.figures.fault_weight,
        r.analysis.weights.coverage.kept_with_component_events
    );
    let s = screen(&mut app, 160, 40);
    assert!(
        s.contains(&format!(
            "{listed} fault sequences, weight {}",
            fmt_probability(r.figures.fault_weight)
        )),
        "{s}"
    );
}

#[test]
fn a_deep_tree_shows_the_depth_where_the_guides_stop() {
    let (mut app, rx) = open(Path::new(TANK));
    settle(&mut app, &rx);
    let r = app.results.clone().unwrap();
    let tree = &r.analysis.tree;
    let deepest = (0..tree.nodes.len() as u32)
        .max_by_key(|&i| tree.depth(i))
        .unwrap();
    let depth = tree.depth(deepest);
    assert!(depth > 25, "the tank at K = 40 goes deep: {depth}");
    app.tree.reveal(tree, &r.map, deepest);
    let s = screen(&mut app, 120, 36);
    let cell = r
        .map
        .state_cell(tree.nodes[deepest as usize].state as usize);
    let vector = r.map.space().vector(cell).to_string();
    let row = s
        .lines()
        .find(|l| l.contains(&format!("‹{depth}›")) && l.contains(&vector))
        .unwrap_or_else(|| panic!("no depth mark ‹{depth}› before {vector}\n{s}"));
    assert!(
        row.contains("path="),
        "the row is not cut before its figures: {row}"
    );
}

#[test]
fn the_top_event_selector_analyses_each_event_of_the_tank() {
    let (mut app, rx) = open(Path::new(TANK));
    settle(&mut app, &rx);
    assert_eq!(app.analysis().unwrap().params.event, 0);
    let builds = app.counters.map_builds;
    keys(&mut app, &rx, "t");
    assert_eq!(app.counters.map_builds, builds, "the same map");
    let r = app.results.clone().unwrap();
    assert_eq!(r.analysis.params.event, 1);
    assert_eq!(r.figures.event, "overflow");
    // The command line's run for that event agrees.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_ccmt"))
        .args(["run", TANK, "--top-event", "overflow", "--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["top_event"], "overflow");
    let exact = v["coverage"]["exact"].as_f64().unwrap();
    assert!(
        (r.figures.p_mission - exact).abs() <= 1e-12 * exact,
        "{exact}"
    );
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("Top Event 2/3: overflow"), "{s}");
    keys(&mut app, &rx, "3");
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("P(overflow by step k)"), "{s}");
    keys(&mut app, &rx, "tt");
    assert_eq!(app.analysis().unwrap().params.event, 0);
}

#[test]
fn the_chart_cursor_reads_the_curve() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    keys(&mut app, &rx, "3");
    keys(&mut app, &rx, "hh");
    let a = app.analysis().unwrap().clone();
    let k = a.forward.len() - 3;
    let p = a.forward[k].top_events[a.params.event];
    let s = screen(&mut app, 120, 36);
    assert!(
        s.contains(&format!(
            "cursor k = {k} ({k} s): current {}",
            fmt_probability(p)
        )),
        "{s}"
    );
    // The y axis is labelled at decades.
    assert!(s.contains("1e-"), "{s}");
    keys(&mut app, &rx, "g");
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("cursor k = 0 (0 s)"), "{s}");
}

#[test]
fn the_grid_zooms_across() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    keys(&mut app, &rx, "2");
    let s = screen(&mut app, 120, 36);
    assert!(!s.contains("cells 4–8 of 10"), "{s}");
    keys(&mut app, &rx, "z");
    // Ten cells, half of them around the middle: cells 4 to 8, x from 3 to 8 m.
    let s = screen(&mut app, 120, 36);
    let axis = s
        .lines()
        .find(|l| l.contains("(2×, cells 4–8 of 10)"))
        .unwrap_or_else(|| panic!("{s}"));
    assert!(axis.contains(" 3 ") || axis.contains("║3"), "{axis}");
    assert!(
        axis.trim_end_matches(['║', '│', ' ']).ends_with('8'),
        "{axis}"
    );
    // The configurations are named by their states.
    assert!(s.contains("Degraded"), "{s}");
    keys(&mut app, &rx, "Z");
    let s = screen(&mut app, 120, 36);
    assert!(!s.contains("2×"), "{s}");
}

#[test]
fn the_help_stops_at_its_last_line() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    keys(&mut app, &rx, "?");
    for _ in 0..300 {
        app.handle(key(KeyCode::Char('j')));
    }
    let s = screen(&mut app, 100, 30);
    assert!(s.contains("replaces them action by action"), "{s}");
    // One step back shows a line more above: the end was reached, not passed.
    keys(&mut app, &rx, "k");
    let s2 = screen(&mut app, 100, 30);
    assert_ne!(s, s2);
}

#[test]
fn the_selected_field_is_named_in_full_with_its_unit() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    select_field(&mut app, "upper");
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("▸ Variable x · upper [m]"), "{s}");
}

#[test]
fn a_grid_label_keeps_its_sign() {
    // The embedded paper baseline: the yaw runs over [-1.047198, 1.047198) rad in one cell.
    let (doc, model) = ccmt::tui::open_document(None).unwrap();
    let (tx, rx) = mpsc::channel();
    let mut app = App::new(doc, model, Keymap::default_keys(), tx);
    settle(&mut app, &rx);
    keys(&mut app, &rx, "2");
    let yaw = app
        .model
        .space
        .variables
        .iter()
        .position(|v| v.label == "Yaw")
        .expect("a yaw variable");
    while app.grid.y != Some(yaw) {
        keys(&mut app, &rx, "Y");
    }
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("║-1.047198 "), "{s}");
}
