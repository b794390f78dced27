//! Ctrl-C and SIGTERM in a headless run: the run stops promptly, exits with 130, and leaves
//! no output file and no cache entry behind. SIGKILL in the middle of writing a 140 MB report
//! leaves the previous file as it was, and the next run replaces it whole.


use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn interrupt_with(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let scenario = ccmt_testkit::slow_scenario(dir.path());
    let output = dir.path().join("report.json");
    let cache = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_ccmt"))
        .args(["run", "--format", "json", "--output"])
        .arg(&output)
        .arg("--cache-dir")
        .arg(cache.path())
        .arg(&scenario)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    assert!(
        child.try_wait().unwrap().is_none(),
        "still building the map"
    );
    let sent = Instant::now();
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let exit = child.wait().unwrap();
    let took = sent.elapsed();
    assert_eq!(exit.code(), Some(130), "{signal}");
    // A batch of 64 points is the unit of work between checks; on a loaded machine allow
    // margin, but far less than the minutes the build would take.
    assert!(
        took < Duration::from_secs(3),
        "{signal}: stopped after {took:?}"
    );
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert!(!output.exists(), "no partial output file");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        leftovers.len(),
        1,
        "only the scenario is left: {leftovers:?}"
    );
    let cached = ccmt_testkit::files_under(cache.path());
    assert!(cached.is_empty(), "no cache entry: {cached:?}");
}

#[test]
fn ctrl_c_stops_a_run_with_130_and_writes_nothing() {
    interrupt_with("-INT");
}

#[test]
fn sigterm_behaves_like_ctrl_c() {
    interrupt_with("-TERM");
}

/// A run killed (SIGKILL: no handler runs) while it writes a large report: the file it was
/// replacing keeps its old contents, and what is left beside it is only the temporary file,
/// which no command reads.
#[test]
fn sigkill_while_writing_a_report_keeps_the_previous_file() {
    let dir = tempfile::tempdir().unwrap();
    let output = dir.path().join("report.json");
    std::fs::write(&output, "the previous report\n").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_ccmt"))
        .args(["run", "scenarios/drift-analytic.toml", "--no-cache"])
        .args([
            "--depth",
            "14",
            "--truncation",
            "1e-300",
            "--format",
            "json",
            "--output",
        ])
        .arg(&output)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the temporary file exists and has grown: the report is being written.
    let deadline = Instant::now() + Duration::from_secs(60);
    let temporary = loop {
        let growing = std::fs::read_dir(dir.path()).unwrap().find_map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            let size = e.metadata().map(|m| m.len()).unwrap_or(0);
            (name.starts_with(".ccmt-") && size > 1_000_000).then_some(e.path())
        });
        if let Some(path) = growing {
            break path;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the test"
        );
        assert!(Instant::now() < deadline, "no temporary file appeared");
        std::thread::sleep(Duration::from_millis(10));
    };
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        std::fs::read_to_string(&output).unwrap(),
        "the previous report\n"
    );
    assert!(temporary.exists(), "the killed writer's temporary file");
    // A later run replaces the file whole, and the leftover does not disturb it.
    let status = Command::new(env!("CARGO_BIN_EXE_ccmt"))
        .args([
            "run",
            "scenarios/drift-analytic.toml",
            "--no-cache",
            "--format",
            "json",
        ])
        .arg("--output")
        .arg(&output)
        .status()
        .unwrap();
    assert!(status.success());
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    assert!(
        report["sequences"]
            .as_array()
            .is_some_and(|s| !s.is_empty())
    );
}
