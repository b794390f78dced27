//! The explorer's terminal may go away. Under tmux: the explorer ends within a bound when the
//! tmux server is killed (its terminal hung up) and when it is sent SIGTERM while idle, and
//! it does not spin in between (its CPU time stays far below the wall-clock time).

use std::process::Command;
use std::time::{Duration, Instant};

const BOUND: Duration = Duration::from_secs(2);

fn tmux_available() -> bool {
    let ok = Command::new("tmux")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        ccmt_testkit::tool_missing(
            "tmux is needed for this test (Debian package tmux; .ci/run installs it)",
        );
    }
    ok
}

/// A tmux server of its own (socket in a temporary folder) running the explorer; returns
/// the socket and the explorer's process id.
fn start(dir: &std::path::Path) -> (std::path::PathBuf, u32) {
    let socket = dir.join("tmux.sock");
    let pid_file = dir.join("pid");
    let line = format!(
        "echo $$ > {}; exec {} tui scenarios/drift-analytic.toml",
        pid_file.display(),
        env!("CARGO_BIN_EXE_ccmt")
    );
    let status = Command::new("tmux")
        .arg("-S")
        .arg(&socket)
        .args([
            "-f",
            "/dev/null",
            "new-session",
            "-d",
            "-x",
            "120",
            "-y",
            "40",
        ])
        .args(["env", "TERM=xterm-256color", "HOME=/nonexistent"])
        .args(["bash", "-c", &line])
        .status()
        .unwrap();
    assert!(status.success());
    let deadline = Instant::now() + Duration::from_secs(10);
    let pid = loop {
        if let Ok(text) = std::fs::read_to_string(&pid_file)
            && let Ok(pid) = text.trim().parse::<u32>()
        {
            break pid;
        }
        assert!(Instant::now() < deadline, "the explorer did not start");
        std::thread::sleep(Duration::from_millis(20));
    };
    // Let it draw its first frames and go idle.
    std::thread::sleep(Duration::from_millis(1500));
    assert!(alive(pid), "the explorer is running");
    (socket, pid)
}

fn alive(pid: u32) -> bool {
    // A zombie has ended; only a live process has a state other than Z.
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| {
        s.rsplit(')')
            .next()
            .is_some_and(|r| !r.trim_start().starts_with('Z'))
    })
}

/// CPU seconds (user + system) the process has used.
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let ticks: f64 = fields.get(11..13).map_or(0.0, |f| {
        f.iter().filter_map(|t| t.parse::<f64>().ok()).sum()
    });
    ticks / 100.0
}

fn wait_gone(pid: u32) -> Duration {
    let started = Instant::now();
    while alive(pid) {
        if started.elapsed() > Duration::from_secs(20) {
            let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
            panic!("the explorer outlived its terminal for 20 s");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    started.elapsed()
}

#[test]
fn the_explorer_ends_when_its_tmux_server_is_killed() {
    if !tmux_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (socket, pid) = start(dir.path());
    let idle_cpu = cpu_seconds(pid);
    std::thread::sleep(Duration::from_secs(1));
    let spent = cpu_seconds(pid) - idle_cpu;
    assert!(spent < 0.5, "an idle explorer used {spent} s of CPU in 1 s");
    let killed = Command::new("tmux")
        .arg("-S")
        .arg(&socket)
        .arg("kill-server")
        .status()
        .unwrap();
    assert!(killed.success());
    let took = wait_gone(pid);
    assert!(took < BOUND, "ended {took:?} after its terminal went away");
}

#[test]
fn an_idle_explorer_ends_promptly_on_sigterm() {
    if !tmux_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (socket, pid) = start(dir.path());
    let sent = Instant::now();
    assert!(
        Command::new("kill")
            .args(["-TERM", &pid.to_string()])
            .status()
            .unwrap()
            .success()
    );
    let _ = wait_gone(pid);
    let took = sent.elapsed();
    let _ = Command::new("tmux")
        .arg("-S")
        .arg(&socket)
        .arg("kill-server")
        .status();
    assert!(took < BOUND, "ended {took:?} after SIGTERM");
}
