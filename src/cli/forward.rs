//! `ccmt forward`: forward evolution from the initial distribution, the probability in each
//! Top Event and sink by step, as text, JSON or CSV.

use ccmt_engine::model;
use ccmt_engine::model::Model;
use ccmt_engine::montecarlo::{
    Simulation, SimulationControl, SimulationError, SimulationRequest, Start, simulate,
};
use ccmt_engine::report::{self, forward::ContinuousCurve, forward::ForwardContext};
use ccmt_engine::scenario::ParsedScenario;

use super::limits;
use super::output::{pretty, write_out};
use super::{ConfirmArgs, ForwardArgs, Globals, TableFormat, chain_of, maps, top_event_index};
use crate::exit::ExitError;
use crate::interrupt::{INTERRUPTED, interrupted};

pub fn execute(args: ForwardArgs, globals: &Globals) -> Result<(), ExitError> {
    let ForwardArgs {
        scenario,
        steps,
        every,
        top_event,
        format,
        output,
        confirm,
    } = args;
    let (parsed, model) = model::load_parsed(&scenario)?;
    let selected = match top_event.as_deref() {
        None => 0,
        Some(name) => top_event_index(&model, name)?,
    };
    // Every step's probabilities are kept until the table is written.
    let per_step = size_of::<ccmt_engine::markov::ForwardStep>()
        + 8 * (model.top_events.len() + model.space.sink_count() as usize);
    let kept = limits::product("--steps", &[steps as u64, 1 + per_step as u64])?;
    limits::check_memory(&format!("--steps {steps}"), kept)?;
    let (map, _) = maps::map_for(&model, globals)?;
    let chain = chain_of(&model, &map)?;
    // A step visits every transition of the chain once, at about a nanosecond each.
    let transitions = map.stats.transitions.max(map.state_count() as u64);
    let visits = limits::product("--steps", &[steps as u64, transitions])?;
    limits::check_time(&format!("--steps {steps}"), visits as f64 * 1e-9)?;
    let evolution = chain.forward_until(&model.initial, steps, Some(&INTERRUPTED));
    if interrupted() {
        return Err(ExitError::Interrupted);
    }
    let last = evolution.last().map_or(0, |s| s.k);
    let evolution: Vec<_> = evolution
        .into_iter()
        .filter(|s| (s.k as u64).is_multiple_of(every) || s.k == last)
        .collect();
    let simulated = match confirm.confirm {
        None => None,
        Some(runs) => Some(simulate_curve(&parsed, &model, runs, steps, &confirm)?),
    };
    let continuous = simulated.as_ref().map(|(sim, bias)| {
        let by_step = &sim.top_events[selected].by_step;
        let chain_last = evolution.last().map_or(0.0, |s| s.top_events[selected]);
        let mc_last = by_step.get(last).copied();
        let warning = mc_last.and_then(|e| {
            let high = if e.hits == 0 { e.high * sim.max_weight.max(1.0) } else { e.high };
            (chain_last > confirm.confirm_factor * high).then(|| {
                format!(
                    "the chain's P({}) by step {last} is {} but the continuous system's is at most {} (95%): more than {}× above it; the partition is too coarse; refine it with `ccmt refine {} -o refined.toml`",
                    model.top_events[selected].name,
                    report::fmt_probability(chain_last),
                    report::fmt_probability(high),
                    report::fmt_number(confirm.confirm_factor),
                    scenario.display()
                )
            })
        });
        ContinuousCurve {
            runs: sim.runs,
            bias: *bias,
            factor: confirm.confirm_factor,
            by_step,
            warning,
        }
    });
    if let Some(w) = continuous.as_ref().and_then(|c| c.warning.as_ref())
        && !globals.quiet
    {
        eprintln!("warning: {w}");
    }
    let ctx = ForwardContext {
        scenario: &model.name,
        top_events: model.top_events.iter().map(|t| t.name.clone()).collect(),
        selected,
        sink_names: chain.sink_names(),
        dt: model.dt_in_unit(),
        unit: model.time_unit.symbol(),
        steps: &evolution,
        continuous,
    };
    let text = match format {
        TableFormat::Text => report::forward::text(&ctx),
        TableFormat::Json => pretty(&report::forward::json(&ctx)),
        TableFormat::Csv => report::forward::csv(&ctx)
            .map_err(|e| ExitError::Failure(format!("cannot write CSV: {e}")))?,
    };
    write_out(output.as_deref(), &mut |w| w.write_all(text.as_bytes()))
}

/// Monte Carlo of the continuous system from the scenario's initial state over `steps`, and
/// the failure bias it used.
fn simulate_curve(
    parsed: &ParsedScenario,
    model: &Model,
    runs: u64,
    steps: usize,
    args: &ConfirmArgs,
) -> Result<(Simulation, f64), ExitError> {
    let bias = match args.confirm_bias {
        None => ccmt_engine::confirm::default_bias(model, steps),
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => {
            return Err(ExitError::Input(format!(
                "--confirm-bias {f} must be a number > 0 (1: plain sampling)"
            )));
        }
    };
    limits::check_steps_of_work(&format!("--confirm {runs}"), model, &[runs, steps as u64])?;
    let start = Start::from_scenario(parsed, model);
    let request = SimulationRequest {
        model,
        start: &start,
        runs,
        seed: args.confirm_seed,
        steps,
        bias,
        checks_per_step: 1,
    };
    let control = SimulationControl {
        cancel: Some(&INTERRUPTED),
        progress: None,
    };
    simulate(&request, &control)
        .map(|sim| (sim, bias))
        .map_err(|e| match e {
            SimulationError::Cancelled => ExitError::Interrupted,
            SimulationError::NoRuns => {
                ExitError::Input("--confirm: the number of runs must be at least 1".into())
            }
            e => ExitError::Input(format!("--confirm: {e}")),
        })
}
