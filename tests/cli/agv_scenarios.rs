//! The paper's two scenarios end to end through the real binary (`ccmt run --format json`),
//! with the structural facts every report must have (ranked, path probability = the product of
//! its steps, every fault a named event, no repair, no step inside the Top Event), and the
//! vehicle file's loading rules.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

fn ccmt() -> Command {
    Command::cargo_bin("ccmt").expect("the ccmt binary")
}

fn run_json(path: &Path, extra: &[&str]) -> Value {
    let out = ccmt()
        .arg("run")
        .arg(path)
        .args(["--format", "json", "--quiet"])
        .args(extra)
        .output()
        .expect("ccmt runs");
    assert!(
        out.status.success(),
        "ccmt run {} failed: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON output")
}

const BRAKE_STATES: [&str; 3] = ["Normal", "Minor Brake Fault", "Major Brake Fault"];

/// Checks what must hold of any run of these scenarios.
fn check_structure(report: &Value, depth: u64, truncation: f64) {
    assert_eq!(report["system"], "agv");
    assert_eq!(report["top_event"], "Collision");
    assert_eq!(report["depth"].as_u64(), Some(depth));
    assert_eq!(report["truncation"].as_f64(), Some(truncation));
    assert_eq!(
        report["complete"], true,
        "the search must not stop at the node cap"
    );
    assert_eq!(report["map"]["numerical_failures"].as_u64(), Some(0));
    let sequences = report["sequences"].as_array().expect("sequences");
    assert!(!sequences.is_empty(), "no sequence into the collision");
    assert_eq!(report["rank"], "weight");
    let exact = report["coverage"]["exact"].as_f64().expect("P(TE by T)");
    let mut last = f64::INFINITY;
    for s in sequences {
        let p = s["path_probability"].as_f64().expect("path probability");
        assert!(p > 0.0 && p <= 1.0, "path probability {p}");
        assert!(p >= truncation, "a kept sequence below the truncation: {p}");
        let w = s["weight"].as_f64().expect("weight");
        assert!(
            w >= 0.0 && w <= exact * (1.0 + 1e-12),
            "weight {w} of {exact}"
        );
        assert!(
            w <= last * (1.0 + 1e-12),
            "sequences are not ranked by weight"
        );
        last = w;
        let steps = s["steps"].as_array().expect("steps");
        assert!(!steps.is_empty() && steps.len() as u64 <= depth);
        let mut product = 1.0;
        for (k, step) in steps.iter().enumerate() {
            let q = step["step_probability"].as_f64().expect("step probability");
            assert!(q > 0.0 && q <= 1.0, "step probability {q}");
            product *= q;
            // q = h × g, from the figures the report gives.
            let g = |v: &Value| {
                v["g"]["points"].as_f64().expect("points") / v["g"]["of"].as_f64().expect("of")
            };
            let from_parts = if k + 1 == steps.len() {
                step["top_event_entries"]
                    .as_array()
                    .expect("the last step lists its entries into the event")
                    .iter()
                    .map(|e| e["h"].as_f64().expect("h") * g(e))
                    .sum::<f64>()
            } else {
                step["h"].as_f64().expect("h") * g(step)
            };
            assert!(
                (from_parts - q).abs() <= 1e-12 * q,
                "step {k}: q = {q} but h × g = {from_parts}"
            );
            let cell = step["cell"].as_array().expect("cell vector");
            assert_eq!(
                cell.len(),
                7,
                "the paper's cells have 6 variables and the brake"
            );
            // No step is in the Top Event (x >= 500 m) until the sequence ends there.
            let x = step["ranges"]["x"].as_array().expect("x range");
            assert!(
                x[1].as_f64().expect("x upper") <= 500.0 + 1e-9,
                "step {k} already in the Top Event"
            );
            let brake = step["components"]["brake"].as_str().expect("brake state");
            assert!(BRAKE_STATES.contains(&brake), "unknown brake state {brake}");
            assert!(
                step["modes"].as_object().expect("modes").is_empty(),
                "the agv declares no modes"
            );
        }
        assert!(
            (product - p).abs() <= 1e-12 * p,
            "path probability {p} is not the product of the steps {product}"
        );
        // The last cell reaches the collision in one step: it is within one step's travel at
        // the top speed of 20 m/s (13.3 m) of the target.
        let final_x = steps.last().expect("a step")["ranges"]["x"][1]
            .as_f64()
            .expect("x");
        assert!(
            final_x > 500.0 - 20.0 * 2.0 / 3.0 - 1e-9,
            "the last cell is too far to collide"
        );
        // Every change of brake state is a named event, and brakes only fail (never repair).
        let events: Vec<&str> = s["events"]
            .as_array()
            .expect("events")
            .iter()
            .map(|e| e.as_str().expect("event text"))
            .collect();
        let states: Vec<&str> = steps
            .iter()
            .map(|st| st["components"]["brake"].as_str().expect("brake"))
            .collect();
        let changes = states.windows(2).filter(|w| w[0] != w[1]).count();
        assert_eq!(
            events.len(),
            changes,
            "events {events:?} for states {states:?}"
        );
        for w in states.windows(2) {
            if w[0] != w[1] {
                assert_eq!(w[0], "Normal", "a fault was repaired: {states:?}");
                assert!(
                    events.iter().any(|e| e.contains(w[1])),
                    "the change to {} is not named: {events:?}",
                    w[1]
                );
            }
        }
    }
}

