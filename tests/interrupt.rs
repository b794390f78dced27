//! Ctrl-C and SIGTERM in a headless run: the run stops promptly, exits with 130, and leaves
//! no output file behind.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn interrupt_with(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let scenario = common::slow_scenario(dir.path());
    let output = dir.path().join("report.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ccmt"))
        .args(["run", "--format", "json", "--output"])
        .arg(&output)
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
}

#[test]
fn ctrl_c_stops_a_run_with_130_and_writes_nothing() {
    interrupt_with("-INT");
}

#[test]
fn sigterm_behaves_like_ctrl_c() {
    interrupt_with("-TERM");
}
