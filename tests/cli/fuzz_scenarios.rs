//! Structured fuzzing of the scenario reader and the engine behind it, on the stable toolchain.
//!
//! Four generators feed the same pipeline (read + parse + validate, then a tiny map build, a
//! shallow BPA and a few steps of forward evolution on whatever is accepted):
//!
//! * documents assembled from the scenario vocabulary: the real tables and keys, a few wrong
//!   ones, and values of every TOML type including NaN, infinities, huge and negative numbers;
//! * drift scenarios built to be valid, of random shape (variables, components, points,
//!   extent, event band, depth, truncation), so that the engine itself is exercised;
//! * the shipped scenarios mutated: lines deleted, duplicated, swapped or replaced, numbers
//!   changed, bytes flipped, the file truncated anywhere (what a killed writer leaves);
//! * random bytes and random TOML-like text.
//!
//! What must hold: nothing panics (a simulator panic caught by the map build counts as one),
//! nothing hangs (each case runs under a watchdog), every rejection is an error value whose
//! message names the file, and what is accepted conserves probability.
//!
//! CI runs a short pass (`CCMT_FUZZ_CASES`, default 256 per generator). The long run keeps
//! generating fresh cases for a number of seconds and prints how many it ran:
//! `CCMT_FUZZ_SECONDS=1200 cargo test --release --test fuzz_scenarios -- --nocapture`.
//! `CCMT_FUZZ_SHOW_REFUSALS=1` prints every refusal, to see what a generator produces.
//!
//! The record of one long run (release build, `CCMT_FUZZ_SECONDS=400` per generator, 20
//! minutes): 1 985 024 cases with no failure: 311 552 vocabulary documents (all refused: they
//! exercise the reader's refusals), 56 832 mutated scenarios (7 137 accepted and mapped, 4 386
//! accepted but larger than the tiny build allows, 45 309 refused) and 1 616 640 random inputs;
//! a second run of the drift generator alone (400 s) ran 420 352 scenarios, 324 921 of them
//! mapped, searched and evolved (93 035 refused, every one for a Top Event band that holds no
//! cell centre).
//!
//! There are no `cargo fuzz` targets: cargo-fuzz needs a nightly toolchain, which this project
//! does not use.

use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ccmt_engine::bpa::{self, BpaParams};
use ccmt_engine::map::{BuildControl, MapError, build_map};
use ccmt_engine::markov::Chain;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// Simulator work (samples × integrator steps) a tiny map build may spend.
const WORK_BUDGET: u64 = 1_000_000;
/// A case that takes longer than this has hung.
const WATCHDOG: Duration = Duration::from_secs(120);

const SHIPPED: [&str; 4] = [
    "scenarios/drift-analytic.toml",
    "scenarios/paper-baseline.toml",
    "scenarios/paper-modified.toml",
    "scenarios/holdup-tank.toml",
];

/// What the pipeline did with one input, for the summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fate {
    Refused,
    Mapped,
    /// Accepted, but the map would cost more than the budget or cells allow.
    TooLarge,
}

