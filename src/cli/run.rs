//! `ccmt run`: the map, the BPA from the Top Event, the weights of its sequences from the
//! initial state, and the report of the ranked sequences and the tree as text, JSON, CSV or
//! DOT.

use ccmt_engine::analysis::Pipeline;
use ccmt_engine::bpa::{self, BpaParams};
use ccmt_engine::classes::{ClassError, MemberSettings};
use ccmt_engine::confirm::{self, ConfirmError, ConfirmRequest, ConfirmResult};
use ccmt_engine::decompose::DecomposeError;
use ccmt_engine::importance::ImportanceError;
use ccmt_engine::model::{self, Model, Span, check_depth, check_mission, check_truncation_rule};
use ccmt_engine::montecarlo::Start;
use ccmt_engine::report::{self, Confirmed, Rank, RunContext, SequenceFilter};
use ccmt_engine::truncation::Truncation;
use ccmt_engine::uncertainty::{UncertaintyError, UncertaintyRequest};
use ccmt_engine::weight::{WeightError, Weights};

/// The most sequences whose weights an uncertainty run samples.
const MAX_SAMPLED_SEQUENCES: usize = 1000;
/// The most sequences a confirmation checks (each has runs of its own from its first cell).
const MAX_CONFIRMED_SEQUENCES: usize = 100;

use super::output::write_out;
use super::{
    AnalysisArgs, ConfirmArgs, Globals, RankBy, RunArgs, RunFormat, maps, top_event_index,
};
use crate::exit::ExitError;
use crate::interrupt::{INTERRUPTED, interrupted};