fn fault_sequences(report: &Value) -> Vec<&Value> {
    report["sequences"]
        .as_array()
        .expect("sequences")
        .iter()
        .filter(|s| !s["events"].as_array().expect("events").is_empty())
        .collect()
}

#[test]
fn the_baseline_runs_end_to_end() {
    let report = run_json(&scenario("paper-baseline.toml"), &[]);
    check_structure(&report, 2, 1e-8);
    // The paper's example sequence [4 1 1 122 1 1 1] -> [3 1 1 124 1 1 2] -> Collision is
    // among ccmt's: a brake fault in the first step, then the collision.
    let example = report["sequences"]
        .as_array()
        .expect("sequences")
        .iter()
        .find(|s| {
            let cells: Vec<&Value> = s["steps"]
                .as_array()
                .expect("steps")
                .iter()
                .map(|st| &st["cell"])
                .collect();
            cells.len() == 2
                && cells[0] == &serde_json::json!([4, 1, 1, 122, 1, 1, 1])
                && cells[1] == &serde_json::json!([3, 1, 1, 124, 1, 1, 2])
        })
        .expect("the paper's example sequence");
    let p = example["path_probability"].as_f64().expect("p");
    assert!(p > 1e-8 && p < 2e-7, "example path probability {p}");
    assert!(
        !fault_sequences(&report).is_empty(),
        "no sequence with a brake fault"
    );
}

#[test]
fn the_modified_design_runs_end_to_end() {
    let report = run_json(&scenario("paper-modified.toml"), &[]);
    check_structure(&report, 3, 1e-8);
}

#[test]
fn the_paper_baseline_needs_no_file_but_itself() {
    // It names no vehicle file, so it runs from a directory holding nothing else.
    let dir = tempfile::tempdir().expect("temp dir");
    let copy = dir.path().join("baseline.toml");
    std::fs::copy(scenario("paper-baseline.toml"), &copy).expect("copy");
    let alone = run_json(&copy, &["--truncation", "1e-3"]);
    // Naming the asset file explicitly gives the same car and the same sequences.
    let text = std::fs::read_to_string(scenario("paper-baseline.toml")).expect("read");
    let asset = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/vehicles/lincoln-mks-2009.toml");
    std::fs::copy(&asset, dir.path().join("car.toml")).expect("copy asset");
    let named = text.replacen(
        "kind = \"agv\"",
        "kind = \"agv\"\nvehicle = \"car.toml\"",
        1,
    );
    let named_path = dir.path().join("named.toml");
    std::fs::write(&named_path, named).expect("write");
    let with_file = run_json(&named_path, &["--truncation", "1e-3"]);
    assert_eq!(alone["sequences"], with_file["sequences"]);
    assert!(!alone["sequences"].as_array().expect("sequences").is_empty());
}

#[test]
fn a_time_step_the_rk4_step_does_not_divide_is_refused_with_its_place() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = std::fs::read_to_string(scenario("paper-baseline.toml")).expect("read");
    let bad = text.replacen("dt = \"2/3\"", "dt = 0.6671", 1);
    let path = dir.path().join("bad-dt.toml");
    std::fs::write(&path, &bad).expect("write");
    let out = ccmt().arg("check").arg(&path).output().expect("ccmt runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let line = bad
        .lines()
        .position(|l| l.starts_with("step = "))
        .expect("step line")
        + 1;
    assert!(err.contains(&format!("bad-dt.toml:{line}:")), "{err}");
    assert!(
        err.contains("system.step") && err.contains("does not divide"),
        "{err}"
    );

    let without_step = bad.replacen("step = \"1/180\"", "", 1);
    std::fs::write(&path, &without_step).expect("write");
    let out = ccmt().arg("check").arg(&path).output().expect("ccmt runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let line = without_step
        .lines()
        .position(|l| l.starts_with("dt = "))
        .expect("dt line")
        + 1;
    assert!(
        err.contains(&format!("bad-dt.toml:{line}:")) && err.contains("time.dt"),
        "{err}"
    );
}

#[test]
fn a_bad_vehicle_file_is_reported_with_its_own_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let asset = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/vehicles/lincoln-mks-2009.toml");
    let car = std::fs::read_to_string(asset).expect("read").replace(
        "mu = { value = 0.9, unit = \"1\"",
        "mu = { value = -0.9, unit = \"1\"",
    );
    std::fs::write(dir.path().join("car.toml"), &car).expect("write");
    let text = std::fs::read_to_string(scenario("paper-baseline.toml")).expect("read");
    let named = text.replacen(
        "kind = \"agv\"",
        "kind = \"agv\"\nvehicle = \"car.toml\"",
        1,
    );
    let path = dir.path().join("s.toml");
    std::fs::write(&path, named).expect("write");
    let out = ccmt().arg("check").arg(&path).output().expect("ccmt runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let line = car
        .lines()
        .position(|l| l.starts_with("mu = "))
        .expect("mu line")
        + 1;
    assert!(err.contains("system.vehicle"), "{err}");
    assert!(
        err.contains(&format!("car.toml:{line}:")) && err.contains("parameters.mu.value"),
        "{err}"
    );
}
