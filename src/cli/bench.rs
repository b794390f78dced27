//! `ccmt bench`: timings of the loops that decide how ccmt feels, with the figures the speed
//! targets are stated in. `forward` and `bpa` run on the seeded synthetic chain (or a
//! scenario's chain), `map` builds a scenario's map. Medians of repeated runs.

use std::path::PathBuf;
use std::time::Instant;

use clap::Subcommand;
use serde_json::json;

use super::output::{pretty, write_out};
use crate::exit::ExitError;
use crate::interrupt::{INTERRUPTED, interrupted};
use ccmt_engine::analysis::Pipeline;
use ccmt_engine::bpa::{self, BpaParams};
use ccmt_engine::map::{BuildControl, build_map};
use ccmt_engine::markov::Chain;
use ccmt_engine::synthetic::{SyntheticChain, SyntheticSpec};
use ccmt_engine::system::Stepping;
use ccmt_engine::truncation::Truncation;

#[derive(Debug, Clone, clap::Args)]
pub struct ChainArgs {
    /// States of the synthetic chain.
    #[arg(long, default_value_t = 1_000_000)]
    pub states: usize,
    /// Transitions per state.
    #[arg(long, default_value_t = 10)]
    pub per_row: usize,
    /// Neighbours lie within ±BAND indices.
    #[arg(long, default_value_t = 2000)]
    pub band: usize,
    /// A Top Event on every N-th state.
    #[arg(long, default_value_t = 997)]
    pub every: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Number the states in a random order (neighbours far apart in memory).
    #[arg(long)]
    pub shuffle: bool,
}

