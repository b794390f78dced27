//! The explorer's editor on listed and refined partitions: a `boundaries` list and an inline
//! `refine` list are text fields checked on every keystroke by the scenario reader, with the size
//! line following; a refined sub-range's ends step by one cell of the equal grid; a bad list is
//! refused with the words `ccmt check` prints for the same file.

use crate::driver::{key, open, settle};

use std::path::{Path, PathBuf};
use std::time::Duration;

use ccmt::tui::app::{App, Focus};
use ccmt::tui::editor::FieldKind;
use crossterm::event::KeyCode;

const DRIFT_X: &str = "lower = 0\nupper = 10\ncells = 10\n";

/// The drift scenario with its `x` table's partition keys replaced, written into `dir`.
fn drift_with(dir: &Path, partition: &str) -> PathBuf {
    let text = std::fs::read_to_string("scenarios/drift-analytic.toml").unwrap();
    assert_eq!(text.matches(DRIFT_X).count(), 1);
    let path = dir.join("drift.toml");
    std::fs::write(&path, text.replace(DRIFT_X, partition)).unwrap();
    path
}

fn select(app: &mut App, key_path: &str) {
    let at = app
        .fields
        .iter()
        .position(|f| f.key.to_string() == key_path)
        .unwrap_or_else(|| panic!("no editor field `{key_path}`"));
    app.editor.selected = at;
    app.focus = Focus::Editor;
}

/// Opens the field for typing and clears it.
fn begin_typing(app: &mut App, key_path: &str) {
    select(app, key_path);
    app.handle(key(KeyCode::Enter));
    for _ in 0..80 {
        app.handle(key(KeyCode::Backspace));
    }
}

