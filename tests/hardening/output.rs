//! Output and keymaps: a reader that stops early (`| head -1`) is not a failure in any
//! format; control characters in a scenario's names reach no terminal raw, in any text
//! output, in messages or in the explorer; keymap files are refused with the clash or the
//! problem named at its line and column.

use std::io::{BufRead, BufReader};
use std::process::Stdio;

use super::{ccmt, drift_with, run, stderr};

#[test]
fn a_reader_that_stops_early_is_not_a_failure_in_any_format() {
    for format in ["text", "json", "csv", "dot"] {
        let mut child = ccmt()
            .args(["run", "scenarios/drift-analytic.toml", "--no-cache"])
            .args(["--depth", "14", "--truncation", "1e-300", "--top", "0"])
            .args(["--format", format])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        assert!(!first.is_empty(), "{format}: a first line");
        // The pipe is closed here, long before the report's megabytes are written.
        let out = child.wait_with_output().unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(0), "{format}: {err}");
        assert!(!err.contains("Broken pipe"), "{format}: {err}");
    }
}

/// Terminal commands hidden in a scenario's strings: ESC (C0), CSI as one C1 character, BEL
/// and DEL, all legal in TOML as escapes.
const HOSTILE: &str = "\\u001b]0;owned\\u0007\\u009b2J\\u007f";

fn hostile_scenario(dir: &std::path::Path) -> std::path::PathBuf {
    drift_with(
        dir,
        "hostile.toml",
        &[
            (
                "name = \"Drifting cart (analytic)\"",
                &format!("name = \"cart {HOSTILE}\""),
            ),
            (
                "label = \"Position\"",
                &format!("label = \"Position {HOSTILE}\""),
            ),
            (
                "name = \"End of track\"",
                &format!("name = \"End {HOSTILE}\""),
            ),
        ],
    )
}

fn has_raw_control(bytes: &[u8]) -> bool {
    String::from_utf8_lossy(bytes)
        .chars()
        .any(|c| c.is_control() && c != '\n' && c != '\t')
}

#[test]
fn control_characters_in_names_are_escaped_in_every_text_output() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = hostile_scenario(dir.path());
    let s = scenario.to_str().unwrap();
    let commands: Vec<Vec<&str>> = vec![
        vec!["check", s],
        vec!["map", s],
        vec!["run", s, "--format", "text"],
        vec!["run", s, "--format", "csv"],
        vec!["run", s, "--format", "dot"],
        vec!["run", s, "--format", "json"],
        vec!["forward", s, "--steps", "5"],
    ];
    for args in commands {
        let mut all = args.clone();
        all.push("--no-cache");
        let out = run(&all);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        assert!(
            !has_raw_control(&out.stdout),
            "{args:?}: raw control characters"
        );
        assert!(
            !has_raw_control(&out.stderr),
            "{args:?}: raw control characters"
        );
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains("\\u001b") || args[0] == "forward",
            "{args:?}: {text}"
        );
    }
    // JSON stays JSON, and decodes to the very strings of the scenario.
    let out = run(&["run", s, "--format", "json", "--no-cache"]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = report.to_string();
    assert!(
        text.contains("\\u001b]0;owned\\u0007\u{9b}2J\u{7f}"),
        "{text}"
    );
}

#[test]
fn control_characters_in_messages_are_escaped() {
    let out = run(&[
        "run",
        "scenarios/drift-analytic.toml",
        "--no-cache",
        "--start-config",
        "gov\u{1b}[2J=Nominal",
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!has_raw_control(&out.stderr), "{err:?}");
    assert!(err.contains("gov\\u001b[2J"), "{err}");
    // A name with a control character is refused at its line and column.
    let dir = tempfile::tempdir().unwrap();
    let scenario = drift_with(
        dir.path(),
        "name.toml",
        &[("name = \"governor\"", "name = \"gov\\u001b\"")],
    );
    let out = run(&["check", scenario.to_str().unwrap()]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!has_raw_control(&out.stderr), "{err:?}");
    assert!(
        err.contains("name.toml:30:") && err.contains("cannot be a name"),
        "{err}"
    );
}

#[test]
fn the_explorer_draws_no_control_character() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = hostile_scenario(dir.path());
    let (tx, _rx) = std::sync::mpsc::channel();
    let (doc, model) = ccmt_engine::scenario::ScenarioDocument::open(&scenario).unwrap();
    let mut app =
        ccmt::tui::app::App::new(doc, model, ccmt::tui::keymap::Keymap::default_keys(), tx);
    let mut terminal = ratatui::Terminal::new(ratatui::backend::TestBackend::new(160, 50)).unwrap();
    terminal
        .draw(|f| ccmt::tui::render::draw(f, &mut app, ccmt::tui::render::Theme { color: false }))
        .unwrap();
    let buffer = terminal.backend().buffer().clone();
    let mut screen = String::new();
    for y in 0..buffer.area.height {
        for x in 0..buffer.area.width {
            screen.push_str(buffer[(x, y)].symbol());
        }
    }
    // What is printable of the hostile text is drawn: the scenario's strings are on screen.
    assert!(screen.contains("owned"), "the strings are drawn: {screen}");
    assert!(!screen.contains(|c: char| c.is_control()), "{screen:?}");
}