/// Reads, validates and, when accepted, exercises the engine on one input.
fn pipeline(bytes: &[u8]) -> Result<Fate, String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let path = dir.path().join("case.toml");
    std::fs::write(&path, bytes).map_err(|e| e.to_string())?;
    let model = match ccmt_engine::model::load(&path) {
        Err(e) => {
            let message = e.to_string();
            if !message.starts_with(&path.display().to_string()) || message.len() < 20 {
                return Err(format!("an error that does not say where: {message:?}"));
            }
            if std::env::var_os("CCMT_FUZZ_SHOW_REFUSALS").is_some() {
                eprintln!("refused: {message}");
            }
            return Ok(Fate::Refused);
        }
        Ok(model) => model,
    };
    let per_cell = u64::from(model.quadrature.samples_per_cell())
        * model.system.steps_per_sample(model.dt).unwrap_or(1).max(1);
    if per_cell > WORK_BUDGET {
        return Ok(Fate::TooLarge);
    }
    let control = BuildControl {
        max_cells: Some((WORK_BUDGET / per_cell).clamp(1, 2_000)),
        ..Default::default()
    };
    let map = match build_map(&model.map_request(), &control, None) {
        Ok(map) => map,
        Err(MapError::TooManyCells { .. }) => return Ok(Fate::TooLarge),
        Err(e @ MapError::SimulatorPanicked { .. }) => return Err(e.to_string()),
        Err(e) => {
            if e.to_string().is_empty() {
                return Err("an empty map error".into());
            }
            return Ok(Fate::Refused);
        }
    };
    let chain = match Chain::new(&map, &model.transitions, &model.top_events) {
        Ok(chain) => chain,
        Err(e) => return Err(format!("an accepted scenario's map makes no chain: {e}")),
    };
    let params = BpaParams {
        event: 0,
        depth: model.analysis.depth.min(3),
        truncation: model.analysis.truncation,
        node_cap: 20_000,
    };
    let tree = bpa::search(&chain, params, None);
    for node in &tree.nodes {
        let p = node.path_probability;
        if !(0.0..=1.0 + 1e-12).contains(&p) {
            return Err(format!("a path probability of {p}"));
        }
    }
    for step in chain.forward(&model.initial, 3) {
        if (step.total - 1.0).abs() > 1e-9 {
            return Err(format!(
                "forward evolution lost probability: {} at k = {}",
                step.total, step.k
            ));
        }
    }
    Ok(Fate::Mapped)
}

/// Runs the pipeline on another thread and fails a case that does not finish in time.
fn guarded(bytes: Vec<u8>) -> Result<Fate, TestCaseError> {
    let (tx, rx) = mpsc::channel();
    let input = bytes.clone();
    std::thread::spawn(move || {
        let outcome = std::panic::catch_unwind(|| pipeline(&input))
            .unwrap_or_else(|p| Err(format!("panicked: {}", panic_text(&p))));
        let _ = tx.send(outcome);
    });
    let show = || String::from_utf8_lossy(&bytes).into_owned();
    match rx.recv_timeout(WATCHDOG) {
        Ok(Ok(fate)) => Ok(fate),
        Ok(Err(why)) => Err(TestCaseError::fail(format!(
            "{why}\n--- input ---\n{}",
            show()
        ))),
        Err(_) => Err(TestCaseError::fail(format!(
            "no answer within {WATCHDOG:?}\n--- input ---\n{}",
            show()
        ))),
    }
}

fn panic_text(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

/// Runs a generator for `CCMT_FUZZ_CASES` cases, or for `CCMT_FUZZ_SECONDS` seconds of fresh
/// cases, and prints what became of them.
fn fuzz<S: Strategy<Value = Vec<u8>>>(name: &str, strategy: S) {
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    let cases = env("CCMT_FUZZ_CASES").unwrap_or(256) as u32;
    let seconds = env("CCMT_FUZZ_SECONDS");
    let started = Instant::now();
    let tally = std::sync::Mutex::new([0u64; 3]);
    let mut rounds = 0u64;
    loop {
        let mut runner = TestRunner::new(Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        });
        let result = runner.run(&strategy, |bytes| {
            let fate = guarded(bytes)?;
            tally.lock().unwrap()[fate as usize] += 1;
            Ok(())
        });
        if let Err(e) = result {
            panic!("{name}: {e}");
        }
        rounds += 1;
        match seconds {
            Some(s) if started.elapsed() < Duration::from_secs(s) => continue,
            _ => break,
        }
    }
    let [refused, mapped, large] = *tally.lock().unwrap();
    eprintln!(
        "{name}: {} cases in {:.0} s ({rounds} rounds): {refused} refused, {mapped} mapped, \
         {large} accepted but over the tiny build's budget",
        refused + mapped + large,
        started.elapsed().as_secs_f64()
    );
}

// ---- documents from the scenario vocabulary ----

fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|i| i.to_string()),
        (-5i64..200).prop_map(|i| i.to_string()),
        any::<f64>().prop_map(|f| format!("{f:?}")),
        prop::sample::select(vec![
            "nan",
            "inf",
            "-inf",
            "0.0",
            "-0.0",
            "1e308",
            "5e-324",
            "0.5",
            "1",
            "2e-7",
            "1e-9",
            "4294967296",
            "65536",
            "true",
        ])
        .prop_map(str::to_string),
        prop::sample::select(vec![
            "\"drift\"",
            "\"agv\"",
            "\"tank\"",
            "\"rest\"",
            "\"1/180\"",
            "\"2/3\"",
            "\"pi/3\"",
            "\"-pi/3\"",
            "\"s\"",
            "\"h\"",
            "\"1/h\"",
            "\"full\"",
            "\"reachable\"",
            "\"Normal\"",
            "\"x\"",
            "\"\"",
            "\"x.above\"",
            "\"numerical_failure\"",
            "\"1/0\"",
        ])
        .prop_map(str::to_string),
        "\"[a-z_./ ]{0,12}\"",
    ]
}

fn value() -> impl Strategy<Value = String> {
    scalar().prop_recursive(3, 24, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec((key(), inner), 0..4).prop_map(|v| {
                let pairs: Vec<String> = v.into_iter().map(|(k, x)| format!("{k} = {x}")).collect();
                format!("{{ {} }}", pairs.join(", "))
            }),
        ]
    })
}

fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        9 => prop::sample::select(vec![
            "name", "description", "kind", "velocity", "speed_factor", "step", "vehicle", "dt",
            "unit", "label", "lower", "upper", "cells", "states", "per_step", "rates",
            "rate_unit", "points", "random", "seed", "extent", "state", "cell", "components",
            "modes", "probability", "bounds", "sinks", "depth", "truncation", "node_cap", "horizon", "x",
            "u", "level", "governor", "brake", "time_gap", "light_brake_clearance",
            "strong_brake_clearance", "speed_limit", "target_x", "brake_component",
            "brake_delivery", "flow", "high", "low", "boundaries", "refine", "width",
        ])
        .prop_map(str::to_string),
        1 => "[a-z_]{1,10}",
    ]
}

fn table_header() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "[system]",
        "[system.tuning]",
        "[time]",
        "[[variables]]",
        "[[components]]",
        "[quadrature]",
        "[map]",
        "[initial]",
        "[[initial]]",
        "[top_event]",
        "[[top_event]]",
        "[analysis]",
        "[bogus]",
    ])
    .prop_map(str::to_string)
}

fn document() -> impl Strategy<Value = Vec<u8>> {
    let table = (
        table_header(),
        prop::collection::vec((key(), value()), 0..8),
    );
    (
        prop::collection::vec((key(), value()), 0..3),
        prop::collection::vec(table, 0..12),
    )
        .prop_map(|(top, tables)| {
            let mut text = String::new();
            for (k, v) in top {
                text.push_str(&format!("{k} = {v}\n"));
            }
            for (header, pairs) in tables {
                text.push_str(&format!("\n{header}\n"));
                for (k, v) in pairs {
                    text.push_str(&format!("{k} = {v}\n"));
                }
            }
            text.into_bytes()
        })
}

// ---- random valid scenarios of the drift system ----

