//! The catalogue of bad scenarios in `tests/bad_scenarios/`: each file must be refused with
//! exit status 2 and exactly the message on its first line (`# expect: …`, or the file
//! `NAME.expected` for files that cannot hold a comment): the file, line and column, the key,
//! and what would be valid. Independently of the wording, a message that names a key and a line
//! must point at a line of the file that holds that key. A 100 MB file is refused from its size
//! before it is read.

use std::path::Path;

use assert_cmd::Command;

fn expected_message(path: &Path) -> String {
    let sidecar = path.with_extension("expected");
    if sidecar.exists() {
        return std::fs::read_to_string(sidecar).unwrap().trim().to_string();
    }
    let bytes = std::fs::read(path).unwrap();
    let first = bytes.split(|&b| b == b'\n').next().unwrap();
    let line = String::from_utf8_lossy(first);
    let message = line
        .strip_prefix("# expect: ")
        .unwrap_or_else(|| panic!("{} has no `# expect:` line", path.display()));
    let limit = ccmt_engine::resources::memory_limit()
        .map(|l| l.describe())
        .unwrap_or_default();
    message.replace("{limit}", &limit)
}

/// `file:line:col: `key`: …` → (line, last named segment of the key, whether the key ends in
/// an array index).
fn located_key(message: &str) -> Option<(usize, String, bool)> {
    let mut parts = message.splitn(4, ':');
    let _file = parts.next()?;
    let line: usize = parts.next()?.parse().ok()?;
    let _col: usize = parts.next()?.parse().ok()?;
    let rest = parts.next()?.trim_start();
    let key = rest.strip_prefix('`')?.split('`').next()?;
    let last = key.rsplit('.').next()?;
    let indexed = last.ends_with(']');
    let last = last.split('[').next()?.to_string();
    Some((line, last, indexed))
}

#[test]
fn every_bad_scenario_gets_its_message() {
    let dir = Path::new("tests/bad_scenarios");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 30, "the catalogue has {} files", files.len());
    let mut failures = Vec::new();
    for path in &files {
        let expected = format!("error: {}", expected_message(path));
        let output = Command::cargo_bin("ccmt")
            .unwrap()
            .arg("check")
            .arg(path)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr).trim().to_string();
        if output.status.code() != Some(2) || stderr != expected {
            failures.push(format!(
                "{}: status {:?}\n  expected: {expected}\n  got:      {stderr}",
                path.display(),
                output.status.code()
            ));
        }
        if let Some((line, key, indexed)) = located_key(&expected["error: ".len()..]) {
            let text = String::from_utf8_lossy(&std::fs::read(path).unwrap()).to_string();
            let lines: Vec<&str> = text.lines().collect();
            let at = lines.get(line - 1).copied().unwrap_or("");
            // An array element sits on its own line below the key that holds the array.
            let found = if indexed {
                lines[..line].iter().any(|l| l.contains(&key))
            } else {
                at.contains(&key)
            };
            if !found {
                failures.push(format!(
                    "{}: line {line} (`{at}`) does not hold the key `{key}`",
                    path.display()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_directory_and_a_missing_file_are_input_errors() {
    for arg in ["tests", "tests/no-such-scenario.toml"] {
        let output = Command::cargo_bin("ccmt")
            .unwrap()
            .args(["check", arg])
            .output()
            .unwrap();
        assert_eq!(output.status.code(), Some(2), "{arg}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.starts_with(&format!("error: {arg}: ")), "{stderr}");
    }
}

/// A 100 MB file is refused from its size, before it is read (a sparse file: no disk used).
#[test]
fn a_100_mb_file_is_refused_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.toml");
    let file = std::fs::File::create(&path).unwrap();
    file.set_len(100 * 1024 * 1024).unwrap();
    drop(file);
    let expected = format!(
        "error: {}: the file is 104857600 bytes; a scenario is at most 16777216 bytes",
        path.display()
    );
    for command in [["check"], ["run"]] {
        let output = Command::cargo_bin("ccmt")
            .unwrap()
            .args(command)
            .arg(&path)
            .output()
            .unwrap();
        assert_eq!(output.status.code(), Some(2), "{command:?}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(stderr.trim(), expected, "{command:?}");
    }
    // The explorer's reader says the same.
    let err = ccmt_engine::scenario::ScenarioDocument::open(&path)
        .err()
        .unwrap();
    assert_eq!(format!("error: {err}"), expected);
}
