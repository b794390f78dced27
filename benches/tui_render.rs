//! One full frame of the explorer with a sequence tree of about 10^5 nodes: closed (the Top
//! Event and its children), and fully expanded with the selection in the middle. Also the
//! cost of rebuilding the visible rows after an expand. `cargo bench --bench tui_render`.

use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ccmt::tui::app::{App, AppEvent};
use ccmt::tui::keymap::Keymap;
use ccmt::tui::render::{self, Theme};
use ccmt_engine::scenario::ScenarioDocument;
use criterion::{Criterion, criterion_group, criterion_main};
use ratatui::Terminal;
use ratatui::backend::TestBackend;

/// The drift scenario searched 15 steps deep with no effective truncation: ~10^5 nodes.
fn big_tree_app() -> App {
    let text = std::fs::read_to_string("scenarios/drift-analytic.toml")
        .unwrap()
        .replace("depth = 6", "depth = 15")
        .replace("truncation = 1e-9", "truncation = 1e-300");
    let doc = ScenarioDocument::from_text(None, "bench", Path::new("."), &text).unwrap();
    let model = doc.model().unwrap();
    let (tx, rx) = mpsc::channel();
    let mut app = App::new(doc, model, Keymap::default_keys(), tx);
    let deadline = Instant::now() + Duration::from_secs(120);
    while app.results.is_none() || app.busy() {
        if let Ok(e) = rx.recv_timeout(Duration::from_millis(50)) {
            app.handle(e);
        } else {
            app.handle(AppEvent::Tick);
        }
        assert!(Instant::now() < deadline);
    }
    app
}

fn frames(c: &mut Criterion) {
    let mut app = big_tree_app();
    let nodes = app.analysis().unwrap().tree.nodes.len();
    eprintln!("tree of {nodes} nodes");
    let mut terminal = Terminal::new(TestBackend::new(160, 48)).unwrap();
    let theme = Theme { color: true };
    c.bench_function("frame, tree closed (160x48)", |b| {
        b.iter(|| {
            terminal.draw(|f| render::draw(f, &mut app, theme)).unwrap();
        })
    });
    let analysis = app.analysis().cloned().unwrap();
    let map = app.results.as_ref().unwrap().map.clone();
    assert!(app.tree.toggle_all(&analysis.tree, &map, usize::MAX));
    app.tree.selected = app.tree.rows().len() / 2;
    eprintln!("{} visible rows", app.tree.rows().len());
    c.bench_function("frame, all 10^5 nodes expanded (160x48)", |b| {
        b.iter(|| {
            terminal.draw(|f| render::draw(f, &mut app, theme)).unwrap();
        })
    });
    c.bench_function("rebuild the visible rows of 10^5 expanded nodes", |b| {
        b.iter(|| app.tree.rebuild(&analysis.tree, &map))
    });
    app.shutdown(Duration::from_secs(1));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(Duration::from_secs(4));
    targets = frames
}
criterion_main!(benches);
