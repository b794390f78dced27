//! `ccmt simulate` end to end: the JSON schema docs/cli.md documents, the same bytes on one
//! and two threads, a start cell, the text table, and bad options refused with exit status 2.

use assert_cmd::Command;
use serde_json::Value;

const TANK: &str = "scenarios/holdup-tank.toml";
const CAR: &str = "scenarios/paper-baseline.toml";

fn ccmt() -> Command {
    Command::cargo_bin("ccmt").unwrap()
}

fn stdout(args: &[&str]) -> Vec<u8> {
    let out = ccmt().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "ccmt {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn json_follows_the_documented_schema() {
    let args = [
        "simulate",
        TANK,
        "--runs",
        "300",
        "--seed",
        "3",
        "--horizon",
        "200",
        "--every",
        "300",
        "--format",
        "json",
    ];
    let v: Value = serde_json::from_slice(&stdout(&args)).unwrap();
    assert_eq!(v["system"], "tank");
    assert_eq!(v["runs"], 300);
    assert_eq!(v["seed"], 3);
    assert_eq!(v["bias"], Value::Null);
    assert_eq!(v["start"], "initial");
    assert_eq!(v["time_unit"], "h");
    assert_eq!(v["steps"], 1200);
    assert_eq!(v["horizon"], 200.0);
    assert_eq!(v["interval"], "wilson");
    assert_eq!(v["confidence"], 0.95);
    assert_eq!(v["numerical_failures"], 0);
    assert_eq!(
        v["top_events"],
        serde_json::json!(["dry-out", "overflow", "either"])
    );
    let times = v["times"].as_array().unwrap();
    let ks: Vec<u64> = times.iter().map(|t| t["k"].as_u64().unwrap()).collect();
    assert_eq!(ks, vec![0, 300, 600, 900, 1200]);
    let last = &times[4];
    assert_eq!(last["time"], 200.0);
    for name in ["dry-out", "overflow", "either"] {
        let e = &last["top_events"][name];
        for key in ["estimate", "low", "high", "hits", "effective_runs"] {
            assert!(e[key].is_number(), "{name}.{key}: {e}");
        }
        let (p, lo, hi) = (
            e["estimate"].as_f64().unwrap(),
            e["low"].as_f64().unwrap(),
            e["high"].as_f64().unwrap(),
        );
        assert!(lo <= p && p <= hi);
        assert_eq!(p, e["hits"].as_f64().unwrap() / 300.0);
    }
    // Dry-out is the sink below, overflow the sink above.
    assert_eq!(
        last["sinks"]["level.below"]["hits"],
        last["top_events"]["dry-out"]["hits"]
    );
    assert_eq!(
        last["sinks"]["level.above"]["hits"],
        last["top_events"]["overflow"]["hits"]
    );
}

#[test]
fn the_same_bytes_on_one_and_two_threads() {
    let run = |threads: &str| {
        stdout(&[
            "--threads",
            threads,
            "simulate",
            TANK,
            "--runs",
            "700",
            "--seed",
            "9",
            "--horizon",
            "300",
            "--bias",
            "2",
            "--format",
            "json",
        ])
    };
    let (one, two) = (run("1"), run("2"));
    assert!(one == two, "the JSON differs between 1 and 2 threads");
    let v: Value = serde_json::from_slice(&one).unwrap();
    assert_eq!(v["bias"], 2.0);
    assert_eq!(v["interval"], "wilson-effective");
}

#[test]
fn text_shows_a_table_by_time() {
    let out = stdout(&["simulate", TANK, "--runs", "200", "--horizon", "1000"]);
    let text = String::from_utf8(out).unwrap();
    assert!(
        text.contains("Runs       200, seed 0, plain sampling"),
        "{text}"
    );
    assert!(
        text.contains("Horizon    1000 h = 6000 steps of 0.166667 h"),
        "{text}"
    );
    assert!(text.contains("P(dry-out) [95 %]"), "{text}");
    // Eleven rows, every 100 h.
    let rows = text
        .lines()
        .skip_while(|l| !l.contains("t [h]"))
        .skip(1)
        .count();
    assert_eq!(rows, 11, "{text}");
}

#[test]
fn a_start_cell_is_decoded_and_used() {
    // The car at 12-16 m/s 8-12 m before the target with a healthy brake: stopping from
    // 14 m/s at 0.8 g takes 12.5 m, so some runs collide, more of them with every step, and
    // none at the start.
    let args = [
        "simulate",
        CAR,
        "--runs",
        "64",
        "--horizon",
        "8/3",
        "--start-cell",
        "[4,1,1,123,1,1,1]",
        "--format",
        "json",
    ];
    let v: Value = serde_json::from_slice(&stdout(&args)).unwrap();
    assert_eq!(v["start"], "[4 1 1 123 1 1 1]");
    assert_eq!(v["steps"], 4);
    let times = v["times"].as_array().unwrap();
    let hits: Vec<u64> = times
        .iter()
        .map(|t| t["top_events"]["Collision"]["hits"].as_u64().unwrap())
        .collect();
    assert_eq!(hits[0], 0);
    assert!(hits[1] < hits[4] && hits[4] < 64, "{hits:?}");
}

#[test]
fn bad_options_are_refused_with_status_2() {
    let refused = |args: &[&str], expected: &str| {
        let out = ccmt().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expected), "{args:?}: {err}");
    };
    refused(
        &["simulate", TANK, "--runs", "0"],
        "--runs must be at least 1",
    );
    refused(
        &["simulate", TANK, "--runs", "5", "--horizon=-1"],
        "--horizon -1 must be a time > 0 in the scenario's unit (h)",
    );
    refused(
        &["simulate", TANK, "--runs", "5", "--horizon", "ten"],
        "--horizon: `ten` is not a number",
    );
    refused(
        &["simulate", TANK, "--runs", "5", "--bias", "0"],
        "--bias: the bias factor is 0; it must be a finite number > 0",
    );
    refused(
        &["simulate", CAR, "--runs", "5", "--bias", "3e6"],
        "--bias: a bias of 3000000 makes component `brake` leave state `Normal` with probability 1.200 per step (3000000 × 4e-7); it must stay below 1: use a bias below 2.5e6",
    );
    refused(
        &["simulate", TANK, "--runs", "5", "--start-cell", "[1 2]"],
        "--start-cell: a cell vector has 5 numbers here (1 variables, 1 modes, 3 components); `[1 2]` has 2",
    );
    refused(
        &[
            "simulate",
            TANK,
            "--runs",
            "5",
            "--start-cell",
            "[61 1 1 1 1]",
        ],
        "--start-cell: variable `level` has cells 1 to 60; the vector gives 61",
    );
}
