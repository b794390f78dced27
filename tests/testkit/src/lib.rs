//! Test support shared by the engine's and the front ends' test targets: a system whose every
//! transition is read from a table, so that tests know the exact `g` of every cell without
//! trusting the map builder; helpers to assemble a chain without a scenario file; random small
//! chains for the property tests (`random`); the repository's own files wherever a test runs
//! from (`repo`); and the rule for a missing external tool (`tool_missing`).

pub mod random;

use ccmt_engine::components::{ConfigTransitions, StepMatrix};
use ccmt_engine::map::{BuildControl, Extent, Map, MapRequest, Quadrature, build_map};
use ccmt_engine::space::{Cell, CellSpace, ConfigId, Discrete, RegionId, Variable};
use ccmt_engine::system::System;
use ccmt_engine::topevent::TopEvent;

/// Where one sample point goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// 0-based cell and mode value.
    Cell(u32, u32),
    Below,
    Above,
    NotANumber,
}

/// One variable `x` in `[0, cells)` with unit cells, an optional mode, and a table
/// `targets[config][mode][cell][sample]`. The grid quadrature puts sample `i` of cell `j` at
/// `j + (i + 1/2)/S`; the step reads `(j, i)` back from the point and moves it to the centre of
/// its target cell, so `g(j | j', m', n') = #{i : target = j} / S` exactly.
#[derive(Debug, Clone)]
pub struct TableSystem {
    pub cells: u32,
    pub samples: u32,
    pub modes: Vec<Discrete>,
    pub targets: Vec<Vec<Vec<Vec<Target>>>>,
    /// Mixed radix of the components, to turn states into a configuration id.
    pub radix: Vec<u32>,
}

impl TableSystem {
    pub fn config_of(&self, states: &[u32]) -> usize {
        let mut id = 0usize;
        for (&s, &r) in states.iter().zip(&self.radix) {
            id = id * r as usize + s as usize;
        }
        id
    }
}

impl System for TableSystem {
    fn kind(&self) -> &'static str {
        "table"
    }

    fn fingerprint(&self) -> String {
        format!(
            "{} {} {:?} {:?}",
            self.cells, self.samples, self.modes, self.targets
        )
    }

    fn modes(&self) -> &[Discrete] {
        &self.modes
    }

    fn step(&self, _dt: f64, state: &mut [f64], modes: &mut [u32], components: &[u32]) {
        let x = state[0];
        let j = x.floor() as usize;
        let i = ((x - j as f64) * f64::from(self.samples)).floor() as usize;
        let m = modes.first().copied().unwrap_or(0) as usize;
        let target = self.targets[self.config_of(components)][m][j][i];
        match target {
            Target::Cell(c, mode) => {
                state[0] = f64::from(c) + 0.5;
                if let Some(slot) = modes.first_mut() {
                    *slot = mode;
                }
            }
            Target::Below => state[0] = -1.0,
            Target::Above => state[0] = f64::from(self.cells) + 1.0,
            Target::NotANumber => state[0] = f64::NAN,
        }
    }
}

pub fn unit_variable(name: &str, cells: u32) -> Variable {
    Variable::uniform(name, 0.0, f64::from(cells), cells).labelled(name, "m")
}

pub fn component(name: &str, states: usize) -> Discrete {
    Discrete {
        name: name.into(),
        label: name.into(),
        values: (0..states).map(|s| format!("{name}-s{s}")).collect(),
    }
}

/// Everything a chain needs, owned.
pub struct Setup {
    pub space: CellSpace,
    pub system: Box<dyn System>,
    pub quadrature: Quadrature,
    pub matrices: Vec<StepMatrix>,
    pub transitions: ConfigTransitions,
    pub top_events: Vec<TopEvent>,
    pub initial: Vec<Cell>,
    pub extent: Extent,
    pub dt: f64,
}

