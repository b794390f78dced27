//! `ccmt scenarios`: the risk-significant scenarios of a design, P(Top Event within the mission
//! time) split exactly by the last component change into classes (semantics §11), each with its
//! fatality, delay and heaviest member sequences; as a text table ranked by probability, JSON
//! or CSV.

use ccmt_engine::analysis::Pipeline;
use ccmt_engine::classes::{ClassError, MemberSettings};
use ccmt_engine::confirm::classes::{
    ClassConfirmError, ClassConfirmRequest, Sampling, Steering, confirm_classes, steering,
};
use ccmt_engine::decompose::DecomposeError;
use ccmt_engine::model;
use ccmt_engine::montecarlo::Start;
use ccmt_engine::report::classes::{self as report, ClassContext, ClassVerdict};
use ccmt_engine::report::fatality::{FatalityMap, PictureOptions, SaveError};

use super::output::{pretty, write_out};
use super::{Globals, ScenariosArgs, TableFormat, maps, top_event_index};
use crate::exit::ExitError;
use crate::interrupt::INTERRUPTED;

pub fn execute(args: ScenariosArgs, globals: &Globals) -> Result<(), ExitError> {
    let (parsed, model) = model::load_parsed(&args.scenario)?;
    let mission = super::run::mission_steps(&model, args.mission_time.as_deref())?;
    let event = match &args.top_event {
        None => 0,
        Some(name) => top_event_index(&model, name)?,
    };
    let (map, _) = maps::map_for(&model, globals)?;
    let pipeline = Pipeline::new(&model, &map, model.bpa_params(event), mission)
        .map_err(|e| ExitError::Failure(e.to_string()))?;
    let top = args.top.unwrap_or(if args.format == TableFormat::Text {
        20
    } else {
        0
    });
    let members = (args.sequences > 0).then(|| MemberSettings {
        per_class: args.sequences,
        classes: if top == 0 { usize::MAX } else { top },
        ..MemberSettings::default()
    });
    let classes = pipeline
        .classes(members, Some(&INTERRUPTED))
        .map_err(|e| match e {
            ClassError::Cancelled | ClassError::Decompose(DecomposeError::Cancelled) => {
                ExitError::Interrupted
            }
            ClassError::Decompose(e @ DecomposeError::TooLarge { .. }) => {
                ExitError::Input(e.to_string())
            }
            e @ ClassError::TooLarge(_) => ExitError::Input(e.to_string()),
            e => ExitError::Failure(e.to_string()),
        })?;
    let verdicts = match args.confirm {
        None => None,
        Some(runs) => Some(confirm(
            &args, &parsed, &model, &pipeline, &classes, runs, globals,
        )?),
    };
    let ctx = ClassContext {
        model: &model,
        chain: &pipeline.chain,
        report: &classes,
        verdicts: verdicts.as_deref(),
        top,
        sequences: args.sequences,
    };
    if let Some(path) = &args.fatality_map {
        fatality_map(&args, &model, &pipeline, &classes, path)?;
    }
    write_out(args.output.as_deref(), &mut |w| match args.format {
        TableFormat::Text => w.write_all(report::text(&ctx).as_bytes()),
        TableFormat::Json => w.write_all(pretty(&report::json(&ctx)).as_bytes()),
        TableFormat::Csv => report::csv(&ctx, w),
    })
}

