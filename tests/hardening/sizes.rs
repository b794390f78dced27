//! Counts that cannot be met, refused before anything is allocated: exit status 2 with a
//! message that names the flag and gives the estimate, never an abort, a panic or a hang.
//! Each case runs under an address-space limit (`ulimit -v`), so the refusal must also name
//! that limit where memory is what binds; and under a time limit, so a hang fails the test.

use std::process::Command;

struct Case {
    args: &'static str,
    /// Pieces the message must hold.
    says: &'static [&'static str],
}

const S: &str = "scenarios/drift-analytic.toml";

const CASES: &[Case] = &[
    Case {
        args: "forward {S} --steps 18446744073709551615",
        says: &["--steps", "too large to count"],
    },
    Case {
        args: "forward {S} --steps 100000000000",
        says: &["--steps 100000000000 needs about", "ulimit -v"],
    },
    Case {
        args: "run {S} --node-cap 18446744073709551615",
        says: &[
            "search tree of up to 18446744073709551615 nodes",
            "ulimit -v",
        ],
    },
    Case {
        args: "--threads 100000000 run {S}",
        says: &["--threads 100000000: give 1 to 1024 worker threads"],
    },
    Case {
        args: "--threads 0 run {S}",
        says: &["--threads must be at least 1"],
    },
    Case {
        args: "run {S} --confirm 18446744073709551615",
        says: &["--confirm 18446744073709551615", "too large to count"],
    },
    Case {
        args: "run {S} --confirm 100000000000000",
        says: &[
            "--confirm 100000000000000 would take about",
            "at most 7.0 days",
        ],
    },
    Case {
        args: "simulate {S} --runs 18446744073709551615",
        says: &["--runs 18446744073709551615", "too large to count"],
    },
    Case {
        args: "simulate {S} --runs 100000000000000",
        says: &["--runs 100000000000000 would take about"],
    },
    Case {
        args: "forward {S} --steps 10 --confirm 100000000000000",
        says: &["--confirm 100000000000000 would take about"],
    },
    Case {
        args: "run {S} --depth 70000",
        says: &["--depth 70000 is not valid"],
    },
    Case {
        args: "simulate {S} --runs 10 --horizon 1e300",
        says: &["--horizon"],
    },
];

/// Runs ccmt under `ulimit -v` (2 GiB) and a 60 s time limit.
fn limited(args: &str) -> std::process::Output {
    let line = format!(
        "ulimit -v 2097152; exec timeout 60 {} {}",
        env!("CARGO_BIN_EXE_ccmt"),
        args.replace("{S}", S)
    );
    Command::new("bash").args(["-c", &line]).output().unwrap()
}

#[test]
fn counts_that_cannot_be_met_are_refused_with_the_estimate() {
    for case in CASES {
        let out = limited(&format!("{} --no-cache", case.args));
        let err = super::stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", case.args);
        for piece in case.says {
            assert!(
                err.contains(piece),
                "{}: {err:?} lacks {piece:?}",
                case.args
            );
        }
    }
}

/// A reachable map that keeps growing stops at what memory holds: with 1 GiB of address
/// space, a drift of 10^9 cells is refused as it grows, before the allocator fails.
#[test]
#[ignore = "no shipped system spreads its reachable set fast enough to outgrow memory in a test's time (a drift of 10^9 cells reaches a few hundred); the stop itself is BuildControl::max_cells, set from the memory limit in src/cli/maps.rs"]
fn a_reachable_map_that_outgrows_memory_is_stopped_with_the_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = super::drift_with(
        dir.path(),
        "growing.toml",
        &[("cells = 10", "cells = 1000000000")],
    );
    let line = format!(
        "ulimit -v 1048576; exec timeout 120 {} map {} --no-cache",
        env!("CARGO_BIN_EXE_ccmt"),
        scenario.display()
    );
    let out = Command::new("bash").args(["-c", &line]).output().unwrap();
    let err = super::stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("the reachable map grew past") && err.contains("ulimit -v"),
        "{err}"
    );
}

/// The memory limit a refusal names is the least of those that apply: under `ulimit -v` the
/// full-map check names it rather than the machine's memory.
#[test]
fn the_full_map_check_honours_the_address_space_limit() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = super::drift_with(
        dir.path(),
        "full.toml",
        &[
            ("cells = 10", "cells = 3000000"),
            ("[initial]", "[map]\nextent = \"full\"\n\n[initial]"),
        ],
    );
    let line = format!(
        "ulimit -v 524288; exec {} check {}",
        env!("CARGO_BIN_EXE_ccmt"),
        scenario.display()
    );
    let out = Command::new("bash").args(["-c", &line]).output().unwrap();
    let err = super::stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("the address-space limit (ulimit -v) is 512.0 MiB"),
        "{err}"
    );
}
