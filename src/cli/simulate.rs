//! `ccmt simulate`: Monte Carlo trajectories of the continuous system, the independent check of
//! the chain's probabilities. Arguments, the run on the library, the report.

use std::path::PathBuf;
use std::time::Duration;

use clap::ValueEnum;

use super::output::{pretty, write_out};
use crate::exit::ExitError;
use crate::interrupt::{INTERRUPTED, interrupted};
use ccmt_engine::model::Model;
use ccmt_engine::montecarlo::{self, SimulationControl, SimulationError, SimulationRequest, Start};
use ccmt_engine::report::simulate::{SimulateContext, json, text};
use ccmt_engine::scenario;
use ccmt_engine::scenario::de::parse_expression;

#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    pub scenario: PathBuf,
    /// Number of runs (trajectories).
    #[arg(long, value_name = "N")]
    pub runs: u64,
    /// Seed of the runs' random streams: the same seed gives the same figures on any thread count.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Horizon in the scenario's time unit, a number or a fraction like "8/3", rounded up to
    /// whole steps (default: analysis.depth steps).
    #[arg(long, value_name = "T")]
    pub horizon: Option<String>,
    /// Failure bias: multiply every component transition probability or rate by F and weight
    /// each run by its likelihood ratio (default: 1, plain sampling).
    #[arg(long, value_name = "F")]
    pub bias: Option<f64>,
    /// Start uniformly inside this cell, a full 1-based vector such as "[4 1 1 100 1 1 1]"
    /// (default: the scenario's initial state).
    #[arg(long, value_name = "CELL")]
    pub start_cell: Option<String>,
    /// Checks of the state per step, equally spaced (1: at the boundary only); every component
    /// change is checked besides.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub checks_per_step: u32,
    /// Report every N-th step and the last (default: every step in JSON, about ten rows in text).
    #[arg(long, value_name = "N")]
    pub every: Option<usize>,
    #[arg(long, value_enum, default_value_t = SimulateFormat::Text)]
    pub format: SimulateFormat,
    /// Write the report to this file (atomically) instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SimulateFormat {
    Text,
    Json,
}

/// The horizon in whole steps: `T / dt` rounded up (a hair of rounding is forgiven).
fn horizon_steps(model: &Model, horizon: Option<&str>) -> Result<usize, ExitError> {
    let Some(text) = horizon else {
        return Ok(model.analysis.depth);
    };
    let t = parse_expression(text).map_err(|e| ExitError::Input(format!("--horizon: {e}")))?;
    if !(t.is_finite() && t > 0.0) {
        return Err(ExitError::Input(format!(
            "--horizon {t} must be a time > 0 in the scenario's unit ({})",
            model.time_unit.symbol()
        )));
    }
    let steps = (t / model.dt_in_unit() * (1.0 - 1e-12)).ceil();
    if steps > f64::from(u32::MAX - 1) {
        return Err(ExitError::Input(format!(
            "--horizon {t} is {steps} steps of {} {}; at most {} steps are allowed",
            model.dt_in_unit(),
            model.time_unit.symbol(),
            u32::MAX - 1
        )));
    }
    Ok(steps.max(1.0) as usize)
}

pub fn execute(args: SimulateArgs, progress: bool) -> Result<(), ExitError> {
    let text_in = scenario::read_text(&args.scenario)?;
    let base = args
        .scenario
        .parent()
        .unwrap_or(std::path::Path::new("."))
        .to_path_buf();
    let parsed = scenario::parse(&args.scenario.display().to_string(), &text_in, &base)?;
    let model = Model::from_parsed(&parsed)?;
    if args.runs == 0 {
        return Err(ExitError::Input("--runs must be at least 1".into()));
    }
    if args.checks_per_step == 0 {
        return Err(ExitError::Input(
            "--checks-per-step must be at least 1".into(),
        ));
    }
    let steps = horizon_steps(&model, args.horizon.as_deref())?;
    super::limits::check_steps_of_work(
        &format!("--runs {}", args.runs),
        &model,
        &[args.runs, steps as u64, u64::from(args.checks_per_step)],
    )?;
    let start = match &args.start_cell {
        None => Start::from_scenario(&parsed, &model),
        Some(vector) => {
            let cell = model
                .space
                .parse_vector(vector)
                .map_err(|e| ExitError::Input(format!("--start-cell: {e}")))?;
            Start::cell(&model, cell).map_err(|e| ExitError::Input(format!("--start-cell: {e}")))?
        }
    };
    let bias = args.bias.unwrap_or(1.0);
    let bar = progress.then(|| {
        let bar = indicatif::ProgressBar::new(args.runs);
        bar.enable_steady_tick(Duration::from_millis(100));
        bar.set_message("simulating…");
        bar
    });
    let report = |n: u64| {
        if let Some(bar) = &bar {
            bar.set_position(n);
            bar.set_message(format!("simulating: {n} of {} runs", args.runs));
        }
    };
    let request = SimulationRequest {
        model: &model,
        start: &start,
        runs: args.runs,
        seed: args.seed,
        steps,
        bias,
        checks_per_step: args.checks_per_step,
    };
    let control = SimulationControl {
        cancel: Some(&INTERRUPTED),
        progress: Some(&report),
    };
    let result = montecarlo::simulate(&request, &control);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let simulation = result.map_err(|e| match e {
        SimulationError::Cancelled => ExitError::Interrupted,
        SimulationError::Bias(e) => ExitError::Input(format!("--bias: {e}")),
        e => ExitError::Input(e.to_string()),
    })?;
    if interrupted() {
        return Err(ExitError::Interrupted);
    }
    let every = args.every.unwrap_or(match args.format {
        SimulateFormat::Json => 1,
        SimulateFormat::Text => steps.div_ceil(10).max(1),
    });
    if every == 0 {
        return Err(ExitError::Input("--every must be at least 1".into()));
    }
    let ctx = SimulateContext {
        scenario: &model.name,
        system: &model.system_kind,
        start_cell: args
            .start_cell
            .as_ref()
            .map(|_| model.space.vector(start.entries[0].cell).to_string()),
        dt: model.dt_in_unit(),
        unit: model.time_unit.symbol(),
        every,
        simulation: &simulation,
    };
    let out = match args.format {
        SimulateFormat::Text => text(&ctx),
        SimulateFormat::Json => pretty(&json(&ctx)),
    };
    write_out(args.output.as_deref(), &mut |w| w.write_all(out.as_bytes()))
}
