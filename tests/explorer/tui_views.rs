//! The explorer's risk views without a terminal: weights and the mission time, the importance
//! view, the uncertainty band, confirmation by the simulator, refinement, and the step-by-step
//! BPA. Each figure on screen is held against a computation that does not share its code
//! where one exists (forward evolution against weights, the engine's search against the
//! teaching walk), and the screens are snapshotted with insta.
//!
//! - The kept depth-1 weights sum to the header's coverage, and its exact figure is the forward
//!   curve at `T`; ranking by weight, path and cell.
//! - `mission_time` typed as steps, as a time and stepped, re-running the weights on the very same
//!   map (no rebuild).
//! - The importance table's `R` equals the weights' `P(TE ≤ T)`, computed only while its view is
//!   open.
//! - The uncertainty band brackets the curve, seeded.
//! - Confirmation: `✓` where the chain is exact (drift), `✗` with the header's warning where it
//!   diffuses.
//! - Refinement rounds reported, loaded and saved beside the scenario.
//! - The step-by-step BPA keeps exactly the engine's tree (sequences, path probabilities bit for
//!   bit, pruned counts and per-depth sums, on the drift and the paper baseline); snapshots of the
//!   importance view and of the teaching view at 80×24.

use crate::driver::{key, keys, open, press, screen, settle};

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::Receiver;

use ccmt::tui::app::confirm::Mark;
use ccmt::tui::app::{App, AppEvent, Focus, Popup, View};
use ccmt_engine::bpa::ROOT;
use crossterm::event::KeyCode;

const DRIFT: &str = "scenarios/drift-analytic.toml";

/// The drift scenario with some of its text replaced, in a temporary directory.
fn drift_with(dir: &tempfile::TempDir, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(DRIFT).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    let path = dir.path().join("drift.toml");
    std::fs::write(&path, text).unwrap();
    path
}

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

/// Types `text` into the editor field with key path `key`.
fn type_into(app: &mut App, rx: &Receiver<AppEvent>, key: &str, text: &str) {
    let field = app
        .fields
        .iter()
        .position(|f| f.key.to_string() == key)
        .unwrap_or_else(|| panic!("no field {key}"));
    app.editor.selected = field;
    app.focus = Focus::Editor;
    press(app, rx, KeyCode::Enter);
    for _ in 0..20 {
        app.handle(key_event(KeyCode::Backspace));
    }
    for c in text.chars() {
        app.handle(key_event(KeyCode::Char(c)));
    }
    press(app, rx, KeyCode::Enter);
}

fn key_event(code: KeyCode) -> AppEvent {
    key(code)
}

/// The depth-1 rows of the tree, in the order shown.
fn depth_one(app: &App) -> Vec<u32> {
    app.tree
        .rows()
        .iter()
        .filter(|r| r.level == 1)
        .map(|r| r.node)
        .collect()
}

#[test]
fn the_tree_ranks_by_weight_and_the_kept_weights_sum_to_the_header_coverage() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    let a = app.analysis().cloned().unwrap();
    let rows = depth_one(&app);
    let w: Vec<f64> = rows.iter().map(|&n| a.weights.node[n as usize]).collect();
    assert!(
        w.windows(2).all(|p| p[0] >= p[1]),
        "ranked by weight: {w:?}"
    );
    // By path probability the tree's own order comes back, which differs here: [8 1] has the
    // lowest path probability of the four and by far the highest weight.
    keys(&mut app, &rx, "s");
    let by_path = depth_one(&app);
    let p: Vec<f64> = by_path
        .iter()
        .map(|&n| a.tree.nodes[n as usize].path_probability)
        .collect();
    assert!(p.windows(2).all(|p| p[0] >= p[1]), "{p:?}");
    assert_ne!(rows, by_path);
    // Σ weight of the kept depth-1 nodes is the coverage's kept figure (semantics §8), and the
    // exact figure is P(TE by T) of forward evolution: the curve at T less the curve at 0.
    let cover = a.weights.coverage;
    let kept: f64 = w.iter().sum();
    assert!(
        (kept - cover.kept).abs() <= 1e-12 * cover.kept.max(1e-300),
        "{kept} vs {cover:?}"
    );
    let curve = ccmt::tui::app::curve(&a);
    let t = a.weights.mission_steps;
    assert!(
        (cover.exact - (curve[t] - curve[0])).abs() < 1e-12,
        "{cover:?}"
    );
    let s = screen(&mut app, 120, 36);
    assert!(
        s.contains("weight: from the initial state, within 90 s"),
        "{s}"
    );
    assert!(s.contains("ranked by path"), "{s}");
    assert!(s.contains("P(TE ≤ 90 s)"), "{s}");
    let first = &a.tree.nodes[rows[0] as usize];
    let text = format!(
        "path={}  weight={}",
        ccmt_engine::report::fmt_probability(first.path_probability),
        ccmt_engine::report::fmt_probability(w[0])
    );
    assert!(s.contains(&text), "{text}\n{s}");
}