/// A drift scenario built to be valid, so that the engine behind the reader is exercised on
/// many shapes: 1-3 variables, 0-2 components with 2-3 states, grids of 1-4 points, either
/// extent, an event on a band of the first variable, random depth and truncation.
fn drift_scenario() -> impl Strategy<Value = Vec<u8>> {
    let variable = (
        -10i32..10,
        1i32..20,
        1u32..12,
        -3.0f64..3.0,
        0.0f64..1.0,
        1u32..5,
    );
    let component = (
        2usize..4,
        prop::collection::vec(prop::sample::select(vec![0.0, 1e-3, 0.05, 0.45]), 9),
        prop::collection::vec(0.25f64..3.0, 3),
    );
    (
        prop::collection::vec(variable, 1..4),
        prop::collection::vec(component, 0..3),
        prop::sample::select(vec!["0.5", "1.0", "2/3", "2"]),
        any::<bool>(),
        (0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0),
        (1usize..6, prop::sample::select(vec!["1e-12", "1e-6", "0.01", "1e-300"])),
    )
        .prop_map(|(vars, comps, dt, full, (start, lo, width), (depth, eps))| {
            let mut t = String::from("name = \"fuzzed drift\"\n\n[system]\nkind = \"drift\"\n");
            let names: Vec<String> = (0..vars.len()).map(|i| format!("v{i}")).collect();
            let list = |f: &dyn Fn(usize) -> String| {
                (0..vars.len()).map(f).collect::<Vec<_>>().join(", ")
            };
            t += &format!("velocity = {{ {} }}\n", list(&|i| format!("{} = {}", names[i], vars[i].3)));
            t += &format!("decay = {{ {} }}\n", list(&|i| format!("{} = {}", names[i], vars[i].4)));
            if !comps.is_empty() {
                let factors: Vec<String> = comps
                    .iter()
                    .enumerate()
                    .map(|(j, (n, _, f))| {
                        let f: Vec<String> = f[..*n].iter().map(|x| x.to_string()).collect();
                        format!("c{j} = [{}]", f.join(", "))
                    })
                    .collect();
                t += &format!("speed_factor = {{ {} }}\n", factors.join(", "));
            }
            t += &format!("\n[time]\ndt = \"{dt}\"\nunit = \"s\"\n");
            for (i, (lower, w, cells, ..)) in vars.iter().enumerate() {
                t += &format!(
                    "\n[[variables]]\nname = \"{}\"\nunit = \"m\"\nlower = {lower}\nupper = {}\ncells = {cells}\n",
                    names[i],
                    lower + w
                );
            }
            for (j, (n, off, _)) in comps.iter().enumerate() {
                let states: Vec<String> = (0..*n).map(|k| format!("\"s{k}\"")).collect();
                let rows: Vec<String> = (0..*n)
                    .map(|r| {
                        let row: Vec<String> = (0..*n)
                            .map(|c| if r == c { "\"rest\"".into() } else { off[r * 3 + c].to_string() })
                            .collect();
                        format!("[{}]", row.join(", "))
                    })
                    .collect();
                t += &format!(
                    "\n[[components]]\nname = \"c{j}\"\nstates = [{}]\nper_step = [{}]\n",
                    states.join(", "),
                    rows.join(", ")
                );
            }
            t += &format!(
                "\n[quadrature]\npoints = {{ {} }}\n",
                list(&|i| format!("{} = {}", names[i], vars[i].5))
            );
            if full {
                t += "\n[map]\nextent = \"full\"\n";
            }
            let at = |i: usize, u: f64| f64::from(vars[i].0) + u * f64::from(vars[i].1) * 0.999;
            t += &format!(
                "\n[initial]\nstate = {{ {} }}\n",
                list(&|i| format!("{} = {}", names[i], at(i, start)))
            );
            let (v0, w0) = (f64::from(vars[0].0), f64::from(vars[0].1));
            let from = v0 + lo * w0;
            let to = (from + width * w0).min(v0 + w0);
            t += &format!(
                "\n[top_event]\nname = \"band\"\nbounds = {{ {} = [{from}, {to}] }}\n",
                names[0]
            );
            t += &format!("\n[analysis]\ndepth = {depth}\ntruncation = {eps}\n");
            t.into_bytes()
        })
}

// ---- the shipped scenarios, mutated ----

#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    ReplaceValue(usize, String),
    InsertLine(usize, String),
    ReplaceNumber(usize, String),
    FlipByte(usize, u8),
    Truncate(usize),
    /// The i-th number scaled (a plausible slip of the finger).
    Nudge(usize, f64),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let at = || any::<usize>();
    prop_oneof![
        1 => at().prop_map(Mutation::DeleteLine),
        1 => at().prop_map(Mutation::DuplicateLine),
        1 => (at(), at()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        3 => (at(), value()).prop_map(|(a, v)| Mutation::ReplaceValue(a, v)),
        1 => (at(), key(), value()).prop_map(|(a, k, v)| Mutation::InsertLine(a, format!("{k} = {v}"))),
        4 => (at(), scalar()).prop_map(|(a, v)| Mutation::ReplaceNumber(a, v)),
        1 => (at(), any::<u8>()).prop_map(|(a, b)| Mutation::FlipByte(a, b)),
        1 => at().prop_map(Mutation::Truncate),
        6 => (at(), prop::sample::select(vec![0.0, 0.5, 0.9, 1.1, 2.0, -1.0, 10.0]))
            .prop_map(|(a, f)| Mutation::Nudge(a, f)),
    ]
}

