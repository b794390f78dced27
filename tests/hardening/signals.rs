//! A signal in every phase: map building, the search and ranking, report writing, a forward
//! sweep of many steps, Monte Carlo. Each case starts a command that would run for minutes,
//! waits until it is in the phase, sends the signal, and checks: exit status 130 soon after,
//! the file the command would replace unchanged, nothing left beside it, and no cache entry.
//!
//! The bound asserted here is generous (a loaded machine may delay any process by hundreds of
//! milliseconds); the latencies themselves are measured by scripts/interrupt-latency.py and
//! recorded in docs/performance.md.

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use super::{ccmt, drift_with};

const BOUND: Duration = Duration::from_millis(1500);

/// When to send the signal.
enum Ready {
    /// After this long.
    After(Duration),
    /// Once a temporary file of at least this many bytes is being written beside the output.
    Writing(u64),
}

struct Phase {
    name: &'static str,
    args: fn(&Path) -> Vec<String>,
    ready: Ready,
}

fn slow_forward(dir: &Path) -> Vec<String> {
    let scenario = drift_with(dir, "wide.toml", &[("cells = 10", "cells = 10000")]);
    vec![
        "forward".into(),
        scenario.display().to_string(),
        "--steps".into(),
        "2000000".into(),
        "--format".into(),
        "csv".into(),
    ]
}

fn large_report(_: &Path) -> Vec<String> {
    [
        "run",
        "scenarios/drift-analytic.toml",
        "--depth",
        "14",
        "--truncation",
        "1e-300",
        "--format",
        "json",
    ]
    .map(String::from)
    .to_vec()
}

fn long_search(_: &Path) -> Vec<String> {
    [
        "run",
        "scenarios/drift-analytic.toml",
        "--depth",
        "16",
        "--truncation",
        "1e-300",
        "--format",
        "csv",
    ]
    .map(String::from)
    .to_vec()
}

const PHASES: &[Phase] = &[
    Phase {
        name: "map build",
        args: |dir| {
            let scenario = ccmt_testkit::slow_scenario(dir);
            vec![
                "run".into(),
                scenario.display().to_string(),
                "--format".into(),
                "json".into(),
            ]
        },
        ready: Ready::After(Duration::from_millis(800)),
    },
    Phase {
        name: "search and ranking",
        args: long_search,
        ready: Ready::After(Duration::from_millis(1500)),
    },
    Phase {
        name: "report writing",
        args: large_report,
        ready: Ready::Writing(1_000_000),
    },
    Phase {
        name: "forward sweep",
        args: slow_forward,
        ready: Ready::After(Duration::from_millis(1500)),
    },
    Phase {
        name: "Monte Carlo",
        args: |_| {
            [
                "simulate",
                "scenarios/drift-analytic.toml",
                "--runs",
                "1000000000",
            ]
            .map(String::from)
            .to_vec()
        },
        ready: Ready::After(Duration::from_millis(800)),
    },
];

fn interrupt_in(phase: &Phase, signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let output = dir.path().join("previous.out");
    std::fs::write(&output, "the previous output\n").unwrap();
    let mut child = ccmt()
        .arg("--cache-dir")
        .arg(cache.path())
        .args((phase.args)(dir.path()))
        .arg("--output")
        .arg(&output)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    match phase.ready {
        Ready::After(wait) => std::thread::sleep(wait),
        Ready::Writing(bytes) => {
            let deadline = Instant::now() + Duration::from_secs(120);
            while !std::fs::read_dir(dir.path()).unwrap().any(|e| {
                let e = e.unwrap();
                e.file_name().to_string_lossy().starts_with(".ccmt-")
                    && e.metadata().is_ok_and(|m| m.len() >= bytes)
            }) {
                assert!(Instant::now() < deadline, "{}: never wrote", phase.name);
                std::thread::sleep(Duration::from_millis(5));
            }
        }
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "{}: the command ended before the signal",
        phase.name
    );
    let sent = Instant::now();
    assert!(
        std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if sent.elapsed() > Duration::from_secs(30) {
            child.kill().unwrap();
            panic!("{}: {signal} did not end the command", phase.name);
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let took = sent.elapsed();
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(
        status.code(),
        Some(130),
        "{} {signal}: {stderr}",
        phase.name
    );
    assert!(
        took < BOUND,
        "{} {signal}: ended after {took:?}",
        phase.name
    );
    assert!(stderr.contains("interrupted"), "{}: {stderr}", phase.name);
    assert_eq!(
        std::fs::read_to_string(&output).unwrap(),
        "the previous output\n",
        "{}: the previous output is kept",
        phase.name
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".ccmt-"))
        .collect();
    assert!(
        left.is_empty(),
        "{}: temporary files left: {left:?}",
        phase.name
    );
    let cached = ccmt_testkit::files_under(cache.path());
    assert!(
        cached.is_empty(),
        "{}: cache entries: {cached:?}",
        phase.name
    );
}

#[test]
fn sigint_in_every_phase_ends_with_130_and_leaves_nothing() {
    for phase in PHASES {
        interrupt_in(phase, "-INT");
    }
}

#[test]
fn sigterm_and_sighup_in_every_phase_end_with_130_and_leave_nothing() {
    for phase in PHASES {
        interrupt_in(phase, "-TERM");
        interrupt_in(phase, "-HUP");
    }
}