#[test]
fn the_mission_time_is_a_live_field_that_reruns_the_weights_never_the_simulator() {
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(&dir, &[]);
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    let map = app.map.clone().unwrap();
    let counters = app.counters;
    assert_eq!(
        app.analysis().unwrap().weights.mission_steps,
        90,
        "the horizon"
    );
    // Absent from the file, it is added when typed.
    type_into(&mut app, &rx, "analysis.mission_time", "30");
    assert!(app.editor.editing.is_none(), "{:?}", app.editor.editing);
    assert!(
        Arc::ptr_eq(&map, app.map.as_ref().unwrap()),
        "the map is not rebuilt"
    );
    assert_eq!(app.counters.map_builds, counters.map_builds);
    assert_eq!(app.counters.map_resumes, counters.map_resumes);
    assert_eq!(app.counters.analyses, counters.analyses + 1);
    assert!(app.analysis_is_current());
    let a = app.analysis().cloned().unwrap();
    assert_eq!(a.weights.mission_steps, 30);
    let curve = ccmt::tui::app::curve(&a);
    assert!((a.weights.coverage.exact - (curve[30] - curve[0])).abs() < 1e-12);
    assert!(
        app.document.text().contains("mission_time = 30"),
        "{}",
        app.document.text()
    );
    // A time in the scenario's unit (dt = 1 s), and a step up by a tenth.
    type_into(&mut app, &rx, "analysis.mission_time", "45 s");
    assert_eq!(app.analysis().unwrap().weights.mission_steps, 45);
    keys(&mut app, &rx, "l");
    assert_eq!(app.model.analysis.mission_steps, 50);
    assert!(app.document.text().contains("mission_time = 50"));
    // Nonsense is refused where it is typed, saying what is valid.
    type_into(&mut app, &rx, "analysis.mission_time", "soon");
    let problem = app
        .editor
        .editing
        .as_ref()
        .unwrap()
        .problem
        .clone()
        .unwrap();
    assert!(problem.contains("a number of steps"), "{problem}");
    assert_eq!(app.model.analysis.mission_steps, 50);
    assert!(Arc::ptr_eq(&map, app.map.as_ref().unwrap()));
}

#[test]
fn the_importance_view_agrees_with_the_weights_and_is_computed_only_when_shown() {
    // Within 10 s only a faster, faulty governor brings the cart from 0.2 m to 8 m.
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(&dir, &[("[analysis]\n", "[analysis]\nmission_time = 10\n")]);
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    assert!(
        app.importance().is_none(),
        "not computed while the view is closed"
    );
    keys(&mut app, &rx, "4");
    assert_eq!(app.view, View::Importance);
    let a = app.analysis().cloned().unwrap();
    let table = app.importance().unwrap().as_ref().unwrap().clone();
    // R is P(TE by T) by the importance code's own forward evolution; the weights compute it
    // apart.
    assert!(
        (table.risk - a.weights.coverage.exact).abs() < 1e-12,
        "{}",
        table.risk
    );
    // Every possible change of the governor: Nominal → Degraded, Nominal → Failed,
    // Degraded → Failed.
    let events: Vec<(u32, u32)> = table
        .events
        .iter()
        .map(|e| (e.event.from, e.event.to))
        .collect();
    assert_eq!(events, vec![(0, 1), (0, 2), (1, 2)]);
    for e in &table.events {
        assert!((e.birnbaum - (e.certain - e.impossible)).abs() < 1e-15);
    }
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("Governor: Nominal → Degraded"), "{s}");
    snapshot!("importance", s);
    // An edit re-runs it while the view is open.
    app.focus = Focus::Editor;
    let field = app
        .fields
        .iter()
        .position(|f| f.label == "P Nominal → Degraded")
        .unwrap();
    app.editor.selected = field;
    keys(&mut app, &rx, "l");
    let again = app.importance().unwrap().as_ref().unwrap();
    assert!(again.risk != table.risk, "the table follows the edit");
    assert!((again.risk - app.analysis().unwrap().weights.coverage.exact).abs() < 1e-12);
}