pub fn execute(args: RunArgs, globals: &Globals) -> Result<(), ExitError> {
    let (parsed, model) = model::load_parsed(&args.scenario)?;
    let params = bpa_params(&model, &args.analysis)?;
    let mission = mission_steps(&model, args.mission_time.as_deref())?;
    let filter = sequence_filter(&model, args.with_events, &args.start_config)?;
    let (map, _) = maps::map_for(&model, globals)?;
    let pipeline = Pipeline::new(&model, &map, params, mission)
        .map_err(|e| ExitError::Failure(e.to_string()))?;
    let tree = pipeline.search(Some(&INTERRUPTED));
    if interrupted() {
        return Err(ExitError::Interrupted);
    }
    let weights = pipeline
        .weigh(&tree, Some(&INTERRUPTED))
        .map_err(|e| match e {
            WeightError::Cancelled => ExitError::Interrupted,
            e => ExitError::Failure(e.to_string()),
        })?;
    let rank = match args.rank {
        RankBy::Weight => Rank::Weight,
        RankBy::Path => Rank::Path,
    };
    let importance = if args.no_importance {
        None
    } else {
        let table = pipeline
            .importance(Some(&INTERRUPTED))
            .map_err(|e| match e {
                ImportanceError::Cancelled => ExitError::Interrupted,
                e => ExitError::Failure(e.to_string()),
            })?;
        Some(table)
    };
    let top = args.top.unwrap_or(if args.format == RunFormat::Text {
        25
    } else {
        0
    });
    // The report's sequences, in its order: ranked, then filtered (what `RunContext::listed`
    // gives), of which the uncertainty and the confirmation take the first ones.
    let listed = |most: usize| -> Vec<u32> {
        report::ranked_nodes(&tree, &weights, rank)
            .into_iter()
            .filter(|&n| filter.accepts(&pipeline.chain, &tree, n))
            .take(if top == 0 { most } else { top.min(most) })
            .collect()
    };
    let uncertainty = match args.uncertainty {
        None => None,
        Some(samples) => {
            let sampled = listed(MAX_SAMPLED_SEQUENCES);
            // Each sample keeps a weight per listed sequence and the total.
            let kept = super::limits::product(
                "--uncertainty",
                &[samples as u64, sampled.len() as u64 + 1, 8],
            )?;
            super::limits::check_memory(&format!("--uncertainty {samples}"), kept)?;
            let request = UncertaintyRequest {
                samples,
                seed: args.seed,
                mission_steps: mission,
                nodes: &sampled,
                curve_steps: 0,
            };
            let result = pipeline
                .uncertainty(&tree, &request, Some(&INTERRUPTED), None)
                .map_err(|e| match e {
                    UncertaintyError::Cancelled => ExitError::Interrupted,
                    UncertaintyError::NothingUncertain | UncertaintyError::NoSamples => {
                        ExitError::Input(format!("--uncertainty: {e}"))
                    }
                    e => ExitError::Failure(e.to_string()),
                })?;
            Some(result)
        }
    };
    let confirmed = match args.confirm.confirm {
        None => None,
        Some(runs) => {
            let nodes = listed(MAX_CONFIRMED_SEQUENCES);
            let start = Start::from_scenario(&parsed, &model);
            let result = confirm_sequences(
                &pipeline,
                &tree,
                &weights,
                &nodes,
                &start,
                runs,
                &args.confirm,
                globals,
            )?;
            let listed_weights: Vec<f64> =
                nodes.iter().map(|&n| weights.node[n as usize]).collect();
            let share = result.artifact_share(&listed_weights);
            Some((result, share))
        }
    };
    let refine_hint = format!("ccmt refine {} -o refined.toml", args.scenario.display());
    let confirmed = confirmed.as_ref().map(|(result, share)| Confirmed {
        result,
        artifact_share: *share,
        warn_above: args.confirm.confirm_warn,
        refine_hint: refine_hint.clone(),
    });
    if let Some(warning) = confirmed.as_ref().and_then(Confirmed::warning)
        && !globals.quiet
    {
        eprintln!("warning: {warning}");
    }
    let scenarios = if args.no_scenarios {
        None
    } else {
        let members = MemberSettings {
            per_class: 3,
            classes: 5,
            ..MemberSettings::default()
        };
        Some(
            pipeline
                .classes(Some(members), Some(&INTERRUPTED))
                .map_err(|e| match e {
                    ClassError::Cancelled | ClassError::Decompose(DecomposeError::Cancelled) => {
                        ExitError::Interrupted
                    }
                    e => ExitError::Failure(format!(
                        "the scenario classes: {e}; --no-scenarios leaves them out"
                    )),
                })?,
        )
    };
    let ctx = RunContext {
        scenarios: scenarios.as_ref(),
        model: &model,
        chain: &pipeline.chain,
        tree: &tree,
        weights: &weights,
        rank,
        filter: &filter,
        importance: importance.as_ref(),
        uncertainty: uncertainty.as_ref(),
        confirmation: confirmed.as_ref(),
        top,
        tree_nodes: args.tree_nodes,
    };
    let format = match args.format {
        RunFormat::Text => report::RunFormat::Text,
        RunFormat::Json => report::RunFormat::Json,
        RunFormat::Csv => report::RunFormat::Csv,
        RunFormat::Dot => report::RunFormat::Dot,
    };
    if format == report::RunFormat::Json && !globals.quiet {
        let bytes = report::json::estimated_bytes(&ctx);
        if bytes >= LARGE_REPORT_BYTES {
            eprintln!(
                "writing a JSON report of about {:.1} MB ({} tree nodes)",
                bytes as f64 / 1e6,
                tree.nodes.len()
            );
        }
    }
    write_out(args.output.as_deref(), &mut |w| {
        report::write_run(&ctx, format, w)
    })?;
    match &tree.stop {
        None => Ok(()),
        Some(stop) => Err(ExitError::Failure(format!(
            "{stop}; the report holds what was found"
        ))),
    }
}

/// A JSON report at least this large says so on standard error before it is written.
const LARGE_REPORT_BYTES: u64 = 16_000_000;

/// The scenario's analysis settings with the command line's overrides, checked by the same
/// functions that check the scenario's own.
fn bpa_params(model: &Model, args: &AnalysisArgs) -> Result<BpaParams, ExitError> {
    let a = model.analysis;
    let depth = match args.depth {
        None => a.depth,
        Some(d) => check_depth(d).map_err(|e| ExitError::Input(format!("--depth {e}")))?,
    };
    let rule = match &args.truncate_by {
        None => a.truncation.rule(),
        Some(name) => check_truncation_rule(name)
            .map_err(|e| ExitError::Input(format!("--truncate-by {e}")))?,
    };
    let threshold = args.truncation.unwrap_or(a.truncation.threshold());
    let truncation = Truncation::new(rule, threshold)
        .map_err(|e| ExitError::Input(format!("--truncation {e}")))?;
    let node_cap = match args.node_cap {
        None => a.node_cap,
        Some(0) => return Err(ExitError::Input("--node-cap must be at least 1".into())),
        Some(n) => n,
    };
    // The tree of the search and, beside it, the weight of every node and the ranking.
    let per_node = (size_of::<bpa::Node>() + 3 * size_of::<f64>() + size_of::<u32>()) as u64;
    super::limits::check_memory(
        &format!("a search tree of up to {node_cap} nodes (--node-cap or analysis.node_cap)"),
        node_cap.saturating_mul(per_node),
    )?;
    let event = match &args.top_event {
        None => 0,
        Some(name) => top_event_index(model, name)?,
    };
    Ok(BpaParams {
        event,
        depth,
        truncation,
        node_cap,
    })
}

