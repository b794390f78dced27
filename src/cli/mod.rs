//! The headless command line: `check`, `map`, `merge`, `run`, `forward`, `export`, `simulate`,
//! `refine`, `slurm` and `bench`, for scripts and tests. A thin front end over the engine:
//! parse arguments, call the engine, render a report. Exit status 0 on success, 2 for invalid
//! input, 1 for any other failure, 130 when interrupted.

mod args;
mod bench;
mod bench_decompose;
mod bench_edit;
mod bench_scenarios;
mod export;
mod forward;
pub mod limits;
mod maps;
mod output;
mod refine;
mod run;
mod scenarios;
mod shard;
mod simulate;
mod slurm;

pub use args::{
    AnalysisArgs, Cli, Command, ConfirmArgs, ExportFormat, ForwardArgs, Globals, Headless,
    MapFormat, RankBy, RefineArgs, RunArgs, RunFormat, ScenariosArgs, SlurmArgs, TableFormat,
};

use ccmt_engine::map::Map;
use ccmt_engine::markov::Chain;
use ccmt_engine::model::{self, Model};
use ccmt_engine::report;

use crate::exit::ExitError;
use output::{pretty, write_out};

/// Runs a headless command on `threads` map-building threads (default: one per core). Output
/// goes to stdout; progress and warnings to stderr.
pub fn run(command: Headless, globals: &Globals, threads: Option<usize>) -> Result<(), ExitError> {
    let pool = match threads {
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| ExitError::Failure(format!("cannot start {n} threads: {e}")))?,
        ),
        None => None,
    };
    let work = || execute(command, globals);
    match pool {
        Some(pool) => pool.install(work),
        None => work(),
    }
}

/// Runs a headless command: computes, then writes its report (only once the work is done, so
/// an interrupted run writes nothing).
fn execute(command: Headless, globals: &Globals) -> Result<(), ExitError> {
    match command {
        Headless::Simulate(args) => simulate::execute(args, globals.progress),
        Headless::Bench { what } => bench::execute(what),
        Headless::Check { scenario } => {
            let model = model::load(&scenario)?;
            write_out(None, &mut |w| {
                w.write_all(report::check::text(&model).as_bytes())
            })
        }
        Headless::Map {
            scenario,
            format,
            shard: Some(shard),
            output,
        } => shard::map_shard(&scenario, &shard, output.as_deref(), format),
        Headless::Map {
            scenario, format, ..
        } => {
            let model = model::load(&scenario)?;
            let (map, cached) = maps::map_for(&model, globals)?;
            let text = match format {
                MapFormat::Text => report::map::text(&model, &map, cached),
                MapFormat::Json => pretty(&report::map::json(&model, &map, cached)),
            };
            write_out(None, &mut |w| w.write_all(text.as_bytes()))
        }
        Headless::Run(args) => run::execute(args, globals),
        Headless::Scenarios(args) => scenarios::execute(args, globals),
        Headless::Refine(args) => refine::execute(args, globals),
        Headless::Export {
            scenario,
            format,
            output,
            top_event,
        } => export::execute(&scenario, format, &output, top_event.as_deref(), globals),
        Headless::Forward(args) => forward::execute(args, globals),
        Headless::Merge {
            dir,
            scenario,
            format,
        } => shard::merge(&dir, scenario.as_deref(), format, globals),
        Headless::Slurm(args) => slurm::execute(args, globals),
    }
}

/// The index of the Top Event `--top-event` names.
fn top_event_index(model: &Model, name: &str) -> Result<usize, ExitError> {
    model.top_event_index(name).ok_or_else(|| {
        let names: Vec<String> = model
            .top_events
            .iter()
            .map(|t| format!("`{}`", t.name))
            .collect();
        ExitError::Input(format!(
            "--top-event: the scenario has no Top Event named `{name}` (valid: {})",
            names.join(", ")
        ))
    })
}

/// The chain of a model on its map.
fn chain_of<'a>(model: &'a Model, map: &'a Map) -> Result<Chain<'a>, ExitError> {
    model
        .chain(map)
        .map_err(|e| ExitError::Failure(e.to_string()))
}
