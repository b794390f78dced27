//! The command line end to end, as a script uses it: every command on a scenario of
//! `scenarios/`, the JSON checked against the documented schema and against numbers worked out
//! by hand for the analytic drift scenario (e.g. the probability of reaching the end of the track
//! by step 5 is `1e-4 + ½·1e-3·1e-3 + ¼·(1 - 1.1e-3)·1e-4`, from the three fault histories that
//! can; a weight from a binomial position), exit statuses, atomic `--output`, and a node cap that
//! stops the search keeping what it found and saying so.

use assert_cmd::Command;
use serde_json::Value;

const DRIFT: &str = "scenarios/drift-analytic.toml";

/// The binary, with the map cache off: these tests build every map they check.
fn ccmt() -> Command {
    let mut c = Command::cargo_bin("ccmt").unwrap();
    c.arg("--no-cache");
    c
}

fn run_json(args: &[&str]) -> Value {
    let out = ccmt().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "ccmt {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

#[test]
fn check_prints_counts_and_event_cells() {
    let out = ccmt().args(["check", DRIFT]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("30 regular cells (10 regions × 3 configurations)"),
        "{text}"
    );
    // Centres 8.5 and 9.5 lie in [8, 10]: cells 9 and 10, under 3 configurations.
    assert!(
        text.contains("End of track: 6 regular cells, 0 sink cells"),
        "{text}"
    );
    assert!(text.contains("cells 9..10 ([8, 10))"), "{text}");
    assert!(text.ends_with("OK\n"));
}

#[test]
fn map_reports_its_statistics() {
    let v = run_json(&["map", DRIFT, "--format", "json"]);
    // From [0, 1) under Nominal the cart reaches cells 1..8 before the event; each fault
    // configuration is reachable from each of them.
    assert_eq!(v["samples_per_cell"], 4);
    let cells = v["cells_mapped"].as_u64().unwrap();
    assert_eq!(v["samples"].as_u64().unwrap(), cells * 4);
    assert_eq!(v["numerical_failures"], 0);
    assert!(cells > 0 && cells <= 24, "{cells}");
}

/// The JSON schema of `run`, as the README documents it.
fn check_run_schema(v: &Value, variables: &[&str], components: &[&str]) {
    for key in [
        "scenario",
        "depth",
        "truncation",
        "cells_mapped",
        "top_event_cells",
        "coverage",
        "sequences",
        "tree",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}`");
    }
    let kept = v["coverage"]["kept"].as_f64().unwrap();
    let exact = v["coverage"]["exact"].as_f64().unwrap();
    assert!(kept <= exact * (1.0 + 1e-12), "kept {kept} > exact {exact}");
    for key in [
        "with_component_events",
        "kept_with_component_events",
        "after_component_events",
    ] {
        assert!(
            v["coverage"][key].as_f64().unwrap() <= exact * (1.0 + 1e-12),
            "{key}"
        );
    }
    assert!(v["coverage"]["conditional_sum"]["kept"].is_number());
    assert!(v["mission_steps"].as_u64().unwrap() >= 1);
    let sequences = v["sequences"].as_array().unwrap();
    let mut last = f64::INFINITY;
    for (i, s) in sequences.iter().enumerate() {
        assert_eq!(s["rank"].as_u64().unwrap(), i as u64 + 1);
        let p = s["path_probability"].as_f64().unwrap();
        assert!(p > 0.0 && p <= 1.0, "path probability {p}");
        let w = s["weight"].as_f64().unwrap();
        assert!(w <= last, "ranked by weight");
        last = w;
        let steps = s["steps"].as_array().unwrap();
        assert!(!steps.is_empty());
        let product: f64 = steps
            .iter()
            .map(|st| st["step_probability"].as_f64().unwrap())
            .product();
        assert!(close(product, p), "path {p} is not the product {product}");
        for st in steps {
            let cell = st["cell"].as_array().unwrap();
            assert_eq!(cell.len(), variables.len() + components.len());
            assert!(cell.iter().all(|c| c.as_u64().unwrap() >= 1), "1-based");
            for var in variables {
                let r = st["ranges"][var].as_array().unwrap();
                assert!(r[0].as_f64().unwrap() < r[1].as_f64().unwrap());
            }
            for c in components {
                assert!(st["components"][c].is_string());
            }
            assert!(st["modes"].is_object());
        }
        assert!(s["events"].is_array());
    }
    fn count(nodes: &Value) -> usize {
        nodes
            .as_array()
            .unwrap()
            .iter()
            .map(|n| 1 + count(&n["children"]))
            .sum()
    }
    assert_eq!(
        count(&v["tree"]["children"]),
        v["nodes"].as_u64().unwrap() as usize
    );
}

#[test]
fn run_json_follows_the_schema_and_the_hand_computed_numbers() {
    let v = run_json(&["run", DRIFT, "--format", "json"]);
    check_run_schema(&v, &["x"], &["governor"]);
    assert_eq!(v["depth"], 6);
    assert_eq!(v["truncation"], 1e-9);
    assert_eq!(v["top_event_cells"], 6);
    assert_eq!(v["complete"], true);
    let sequences = v["sequences"].as_array().unwrap();
    let find = |cells: &[[u64; 2]]| -> &Value {
        sequences
            .iter()
            .find(|s| {
                let steps = s["steps"].as_array().unwrap();
                steps.len() == cells.len()
                    && steps.iter().zip(cells).all(|(st, c)| {
                        st["cell"]
                            .as_array()
                            .unwrap()
                            .iter()
                            .map(|x| x.as_u64().unwrap())
                            .eq(c.iter().copied())
                    })
            })
            .unwrap_or_else(|| panic!("no sequence {cells:?}"))
    };
    // [7, 8) Nominal: half of its points cross 8 m; h sums to 1 over the next states.
    let s = find(&[[8, 1]]);
    assert_eq!(s["path_probability"].as_f64().unwrap(), 0.5);
    assert_eq!(s["steps"][0]["ranges"]["x"], serde_json::json!([7.0, 8.0]));
    assert_eq!(s["steps"][0]["components"]["governor"], "Nominal");
    // [6, 7) Nominal → [7, 8) Nominal: g = 1/2, h(Nominal | Nominal) = 1 - 1e-3 - 1e-4.
    let s = find(&[[7, 1], [8, 1]]);
    let h = 1.0 - 1e-3 - 1e-4;
    assert!(close(
        s["steps"][0]["step_probability"].as_f64().unwrap(),
        0.5 * h
    ));
    assert!(close(
        s["path_probability"].as_f64().unwrap(),
        0.5 * h * 0.5
    ));
    assert_eq!(s["events"].as_array().unwrap().len(), 0);
    // [6, 7) Nominal → [7, 8) Degraded (a fault at step 1) → the end at twice the speed.
    let s = find(&[[7, 1], [8, 2]]);
    assert!(close(
        s["path_probability"].as_f64().unwrap(),
        0.5 * 1e-3 * 1.0
    ));
    assert_eq!(
        s["events"],
        serde_json::json!([
            "Degraded at t = 1 s (between steps 1 and 2); step 2 is simulated with it"
        ])
    );
    assert_eq!(
        s["component_events"],
        serde_json::json!([{"component": "governor", "from": "Nominal", "to": "Degraded", "k": 1, "t": 1.0}])
    );
}

/// The weight of a sequence from the initial state, worked out by hand (semantics §8): under
/// the nominal governor the cart moves half a cell a step with g = 1/2 and 1/2, so from cell 1
/// it is in cell 1 + Binomial(t, 1/2) at step t while the governor stays Nominal (probability
/// (1 − 1.1e-3)^t). [7, 8) Nominal enters the end of the track with 1/2, so its weight over
/// the default mission of 90 steps is 1/2 × Σ_{t<90} 0.9989^t C(t, 7) 2^−t.
#[test]
fn a_weight_matches_the_hand_computed_sum() {
    let v = run_json(&["run", DRIFT, "--format", "json"]);
    assert_eq!(v["mission_steps"], 90);
    let s = v["sequences"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| {
            s["steps"].as_array().unwrap().len() == 1
                && s["steps"][0]["cell"] == serde_json::json!([8, 1])
        })
        .unwrap();
    let mut expected = 0.0;
    for t in 0..90u32 {
        let choose: f64 = (0..7)
            .map(|i| f64::from(t - i.min(t)) / f64::from(i + 1))
            .product();
        let choose = if t < 7 { 0.0 } else { choose };
        expected += 0.5 * (1.0 - 1.1e-3f64).powi(t as i32) * choose * 0.5f64.powi(t as i32);
    }
    let weight = s["weight"].as_f64().unwrap();
    assert!(
        (weight - expected).abs() <= 1e-12 * expected,
        "{weight} vs {expected}"
    );
    // And a shorter mission: 10 steps.
    let short = run_json(&["run", DRIFT, "--format", "json", "--mission-time", "10 s"]);
    assert_eq!(short["mission_steps"], 10);
    let s = short["sequences"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| {
            s["steps"].as_array().unwrap().len() == 1
                && s["steps"][0]["cell"] == serde_json::json!([8, 1])
        })
        .unwrap();
    // t = 7, 8, 9: C(7,7)/2^7, C(8,7)/2^8, C(9,7)/2^9.
    let h = 1.0 - 1.1e-3f64;
    let expected = 0.5 * (h.powi(7) / 128.0 + h.powi(8) * 8.0 / 256.0 + h.powi(9) * 36.0 / 512.0);
    let weight = s["weight"].as_f64().unwrap();
    assert!(
        (weight - expected).abs() <= 1e-12 * expected,
        "{weight} vs {expected}"
    );
}

#[test]
fn truncation_and_depth_on_the_command_line_shrink_the_tree() {
    let all = run_json(&["run", DRIFT, "--format", "json"]);
    let cut = run_json(&[
        "run",
        DRIFT,
        "--format",
        "json",
        "--truncation",
        "1e-3",
        "--depth",
        "2",
    ]);
    assert_eq!(cut["depth"], 2);
    assert_eq!(cut["truncation"], 1e-3);
    assert!(cut["nodes"].as_u64() < all["nodes"].as_u64());
    for s in cut["sequences"].as_array().unwrap() {
        assert!(s["path_probability"].as_f64().unwrap() >= 1e-3);
        assert!(s["steps"].as_array().unwrap().len() <= 2);
    }
    let given = &cut["coverage"]["conditional_sum"];
    let f = given["kept"].as_f64().unwrap() / given["exact"].as_f64().unwrap();
    assert!(f < 1.0, "a truncation throws something away here");
    let c = &cut["coverage"];
    assert!(
        c["kept_with_component_events"].as_f64().unwrap()
            < c["with_component_events"].as_f64().unwrap(),
        "fault sequences are pruned here: {c}"
    );
}

#[test]
fn text_csv_and_dot_render_the_same_sequences() {
    let json = run_json(&["run", DRIFT, "--format", "json", "--truncation", "1e-4"]);
    let n = json["sequences"].as_array().unwrap().len();
    let out = ccmt()
        .args(["run", DRIFT, "--format", "csv", "--truncation", "1e-4"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let csv = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "rank,path_probability,steps,start_cell,cells,step_probabilities,events,weight"
    );
    assert_eq!(lines.len(), n + 1);
    let out = ccmt()
        .args(["run", DRIFT, "--format", "dot", "--truncation", "1e-4"])
        .output()
        .unwrap();
    let dot = String::from_utf8(out.stdout).unwrap();
    assert!(dot.starts_with("digraph bpa {"));
    assert_eq!(
        dot.matches(" -> ").count(),
        json["nodes"].as_u64().unwrap() as usize
    );
    let out = ccmt()
        .args(["run", DRIFT, "--truncation", "1e-4", "--top", "3"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("End of track (Top Event)"));
    assert!(text.contains("Ranked sequences, by weight (3 of"), "{text}");
    assert!(text.contains("[8 1]  P=0.5  path=0.5  weight="), "{text}");
}

#[test]
fn forward_every_keeps_every_nth_step_and_the_last() {
    let all = run_json(&["forward", DRIFT, "--steps", "10", "--format", "json"]);
    let some = run_json(&[
        "forward", DRIFT, "--steps", "10", "--every", "4", "--format", "json",
    ]);
    let ks: Vec<u64> = some["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["k"].as_u64().unwrap())
        .collect();
    assert_eq!(ks, [0, 4, 8, 10]);
    for s in some["steps"].as_array().unwrap() {
        let k = s["k"].as_u64().unwrap() as usize;
        assert_eq!(s, &all["steps"][k], "step {k} is the full run's step {k}");
    }
    let zero = ccmt()
        .args(["forward", DRIFT, "--steps", "3", "--every", "0"])
        .output()
        .unwrap();
    assert_eq!(zero.status.code(), Some(2));
}

#[test]
fn forward_json_gives_the_event_and_sinks_per_step() {
    let v = run_json(&["forward", DRIFT, "--steps", "200", "--format", "json"]);
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 201);
    assert_eq!(steps[0]["k"], 0);
    assert_eq!(steps[0]["top_event"], 0.0);
    let mut last = 0.0;
    for s in steps {
        let p = s["top_event"].as_f64().unwrap();
        assert!(p >= last, "absorbed probability never decreases");
        last = p;
        assert!(s["sinks"]["x.above"].is_number());
        assert!((s["total"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    }
    // Under Nominal each step moves a cell with probability 1/2; 8 moves are needed, and
    // P(fewer than 8 moves in 200 steps) is about 1e-48.
    assert!((last - 1.0).abs() < 1e-12, "{last}");
    // The earliest arrivals, by hand. From [0, 1) the event needs 8 cells; Nominal moves 0 or
    // 1 cell a step, Degraded 1, Failed 2, and faults happen between steps. In 4 steps at most
    // 1 + 2 + 2 + 2 = 7 cells: nothing arrives. In 5 steps exactly three fault histories
    // arrive: N F F F F (either step-1 outcome): 1e-4; N D F F F (step 1 moves): 1/2 · 1e-3 ·
    // 1e-3; N N F F F (steps 1 and 2 move): 1/4 · (1 - 1e-3 - 1e-4) · 1e-4.
    assert_eq!(steps[4]["top_event"].as_f64().unwrap(), 0.0);
    let expected = 1e-4 + 0.5 * 1e-3 * 1e-3 + 0.25 * (1.0 - 1e-3 - 1e-4) * 1e-4;
    let p5 = steps[5]["top_event"].as_f64().unwrap();
    assert!(close(p5, expected), "{p5} vs {expected}");
    let csv = ccmt()
        .args(["forward", DRIFT, "--steps", "3", "--format", "csv"])
        .output()
        .unwrap();
    let csv = String::from_utf8(csv.stdout).unwrap();
    assert!(
        csv.starts_with("k,time,End of track,x.below,x.above,numerical_failure\n"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 5);
}

#[test]
fn output_goes_to_a_file_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.json");
    std::fs::write(&path, "old").unwrap();
    let out = ccmt()
        .args(["run", DRIFT, "--format", "json", "--output"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(out.stdout.is_empty());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["scenario"], "Drifting cart (analytic)");
    // Only the report is left in the directory: no temporary file.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // A replaced file keeps its permissions (not the temporary file's 0600).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).unwrap();
        let out = ccmt()
            .args(["run", DRIFT, "--format", "csv", "--output"])
            .arg(&path)
            .output()
            .unwrap();
        assert!(out.status.success());
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
        assert!(std::fs::read_to_string(&path).unwrap().starts_with("rank,"));
    }
}

#[test]
fn invalid_arguments_exit_with_status_two() {
    for args in [
        vec!["run", DRIFT, "--truncation", "0"],
        vec!["run", DRIFT, "--truncation", "1.5"],
        vec!["run", DRIFT, "--depth", "0"],
        vec!["run", DRIFT, "--top-event", "Nope"],
        vec!["forward", DRIFT, "--steps", "3", "--top-event", "Nope"],
        vec!["--threads", "0", "check", DRIFT],
        vec!["run", DRIFT, "--format", "xml"],
    ] {
        let out = ccmt().args(&args).output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!out.stderr.is_empty());
    }
}

#[test]
fn a_broken_scenario_names_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken.toml");
    let text = std::fs::read_to_string(DRIFT)
        .unwrap()
        .replace("cells = 10", "cells = -3");
    std::fs::write(&path, &text).unwrap();
    let line = text.lines().position(|l| l.contains("cells = -3")).unwrap() + 1;
    for command in ["check", "map", "run", "forward"] {
        let mut cmd = ccmt();
        cmd.arg(command).arg(&path);
        if command == "forward" {
            cmd.args(["--steps", "1"]);
        }
        let out = cmd.output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{command}");
        let stderr = String::from_utf8(out.stderr).unwrap();
        let expected = format!("error: {}:{line}:1: `variables[1].cells`: ", path.display());
        assert!(stderr.starts_with(&expected), "{command}: {stderr}");
    }
}

#[test]
fn a_node_cap_stops_the_search_and_keeps_what_it_found() {
    let out = ccmt()
        .args(["run", DRIFT, "--format", "json", "--node-cap", "10"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["complete"], false);
    assert_eq!(v["nodes"], 10);
    assert!(v["stopped"].as_str().unwrap().contains("node cap of 10"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("node cap"));
}

#[test]
fn the_same_map_with_one_and_two_threads() {
    let one = run_json(&["--threads", "1", "run", DRIFT, "--format", "json"]);
    let two = run_json(&["--threads", "2", "run", DRIFT, "--format", "json"]);
    assert_eq!(one["sequences"], two["sequences"]);
    assert_eq!(one["tree"], two["tree"]);
}

#[test]
fn no_argument_without_a_terminal_points_to_the_headless_commands() {
    // The explorer needs a terminal; under a pipe it says so instead of drawing garbage.
    let out = ccmt().output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.contains("the explorer needs a terminal"), "{stderr}");
    for command in ["check", "map", "run", "forward"] {
        assert!(stderr.contains(command), "{stderr}");
    }
    assert!(out.stdout.is_empty(), "nothing drawn on a pipe");
    let help = ccmt().arg("--help").output().unwrap();
    assert!(String::from_utf8(help.stdout).unwrap().contains("tui"));
}

/// A large JSON report says how large before it is written, and the figure it gives is within
/// 25 % of the file it then writes (depth 5 of the paper's baseline: about 32 MB); a small one
/// says nothing.
#[test]
fn a_large_json_report_announces_its_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("deep.json");
    let assert = ccmt()
        .args(["run", "scenarios/paper-baseline.toml", "--depth", "5"])
        .args([
            "--truncation",
            "1e-30",
            "--no-importance",
            "--format",
            "json",
            "-o",
        ])
        .arg(&out)
        .assert()
        .success();
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    let line = stderr
        .lines()
        .find(|l| l.starts_with("writing a JSON report of about "))
        .unwrap_or_else(|| panic!("no size notice in {stderr:?}"));
    let announced: f64 = line["writing a JSON report of about ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let written = std::fs::metadata(&out).unwrap().len() as f64 / 1e6;
    assert!(
        (announced / written - 1.0).abs() <= 0.25,
        "announced {announced} MB, wrote {written} MB"
    );
    let small = ccmt()
        .args(["run", "scenarios/paper-baseline.toml", "--format", "json"])
        .assert()
        .success();
    assert!(!String::from_utf8_lossy(&small.get_output().stderr).contains("writing a JSON report"));
}
