//! Where the paper's coarse partition puts the BPA tree: the cells of the baseline tree against
//! the cells the continuous vehicle occupies at step boundaries (starts in the initial cell, no
//! fault or one fault at any boundary). The measured fact docs/reproduction.md builds on: no
//! sequence with a fault event, and no sequence with a healthy brake, lies on cells the
//! continuous vehicle occupies; those that do start with a Major fault already present.

use std::collections::BTreeSet;
use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

/// (u cell, x cell, brake state), 1-based, as the paper prints them.
type CellKey = (i64, i64, i64);

fn key(cell: &Value) -> CellKey {
    let c = cell.as_array().expect("a cell vector");
    let n = |i: usize| c[i].as_i64().expect("an integer");
    (n(0), n(3), n(6))
}

#[test]
fn the_baseline_tree_lies_in_cells_the_car_reaches_only_by_diffusion() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-baseline.toml");
    let model = ccmt_engine::model::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let dt = 2.0 / 3.0;

    // Continuous runs from four points of the initial cell u [12, 16) × x [0, 4).
    let mut visited: BTreeSet<CellKey> = BTreeSet::new();
    for (u0, x0) in [(12.5, 0.5), (12.5, 3.5), (15.5, 0.5), (15.5, 3.5)] {
        for fault_at in 0..=70u32 {
            for brake in [1u32, 2] {
                let mut x: [f64; 6] = [u0, 0.0, 0.0, x0, 0.0, 0.0];
                for k in 0..150u32 {
                    if x[3] >= 500.0 {
                        break;
                    }
                    // fault_at == 70: no fault at all.
                    let state = if fault_at < 70 && k >= fault_at {
                        brake
                    } else {
                        0
                    };
                    let cell = (
                        (x[0] / 4.0).floor() as i64 + 1,
                        (x[3] / 4.0).floor() as i64 + 1,
                        i64::from(state) + 1,
                    );
                    visited.insert(cell);
                    if x[0] == 0.0 {
                        break; // at rest and held: it stays in this cell
                    }
                    model.system.step(dt, &mut x, &mut [], &[state]);
                }
            }
        }
    }

    let out = Command::cargo_bin("ccmt")
        .expect("the ccmt binary")
        .arg("run")
        .arg(&path)
        .args(["--format", "json", "--quiet"])
        .output()
        .expect("ccmt runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let sequences = report["sequences"].as_array().expect("sequences");
    let tree_cells: BTreeSet<CellKey> = sequences
        .iter()
        .flat_map(|s| {
            s["steps"]
                .as_array()
                .expect("steps")
                .iter()
                .map(|st| key(&st["cell"]))
        })
        .collect();
    let reached: Vec<&CellKey> = tree_cells.iter().filter(|c| visited.contains(c)).collect();
    let on_continuous: Vec<&Value> = sequences
        .iter()
        .filter(|s| {
            s["steps"]
                .as_array()
                .expect("steps")
                .iter()
                .all(|st| visited.contains(&key(&st["cell"])))
        })
        .collect();
    println!(
        "{} cells visited by continuous runs; {} of the tree's {} distinct cells among them: {reached:?}; {} of {} sequences lie on them",
        visited.len(),
        reached.len(),
        tree_cells.len(),
        on_continuous.len(),
        sequences.len()
    );
    assert!(
        reached.len() * 2 < tree_cells.len(),
        "most tree cells should be reached only by diffusion"
    );
    for s in &on_continuous {
        assert!(
            s["events"].as_array().expect("events").is_empty(),
            "a fault-event sequence on continuous cells: {s}"
        );
        assert_eq!(
            s["steps"][0]["components"]["brake"], "Major Brake Fault",
            "{s}"
        );
    }
    // The paper's example starts where the continuous car never is.
    assert!(!visited.contains(&(4, 122, 1)));
}