/// (problem, preview) after typing one more character.
fn type_char(app: &mut App, c: char) -> (Option<String>, Option<String>) {
    app.handle(key(KeyCode::Char(c)));
    let e = app.editor.editing.as_ref().expect("still typing");
    (e.problem.clone(), e.preview.clone())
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
fn a_boundaries_list_is_typed_and_checked_on_every_keystroke() {
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(dir.path(), "boundaries = [0, 2, 4, 6, 8, 10]\n");
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    let field = app
        .fields
        .iter()
        .find(|f| f.key.to_string() == "variables[1].boundaries")
        .expect("a boundaries field");
    assert_eq!(field.kind, FieldKind::List);
    assert_eq!(field.group, "Variable x");

    begin_typing(&mut app, "variables[1].boundaries");
    let mut seen = Vec::new();
    for c in "[0, 1, 5, 8, 10]".chars() {
        seen.push(type_char(&mut app, c));
    }
    // Half a list is no list; the full one is a scenario of 4 cells × 3 governor states.
    let (problem, _) = &seen[6];
    assert!(
        problem
            .as_deref()
            .is_some_and(|p| p.contains("is not a list")),
        "{problem:?}"
    );
    let (problem, preview) = seen.last().unwrap();
    assert_eq!(problem, &None);
    assert!(
        preview
            .as_deref()
            .is_some_and(|p| p.starts_with("12 cells ·")),
        "{preview:?}"
    );
    // One cell more, and the size line follows before anything is accepted.
    app.handle(key(KeyCode::Backspace));
    let (problem, preview) = ", 12]"
        .chars()
        .map(|c| type_char(&mut app, c))
        .last()
        .unwrap();
    assert_eq!(problem, None);
    assert!(
        preview
            .as_deref()
            .is_some_and(|p| p.starts_with("15 cells ·")),
        "{preview:?}"
    );
    // A list that is not increasing, in the reader's words.
    for _ in 0..5 {
        app.handle(key(KeyCode::Backspace));
    }
    let (problem, _) = ", 7]"
        .chars()
        .map(|c| type_char(&mut app, c))
        .last()
        .unwrap();
    assert_eq!(
        problem.as_deref(),
        Some(
            "`variables[1].boundaries[6]`: variable `x`: boundary 6 (7) is not greater than boundary 5 (10); boundaries increase strictly"
        )
    );
    app.handle(key(KeyCode::Esc));
    assert!(
        app.document
            .text()
            .contains("boundaries = [0, 2, 4, 6, 8, 10]")
    );

    // Accepted: the document holds the typed list and the model its cells.
    begin_typing(&mut app, "variables[1].boundaries");
    for c in "0, 1, 5, 8, 10".chars() {
        type_char(&mut app, c);
    }
    app.handle(key(KeyCode::Enter));
    settle(&mut app, &rx);
    assert!(app.editor.editing.is_none(), "{:?}", app.editor.problem);
    assert!(
        app.document
            .text()
            .contains("boundaries = [0, 1, 5, 8, 10]")
    );
    let x = &app.model.space.variables[0];
    assert_eq!(x.listed_boundaries(), Some(&[0.0, 1.0, 5.0, 8.0, 10.0][..]));
    assert!(
        app.map_is_current(),
        "the map was rebuilt for the new cells"
    );

    // A list is typed, not stepped.
    select(&mut app, "variables[1].boundaries");
    app.handle(key(KeyCode::Char('l')));
    assert!(
        app.editor
            .problem
            .as_deref()
            .is_some_and(|p| p.contains("typed, not stepped")),
        "{:?}",
        app.editor.problem
    );
    assert!(app.shutdown(Duration::from_secs(5)));
}

#[test]
fn a_refined_sub_range_steps_by_one_cell_of_the_grid() {
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(
        dir.path(),
        "lower = 0\nupper = 10\ncells = 10\nrefine = [{ lower = 6, upper = 10, width = 0.5 }]\n",
    );
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    // 6 cells of 1, then 8 of 0.5.
    assert_eq!(app.model.space.variables[0].cells, 14);
    let labels: Vec<&str> = app
        .fields
        .iter()
        .filter(|f| f.group == "Variable x")
        .map(|f| f.label.as_str())
        .collect();
    assert_eq!(
        labels,
        [
            "lower",
            "upper",
            "cells",
            "refine",
            "refine[1] lower",
            "refine[1] upper",
            "refine[1] width"
        ]
    );
    // Down by one grid cell: [5, 10) in cells of 0.5 is 10 cells, after 5 of 1.
    select(&mut app, "variables[1].refine[1].lower");
    app.handle(key(KeyCode::Char('h')));
    settle(&mut app, &rx);
    assert_eq!(app.editor.problem, None);
    assert!(
        app.document
            .text()
            .contains("refine = [{ lower = 5.0, upper = 10, width = 0.5 }]"),
        "{}",
        app.document.text()
    );
    assert_eq!(app.model.space.variables[0].cells, 15);

    // The whole list is a text field too: a second sub-range, checked as it is typed.
    begin_typing(&mut app, "variables[1].refine");
    let typed = "[{ lower = 0, upper = 2, cells = 4 }, { lower = 5, upper = 10, width = 0.5 }]";
    let (problem, preview) = typed
        .chars()
        .map(|c| type_char(&mut app, c))
        .last()
        .unwrap();
    assert_eq!(problem, None);
    // 4 + 3 + 10 cells of x, 3 governor states.
    assert!(
        preview
            .as_deref()
            .is_some_and(|p| p.starts_with("51 cells ·")),
        "{preview:?}"
    );
    app.handle(key(KeyCode::Enter));
    settle(&mut app, &rx);
    assert_eq!(app.model.space.variables[0].cells, 17);
    assert!(
        app.fields
            .iter()
            .any(|f| f.key.to_string() == "variables[1].refine[2].width"),
        "the fields follow the new list"
    );
    assert!(app.shutdown(Duration::from_secs(5)));
}

#[test]
fn a_bad_list_is_refused_with_the_words_of_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let refined =
        "lower = 0\nupper = 10\ncells = 10\nrefine = [{ lower = 6, upper = 10, width = 0.5 }]\n";
    let cases = [
        (
            "boundaries = [0, 2, 4, 6, 8, 10]\n",
            "variables[1].boundaries",
            "[0, 5, 5, 10]",
            ("[0, 2, 4, 6, 8, 10]", "[0, 5, 5, 10]"),
        ),
        (
            refined,
            "variables[1].refine",
            "[{ lower = 6.5, upper = 10, width = 0.5 }]",
            ("lower = 6,", "lower = 6.5,"),
        ),
        (
            refined,
            "variables[1].refine[1].width",
            "0.3",
            ("width = 0.5", "width = 0.3"),
        ),
        (
            refined,
            "variables[1].cells",
            "4",
            ("cells = 10", "cells = 4"),
        ),
    ];
    for (partition, field, value, (from, to)) in cases {
        let path = drift_with(dir.path(), partition);
        let (mut app, _rx) = open(&path);
        begin_typing(&mut app, field);
        let mut last = (None, None);
        for c in value.chars() {
            last = type_char(&mut app, c);
        }
        let in_editor = last
            .0
            .unwrap_or_else(|| panic!("`{field}` = {value} was accepted"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.matches(from).count(), 1, "`{from}`");
        let on_command_line = check_message(&text.replace(from, to));
        assert_eq!(in_editor, on_command_line, "{field} = {value}");
        app.handle(key(KeyCode::Esc));
        assert!(app.shutdown(Duration::from_secs(5)));
    }
}

#[test]
fn the_grid_draws_listed_cells_with_their_bounds() {
    use ccmt::tui::render::{self, Theme};
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(dir.path(), "boundaries = [0, 1, 5, 8, 10]\n");
    let (mut app, rx) = open(&path);
    settle(&mut app, &rx);
    app.handle(key(KeyCode::Char('2')));
    let mut terminal = Terminal::new(TestBackend::new(120, 36)).unwrap();
    terminal
        .draw(|f| render::draw(f, &mut app, Theme { color: false }))
        .unwrap();
    let buffer = terminal.backend().buffer().clone();
    let lines: Vec<String> = (0..buffer.area.height)
        .map(|y| {
            (0..buffer.area.width)
                .map(|x| buffer[(x, y)].symbol().to_string())
                .collect::<String>()
        })
        .collect();
    let screen = lines.join("\n");
    assert!(screen.contains("Cell grid · Position across"), "{screen}");
    // The axis runs from the first boundary to the last, whatever the widths between.
    assert!(
        lines.iter().any(|l| {
            let t = l.trim_start_matches(|c| c != '║');
            t.starts_with("║         0 ") && t.contains(" 10║")
        }),
        "no axis from 0 to 10: {screen}"
    );
    assert!(app.shutdown(Duration::from_secs(5)));
}
