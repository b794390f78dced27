//! `ccmt scenarios` end to end, as a script reads it: the JSON report's split of P(Top Event
//! within the mission time) against `ccmt forward` (an independent computation: plain forward
//! evolution), the classes adding up to its fault part, every documented field of a class
//! (probability, share, change, window, region, fatality, delay, sequences), the same classes in
//! `ccmt run`'s JSON and as CSV rows, the member sequences' weights within their class, and a
//! bad `[analysis.classes]` refused at its key.

use assert_cmd::Command;
use serde_json::Value;

const DRIFT: &str = "scenarios/drift-analytic.toml";
const TANK: &str = "scenarios/holdup-tank.toml";

fn ccmt(args: &[&str]) -> std::process::Output {
    Command::cargo_bin("ccmt")
        .unwrap()
        .arg("--no-cache")
        .args(args)
        .output()
        .unwrap()
}

fn json(args: &[&str]) -> Value {
    let out = ccmt(args);
    assert!(
        out.status.success(),
        "ccmt {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-300
}

#[test]
fn the_split_matches_forward_evolution_and_the_classes_add_up() {
    for (scenario, mission) in [(DRIFT, "8"), (TANK, "200 h")] {
        let v = json(&[
            "scenarios",
            scenario,
            "--format",
            "json",
            "--mission-time",
            mission,
        ]);
        let steps = v["mission_steps"].as_u64().unwrap();
        let f = json(&[
            "forward",
            scenario,
            "--steps",
            &steps.to_string(),
            "--every",
            &steps.to_string(),
            "--format",
            "json",
        ]);
        let forward = f["steps"].as_array().unwrap().last().unwrap()["top_event"]
            .as_f64()
            .unwrap();
        let total = v["total"].as_f64().unwrap();
        assert!(
            close(total, forward, 1e-12),
            "{scenario}: {total} vs forward {forward}"
        );
        let parts: f64 = ["initial", "no_change", "fault"]
            .iter()
            .map(|k| v[k].as_f64().unwrap())
            .sum();
        assert!(close(parts, total, 1e-12), "{scenario}: {parts} vs {total}");
        let classes = v["classes"].as_array().unwrap();
        assert_eq!(classes.len() as u64, v["class_count"].as_u64().unwrap());
        let sum: f64 = classes
            .iter()
            .map(|c| c["probability"].as_f64().unwrap())
            .sum();
        let fault = v["fault"].as_f64().unwrap();
        assert!(
            close(sum, fault, 1e-12),
            "{scenario}: classes {sum} vs fault {fault}"
        );
        assert!(fault > 0.0, "{scenario}: a fault part to split");
        for c in classes {
            for key in [
                "probability",
                "share",
                "change",
                "window",
                "region",
                "fatality",
                "delay",
                "sequences",
            ] {
                assert!(
                    c.get(key).is_some(),
                    "{scenario}: a class without `{key}`: {c}"
                );
            }
            let p = c["probability"].as_f64().unwrap();
            assert!(close(c["share"].as_f64().unwrap(), p / total, 1e-12));
            let fatality = c["fatality"].as_f64().unwrap();
            assert!(close(fatality, p / c["exposure"].as_f64().unwrap(), 1e-12));
            assert!(fatality <= 1.0 + 1e-12);
            let delays: f64 = c["delay"]["by_steps"]
                .as_array()
                .unwrap()
                .iter()
                .map(|d| d.as_f64().unwrap())
                .sum();
            assert!(close(delays, p, 1e-9), "{scenario}: delays {delays} vs {p}");
            let listed: f64 = c["sequences"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s["weight"].as_f64().unwrap())
                .sum();
            assert!(
                listed <= p * (1.0 + 1e-9),
                "{scenario}: sequences {listed} > {p}"
            );
            assert!(close(
                c["sequences_listed_share"].as_f64().unwrap() * p,
                listed,
                1e-9
            ));
        }
        let ranked: Vec<f64> = classes
            .iter()
            .map(|c| c["probability"].as_f64().unwrap())
            .collect();
        assert!(
            ranked.windows(2).all(|w| w[0] >= w[1]),
            "ranked by probability"
        );
    }
}

#[test]
fn run_carries_the_same_classes_and_csv_one_row_each() {
    let args = ["--mission-time", "8"];
    let s = json(&[&["scenarios", DRIFT, "--format", "json"], &args[..]].concat());
    let r = json(
        &[
            &["run", DRIFT, "--format", "json", "--no-importance"],
            &args[..],
        ]
        .concat(),
    );
    let in_run = &r["scenarios"];
    assert_eq!(in_run["total"], s["total"]);
    assert_eq!(in_run["fault"], s["fault"]);
    let a = s["classes"].as_array().unwrap();
    let b = in_run["classes"].as_array().unwrap();
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x["probability"], y["probability"]);
        assert_eq!(x["change"], y["change"]);
        assert_eq!(x["region"]["text"], y["region"]["text"]);
    }
    // The run's exact P(TE within T) is the classes' total.
    assert!(close(
        r["coverage"]["exact"].as_f64().unwrap(),
        s["total"].as_f64().unwrap() - s["initial"].as_f64().unwrap(),
        1e-12
    ));
    let out = ccmt(&[&["scenarios", DRIFT, "--format", "csv"], &args[..]].concat());
    assert!(out.status.success());
    let mut reader = csv::Reader::from_reader(out.stdout.as_slice());
    let header = reader.headers().unwrap().clone();
    assert_eq!(&header[0], "rank");
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), a.len());
    for (row, c) in rows.iter().zip(a) {
        let p: f64 = row[1].parse().unwrap();
        assert!(close(p, c["probability"].as_f64().unwrap(), 1e-14));
        assert_eq!(&row[3], c["change"].as_str().unwrap());
    }
    let text = ccmt(&[&["scenarios", DRIFT], &args[..]].concat());
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(text.contains("P(End of track within 8 s) = "), "{text}");
    assert!(text.contains("Governor: Nominal → Degraded"), "{text}");
}