fn apply(text: &[u8], m: &Mutation) -> Vec<u8> {
    let lines = || -> Vec<Vec<u8>> { text.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect() };
    let join = |l: Vec<Vec<u8>>| l.join(&b'\n');
    match m {
        Mutation::DeleteLine(i) => {
            let mut l = lines();
            l.remove(i % l.len());
            join(l)
        }
        Mutation::DuplicateLine(i) => {
            let mut l = lines();
            let at = i % l.len();
            l.insert(at, l[at].clone());
            join(l)
        }
        Mutation::SwapLines(a, b) => {
            let mut l = lines();
            let n = l.len();
            l.swap(a % n, b % n);
            join(l)
        }
        Mutation::ReplaceValue(i, v) => {
            let mut l = lines();
            let with_value: Vec<usize> = (0..l.len()).filter(|&j| l[j].contains(&b'=')).collect();
            if let Some(&j) = with_value.get(i % with_value.len().max(1)) {
                let eq = l[j].iter().position(|&b| b == b'=').unwrap();
                l[j].truncate(eq + 1);
                l[j].extend_from_slice(format!(" {v}").as_bytes());
            }
            join(l)
        }
        Mutation::InsertLine(i, line) => {
            let mut l = lines();
            let at = i % (l.len() + 1);
            l.insert(at, line.clone().into_bytes());
            join(l)
        }
        Mutation::ReplaceNumber(i, v) => {
            // The i-th run of digits (with its sign, point and exponent) becomes `v`.
            let runs = number_runs(text);
            match runs.get(i % runs.len().max(1)) {
                Some(&(start, end)) => [&text[..start], v.as_bytes(), &text[end..]].concat(),
                None => text.to_vec(),
            }
        }
        Mutation::FlipByte(i, b) => {
            let mut t = text.to_vec();
            if !t.is_empty() {
                let at = i % t.len();
                t[at] = *b;
            }
            t
        }
        Mutation::Truncate(i) => text[..i % (text.len() + 1)].to_vec(),
        Mutation::Nudge(i, f) => {
            let runs = number_runs(text);
            let Some(&(start, end)) = runs.get(i % runs.len().max(1)) else {
                return text.to_vec();
            };
            match std::str::from_utf8(&text[start..end])
                .ok()
                .and_then(|n| n.parse::<f64>().ok())
            {
                Some(x) => [
                    &text[..start],
                    format!("{:?}", x * f).as_bytes(),
                    &text[end..],
                ]
                .concat(),
                None => text.to_vec(),
            }
        }
    }
}

fn number_runs(text: &[u8]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut i = 0;
    while i < text.len() {
        if text[i].is_ascii_digit() {
            let mut start = i;
            if start > 0 && text[start - 1] == b'-' {
                start -= 1;
            }
            while i < text.len() && (text[i].is_ascii_alphanumeric() || b".-+_".contains(&text[i]))
            {
                i += 1;
            }
            runs.push((start, i));
        } else {
            i += 1;
        }
    }
    runs
}

fn mutated() -> impl Strategy<Value = Vec<u8>> {
    let mut bases: Vec<Vec<u8>> = SHIPPED
        .iter()
        .map(|p| std::fs::read(Path::new(p)).unwrap())
        .collect();
    // The paper baseline with 2 x 2 points per cell, so that its mutants fit the tiny build.
    let baseline = String::from_utf8(bases[1].clone()).unwrap();
    bases.push(
        baseline
            .replace("points = { u = 16, x = 16 }", "points = { u = 2, x = 2 }")
            .into_bytes(),
    );
    (
        prop::sample::select(bases),
        prop::collection::vec(mutation(), 1..4),
    )
        .prop_map(|(base, mutations)| mutations.iter().fold(base, |t, m| apply(&t, m)))
}

// ---- random input ----

fn noise() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        prop::collection::vec(any::<u8>(), 0..2000),
        "[a-z_=\\[\\]{}\", .0-9\n#-]{0,600}".prop_map(String::into_bytes),
    ]
}

#[test]
fn documents_from_the_vocabulary() {
    fuzz("vocabulary", document());
}

#[test]
fn random_drift_scenarios() {
    fuzz("drift", drift_scenario());
}

