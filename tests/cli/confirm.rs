//! Confirmation by the continuous system (semantics §10), through `ccmt run --confirm` and
//! `ccmt forward --confirm`: on the whole-cell drift, where the chain is exact, its sequences are
//! confirmed and the chain lies in the continuous interval; on a drift mapped by one midpoint per
//! cell at 0.6 cells a step, where the chain is wrong by construction, the top sequence is judged
//! an artifact and `run` and `forward` warn and name `ccmt refine`. The figures are the same on 1
//! and 2 threads, and without the flag no output changes.

use assert_cmd::Command;
use serde_json::Value;

const DRIFT: &str = "scenarios/drift-analytic.toml";

/// The drift scenario with some of its text replaced, in a temporary directory.
fn drift_with(dir: &tempfile::TempDir, edits: &[(&str, &str)]) -> std::path::PathBuf {
    let mut text = std::fs::read_to_string(DRIFT).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    let path = dir.path().join("drift.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn ccmt(args: &[&str]) -> (Value, String) {
    let out = Command::cargo_bin("ccmt")
        .unwrap()
        .arg("--no-cache")
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "ccmt {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        serde_json::from_slice(&out.stdout).unwrap(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// At 1 m/s every sample point of a 1 m cell moves by whole cells, so `g` is the continuous
/// system's own probability and the chain is exact, start point included: every listed
/// sequence with hits enough is confirmed, none is an artifact, and nothing warns.
#[test]
fn where_the_chain_is_exact_the_sequences_are_confirmed() {
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(
        &dir,
        &[("velocity = { x = 0.5 }", "velocity = { x = 1.0 }")],
    );
    let path = path.to_str().unwrap();
    let (v, stderr) = ccmt(&[
        "run",
        path,
        "--format",
        "json",
        "--top",
        "5",
        "--mission-time",
        "12",
        "--confirm",
        "4000",
    ]);
    assert!(!stderr.contains("warning"), "{stderr}");
    let c = &v["confirmation"];
    assert!(c["warning"].is_null(), "{c}");
    assert_eq!(c["artifact_share"], 0.0);
    let exact = v["coverage"]["exact"].as_f64().unwrap();
    let mc = &c["top_event"];
    assert!(
        mc["low"].as_f64().unwrap() <= exact && exact <= mc["high"].as_f64().unwrap(),
        "chain {exact} outside the continuous interval {mc}"
    );
    let sequences = v["sequences"].as_array().unwrap();
    let mut confirmed = 0;
    for s in sequences {
        let verdict = s["confirmation"]["verdict"].as_str().unwrap();
        assert_ne!(verdict, "artifact", "{s}");
        if verdict == "confirmed" {
            confirmed += 1;
            let ratio = s["confirmation"]["ratio"].as_f64().unwrap();
            assert!((0.8..1.25).contains(&ratio), "ratio {ratio}: {s}");
        }
    }
    assert!(confirmed >= 1, "{sequences:?}");
    // The most likely sequence, Nominal all the way, is hit by most runs.
    assert_eq!(sequences[0]["confirmation"]["verdict"], "confirmed");
}

/// With a single sample point per cell at its midpoint, a cart at 0.6 cells a step is mapped as
/// moving a whole cell a step: the chain reaches the end of the track in 8 steps where the cart
/// needs 13. Within 10 steps the chain's fault-free sequences are artifacts of the quadrature,
/// the continuous system's own probability is far lower, and `run` and `forward` say so.
#[test]
fn where_the_chain_diffuses_the_sequences_are_artifacts() {
    let dir = tempfile::tempdir().unwrap();
    let path = drift_with(
        &dir,
        &[
            ("velocity = { x = 0.5 }", "velocity = { x = 0.6 }"),
            ("points = { x = 4 }", "points = { x = 1 }"),
        ],
    );
    let path = path.to_str().unwrap();
    let (v, stderr) = ccmt(&[
        "run",
        path,
        "--format",
        "json",
        "--top",
        "3",
        "--mission-time",
        "10",
        "--confirm",
        "2000",
    ]);
    assert!(
        stderr.contains("warning: sequences judged artifacts"),
        "{stderr}"
    );
    assert!(
        stderr.contains("ccmt refine"),
        "the warning names the command that refines"
    );
    let top = &v["sequences"][0];
    assert_eq!(top["confirmation"]["verdict"], "artifact", "{top}");
    assert!(
        top["weight"].as_f64().unwrap() > 0.5,
        "the chain puts its weight there: {top}"
    );
    assert!(v["confirmation"]["artifact_share"].as_f64().unwrap() > 0.9);
    let chain = v["coverage"]["exact"].as_f64().unwrap();
    let continuous = v["confirmation"]["top_event"]["high"].as_f64().unwrap();
    assert!(
        chain > 10.0 * continuous,
        "chain {chain}, continuous at most {continuous}"
    );
    // forward --confirm checks the curve the same way.
    let (f, stderr) = ccmt(&[
        "forward",
        path,
        "--steps",
        "10",
        "--format",
        "json",
        "--confirm",
        "2000",
    ]);
    assert!(
        stderr.contains("warning: the chain's P(End of track) by step 10"),
        "{stderr}"
    );
    assert!(f["confirmation"]["warning"].is_string());
    let last = f["steps"].as_array().unwrap().last().unwrap().clone();
    assert!(last["continuous"]["high"].as_f64().unwrap() < last["top_event"].as_f64().unwrap());
}

/// No output changes unless the flag asks: a run without `--confirm` has no confirmation.
#[test]
fn without_the_flag_nothing_is_confirmed() {
    let (v, _) = ccmt(&["run", DRIFT, "--format", "json", "--top", "2"]);
    assert!(v.get("confirmation").is_none());
    assert!(v.get("missed").is_none());
    assert!(v["sequences"][0].get("confirmation").is_none());
}

/// Seeded: the same figures on one thread and on two.
#[test]
fn confirmation_is_reproducible_on_any_thread_count() {
    let run = |threads: &str| -> Value {
        let out = Command::cargo_bin("ccmt")
            .unwrap()
            .args([
                "--no-cache",
                "--threads",
                threads,
                "run",
                DRIFT,
                "--format",
                "json",
            ])
            .args(["--top", "4", "--confirm", "1500", "--confirm-seed", "9"])
            .output()
            .unwrap();
        assert!(out.status.success());
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        let verdicts: Vec<Value> = v["sequences"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["confirmation"].clone())
            .collect();
        serde_json::json!({ "summary": v["confirmation"], "sequences": verdicts, "missed": v["missed"] })
    };
    assert_eq!(run("1"), run("2"));
}

/// On the paper's car with failure biasing, a sequence no unconditional run hit is bounded by a
/// zero count in RUNS runs times the weight a hit would have carried, which biasing makes about
/// `1/F`: a run entering the Top Event has changed the brake once (the nominal car stops), so
/// its weight is `r^k / F` for the `k < T` boundaries it stayed Normal, with
/// `r = (1 − 4e-7) / (1 − 4e-7 F)` (the brake leaves Normal with 2e-7 to each fault state per
/// step, and neither fault state is left). Every verdict follows the rule of semantics §10 from
/// the figures printed with it, and the warning's share is that of the judged sequences.
#[test]
fn a_sequence_nobody_hit_is_bounded_at_the_weight_a_hit_would_carry() {
    let runs = 2000.0;
    let (v, stderr) = ccmt(&[
        "run",
        "scenarios/paper-baseline.toml",
        "--format",
        "json",
        "--with-events",
        "--confirm",
        "2000",
    ]);
    let c = &v["confirmation"];
    let bias = c["bias"].as_f64().unwrap();
    let factor = c["factor"].as_f64().unwrap();
    let min_hits = c["min_hits"].as_u64().unwrap();
    let mission = v["mission_steps"].as_u64().unwrap() as i32;
    let leave = 4e-7;
    let r = (1.0 - leave) / (1.0 - leave * bias);
    let (least, most) = (1.0 / bias, r.powi(mission) / bias);
    let z2 = 1.959_963_984_540_054_f64.powi(2);
    let zero_count = z2 / (runs + z2);
    let sequences = v["sequences"].as_array().unwrap();
    assert!(!sequences.is_empty());
    let (mut judged, mut artifacts, mut unhit) = (0.0, 0.0, 0);
    for s in sequences {
        let conf = &s["confirmation"];
        let (u, k) = (&conf["unconditional"], &conf["conditional"]);
        let f = |x: &Value, key: &str| x[key].as_f64().unwrap();
        for check in [u, k] {
            assert!(
                0.0 <= f(check, "low") && f(check, "low") <= f(check, "high"),
                "{s}"
            );
            assert!(f(check, "high") <= 1.0, "{s}");
        }
        if u["hits"] == 0 {
            unhit += 1;
            let high = f(u, "high");
            assert!(
                high >= zero_count * least * (1.0 - 1e-9)
                    && high <= zero_count * most * (1.0 + 1e-9),
                "a sequence with no hit is bounded at {high}, not within [{}, {}] (a zero count of {runs} runs times the weight of a run with one brake fault)",
                zero_count * least,
                zero_count * most
            );
        }
        let weight = s["weight"].as_f64().unwrap();
        let path = s["path_probability"].as_f64().unwrap();
        let hits = |x: &Value| x["hits"].as_u64().unwrap();
        let expected = if weight > factor * f(u, "high") || path > factor * f(k, "high") {
            "artifact"
        } else if hits(u) >= min_hits
            && weight * factor >= f(u, "low")
            && !(hits(k) >= min_hits && path * factor < f(k, "low"))
        {
            "confirmed"
        } else {
            "inconclusive"
        };
        assert_eq!(conf["verdict"], expected, "{s}");
        judged += weight;
        if expected == "artifact" {
            artifacts += weight;
        }
    }
    assert!(unhit > 0, "the check covers sequences nobody hit");
    let w = c["largest_weight"].as_f64().unwrap();
    assert!(least <= w && w <= most, "{w} outside [{least}, {most}]");
    let share = c["artifact_share"].as_f64().unwrap();
    assert!((share - artifacts / judged).abs() < 1e-12, "{share}");
    if share > 0.1 {
        assert!(
            stderr.contains(&format!(
                "carry {:.1}% of the judged sequences' weight",
                100.0 * share
            )),
            "{stderr}"
        );
    }
}