#[test]
fn the_uncertainty_band_brackets_the_curve_and_is_reproducible() {
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(
        &dir,
        &[(
            "[\"rest\", 1e-3, 1e-4]",
            "[\"rest\", { value = 1e-3, error_factor = 3 }, 1e-4]",
        )],
    );
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    keys(&mut app, &rx, "3u");
    assert!(app.figures.band);
    let u = app.uncertainty().unwrap().as_ref().unwrap().clone();
    let curve = ccmt::tui::app::curve(app.analysis().unwrap());
    assert_eq!(u.samples, 200);
    assert_eq!(u.curve.len(), curve.len());
    // P(TE by k) grows with the one uncertain probability, whose median is the value given:
    // the curve at the value lies between the 5 and 95 % points.
    for (k, (q, &p)) in u.curve.iter().zip(&curve).enumerate() {
        assert!(q.p05 <= q.p50 && q.p50 <= q.p95, "step {k}: {q:?}");
        assert!(
            q.p05 <= p * (1.0 + 1e-9) && p <= q.p95 * (1.0 + 1e-9),
            "step {k}: {p} {q:?}"
        );
    }
    assert!(u.curve[30].p95 > u.curve[30].p05, "a band, not a line");
    let s = screen(&mut app, 120, 36);
    assert!(s.contains("5–95 % band of 200 samples"), "{s}");
    // Off and on again after an edit and back: the same seed, the same band.
    keys(&mut app, &rx, "u");
    assert!(!app.figures.band);
    app.figures.uncertainty = None;
    keys(&mut app, &rx, "u");
    let again = app.uncertainty().unwrap().as_ref().unwrap();
    assert_eq!(again.curve, u.curve);
    // A scenario without error factors says why there is no band.
    let (mut plain, rx2) = open(Path::new(DRIFT));
    settle(&mut plain, &rx2);
    keys(&mut plain, &rx2, "3u");
    assert!(plain.status.contains("no error factor"), "{}", plain.status);
    assert!(plain.uncertainty().is_none());
}

#[test]
fn where_the_chain_is_exact_the_visible_rows_are_confirmed() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    keys(&mut app, &rx, "v");
    let visible: Vec<u32> = app
        .tree
        .rows()
        .iter()
        .map(|r| r.node)
        .filter(|&n| n != ROOT)
        .collect();
    assert_eq!(visible.len(), 4);
    // Every row is judged; none is an artifact; a row with hits enough in both checks is
    // confirmed (the rare fault sequences get few hits in 1000 runs from the initial state).
    for &n in &visible {
        let c = app.confirmation(n).expect("every visible row is judged");
        assert_ne!(app.mark(n), Some(Mark::Artifact), "{c:?}");
        if c.conditional.hits >= 10 && c.unconditional.hits >= 10 {
            assert_eq!(app.mark(n), Some(Mark::Confirmed), "{c:?}");
        }
    }
    assert_eq!(app.mark(visible[0]), Some(Mark::Confirmed));
    assert!(app.artifact_warning().is_none());
    let s = screen(&mut app, 160, 40);
    assert!(s.contains("▸ ✓ [8 1]"), "{s}");
    assert!(s.contains("Confirmation ✓ confirmed"), "{s}");
    snapshot!("confirmed", s);
    // Rows opened later are not judged until asked.
    keys(&mut app, &rx, "l");
    let child = app.tree.rows()[app.tree.selected + 1].node;
    assert_eq!(app.mark(child), None);
}

