//! The independent oracle for the whole Markov side: chains that ccmt exports (UMB, DRN, and
//! PRISM's explicit files) are checked by Storm (stormpy) and by scipy.sparse, which compute
//! `P=? [F<=k "top_event"]` in every state; ccmt's own values must agree to 1e-9. The chains:
//! the drift scenario, the paper baseline (at k = 2 and k = 60), the tank and a seeded random
//! chain.
//!
//! Needs a Python with stormpy, numpy and scipy: `CCMT_PYTHON`, or `.venv/bin/python`, which
//! `.ci/run` makes (from the pinned `tests/storm/requirements.txt`). Without one the test says so
//! and passes, unless `CCMT_REQUIRE_TOOLS=1` (as in CI), when it fails.

use std::path::{Path, PathBuf};
use std::process::Command;

use ccmt_engine::components::{ConfigTransitions, StepMatrix};
use ccmt_engine::export::{ExportedChain, drn, prism, umb};
use ccmt_engine::map::{BuildControl, Extent, Quadrature, build_map};
use ccmt_engine::markov::Chain;
use ccmt_engine::space::{CellSpace, Discrete};
use ccmt_testkit::*;
use serde_json::json;

fn python() -> Option<PathBuf> {
    let candidates: Vec<PathBuf> = std::env::var_os("CCMT_PYTHON")
        .map(PathBuf::from)
        .into_iter()
        .chain(std::iter::once(PathBuf::from(".venv/bin/python")))
        .collect();
    candidates.into_iter().find(|p| {
        Command::new(p)
            .args(["-c", "import stormpy, scipy, numpy"])
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

/// Writes the three exports of a chain and returns the cases for check.py.
fn cases(
    name: &str,
    chain: &Chain<'_>,
    initial: &[ccmt_engine::space::Cell],
    k: usize,
    dir: &Path,
) -> Vec<serde_json::Value> {
    let exported = ExportedChain::new(chain, initial, 0);
    let expected = exported.bounded_reachability(chain, 0, k);
    assert!(
        expected.iter().any(|&p| p > 0.0 && p < 1.0),
        "{name}: a case worth checking"
    );
    let base = dir.join(name);
    let umb_path = base.with_extension("umb");
    let drn_path = base.with_extension("drn");
    ccmt_engine::fsutil::write_atomic_with(&umb_path, |w| umb::write(&exported, name, w)).unwrap();
    ccmt_engine::fsutil::write_atomic_with(&drn_path, |w| drn::write(&exported, name, w)).unwrap();
    ccmt_engine::fsutil::write_atomic_with(&base.with_extension("tra"), |w| {
        prism::write_tra(&exported, w)
    })
    .unwrap();
    ccmt_engine::fsutil::write_atomic_with(&base.with_extension("lab"), |w| {
        prism::write_lab(&exported, w)
    })
    .unwrap();
    ccmt_engine::fsutil::write_atomic_with(&base.with_extension("sta"), |w| {
        prism::write_sta(&exported, w)
    })
    .unwrap();
    vec![
        json!({"name": name, "format": "umb", "path": umb_path, "k": k, "expected": expected}),
        json!({"name": name, "format": "drn", "path": drn_path, "k": k, "expected": expected}),
        json!({"name": name, "format": "prism", "path": base, "k": k, "expected": expected}),
    ]
}

fn scenario_cases(file: &str, k: usize, dir: &Path) -> Vec<serde_json::Value> {
    let model = ccmt_engine::model::load(Path::new(file)).unwrap();
    let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
    let name = Path::new(file).file_stem().unwrap().to_str().unwrap();
    cases(name, &chain, &model.initial_cells, k, dir)
}

/// A seeded random chain: 40 cells, 2 modes, a component of 3 states, 6 samples per cell.
fn random_cases(dir: &Path) -> Vec<serde_json::Value> {
    let mut seed = 0x5EED_u64;
    let mut next = move |n: u64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 33) % n
    };
    let (cells, samples, modes, states) = (40u32, 6u32, 2u32, 3usize);
    let targets = (0..states)
        .map(|_| {
            (0..modes)
                .map(|_| {
                    (0..cells)
                        .map(|_| {
                            (0..samples)
                                .map(|_| match next(25) {
                                    0 => Target::Below,
                                    1 => Target::Above,
                                    _ => {
                                        Target::Cell(next(u64::from(cells)) as u32, next(2) as u32)
                                    }
                                })
                                .collect()
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let mode = Discrete {
        name: "m".into(),
        label: "m".into(),
        values: vec!["a".into(), "b".into()],
    };
    let system = TableSystem {
        cells,
        samples,
        modes: vec![mode.clone()],
        targets,
        radix: vec![states as u32],
    };
    let space = CellSpace::new(
        vec![unit_variable("x", cells)],
        vec![mode],
        vec![component("c", states)],
    )
    .unwrap();
    let matrices = vec![
        StepMatrix::from_rows(
            &[
                vec![0.9, 0.07, 0.03],
                vec![0.02, 0.9, 0.08],
                vec![0.0, 0.0, 1.0],
            ],
            3,
        )
        .unwrap(),
    ];
    let transitions = ConfigTransitions::new(&space, &matrices);
    let top_events = vec![box_event(&space, 35, 39)];
    let initial = vec![cell(&space, &[0], &[0], &[0])];
    let setup = Setup {
        space,
        system: Box::new(system),
        quadrature: Quadrature::Grid {
            points: vec![samples],
        },
        matrices,
        transitions,
        top_events,
        initial,
        extent: Extent::Reachable,
        dt: 1.0,
    };
    let map = setup.build();
    let chain = Chain::new(&map, &setup.transitions, &setup.top_events).unwrap();
    cases("random", &chain, &setup.initial, 12, dir)
}

#[test]
fn storm_and_scipy_agree_with_ccmt_on_exported_chains() {
    let Some(python) = python() else {
        tool_missing(
            "no Python with stormpy, scipy and numpy (set CCMT_PYTHON or make .venv as .ci/run does)",
        );
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut all = Vec::new();
    all.extend(scenario_cases(
        "scenarios/drift-analytic.toml",
        6,
        dir.path(),
    ));
    all.extend(scenario_cases(
        "scenarios/paper-baseline.toml",
        2,
        dir.path(),
    ));
    all.extend(
        scenario_cases("scenarios/paper-baseline.toml", 60, dir.path())
            .into_iter()
            .map(|mut c| {
                c["name"] = json!("paper-baseline, k = 60");
                c
            }),
    );
    if Path::new("scenarios/holdup-tank.toml").exists() {
        all.extend(scenario_cases("scenarios/holdup-tank.toml", 50, dir.path()));
    }
    all.extend(random_cases(dir.path()));
    let list = dir.path().join("cases.json");
    std::fs::write(&list, serde_json::to_vec(&all).unwrap()).unwrap();
    let out = Command::new(&python)
        .arg("tests/storm/check.py")
        .arg(&list)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{text}");
    assert!(out.status.success(), "{text}");
    assert_eq!(
        text.matches("largest difference").count(),
        all.len(),
        "{text}"
    );
}
