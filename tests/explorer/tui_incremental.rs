//! The explorer's map job after a parameter edit: the map on screen (or the cached one with
//! its footprints, after a restart) lends the rows the edit leaves alone, and the map that
//! lands is the one a full build of the edited scenario gives.

use crate::driver::{key, settle};

use std::path::Path;
use std::sync::mpsc::{self, Receiver};

use ccmt::tui::app::{App, AppEvent, Focus};
use ccmt::tui::keymap::Keymap;
use ccmt_engine::map::{BuildControl, build_map};
use ccmt_engine::scenario::ScenarioDocument;
use crossterm::event::KeyCode;

/// The car in the last 120 m before the target, 5 m × 2.5 m/s cells, 2 × 2 points.
const CAR: &str = r#"
[system]
kind = "agv"
step = "1/60"
brake_component = "brake"
brake_delivery = [1.0, 0.5, 0.25]
speed_limit = 15.0
sensor_range = 60.0
target_x = 500.0
time_gap = 1.3
light_brake_clearance = 20.0
strong_brake_clearance = 10.0
light_brake_g = 0.3
strong_brake_g = 0.8
[time]
dt = "2/3"
[[variables]]
name = "u"
lower = 0
upper = 20
cells = 8
[[variables]]
name = "v"
lower = -5
upper = 5
cells = 1
[[variables]]
name = "r"
lower = -0.5
upper = 0.5
cells = 1
[[variables]]
name = "x"
lower = 400
upper = 520
cells = 24
[[variables]]
name = "y"
lower = -1
upper = 1
cells = 1
[[variables]]
name = "psi"
lower = "-pi/3"
upper = "pi/3"
cells = 1
[[components]]
name = "brake"
states = ["Normal", "Minor", "Major"]
per_step = [["rest", 2e-7, 2e-7], [0, "rest", 0], [0, 0, "rest"]]
[quadrature]
points = { u = 2, x = 2 }
[map]
extent = "full"
[initial]
state = { u = 15, v = 0, r = 0, x = 401, y = 0, psi = 0 }
components = { brake = "Normal" }
[top_event]
bounds = { u = [0, 20], v = [-5, 5], r = [-0.5, 0.5], x = [500, 520], y = [-1, 1], psi = ["-pi/3", "pi/3"] }
[analysis]
depth = 2
truncation = 1e-8
"#;

fn open(text: &str, cache: &Path) -> (App, Receiver<AppEvent>) {
    let (tx, rx) = mpsc::channel();
    let doc = ScenarioDocument::from_text(None, "car.toml", Path::new("."), text).unwrap();
    let model = doc.model().unwrap();
    let app = App::with_cache(
        doc,
        model,
        Keymap::default_keys(),
        tx,
        Some(cache.to_path_buf()),
    );
    (app, rx)
}

/// Types `value` into the field labelled `label` and accepts it.
fn edit(app: &mut App, rx: &Receiver<AppEvent>, label: &str, value: &str) {
    let field = app.fields.iter().position(|f| f.label == label).unwrap();
    app.editor.selected = field;
    app.focus = Focus::Editor;
    app.handle(key(KeyCode::Enter));
    for _ in 0..12 {
        app.handle(key(KeyCode::Backspace));
    }
    for ch in value.chars() {
        app.handle(key(KeyCode::Char(ch)));
    }
    app.handle(key(KeyCode::Enter));
    assert!(app.editor.editing.is_none(), "the edit was accepted");
    settle(app, rx);
}

/// Checks the map on screen against a full build of the app's model; returns the samples
/// the last build simulated and the full build's.
fn check_current(app: &App) -> (u64, u64) {
    assert!(app.map_is_current() && app.analysis_is_current());
    let map = app.map.as_ref().unwrap();
    let full = build_map(&app.model.map_request(), &BuildControl::default(), None).unwrap();
    assert!(
        map.same_as(&full),
        "the explorer's map differs from a full rebuild"
    );
    assert!(
        map.trace().is_some(),
        "the explorer's maps carry footprints"
    );
    (map.stats.samples, full.stats.samples)
}

#[test]
fn a_time_gap_edit_rebuilds_only_the_cells_it_reaches() {
    let cache = tempfile::tempdir().unwrap();
    let (mut app, rx) = open(CAR, cache.path());
    settle(&mut app, &rx);
    let (first, all) = check_current(&app);
    assert_eq!(first, all, "the first map is built whole");
    assert!(!app.status.contains("after the edit"), "{}", app.status);

    edit(&mut app, &rx, "time_gap", "2.0");
    let (simulated, all) = check_current(&app);
    assert!(0 < simulated && simulated < all, "{simulated} of {all}");
    // The status says how long the edit took to reach a current tree.
    let took = app
        .status
        .split(" · current ")
        .nth(1)
        .and_then(|rest| rest.strip_suffix(" s after the edit"))
        .and_then(|s| s.parse::<f64>().ok());
    assert!(took.is_some_and(|s| s >= 0.0), "{}", app.status);

    // Reopened, the explorer reads the map and its footprints from the cache: the next edit
    // is incremental too.
    let text = app.document.text();
    drop(app);
    let (mut app, rx) = open(&text, cache.path());
    settle(&mut app, &rx);
    assert_eq!(
        app.map.as_ref().unwrap().stats.samples,
        simulated,
        "from the cache"
    );
    assert!(app.map.as_ref().unwrap().trace().is_some());
    edit(&mut app, &rx, "light_brake_clearance", "25.0");
    let (simulated, all) = check_current(&app);
    assert!(0 < simulated && simulated < all, "{simulated} of {all}");
}
