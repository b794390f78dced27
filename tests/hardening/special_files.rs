//! Special files. As inputs (scenario, vehicle file, keymap, cache) a device, a FIFO or a
//! directory is refused at once with what it is, never read until memory runs out and never
//! waited on. As outputs, a device is written into (the node is not replaced) and a symbolic
//! link keeps pointing where it did while its target gets the new contents atomically.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use super::{ccmt, run, stderr};

/// Every kind of special file, made in `dir`.
fn specials(dir: &Path) -> Vec<(String, &'static str)> {
    let fifo = dir.join("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    vec![
        ("/dev/zero".into(), "a character device"),
        ("/dev/null".into(), "a character device"),
        (fifo.display().to_string(), "a FIFO (named pipe)"),
        (dir.display().to_string(), "directory"),
    ]
}

/// Runs ccmt with a time limit: a read that blocks fails the test instead of hanging it.
fn bounded_run(args: &[&str]) -> std::process::Output {
    let started = Instant::now();
    let out = Command::new("timeout")
        .arg("20")
        .arg(env!("CARGO_BIN_EXE_ccmt"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        started.elapsed() < Duration::from_secs(15),
        "{args:?} took {:?}",
        started.elapsed()
    );
    out
}

#[test]
fn a_special_file_as_a_scenario_is_refused_by_kind() {
    let dir = tempfile::tempdir().unwrap();
    for (path, kind) in specials(dir.path()) {
        for command in ["check", "run", "map"] {
            let out = bounded_run(&[command, &path, "--no-cache"]);
            let err = stderr(&out);
            assert_eq!(out.status.code(), Some(2), "{command} {path}: {err}");
            assert!(err.contains(kind), "{command} {path}: {err}");
        }
    }
}

#[test]
fn a_special_file_as_a_vehicle_file_or_keymap_is_refused_by_kind() {
    let dir = tempfile::tempdir().unwrap();
    let agv = std::fs::read_to_string("scenarios/paper-baseline.toml").unwrap();
    for (path, kind) in specials(dir.path()) {
        let text = agv.replacen("[system]\n", &format!("[system]\nvehicle = {path:?}\n"), 1);
        let scenario = dir.path().join("car.toml");
        std::fs::write(&scenario, text).unwrap();
        let out = bounded_run(&["check", scenario.to_str().unwrap()]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "vehicle {path}: {err}");
        assert!(
            err.contains("system.vehicle") && err.contains(kind),
            "vehicle {path}: {err}"
        );
        // The keymap is read before the explorer asks for a terminal.
        let out = bounded_run(&["tui", "--keymap", &path]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "keymap {path}: {err}");
        assert!(err.contains(kind), "keymap {path}: {err}");
    }
}

#[test]
fn a_special_file_in_place_of_a_cache_entry_is_not_read() {
    let cache = tempfile::tempdir().unwrap();
    let cache_dir = cache.path().to_str().unwrap();
    let s = "scenarios/drift-analytic.toml";
    let first = run(&["--cache-dir", cache_dir, "run", s, "--format", "csv"]);
    assert!(first.status.success());
    let entries = ccmt_testkit::files_under(cache.path());
    assert_eq!(entries.len(), 1);
    let entry = &entries[0];
    std::fs::remove_file(entry).unwrap();
    assert!(
        Command::new("mkfifo")
            .arg(entry)
            .status()
            .unwrap()
            .success()
    );
    let out = bounded_run(&["--cache-dir", cache_dir, "run", s, "--format", "csv"]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("FIFO"),
        "the cache says why it was not used: {err}"
    );
    assert_eq!(
        out.stdout, first.stdout,
        "the rebuilt map gives the same report"
    );
}

#[test]
fn output_onto_a_device_is_written_into_it() {
    let s = "scenarios/drift-analytic.toml";
    let expected = run(&["run", s, "--no-cache", "--format", "csv"]);
    assert!(expected.status.success());
    // /dev/stdout, here a pipe: the report arrives on it.
    let out = run(&[
        "run",
        s,
        "--no-cache",
        "--format",
        "csv",
        "-o",
        "/dev/stdout",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(out.stdout, expected.stdout);
    // /dev/null stays the device it was.
    let out = run(&["run", s, "--no-cache", "--format", "csv", "-o", "/dev/null"]);
    assert!(out.status.success(), "{}", stderr(&out));
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    // /dev/stdout redirected to a file opened for appending keeps what the file held.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    std::fs::write(&log, "earlier line\n").unwrap();
    let line = format!(
        "{} run {s} --no-cache --format csv -o /dev/stdout >> {}",
        env!("CARGO_BIN_EXE_ccmt"),
        log.display()
    );
    assert!(
        Command::new("bash")
            .args(["-c", &line])
            .status()
            .unwrap()
            .success()
    );
    let mut both = b"earlier line\n".to_vec();
    both.extend(&expected.stdout);
    assert_eq!(std::fs::read(&log).unwrap(), both);
}

#[test]
fn output_onto_a_symlink_replaces_its_target_and_keeps_the_link() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("reports").join("real.csv");
    std::fs::create_dir(real.parent().unwrap()).unwrap();
    std::fs::write(&real, "old\n").unwrap();
    let link = dir.path().join("latest.csv");
    std::os::unix::fs::symlink("reports/real.csv", &link).unwrap();
    let s = "scenarios/drift-analytic.toml";
    let out = ccmt()
        .args(["run", s, "--no-cache", "--format", "csv", "-o"])
        .arg(&link)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let expected = run(&["run", s, "--no-cache", "--format", "csv"]).stdout;
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(
        std::fs::read_link(&link).unwrap(),
        Path::new("reports/real.csv")
    );
    assert_eq!(std::fs::read(&real).unwrap(), expected);
    // The new contents were renamed into place beside the target: nothing else is left.
    let beside: Vec<_> = std::fs::read_dir(real.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(beside, ["real.csv"]);
}

/// The explorer's save goes through the same writer: a symlinked scenario keeps its link.
#[test]
fn saving_a_symlinked_scenario_replaces_the_target() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real.toml");
    std::fs::copy("scenarios/drift-analytic.toml", &real).unwrap();
    let link = dir.path().join("link.toml");
    std::os::unix::fs::symlink("real.toml", &link).unwrap();
    let (mut document, _) = ccmt_engine::scenario::ScenarioDocument::open(&link).unwrap();
    document.save_to(&link).unwrap();
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(
        std::fs::read_to_string(&real).unwrap(),
        std::fs::read_to_string("scenarios/drift-analytic.toml").unwrap()
    );
}