/// The mission time in steps: `--mission-time`, else the scenario's.
pub(super) fn mission_steps(model: &Model, given: Option<&str>) -> Result<usize, ExitError> {
    let Some(text) = given else {
        return Ok(model.analysis.mission_steps);
    };
    let span = Span::parse(text).map_err(|e| ExitError::Input(format!("--mission-time: {e}")))?;
    check_mission(span, model.dt, model.time_unit)
        .map_err(|e| ExitError::Input(format!("--mission-time {e}")))
}

/// `--with-events` and `--start-config NAME=STATE`, checked against the scenario's components.
fn sequence_filter(
    model: &Model,
    with_events: bool,
    start_config: &[String],
) -> Result<SequenceFilter, ExitError> {
    let components = &model.space.components;
    let names = |list: &mut dyn Iterator<Item = &String>| -> String {
        list.map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut filter = SequenceFilter {
        with_events,
        start_config: Vec::new(),
    };
    for given in start_config {
        let Some((name, state)) = given.split_once('=') else {
            return Err(ExitError::Input(format!(
                "--start-config `{given}`: give NAME=STATE, e.g. {}",
                components
                    .first()
                    .map_or("brake=Normal".to_string(), |c| format!(
                        "{}={}",
                        c.name, c.values[0]
                    ))
            )));
        };
        let (name, state) = (name.trim(), state.trim());
        let Some(m) = components.iter().position(|c| c.name == name) else {
            return Err(ExitError::Input(format!(
                "--start-config: the scenario has no component named `{name}` (valid: {})",
                names(&mut components.iter().map(|c| &c.name))
            )));
        };
        let Some(s) = components[m].index_of(state) else {
            return Err(ExitError::Input(format!(
                "--start-config: component `{name}` has no state `{state}` (valid: {})",
                names(&mut components[m].values.iter())
            )));
        };
        filter.start_config.push((m, s));
    }
    Ok(filter)
}

/// The confirmation of `nodes` by the continuous system, with a progress line on stderr.
#[allow(clippy::too_many_arguments)] // the parts of one run that the confirmation reads
fn confirm_sequences(
    pipeline: &Pipeline<'_>,
    tree: &ccmt_engine::bpa::Tree,
    weights: &Weights,
    nodes: &[u32],
    start: &Start,
    runs: u64,
    args: &ConfirmArgs,
    globals: &Globals,
) -> Result<ConfirmResult, ExitError> {
    let (model, mission) = (pipeline.model, pipeline.mission_steps);
    let bias = match args.confirm_bias {
        None => confirm::default_bias(model, mission),
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => {
            return Err(ExitError::Input(format!(
                "--confirm-bias {f} must be a number > 0 (1: plain sampling)"
            )));
        }
    };
    super::limits::check_steps_of_work(
        &format!("--confirm {runs}"),
        model,
        &[runs, nodes.len() as u64 + 1, mission as u64],
    )?;
    let request = ConfirmRequest {
        runs,
        seed: args.confirm_seed,
        bias,
        factor: args.confirm_factor,
        min_hits: args.confirm_min_hits,
        mission_steps: mission,
        nodes,
        missed: 10,
        start,
    };
    let bar = globals.progress.then(|| {
        let bar = indicatif::ProgressBar::new(runs * (nodes.len() as u64 + 1));
        bar.set_message("confirming by the continuous system");
        bar
    });
    let progress = |done: u64, _all: u64| {
        if let Some(bar) = &bar {
            bar.set_position(done);
        }
    };
    let result = pipeline.confirm(tree, weights, &request, Some(&INTERRUPTED), Some(&progress));
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    result.map_err(|e| match e {
        ConfirmError::Cancelled => ExitError::Interrupted,
        ConfirmError::NoRuns | ConfirmError::Factor(_) => {
            ExitError::Input(format!("--confirm: {e}"))
        }
        e => ExitError::Failure(e.to_string()),
    })
}