impl ChainArgs {
    fn spec(&self) -> SyntheticSpec {
        SyntheticSpec {
            states: self.states,
            per_row: self.per_row,
            band: self.band,
            event_every: self.every,
            seed: self.seed,
            shuffle: self.shuffle,
        }
    }
}

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Forward evolution P(k+1) = Q P(k) from the uniform distribution on the synthetic chain.
    Forward {
        #[command(flatten)]
        chain: ChainArgs,
        #[arg(long, default_value_t = 100)]
        steps: usize,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Also write the chain as UMB (every state initial), for Storm and scipy.
        #[arg(long, value_name = "PATH")]
        export: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// The BPA on the synthetic chain, or on a scenario's chain with --scenario.
    Bpa {
        #[command(flatten)]
        chain: ChainArgs,
        /// Run on this scenario's chain instead of the synthetic one.
        #[arg(long, value_name = "SCENARIO")]
        scenario: Option<PathBuf>,
        #[arg(long, default_value_t = 8)]
        depth: usize,
        #[arg(long, default_value_t = 1e-9)]
        truncation: f64,
        #[arg(long, default_value_t = 50_000_000)]
        node_cap: u64,
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Hand each run's tree back to the next as its node arena, as a program searching the
        /// same chain again can (the default allocates a new tree each run, as `ccmt run` does).
        #[arg(long)]
        reuse_arena: bool,
        #[arg(long)]
        json: bool,
    },
    /// Sample a scenario's uncertain failure data: P(TE by T) and the weights of the first
    /// listed sequences, re-run on the same map (the map is built once, outside the timing).
    Uncertainty {
        scenario: PathBuf,
        #[arg(long, default_value_t = 1000)]
        samples: usize,
        /// Sequences whose weights are sampled too (the best by weight).
        #[arg(long, default_value_t = 25)]
        sequences: usize,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        #[arg(long)]
        json: bool,
    },
    /// The exact decomposition of P(TE within T) by the last component change on a scenario's
    /// chain (the map is built once, outside the timing).
    Decompose {
        scenario: PathBuf,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Classes per change label: windows of equal steps over the mission.
        #[arg(long, default_value_t = 10)]
        windows: usize,
        #[arg(long)]
        json: bool,
    },
    /// The scenario classes with the heaviest member sequences of every class over 1 % of
    /// P(TE within T) (the map is built once, outside the timing).
    Scenarios {
        scenario: PathBuf,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Member sequences per class.
        #[arg(long, default_value_t = 10)]
        sequences: usize,
        #[arg(long)]
        json: bool,
    },
    /// Build a scenario's map.
    Map {
        scenario: PathBuf,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Time the map and tree after this edit instead (e.g. `system.time_gap=1.5`): a full
        /// rebuild against the incremental one, which re-simulates only the cells the edit
        /// can change.
        #[arg(long, value_name = "KEY=VALUE", conflicts_with_all = ["scalar", "compare_scalar"])]
        after_edit: Option<String>,
        /// Step the sample points one by one (the scalar path) instead of in lanes.
        #[arg(long, conflicts_with = "compare_scalar")]
        scalar: bool,
        /// Build with both paths in turn, each repeat scalar then lanes, check that the maps
        /// are equal, and report both medians and their ratio.
        #[arg(long)]
        compare_scalar: bool,
        #[arg(long)]
        json: bool,
    },
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn report(value: serde_json::Value, as_json: bool) -> Result<(), ExitError> {
    let text = if as_json {
        pretty(&value)
    } else {
        let mut s = String::new();
        if let serde_json::Value::Object(m) = &value {
            for (k, v) in m {
                s.push_str(&format!("{k:<28} {v}\n"));
            }
        }
        s
    };
    write_out(None, &mut |w| w.write_all(text.as_bytes()))
}

pub fn execute(command: BenchCommand) -> Result<(), ExitError> {
    let threads = rayon::current_num_threads();
    match command {
        BenchCommand::Forward {
            chain,
            steps,
            repeats,
            export,
            json: as_json,
        } => {
            let started = Instant::now();
            let synthetic = SyntheticChain::generate(chain.spec())
                .map_err(|e| ExitError::Failure(e.to_string()))?;
            let generated = started.elapsed().as_secs_f64();
            let c = synthetic
                .chain()
                .map_err(|e| ExitError::Failure(e.to_string()))?;
            let p0 = synthetic.uniform();
            let mut p = p0.clone();
            let mut next = vec![0.0; p.len()];
            // The first step builds the predecessor lists; it is not timed.
            c.forward_step(&p, &mut next);
            let mut times = Vec::with_capacity(repeats);
            let mut absorbed = 0.0;
            for _ in 0..repeats.max(1) {
                p.clone_from(&p0);
                let t = Instant::now();
                for _ in 0..steps {
                    c.forward_step(&p, &mut next);
                    std::mem::swap(&mut p, &mut next);
                }
                times.push(t.elapsed().as_secs_f64());
                if interrupted() {
                    return Err(ExitError::Interrupted);
                }
                absorbed = (0..p.len())
                    .filter(|&s| c.in_top_event(s, 0))
                    .map(|s| p[s])
                    .sum();
            }
            // Counted from the rows: a map assembled from parts has no build statistics.
            let transitions: u64 = (0..synthetic.map.configs())
                .map(|n| {
                    let rows = synthetic
                        .map
                        .config_rows(ccmt_engine::space::ConfigId(n as u32));
                    rows.entries() as u64
                })
                .sum();
            let seconds = median(times.clone());
            if let Some(path) = &export {
                let every: Vec<ccmt_engine::space::Cell> =
                    (0..c.state_count()).map(|s| c.cell(s)).collect();
                let exported = ccmt_engine::export::ExportedChain::new(&c, &every, 0);
                ccmt_engine::fsutil::write_atomic_with(path, |w| {
                    ccmt_engine::export::umb::write(&exported, "synthetic chain", w)
                })
                .map_err(|e| ExitError::Failure(format!("cannot write {}: {e}", path.display())))?;
            }
            report(
                json!({
                    "benchmark": "forward",
                    "states": synthetic.map.state_count(),
                    "transitions": transitions,
                    "shuffled": chain.shuffle,
                    "steps": steps,
                    "threads": threads,
                    "repeats": repeats,
                    "seconds_median": seconds,
                    "seconds_min": times.iter().copied().fold(f64::INFINITY, f64::min),
                    "nonzeros_per_second": transitions as f64 * steps as f64 / seconds,
                    "bytes_per_transition": synthetic.map.rows_bytes() as f64 / transitions as f64,
                    "p_top_event": absorbed,
                    "generate_seconds": generated,
                }),
                as_json,
            )
        }
        BenchCommand::Bpa {
            chain,
            scenario,
            depth,
            truncation,
            node_cap,
            repeats,
            reuse_arena,
            json: as_json,
        } => {
            let truncation = Truncation::by_path(truncation)
                .map_err(|e| ExitError::Input(format!("--truncation {e}")))?;
            let params = BpaParams {
                event: 0,
                depth,
                truncation,
                node_cap,
            };
            let run = |c: &Chain<'_>, label: String| -> Result<serde_json::Value, ExitError> {
                // Warm up: the predecessor lists are built on first use, once per chain.
                let warm = Instant::now();
                let _ = bpa::search(c, BpaParams { depth: 1, ..params }, None);
                let lists_seconds = warm.elapsed().as_secs_f64();
                let mut times = Vec::new();
                let mut last: Option<bpa::Tree> = None;
                let mut arena = bpa::Arena::default();
                for _ in 0..repeats.max(1) {
                    if let Some(tree) = last.take().filter(|_| reuse_arena) {
                        arena.recycle(tree);
                    }
                    // The previous tree is dropped (or recycled) outside the timing.
                    let t = Instant::now();
                    let tree = bpa::search_in(c, params, None, Some(&INTERRUPTED), &mut arena);
                    times.push(t.elapsed().as_secs_f64());
                    if interrupted() {
                        return Err(ExitError::Interrupted);
                    }
                    last = Some(tree);
                }
                let tree = last.expect("at least one run");
                let seconds = median(times);
                Ok(json!({
                    "benchmark": "bpa",
                    "chain": label,
                    "depth": depth,
                    "truncation": truncation.threshold(),
                    "nodes": tree.nodes.len(),
                    "complete": tree.is_complete(),
                    "edges_examined": tree.edges_examined,
                    "seconds_median": seconds,
                    "edges_per_second": tree.edges_examined as f64 / seconds,
                    "nodes_per_second": tree.nodes.len() as f64 / seconds,
                    "bytes_per_node": std::mem::size_of::<ccmt_engine::bpa::Node>(),
                    "coverage": tree.coverage.fraction(),
                    "reuse_arena": reuse_arena,
                    "predecessor_lists_seconds": lists_seconds,
                    "ranked_list_bytes": c.ranked_predecessors().bytes(),
                }))
            };
            let value = match &scenario {
                Some(path) => {
                    let model = ccmt_engine::model::load(path)?;
                    let map = build_map(&model.map_request(), &BuildControl::default(), None)
                        .map_err(|e| ExitError::Failure(e.to_string()))?;
                    let c = model
                        .chain(&map)
                        .map_err(|e| ExitError::Failure(e.to_string()))?;
                    run(&c, path.display().to_string())?
                }
                None => {
                    let synthetic = SyntheticChain::generate(chain.spec())
                        .map_err(|e| ExitError::Failure(e.to_string()))?;
                    let c = synthetic
                        .chain()
                        .map_err(|e| ExitError::Failure(e.to_string()))?;
                    run(
                        &c,
                        format!("synthetic, {} states", synthetic.map.state_count()),
                    )?
                }
            };
            report(value, as_json)
        }
        BenchCommand::Uncertainty {
            scenario,
            samples,
            sequences,
            repeats,
            json: as_json,
        } => {
            use ccmt_engine::uncertainty::UncertaintyRequest;
            let model = ccmt_engine::model::load(&scenario)?;
            let map = build_map(&model.map_request(), &BuildControl::default(), None)
                .map_err(|e| ExitError::Failure(e.to_string()))?;
            let a = model.analysis;
            let pipeline = Pipeline::new(&model, &map, model.bpa_params(0), a.mission_steps)
                .map_err(|e| ExitError::Failure(e.to_string()))?;
            let tree = pipeline.search(None);
            let weights = pipeline
                .weigh(&tree, None)
                .map_err(|e| ExitError::Failure(e.to_string()))?;
            let nodes: Vec<u32> = tree
                .ranked_by(&weights.node)
                .into_iter()
                .take(sequences)
                .collect();
            let request = UncertaintyRequest {
                samples,
                seed: 1,
                mission_steps: a.mission_steps,
                nodes: &nodes,
                curve_steps: 0,
            };
            let mut times = Vec::new();
            for _ in 0..repeats.max(1) {
                let started = Instant::now();
                pipeline
                    .uncertainty(&tree, &request, Some(&INTERRUPTED), None)
                    .map_err(|e| ExitError::Failure(e.to_string()))?;
                if interrupted() {
                    return Err(ExitError::Interrupted);
                }
                times.push(started.elapsed().as_secs_f64());
            }
            let seconds = median(times);
            report(
                json!({
                    "benchmark": "uncertainty",
                    "scenario": model.name,
                    "threads": threads,
                    "repeats": repeats,
                    "samples": samples,
                    "sequences": nodes.len(),
                    "mission_steps": a.mission_steps,
                    "chain_states": pipeline.chain.state_count(),
                    "seconds_median": seconds,
                    "samples_per_second": samples as f64 / seconds,
                }),
                as_json,
            )
        }
        BenchCommand::Decompose {
            scenario,
            repeats,
            windows,
            json: as_json,
        } => report(
            super::bench_decompose::run(&scenario, repeats, windows)?,
            as_json,
        ),
        BenchCommand::Scenarios {
            scenario,
            repeats,
            sequences,
            json: as_json,
        } => report(
            super::bench_scenarios::run(&scenario, repeats, sequences)?,
            as_json,
        ),
        BenchCommand::Map {
            scenario,
            repeats,
            after_edit: Some(edit),
            scalar: _,
            compare_scalar: _,
            json: as_json,
        } => report(super::bench_edit::run(&scenario, &edit, repeats)?, as_json),
        BenchCommand::Map {
            scenario,
            repeats,
            after_edit: None,
            scalar,
            compare_scalar,
            json: as_json,
        } => {
            let model = ccmt_engine::model::load(&scenario)?;
            let build = |batched: bool| -> Result<ccmt_engine::map::Map, ExitError> {
                let stepping = if batched {
                    Stepping::Batched
                } else {
                    Stepping::PointByPoint
                };
                let built = build_map(
                    &model.map_request(),
                    &BuildControl {
                        cancel: Some(&INTERRUPTED),
                        stepping,
                        ..Default::default()
                    },
                    None,
                );
                built.map_err(|e| match e {
                    ccmt_engine::map::MapError::Cancelled => ExitError::Interrupted,
                    e => ExitError::Failure(e.to_string()),
                })
            };
            let paths: &[bool] = if compare_scalar {
                &[false, true]
            } else if scalar {
                &[false]
            } else {
                &[true]
            };
            let mut times = vec![Vec::new(); paths.len()];
            let mut stats = None;
            for _ in 0..repeats.max(1) {
                let mut maps = Vec::with_capacity(paths.len());
                for (k, &batched) in paths.iter().enumerate() {
                    let map = build(batched)?;
                    times[k].push(map.stats.seconds);
                    stats = Some(map.stats.clone());
                    maps.push(map);
                }
                // Both paths must give the same map (their timings aside).
                for map in &mut maps {
                    map.stats = Default::default();
                }
                if maps.windows(2).any(|w| w[0] != w[1]) {
                    return Err(ExitError::Failure(
                        "the scalar and the batched path gave different maps".to_string(),
                    ));
                }
            }
            let stats = stats.expect("at least one build");
            let steps_per_sample = model.system.steps_per_sample(model.dt);
            let figures = |seconds: f64| {
                json!({
                    "seconds_median": seconds,
                    "samples_per_second": stats.samples as f64 / seconds,
                    "integrator_steps_per_second": steps_per_sample.map(|n| n as f64 * stats.samples as f64 / seconds),
                })
            };
            let medians: Vec<f64> = times.into_iter().map(median).collect();
            let mut value = json!({
                "benchmark": "map",
                "scenario": model.name,
                "threads": threads,
                "repeats": repeats,
                "path": if compare_scalar { "both" } else if scalar { "scalar" } else { "lanes" },
                "cells_mapped": stats.cells_mapped,
                "samples": stats.samples,
                "integrator_steps_per_sample": steps_per_sample,
                "stepping_share": stats.step_seconds / (stats.seconds * threads as f64),
            });
            let fields = value.as_object_mut().expect("an object");
            if compare_scalar {
                fields.insert("scalar".into(), figures(medians[0]));
                fields.insert("lanes".into(), figures(medians[1]));
                fields.insert("speedup".into(), json!(medians[0] / medians[1]));
            } else if let serde_json::Value::Object(f) = figures(medians[0]) {
                fields.extend(f);
            }
            report(value, as_json)
        }
    }
}
