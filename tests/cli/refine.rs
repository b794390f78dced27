//! `ccmt refine` end to end: the answer of a coarse partition refined until it converges,
//! against answers that do not come from the chain. The 0.6 m/s drift cart, from a coarse chain 8
//! times off, is refined to within a factor 1.5 of its closed form (enumerated histories), its
//! cells re-binned rather than simulated again, and the written scenario (comments kept) gives,
//! on a fresh map, the last round's figure exactly; the paper baseline is refined from 0.028 to
//! within a factor 1.5 of the continuous car's Monte Carlo P(Collision within 40 s); a spent
//! budget exits with 1 and still writes the scenario.

use assert_cmd::Command;
use serde_json::Value;

fn refine(args: &[&str]) -> (Option<i32>, Value, String) {
    let out = Command::cargo_bin("ccmt")
        .unwrap()
        .args(["--no-cache", "refine"])
        .args(args)
        .args(["--format", "json"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let value = serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"));
    (
        out.status.code(),
        value,
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// P(Top Event within the mission) of a scenario, by `ccmt run`.
fn p_top_event(path: &std::path::Path, mission: &str) -> f64 {
    let out = Command::cargo_bin("ccmt")
        .unwrap()
        .args(["--no-cache", "run"])
        .arg(path)
        .args([
            "--format",
            "json",
            "--top",
            "1",
            "--no-importance",
            "--mission-time",
            mission,
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    v["coverage"]["exact"].as_f64().unwrap()
}

/// P(end of track within 10 s) of the drift cart at 0.6 m/s from x = 0.2: 0.6, 1.2 or 2.4 m a
/// step under a Nominal, Degraded or Failed governor, the end of the track at [8, 10), off the
/// track beyond 10; enumerated over the governor's histories.
fn cart_closed_form() -> f64 {
    let h = [
        [1.0 - 1.1e-3, 1e-3, 1e-4],
        [0.0, 1.0 - 1e-3, 1e-3],
        [0.0, 0.0, 1.0],
    ];
    let speed = [0.6, 1.2, 2.4];
    fn go(x: f64, n: usize, k: usize, p: f64, h: &[[f64; 3]; 3], speed: &[f64; 3]) -> f64 {
        if k == 10 {
            return 0.0;
        }
        let x = x + speed[n];
        if x >= 10.0 {
            return 0.0;
        }
        if x >= 8.0 {
            return p;
        }
        (0..3)
            .filter(|&m| h[n][m] > 0.0)
            .map(|m| go(x, m, k + 1, p * h[n][m], h, speed))
            .sum()
    }
    go(0.2, 0, 0, 1.0, &h, &speed)
}

#[test]
fn refining_the_drift_cart_approaches_its_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenarios/drift-analytic.toml")
        .unwrap()
        .replace("velocity = { x = 0.5 }", "velocity = { x = 0.6 }");
    let coarse = dir.path().join("cart.toml");
    std::fs::write(&coarse, &text).unwrap();
    let out = dir.path().join("cart-refined.toml");
    let exact = cart_closed_form();
    let before = p_top_event(&coarse, "10");
    assert!(
        before > 5.0 * exact,
        "the coarse chain is far off: {before} vs {exact}"
    );
    let (code, v, stderr) = refine(&[
        coarse.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--mission-time",
        "10",
        "--least-width",
        "0.01",
        "--max-rounds",
        "9",
    ]);
    let rounds = v["rounds"].as_array().unwrap();
    let last = rounds.last().unwrap();
    let after = last["p_top_event"].as_f64().unwrap();
    assert!(
        after < 1.5 * exact && after > exact / 1.5,
        "refined {after} vs closed form {exact} (coarse {before}): {v}"
    );
    // Later rounds re-bin the cells they keep: fewer simulated than mapped.
    assert!(
        rounds[1..]
            .iter()
            .any(|r| r["cells_simulated"].as_u64() < r["cells_mapped"].as_u64()),
        "{v}"
    );
    // Stopped by the rounds or converged: either way the scenario is written, and a fresh
    // build of it (no re-binning) gives the last round's figure exactly.
    if v["converged"] == false {
        assert_eq!(code, Some(1), "{stderr}");
        assert!(
            stderr.contains("the refined scenario of the last round is written"),
            "{stderr}"
        );
    } else {
        assert_eq!(code, Some(0));
    }
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(written.contains("boundaries = ["), "{written}");
    assert!(
        written.contains("# An analytic scenario"),
        "the comments are kept"
    );
    assert_eq!(p_top_event(&out, "10"), after);
}

#[test]
fn a_spent_budget_says_so_and_still_writes_the_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.toml");
    let (code, v, stderr) = refine(&[
        "scenarios/drift-analytic.toml",
        "-o",
        out.to_str().unwrap(),
        "--max-rounds",
        "1",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert_eq!(v["converged"], false);
    assert!(v["ending"].as_str().unwrap().contains("rounds"), "{v}");
    assert!(out.exists());
}

/// The paper's 1.3 s design, refined from its 4 m/s × 4 m cells for P(Collision within 40 s).
/// The continuous car's own figure, a golden value from the simulator (not the chain), is
/// 8.66e-6, 95 % interval [8.38e-6, 8.95e-6]: 40 000 trajectories of the vehicle model with
/// failure bias 1e4; regenerate with `ccmt simulate scenarios/paper-baseline.toml --runs 40000
/// --bias 1e4 --horizon 40` (docs/validation.md).
/// The coarse chain is off by three orders of magnitude; the refined one must end within a
/// factor 1.5 of it.
#[test]
fn refining_the_paper_baseline_meets_the_continuous_car() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("baseline-refined.toml");
    let (code, v, stderr) = refine(&[
        "scenarios/paper-baseline.toml",
        "-o",
        out.to_str().unwrap(),
        "--mission-time",
        "40 s",
    ]);
    let rounds = v["rounds"].as_array().unwrap();
    let first = rounds[0]["p_top_event"].as_f64().unwrap();
    let last = rounds.last().unwrap()["p_top_event"].as_f64().unwrap();
    let continuous = 8.66e-6;
    assert!(first > 100.0 * continuous, "{first}");
    assert!(
        last < 1.5 * continuous && last > continuous / 1.5,
        "refined {last} against the continuous car's {continuous}: {v}"
    );
    assert!(code == Some(0) || code == Some(1), "{stderr}");
    let check = Command::cargo_bin("ccmt")
        .unwrap()
        .arg("check")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
}

/// The mission time given to `refine` is written into the refined scenario, as a time or as
/// steps, the way it was given: `ccmt run` on the output analyses the mission the rounds did,
/// and gives the last round's P(TE within T). Without the flag the scenario's own stays.
#[test]
fn the_refined_scenario_keeps_the_mission_time_it_was_refined_for() {
    let dir = tempfile::tempdir().unwrap();
    let run = |path: &std::path::Path| -> Value {
        let out = Command::cargo_bin("ccmt")
            .unwrap()
            .args(["--no-cache", "run"])
            .arg(path)
            .args(["--format", "json", "--top", "1", "--no-importance"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let original = run(std::path::Path::new("scenarios/drift-analytic.toml"));
    let scenario_steps = original["mission_steps"].as_u64().unwrap();
    for (given, steps) in [(Some("12 s"), 12), (Some("7"), 7), (None, scenario_steps)] {
        let out = dir.path().join("r.toml");
        let mut args = vec![
            "scenarios/drift-analytic.toml",
            "-o",
            out.to_str().unwrap(),
            "--max-rounds",
            "2",
        ];
        if let Some(t) = given {
            args.extend(["--mission-time", t]);
        }
        let (_, v, stderr) = refine(&args);
        assert!(out.exists(), "{stderr}");
        assert_eq!(v["mission_steps"], steps, "{v}");
        let last = v["rounds"].as_array().unwrap().last().unwrap()["p_top_event"].clone();
        let report = run(&out);
        assert_eq!(report["mission_steps"], steps, "{given:?}");
        // The drift's time step is 1 s.
        assert_eq!(
            report["mission_time"].as_f64(),
            Some(steps as f64),
            "{given:?}"
        );
        assert_eq!(report["coverage"]["exact"], last, "{given:?}");
        let written = std::fs::read_to_string(&out).unwrap();
        assert!(written.contains("# An analytic scenario"), "comments kept");
        if let Some(t) = given {
            let line = if t.ends_with('s') {
                format!("mission_time = \"{t}\"")
            } else {
                format!("mission_time = {t}")
            };
            assert!(written.contains(&line), "{written}");
        } else {
            assert!(!written.contains("mission_time"), "{written}");
        }
    }
}
