//! The explorer end to end under tmux: `tests/e2e/tui.sh` drives the real binary as a person
//! would, with the project's own tmux driver (`tests/e2e/drive.sh`): open with no argument, read a
//! node's ranges and brake state, change `ε` and see the tree change, quit with the exit status and
//! the alternate screen left, a forced panic that restores the terminal, a resize below and back
//! above the minimum size. It needs tmux, which `.ci/run` installs; without tmux the test says so
//! and passes, unless `CCMT_REQUIRE_TOOLS=1` (as in CI), when it fails.

use std::process::Command;

#[test]
fn the_explorer_works_under_a_real_terminal() {
    let tmux = Command::new("tmux").arg("-V").output();
    if !tmux.is_ok_and(|o| o.status.success()) {
        ccmt_testkit::tool_missing(
            "tmux is needed for this test (Debian package tmux; .ci/run installs it)",
        );
        return;
    }
    let out = Command::new("bash")
        .arg("tests/e2e/tui.sh")
        .arg(env!("CARGO_BIN_EXE_ccmt"))
        .output()
        .unwrap();
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    assert!(text.contains("all explorer checks passed"), "{text}");
}