#[test]
fn a_bad_class_setting_is_refused_at_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(DRIFT).unwrap();
    for (table, wanted) in [
        (
            "[analysis.classes]\nbins = { y = 4 }\n",
            "`analysis.classes.bins.y`: no variable is named `y`",
        ),
        (
            "[analysis.classes]\nbins = { x = [5, 2] }\n",
            "the edges must increase",
        ),
        (
            "[analysis.classes]\nwindow = 0\n",
            "window 0 steps is not valid",
        ),
    ] {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, format!("{base}\n{table}")).unwrap();
        let out = ccmt(&["check", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{table}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(wanted), "{table}: {stderr}");
    }
}

/// Every class over 1 % of the drift at 1 m/s within 7 s (each sample point moves exactly a
/// cell per step, so the chain is the continuous cart itself; the healthy cart needs 8 s) is
/// confirmed by the continuous system; the shipped
/// drift at 0.5 m/s (the chain spreads half a cell's mass a step ahead, the cart does not)
/// has its heaviest class judged an artifact: the chain puts a Degraded governor from the
/// first two metres into the event within 8 s, where the cart, 8 cells at 1 m/s from x = 0.2,
/// arrives a step later.
#[test]
fn the_classes_are_confirmed_where_the_chain_is_exact_and_artifacts_where_it_diffuses() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(DRIFT)
        .unwrap()
        .replace("velocity = { x = 0.5 }", "velocity = { x = 1.0 }");
    let exact = dir.path().join("exact.toml");
    std::fs::write(&exact, text).unwrap();
    let args = ["--sequences", "0", "--confirm", "4000", "--format", "json"];
    let v = json(
        &[
            &["scenarios", exact.to_str().unwrap(), "--mission-time", "7"],
            &args[..],
        ]
        .concat(),
    );
    let total = v["total"].as_f64().unwrap();
    let mut judged = 0;
    for c in v["classes"].as_array().unwrap() {
        if c["probability"].as_f64().unwrap() >= 0.01 * total {
            assert_eq!(c["confirmation"]["verdict"], "confirmed", "{c}");
            judged += 1;
        }
    }
    assert!(judged >= 3, "{judged} classes over 1 %");
    let v = json(&[&["scenarios", DRIFT, "--mission-time", "8"], &args[..]].concat());
    let top = &v["classes"][0];
    assert_eq!(top["change"], "Governor: Nominal → Degraded", "{top}");
    assert_eq!(top["confirmation"]["hits"], 0, "{top}");
    assert_eq!(top["confirmation"]["verdict"], "artifact", "{top}");
}
