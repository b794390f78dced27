//! Importance of component events and uncertainty of the failure data (semantics §9), through
//! `ccmt run` as a script uses it, against figures worked out independently of the chain.
//!
//! The closed form: the drift cart at 1 m/s on ten 1 m cells moves exactly 1, 2 or 4 cells a
//! step under a Nominal, Degraded or Failed governor (every sample point shifts by whole cells,
//! so g is 0 or 1). P(End of track within T) is then a sum over the governor's histories, which
//! a few lines below enumerate by dynamic programming from the scenario's own numbers, with the
//! component matrix changed as each importance measure asks: Fussell-Vesely, RAW, RRW and
//! Birnbaum of every governor event against it. The sampled quantiles of P(TE) against the risk
//! at the lognormal law's 5 / 50 / 95 % points; the same samples on 1 and 2 threads; a scenario
//! without uncertain data refused.

use assert_cmd::Command;
use serde_json::Value;

const DRIFT: &str = "scenarios/drift-analytic.toml";

fn run_json(scenario: &std::path::Path, args: &[&str]) -> Value {
    let out = Command::cargo_bin("ccmt")
        .unwrap()
        .arg("--no-cache")
        .arg("run")
        .arg(scenario)
        .args(["--format", "json"])
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "ccmt run {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The drift scenario at 1 m/s, written into a temporary directory, with `row` as the
/// governor's first row.
fn whole_cell_drift(dir: &tempfile::TempDir, row: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(DRIFT).unwrap();
    let text = text
        .replace("velocity = { x = 0.5 }", "velocity = { x = 1.0 }")
        .replace(r#"  ["rest", 1e-3, 1e-4],"#, row);
    let path = dir.path().join("whole-cell-drift.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// P(End of track within `steps`) from cell 1 (x = 0.2) under a Nominal governor whose per-step
/// matrix is `h`: cells move by 1, 2 or 4 a step; cells 9 and 10 are the end of the track; a
/// move past cell 10 leaves the track (a sink, not the event). The move happens under the
/// state at the start of the step; the governor changes at its end.
fn end_of_track(h: [[f64; 3]; 3], steps: usize) -> f64 {
    let speed = [1usize, 2, 4];
    // p[cell][state], cells 0-based 0..8 (8 and 9 are the event).
    let mut p = [[0.0f64; 3]; 8];
    p[0][0] = 1.0;
    let mut event = 0.0;
    for _ in 0..steps {
        let mut next = [[0.0f64; 3]; 8];
        for (cell, states) in p.iter().enumerate() {
            for (n, &mass) in states.iter().enumerate() {
                if mass == 0.0 {
                    continue;
                }
                let to = cell + speed[n];
                if to >= 10 {
                    continue; // off the track
                }
                if to >= 8 {
                    event += mass;
                    continue;
                }
                for (m, &hm) in h[n].iter().enumerate() {
                    next[to][m] += mass * hm;
                }
            }
        }
        p = next;
    }
    event
}

fn relative_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs())
}

#[test]
fn importance_measures_match_the_enumerated_histories() {
    let dir = tempfile::tempdir().unwrap();
    let path = whole_cell_drift(&dir, r#"  ["rest", 1e-3, 1e-4],"#);
    let v = run_json(&path, &["--mission-time", "12"]);
    let nominal = [1.0 - 1.1e-3, 1e-3, 1e-4];
    let degraded = [0.0, 1.0 - 1e-3, 1e-3];
    let failed = [0.0, 0.0, 1.0];
    let base = [nominal, degraded, failed];
    let r = end_of_track(base, 12);
    assert!(relative_close(
        v["coverage"]["exact"].as_f64().unwrap(),
        r,
        1e-12
    ));
    let table = v["importance"].as_array().unwrap();
    // Nominal → Degraded, Nominal → Failed, Degraded → Failed.
    assert_eq!(table.len(), 3, "{table:?}");
    for entry in table {
        let (from, to) = (
            entry["from"].as_str().unwrap(),
            entry["to"].as_str().unwrap(),
        );
        let index = |s: &str| {
            ["Nominal", "Degraded", "Failed"]
                .iter()
                .position(|&n| n == s)
                .unwrap()
        };
        let (a, b) = (index(from), index(to));
        let mut impossible = base;
        impossible[a][a] += impossible[a][b];
        impossible[a][b] = 0.0;
        let mut certain = base;
        certain[a] = [0.0; 3];
        certain[a][b] = 1.0;
        let (r0, r1) = (end_of_track(impossible, 12), end_of_track(certain, 12));
        let name = format!("{from} → {to}");
        let field = |k: &str| entry[k].as_f64().unwrap_or_else(|| panic!("{name}: {k}"));
        assert!(
            relative_close(field("risk_impossible"), r0, 1e-12),
            "{name}: R0 {} vs {r0}",
            field("risk_impossible")
        );
        assert!(
            relative_close(field("risk_certain"), r1, 1e-12),
            "{name}: R1 {} vs {r1}",
            field("risk_certain")
        );
        assert!(
            relative_close(field("fussell_vesely"), (r - r0) / r, 1e-9),
            "{name}: FV"
        );
        assert!(relative_close(field("raw"), r1 / r, 1e-12), "{name}: RAW");
        assert!(relative_close(field("rrw"), r / r0, 1e-12), "{name}: RRW");
        assert!(
            relative_close(field("birnbaum"), r1 - r0, 1e-12),
            "{name}: Birnbaum"
        );
    }
}

#[test]
fn sampled_failure_data_gives_the_quantiles_of_the_law() {
    // Only Nominal → Failed is uncertain: lognormal, median 1e-4, error factor 3. P(End of
    // track within 6 steps) rises with it, so its 5 / 50 / 95 % points are the risk at the
    // law's: 1e-4 / 3, 1e-4 and 3e-4.
    let dir = tempfile::tempdir().unwrap();
    let path = whole_cell_drift(
        &dir,
        r#"  ["rest", 1e-3, { value = 1e-4, error_factor = 3 }],"#,
    );
    let v = run_json(
        &path,
        &[
            "--mission-time",
            "6",
            "--uncertainty",
            "4000",
            "--seed",
            "11",
        ],
    );
    let u = &v["uncertainty"];
    assert_eq!(u["samples"], 4000);
    assert_eq!(u["uncertain_entries"], 1);
    let risk_at = |p: f64| {
        end_of_track(
            [
                [1.0 - 1e-3 - p, 1e-3, p],
                [0.0, 1.0 - 1e-3, 1e-3],
                [0.0, 0.0, 1.0],
            ],
            6,
        )
    };
    let q = &u["top_event"];
    let at = |k: &str| q[k].as_f64().unwrap();
    // Sampling error of a quantile of 4000 draws: about 2.5 % of the value at 5 % and 95 %
    // (σ = ln 3 / 1.645 in log space), 1.5 % at the median; four standard errors allowed.
    assert!(
        relative_close(at("p50"), risk_at(1e-4), 0.06),
        "median {} vs {}",
        at("p50"),
        risk_at(1e-4)
    );
    assert!(
        relative_close(at("p95"), risk_at(3e-4), 0.10),
        "95% {} vs {}",
        at("p95"),
        risk_at(3e-4)
    );
    assert!(
        relative_close(at("p05"), risk_at(1e-4 / 3.0), 0.10),
        "5% {} vs {}",
        at("p05"),
        risk_at(1e-4 / 3.0)
    );
    assert!(at("p05") < at("p50") && at("p50") < at("p95"));
    // The point value of the run is the law's median.
    assert!(relative_close(
        v["coverage"]["exact"].as_f64().unwrap(),
        risk_at(1e-4),
        1e-12
    ));
    let sequences = u["sequences"].as_array().unwrap();
    assert_eq!(sequences.len(), v["sequences"].as_array().unwrap().len());
}

#[test]
fn sampling_is_reproducible_on_any_thread_count() {
    let path = std::path::Path::new("scenarios/paper-baseline.toml");
    let run = |threads: &str, seed: &str| -> Value {
        let out = Command::cargo_bin("ccmt")
            .unwrap()
            .args(["--threads", threads, "--no-cache", "run"])
            .arg(path)
            .args([
                "--format",
                "json",
                "--top",
                "5",
                "--uncertainty",
                "200",
                "--seed",
                seed,
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        v["uncertainty"].clone()
    };
    let one = run("1", "5");
    assert_eq!(one, run("2", "5"));
    assert_ne!(one, run("2", "6"), "another seed draws other samples");
}

#[test]
fn uncertainty_without_uncertain_data_is_refused() {
    let out = Command::cargo_bin("ccmt")
        .unwrap()
        .args(["--no-cache", "run", DRIFT, "--uncertainty", "10"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--uncertainty: the scenario gives no uncertain failure data"),
        "{err}"
    );
}