#[test]
fn mutated_shipped_scenarios() {
    fuzz("mutated", mutated());
}

#[test]
fn random_bytes_and_text() {
    fuzz("noise", noise());
}

/// The pipeline itself can fail: a probability leak or a panic is reported, not passed.
#[test]
fn the_pipeline_accepts_the_shipped_scenarios_and_maps_the_small_ones() {
    for path in SHIPPED {
        let fate = pipeline(&std::fs::read(path).unwrap()).unwrap();
        assert_ne!(fate, Fate::Refused, "{path}");
    }
    let drift = std::fs::read(SHIPPED[0]).unwrap();
    assert_eq!(pipeline(&drift).unwrap(), Fate::Mapped);
    assert_eq!(pipeline(b"name = 1").unwrap(), Fate::Refused);
    // Every truncation of a scenario is refused or read as a whole scenario, never a panic.
    for end in (0..drift.len()).step_by(7) {
        pipeline(&drift[..end]).unwrap();
    }
}

// ---- the command line's counts ----

/// Values at the edges of every numeric flag: zero, negatives, the ends of the integer types
/// and one past them, floats that are not numbers, text. Values that are valid stay small, so
/// that a case that is accepted finishes in moments and a hang is a finding.
const EDGE_VALUES: &[&str] = &[
    "0",
    "1",
    "-1",
    "3",
    "65535",
    "65536",
    "9223372036854775807",
    "18446744073709551615",
    "18446744073709551616",
    "1e300",
    "-1e-300",
    "NaN",
    "inf",
    "x",
    "",
];

/// `(command, flags it takes)`.
const FLAGS: &[(&str, &[&str])] = &[
    (
        "run",
        &[
            "--depth",
            "--truncation",
            "--node-cap",
            "--top",
            "--tree-nodes",
            "--mission-time",
            "--uncertainty",
            "--confirm",
            "--confirm-bias",
            "--confirm-factor",
            "--confirm-min-hits",
            "--confirm-warn",
            "--threads",
        ],
    ),
    ("forward", &["--steps", "--every", "--confirm", "--threads"]),
    (
        "simulate",
        &[
            "--runs",
            "--horizon",
            "--bias",
            "--checks-per-step",
            "--every",
            "--threads",
        ],
    ),
];

fn command_line() -> impl Strategy<Value = Vec<String>> {
    (
        prop::sample::select(FLAGS),
        prop::collection::vec(
            (
                any::<prop::sample::Index>(),
                prop::sample::select(EDGE_VALUES),
            ),
            1..3,
        ),
    )
        .prop_map(|((command, flags), picks)| {
            let mut args = Vec::new();
            let mut rest = vec![command.to_string(), SHIPPED[0].to_string()];
            if command == "simulate" {
                rest.extend(["--runs".to_string(), "10".to_string()]);
            }
            for (index, value) in picks {
                let flag = *index.get(flags);
                let pair = [flag.to_string(), value.to_string()];
                // --threads is a global option: before the command.
                if flag == "--threads" {
                    args.extend(pair);
                } else {
                    rest.extend(pair);
                }
            }
            args.extend(rest);
            args.push("--no-cache".into());
            args
        })
}

/// Every combination of edge values is refused with 2, or run to its end with 0 or 1: never
/// a panic (101), an abort of the allocator (134), a hang (124) or a kill for memory (137),
/// under a 2 GiB address-space limit.
#[test]
fn command_line_counts_at_their_edges() {
    let cases = std::env::var("CCMT_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .unwrap_or(256)
        .div_ceil(4);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&command_line(), |args| {
            let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
            let line = format!(
                "ulimit -v 2097152; exec timeout 60 {} {} >/dev/null",
                env!("CARGO_BIN_EXE_ccmt"),
                quoted.join(" ")
            );
            let out = std::process::Command::new("bash")
                .args(["-c", &line])
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            let code = out.status.code();
            prop_assert!(
                matches!(code, Some(0..=2)),
                "ccmt {}: exit {code:?}: {err}",
                args.join(" ")
            );
            prop_assert!(!err.contains("panicked"), "ccmt {}: {err}", args.join(" "));
            Ok(())
        })
        .unwrap();
}