struct KeymapCase {
    file: &'static str,
    /// The whole message after `FILE:`.
    message: &'static str,
}

const KEYMAPS: &[KeymapCase] = &[
    KeymapCase {
        file: "[tree]\nup = [\"k\", \"j\"]\n",
        message: "2:1: `tree.up`: `j` is bound to both `up` and `down` in [tree]; give one of them another key",
    },
    KeymapCase {
        file: "[global]\nsave = [\"q\"]\n",
        message: "2:1: `global.save`: `q` is bound to both `quit` and `save` in [global]; give one of them another key",
    },
    KeymapCase {
        file: "[global]\nquit = []\nforce_quit = []\n",
        message: "2:1: `global.quit`: `quit` and `force_quit` have no key; give one of them a key, or the explorer cannot be left",
    },
    KeymapCase {
        file: "[global]\nquit = [\"W\"]\nforce_quit = []\n\n[grid]\nx_axis = [\"W\"]\n",
        message: "6:1: `grid.x_axis`: in [grid] every key of `quit` and `force_quit` is taken by the pane's own bindings (`x_axis` first), so the explorer cannot be left from there; keep one quitting key free",
    },
    KeymapCase {
        file: "[global]\nquit = [\"q\", 7]\n",
        message: "2:14: `global.quit[2]`: keys are strings",
    },
    KeymapCase {
        file: "[global]\nquit = [\"hyper-q\"]\n",
        message: "2:9: `global.quit[1]`: `hyper-q` is not a key",
    },
    KeymapCase {
        file: "[global]\nquit = [\"q\"\n",
        message: "2:12: TOML syntax error: unclosed array, expected `]`",
    },
    KeymapCase {
        file: "[pane]\nquit = [\"q\"]\n",
        message: "1:2: `pane`: unknown section [pane] (valid: global, editor, tree, grid, chart, teach, popup, confirm, input)",
    },
    KeymapCase {
        file: "[tree]\nfly = [\"f\"]\n",
        message: "2:1: `tree.fly`: [tree] has no action `fly` (valid: up, down, top, bottom, page_up, page_down, expand, collapse, toggle, toggle_all, parent, next_sibling, prev_sibling, search, next_match, prev_match, sort, confirm_visible)",
    },
];

#[test]
fn keymap_files_are_refused_with_the_problem_at_its_line_and_column() {
    for case in KEYMAPS {
        let got =
            ccmt::tui::keymap::Keymap::with_user_file(case.file, "keys.toml").expect_err(case.file);
        assert_eq!(
            got,
            format!("keys.toml:{}", case.message),
            "{:?}",
            case.file
        );
    }
    // Rebinding a key that a default of the same pane holds is a clash; moving both is not.
    let moved =
        "[tree]\nup = [\"k\", \"j\"]\ndown = [\"J\", \"down\"]\nnext_sibling = [\"alt-j\"]\n";
    assert!(ccmt::tui::keymap::Keymap::with_user_file(moved, "keys.toml").is_ok());
}

#[test]
fn a_dumb_terminal_gets_the_headless_hint() {
    // `script` gives the explorer a real terminal; TERM=dumb says it cannot draw.
    let script = std::process::Command::new("script")
        .arg("--version")
        .output();
    if !script.is_ok_and(|o| o.status.success()) {
        ccmt_testkit::tool_missing("script (util-linux) is needed for this test");
        return;
    }
    let line = format!(
        "{} tui scenarios/drift-analytic.toml",
        env!("CARGO_BIN_EXE_ccmt")
    );
    let out = std::process::Command::new("script")
        .args(["-qec", &line, "/dev/null"])
        .env("TERM", "dumb")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(text.contains("ccmt check, map, run, forward"), "{text}");
    assert!(!text.contains('\u{1b}'), "no escape sequences: {text:?}");
}