/// One sample point at each cell's midpoint and 0.6 cells a step: the chain reaches the end of
/// the track in 8 steps where the cart needs 13, so within 10 steps its sequences are
/// artifacts of the discretization, and the header says so and names the key that refines.
#[test]
fn where_the_chain_diffuses_the_rows_are_artifacts_and_the_header_warns() {
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(
        &dir,
        &[
            ("velocity = { x = 0.5 }", "velocity = { x = 0.6 }"),
            ("points = { x = 4 }", "points = { x = 1 }"),
            ("[analysis]\n", "[analysis]\nmission_time = 10\n"),
        ],
    );
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    keys(&mut app, &rx, "v");
    let first = depth_one(&app)[0];
    assert_eq!(
        app.mark(first),
        Some(Mark::Artifact),
        "{:?}",
        app.confirmation(first)
    );
    let warning = app.artifact_warning().expect("a warning");
    assert!(warning.contains("press R to refine"), "{warning}");
    let s = screen(&mut app, 120, 36);
    assert!(
        s.lines()
            .nth(1)
            .unwrap()
            .contains("artifacts of the partition carry"),
        "{s}"
    );
    assert!(s.contains("✗ [9 1]") || s.contains("✗ [8 1]"), "{s}");
}

#[test]
fn refinement_reports_its_rounds_and_loads_and_saves_the_refined_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(&dir, &[]);
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    keys(&mut app, &rx, "R");
    let rounds = app.figures.refine.rounds.len();
    let Some(Ok(r)) = &app.figures.refine.result else {
        panic!("{:?} {:?}", app.figures.refine.result, app.popup);
    };
    assert_eq!(
        rounds,
        r.rounds.len(),
        "every round was reported as it ended"
    );
    assert!(
        matches!(app.popup, Some(Popup::Confirm { .. })),
        "{:?}",
        app.popup
    );
    keys(&mut app, &rx, "y");
    let text = app.document.text();
    assert!(text.contains("boundaries = ["), "{text}");
    assert!(
        text.starts_with("# An analytic scenario"),
        "comments are kept"
    );
    assert!(app.document.is_dirty());
    // The save prompt names a new file beside the scenario; Enter writes it there.
    let Some(Popup::Prompt { input, .. }) = &app.popup else {
        panic!("{:?}", app.popup);
    };
    let target = dir.path().join("drift-refined.toml");
    assert_eq!(input.value(), target.display().to_string());
    press(&mut app, &rx, KeyCode::Enter);
    let saved = std::fs::read_to_string(&target).unwrap();
    assert_eq!(saved, text);
    assert!(
        !std::fs::read_to_string(&path)
            .unwrap()
            .contains("boundaries"),
        "the original stays"
    );
    settle(&mut app, &rx);
    assert!(app.map_is_current() && app.analysis_is_current());
}

/// The chain states of every node's sequence, from its cell to the one entering the event.
fn tree_sequences(tree: &ccmt_engine::bpa::Tree) -> BTreeSet<Vec<u64>> {
    (0..tree.nodes.len() as u32)
        .map(|n| {
            tree.path(n)
                .iter()
                .map(|&i| u64::from(tree.nodes[i as usize].state))
                .collect()
        })
        .collect()
}

fn teaching_sequences(t: &ccmt::tui::app::teach::Teaching) -> BTreeSet<Vec<u64>> {
    t.levels
        .iter()
        .flat_map(|l| l.kept.iter().map(move |&k| t.sequence(l.depth, k)))
        .collect()
}