impl Setup {
    pub fn request(&self) -> MapRequest<'_> {
        MapRequest {
            space: &self.space,
            system: self.system.as_ref(),
            dt: self.dt,
            quadrature: &self.quadrature,
            transitions: &self.transitions,
            top_events: &self.top_events,
            extent: self.extent,
            initial: &self.initial,
        }
    }

    pub fn build(&self) -> Map {
        build_map(&self.request(), &BuildControl::default(), None).expect("map builds")
    }
}

/// A Top Event over an inclusive range of 0-based partitions of the first variable.
pub fn box_event(space: &CellSpace, first: u32, last: u32) -> TopEvent {
    let mut partitions: Vec<(u32, u32)> =
        space.variables.iter().map(|v| (0, v.cells - 1)).collect();
    partitions[0] = (first, last);
    TopEvent {
        name: "TE".into(),
        partitions: Some(partitions),
        bounds: None,
        modes: space
            .modes
            .iter()
            .map(|m| vec![true; m.values.len()])
            .collect(),
        components: space
            .components
            .iter()
            .map(|c| vec![true; c.values.len()])
            .collect(),
        sinks: Vec::new(),
    }
}

pub fn cell(space: &CellSpace, partitions: &[u32], modes: &[u32], states: &[u32]) -> Cell {
    Cell {
        region: space.region_of(partitions, modes),
        config: space.config_of(states),
    }
}

pub fn regular(id: u64, config: u32) -> Cell {
    Cell {
        region: RegionId(id),
        config: ConfigId(config),
    }
}

/// `|a - b| <= rel · max(|a|, |b|)`, with an absolute floor for values that are both tiny.
pub fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) || (a - b).abs() < 1e-300
}

/// A file of the repository, by its path from the repository's root: the engine's tests run in
/// `engine/`, the front ends' at the root, and both read the shipped scenarios.
pub fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

/// The text of a file of the repository (`repo`).
pub fn repo_text(path: &str) -> String {
    let file = repo(path);
    std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()))
}

/// A drift scenario whose map takes minutes (2·10^6 cells × 3 configurations × 256 points,
/// full extent), written into `dir`: for cancelling and interrupting.
pub fn slow_scenario(dir: &std::path::Path) -> std::path::PathBuf {
    let text = repo_text("scenarios/drift-analytic.toml")
        .replace("cells = 10", "cells = 2000000")
        .replace("points = { x = 4 }", "random = 256\nseed = 3")
        .replace("[initial]", "[map]\nextent = \"full\"\n\n[initial]");
    let path = dir.join("slow.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Handles a missing external tool: fails when `CCMT_REQUIRE_TOOLS=1` (CI), else says why the
/// test checks nothing here.
pub fn tool_missing(message: &str) {
    if std::env::var("CCMT_REQUIRE_TOOLS").is_ok_and(|v| v == "1") {
        panic!("{message} (CCMT_REQUIRE_TOOLS=1 makes a missing tool a failure)");
    }
    // Straight to the process's stderr: the test harness captures `eprintln!` of a passing
    // test, and a skip must be seen.
    use std::io::Write as _;
    let test = std::thread::current()
        .name()
        .unwrap_or("a test")
        .to_string();
    let _ = writeln!(std::io::stderr(), "skipped: {test}: {message}");
}

/// Every file under a directory, recursively.
pub fn files_under(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(files_under(&path));
        } else {
            out.push(path);
        }
    }
    out
}

/// The shipped tank with a 10 h step: the same system and failure laws, fewer checks.
pub fn tank_with_10_h_steps() -> (ccmt_engine::model::Model, ccmt_engine::montecarlo::Start) {
    let text = repo_text("scenarios/holdup-tank.toml");
    let text = text.replacen("dt = \"1/6\"", "dt = 10", 1);
    let parsed =
        ccmt_engine::scenario::parse("tank.toml", &text, std::path::Path::new(".")).unwrap();
    let model = ccmt_engine::model::Model::from_parsed(&parsed).unwrap();
    let start = ccmt_engine::montecarlo::Start::from_scenario(&parsed, &model);
    (model, start)
}