/// The fatality map `--fatality-map` asks for, written by its extension.
fn fatality_map(
    args: &ScenariosArgs,
    model: &ccmt_engine::model::Model,
    pipeline: &Pipeline<'_>,
    classes: &ccmt_engine::classes::ClassReport,
    path: &std::path::Path,
) -> Result<(), ExitError> {
    let level = args.fatality_level;
    if !(level > 0.0 && level < 1.0) {
        return Err(ExitError::Input(format!(
            "--fatality-level {level} must lie in (0, 1)"
        )));
    }
    let steps = match &args.fatality_horizon {
        None => pipeline.mission_steps,
        Some(text) => super::run::mission_steps(model, Some(text)).map_err(|e| {
            ExitError::Input(
                e.to_string()
                    .replace("--mission-time", "--fatality-horizon"),
            )
        })?,
    };
    let space = &model.space;
    let initial = model
        .initial
        .first()
        .map(|(c, _)| c.config)
        .unwrap_or(ccmt_engine::space::ConfigId(0));
    let mut states = space.config_states(initial);
    if args.fatality_of.is_empty() {
        // The most probable class's change, applied to the initial configuration.
        if let Some(c) = classes.classes.first() {
            for ch in &classes.labels.labels[c.label].changes {
                states[ch.component] = ch.to;
            }
        }
    }
    for given in &args.fatality_of {
        let (name, state) = given.split_once('=').ok_or_else(|| {
            ExitError::Input(format!(
                "--fatality-of `{given}`: give NAME=STATE, e.g. {}",
                space
                    .components
                    .first()
                    .map_or("brake=Major".to_string(), |c| format!(
                        "{}={}",
                        c.name,
                        c.values.last().cloned().unwrap_or_default()
                    ))
            ))
        })?;
        let (name, state) = (name.trim(), state.trim());
        let m = space
            .components
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| {
                ExitError::Input(format!(
                    "--fatality-of: the scenario has no component named `{name}` (valid: {})",
                    space
                        .components
                        .iter()
                        .map(|c| format!("`{}`", c.name))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
        let s = space.components[m].index_of(state).ok_or_else(|| {
            ExitError::Input(format!(
                "--fatality-of: component `{name}` has no state `{state}` (valid: {})",
                space.components[m]
                    .values
                    .iter()
                    .map(|v| format!("`{v}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        states[m] = s;
    }
    let config = space.config_of(&states);
    let map = FatalityMap::for_model(
        model,
        &pipeline.chain,
        pipeline.params.event,
        config,
        steps,
        None,
    )
    .map_err(|e| ExitError::Input(format!("--fatality-map: {e}")))?;
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("csv") => write_out(Some(path), &mut |w| map.write_csv(w)),
        Some("json") => {
            let contour = map
                .contour(level)
                .map_err(|e| ExitError::Input(format!("--fatality-map: {e}")))?;
            write_out(Some(path), &mut |w| map.write_json(&contour, w))
        }
        _ => {
            let options = PictureOptions {
                level,
                ..PictureOptions::default()
            };
            map.save_picture(path, &options).map_err(|e| match e {
                SaveError::Refused(e) => ExitError::Input(format!(
                    "--fatality-map {}: {e} (or .csv, .json for the cells)",
                    path.display()
                )),
                e => ExitError::Failure(e.to_string()),
            })
        }
    }
}

/// Every class confirmed by the continuous system, in the report's order.
fn confirm(
    args: &ScenariosArgs,
    parsed: &ccmt_engine::scenario::ParsedScenario,
    model: &ccmt_engine::model::Model,
    pipeline: &Pipeline<'_>,
    classes: &ccmt_engine::classes::ClassReport,
    runs: u64,
    globals: &Globals,
) -> Result<Vec<ClassVerdict>, ExitError> {
    let mission = pipeline.mission_steps;
    super::limits::check_steps_of_work(
        &format!("--confirm {runs}"),
        model,
        &[runs, mission as u64],
    )?;
    let schedule;
    let sampling = if args.confirm_steer {
        let steer = Steering::new(model, mission);
        schedule = steering(model, &classes.labels, &classes.decomposition, steer)
            .map_err(|e| ExitError::Input(format!("--confirm-steer: {e}")))?;
        Sampling::Steered(&schedule)
    } else {
        let bias = match args.confirm_bias {
            None => ccmt_engine::confirm::default_bias(model, mission),
            Some(f) if f.is_finite() && f > 0.0 => f,
            Some(f) => {
                return Err(ExitError::Input(format!(
                    "--confirm-bias {f} must be a number > 0 (1: plain sampling)"
                )));
            }
        };
        Sampling::Biased(bias)
    };
    let start = Start::from_scenario(parsed, model);
    let request = ClassConfirmRequest {
        runs,
        seed: args.confirm_seed,
        sampling,
        factor: args.confirm_factor,
        min_hits: args.confirm_min_hits,
        event: pipeline.params.event,
        decomposition: &classes.decomposition,
        start: &start,
        groups: Some(&|i| classes.group_of(i)),
    };
    let bar = globals.progress.then(|| {
        let bar = indicatif::ProgressBar::new(runs);
        bar.set_message("confirming the classes by the continuous system");
        bar
    });
    let progress = |done: u64, _all: u64| {
        if let Some(bar) = &bar {
            bar.set_position(done);
        }
    };
    let result = confirm_classes(
        model,
        &pipeline.chain,
        &classes.labels,
        |t| classes.classify(t),
        &request,
        Some(&INTERRUPTED),
        Some(&progress),
    );
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let result = result.map_err(|e| match e {
        ClassConfirmError::Cancelled => ExitError::Interrupted,
        ClassConfirmError::NoRuns | ClassConfirmError::Factor(_) => {
            ExitError::Input(format!("--confirm: {e}"))
        }
        e => ExitError::Failure(e.to_string()),
    })?;
    let mut out = vec![None; classes.classes.len()];
    for (i, part) in result.classes.iter().enumerate() {
        if let Some(p) = classes.position(i) {
            out[p] = Some(ClassVerdict {
                estimate: part.check.estimate,
                low: part.check.low,
                high: part.check.high,
                hits: part.check.hits,
                verdict: part.verdict.name().to_string(),
            });
        }
    }
    Ok(out
        .into_iter()
        .map(|v| {
            v.unwrap_or(ClassVerdict {
                estimate: 0.0,
                low: 0.0,
                high: 0.0,
                hits: 0,
                verdict: "inconclusive".to_string(),
            })
        })
        .collect())
}