/// The walk's kept cells of all depths are exactly the engine's tree, with the same path
/// probabilities, on the drift and on the paper's baseline.
#[test]
fn the_step_by_step_bpa_keeps_exactly_the_tree_of_the_search() {
    for scenario in [DRIFT, "scenarios/paper-baseline.toml"] {
        let (mut app, rx) = open(Path::new(scenario));
        settle(&mut app, &rx);
        keys(&mut app, &rx, "5");
        assert_eq!(app.view, View::Teach);
        let a = app.analysis().cloned().unwrap();
        let t = app.teach.clone().unwrap();
        assert!(t.problem.is_none(), "{:?}", t.problem);
        assert!(a.tree.stop.is_none());
        assert_eq!(
            teaching_sequences(&t),
            tree_sequences(&a.tree),
            "{scenario}"
        );
        let kept: usize = t.levels.iter().map(|l| l.kept.len()).sum();
        assert_eq!(kept, a.tree.nodes.len());
        // Pruned counts and kept path sums per depth as the search counted them.
        let pruned: usize = t.levels.iter().map(|l| l.pruned()).sum();
        assert_eq!(pruned as u64, a.tree.pruned, "{scenario}");
        for (l, d) in t.levels.iter().zip(&a.tree.coverage.per_depth) {
            assert_eq!(l.kept.len() as u64, d.nodes);
            assert!((l.kept_probability - d.kept).abs() <= 1e-12 * d.kept.max(1.0));
            assert!((l.exact - d.exact).abs() <= 1e-12 * d.exact.max(1.0));
        }
        // Path probabilities bit for bit: a node's is its parent's times q in both.
        let mut by_sequence = std::collections::HashMap::new();
        for n in 0..a.tree.nodes.len() as u32 {
            let seq: Vec<u64> = a
                .tree
                .path(n)
                .iter()
                .map(|&i| u64::from(a.tree.nodes[i as usize].state))
                .collect();
            by_sequence.insert(seq, a.tree.nodes[n as usize].path_probability);
        }
        for l in &t.levels {
            for &k in &l.kept {
                let seq = t.sequence(l.depth, k);
                assert_eq!(by_sequence[&seq], l.candidates[k as usize].path);
            }
        }
        // Pruned candidates fall below ε, kept ones do not.
        for l in &t.levels {
            for c in &l.candidates {
                assert_eq!(c.kept, t.truncation.keeps(c.path));
            }
        }
    }
}

#[test]
fn the_step_by_step_bpa_walks_one_depth_at_a_time_at_80_by_24() {
    let (mut app, rx) = open(Path::new(DRIFT));
    settle(&mut app, &rx);
    keys(&mut app, &rx, "5");
    assert_eq!(app.teach.as_ref().unwrap().shown, 1);
    let s = screen(&mut app, 80, 24);
    assert!(
        s.contains("Depth 1: the cells that enter End of track in one step."),
        "{s}"
    );
    assert!(s.contains("✓ 4 kept"), "{s}");
    snapshot!("teach_depth_1", s);
    press(&mut app, &rx, KeyCode::Char(' '));
    press(&mut app, &rx, KeyCode::Char(' '));
    assert_eq!(app.teach.as_ref().unwrap().shown, 3);
    let s = screen(&mut app, 80, 24);
    assert!(s.contains("Depth 3: one step before each of the"), "{s}");
    snapshot!("teach_depth_3", s);
    press(&mut app, &rx, KeyCode::Char('h'));
    assert_eq!(app.teach.as_ref().unwrap().shown, 2);
    // No hidden pane takes the focus (and the keys) while the view fills the screen.
    press(&mut app, &rx, KeyCode::Tab);
    assert_eq!(app.focus, Focus::Main);
    assert!(app.status.contains("fills the screen"), "{}", app.status);
    // To the end: the last depth says the walk is the tree.
    for _ in 0..10 {
        press(&mut app, &rx, KeyCode::Char(' '));
    }
    let t = app.teach.clone().unwrap();
    assert_eq!(t.shown, t.levels.len());
    let s = screen(&mut app, 80, 24);
    assert!(s.contains("Search complete: the 596 kept cells"), "{s}");
    // The coverage ends at the tree's.
    let (kept, exact) = t.coverage();
    let tree = &app.analysis().unwrap().tree;
    assert!(
        (kept - tree.coverage.kept).abs() < 1e-12 && (exact - tree.coverage.exact).abs() < 1e-12
    );
    keys(&mut app, &rx, "1");
    assert_eq!(app.view, View::Tree);
}

#[test]
fn the_step_by_step_bpa_marks_pruned_candidates_against_epsilon() {
    // ε = 1e-3 prunes the governor's rare changes at depth 2.
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(&dir, &[("truncation = 1e-9", "truncation = 1e-3")]);
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    keys(&mut app, &rx, "5 ");
    let t = app.teach.as_ref().unwrap();
    let level = t.current().unwrap();
    assert!(level.pruned() > 0, "{level:?}");
    let s = screen(&mut app, 80, 24);
    assert!(s.contains("< ε pruned"), "{s}");
    assert!(s.contains("≥ ε kept"), "{s}");
    snapshot!("teach_pruned", s);
}
