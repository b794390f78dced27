//! `ccmt refine`: rounds of splitting the cells where the weight of the Top Event lives until
//! the answer converges, each round printed as it ends, and the refined scenario written with
//! every comment of the original kept. What changes is the variables' partitions and the
//! analysis settings the rounds took from the command line instead of the scenario (the mission
//! time), so that `ccmt run` on the output analyses what the rounds analysed.

use std::io::Write;

use ccmt_engine::model::{self, Span, check_mission};
use ccmt_engine::refine::{self, Ending, RefineError, RefineSettings, Round};
use ccmt_engine::report::{fmt_probability, fmt_time};
use ccmt_engine::scenario::document::{self, set_partitions};
use ccmt_engine::scenario::source::KeyPath;
use toml_edit::DocumentMut;

use super::output::pretty;
use super::{Globals, MapFormat, RefineArgs};
use crate::exit::ExitError;
use crate::interrupt::INTERRUPTED;

pub fn execute(args: RefineArgs, globals: &Globals) -> Result<(), ExitError> {
    let (parsed, model) = model::load_parsed(&args.scenario)?;
    let (mission, mission_given) = match &args.mission_time {
        None => (model.analysis.mission_steps, None),
        Some(text) => {
            let span =
                Span::parse(text).map_err(|e| ExitError::Input(format!("--mission-time: {e}")))?;
            let steps = check_mission(span, model.dt, model.time_unit)
                .map_err(|e| ExitError::Input(format!("--mission-time {e}")))?;
            (steps, Some((span, text.trim())))
        }
    };
    if !(args.tolerance > 0.0 && args.tolerance < 1.0) {
        return Err(ExitError::Input(format!(
            "--tolerance {} must lie in (0, 1)",
            args.tolerance
        )));
    }
    if !(args.share > 0.0 && args.share <= 1.0) {
        return Err(ExitError::Input(format!(
            "--share {} must lie in (0, 1]",
            args.share
        )));
    }
    if !(args.least_width > 0.0 && args.least_width <= 1.0) {
        return Err(ExitError::Input(format!(
            "--least-width {} must lie in (0, 1]",
            args.least_width
        )));
    }
    let variables = match &args.variables {
        None => None,
        Some(names) => Some(
            names
                .iter()
                .map(|n| {
                    model
                        .space
                        .variables
                        .iter()
                        .position(|v| &v.name == n)
                        .ok_or_else(|| {
                            let valid: Vec<String> = model
                                .space
                                .variables
                                .iter()
                                .map(|v| format!("`{}`", v.name))
                                .collect();
                            ExitError::Input(format!(
                                "--variables: the scenario has no variable `{n}` (valid: {})",
                                valid.join(", ")
                            ))
                        })
                })
                .collect::<Result<Vec<_>, _>>()?,
        ),
    };
    let settings = RefineSettings {
        tolerance: args.tolerance,
        compare: args.compare.max(1),
        mission_steps: mission,
        share: args.share,
        least_width: args.least_width,
        variables,
        max_rounds: args.max_rounds.max(1),
        max_cells: args.max_cells,
        max_seconds: args.max_seconds,
    };
    let names: Vec<String> = model
        .space
        .variables
        .iter()
        .map(|v| v.name.clone())
        .collect();
    let unit = model.time_unit.symbol();
    let mission_text = format!("{} {unit}", fmt_time(mission as f64 * model.dt_in_unit()));
    let event = model.top_events[0].name.clone();
    let text = args.format == MapFormat::Text;
    let mut stdout = std::io::stdout().lock();
    if text {
        let _ = writeln!(
            stdout,
            "Refining {} until P({event} within {mission_text}) and the best {} weights change by less than {}%",
            model.name,
            settings.compare,
            fmt_time(100.0 * settings.tolerance)
        );
        let _ = writeln!(
            stdout,
            "{:>5}  {:>24}  {:>10}  {:>10}  {:>8}  {:>12}  {:>9}  {:>9}",
            "round",
            "cells per variable",
            "mapped",
            "simulated",
            "seconds",
            "P(TE)",
            "ΔP",
            "Δweights"
        );
    }
    let quiet = globals.quiet;
    let mut print_round = |r: &Round| {
        if !text {
            return;
        }
        let cells: Vec<String> = r
            .partitions
            .iter()
            .zip(&names)
            .filter(|&(&n, _)| n > 1)
            .map(|(n, name)| format!("{name} {n}"))
            .collect();
        let (dp, dw) = match r.change {
            Some((dp, dw)) => (format!("{:.1}%", 100.0 * dp), format!("{:.1}%", 100.0 * dw)),
            None => ("-".into(), "-".into()),
        };
        let _ = writeln!(
            stdout,
            "{:>5}  {:>24}  {:>10}  {:>10}  {:>8.2}  {:>12}  {:>9}  {:>9}",
            r.round,
            cells.join(" × "),
            r.cells_mapped,
            r.cells_simulated,
            r.seconds,
            fmt_probability(r.p_top_event),
            dp,
            dw
        );
        let _ = stdout.flush();
    };
    let result = refine::refine(&parsed, &settings, Some(&INTERRUPTED), &mut print_round);
    let refinement = result.map_err(|e| match e {
        RefineError::Cancelled => ExitError::Interrupted,
        RefineError::RandomQuadrature | RefineError::Invalid(_) => ExitError::Input(e.to_string()),
        e => ExitError::Failure(e.to_string()),
    })?;
    let original = ccmt_engine::scenario::read_text(&args.scenario).map_err(|e| {
        ExitError::Failure(format!(
            "cannot read {} again: {e}",
            args.scenario.display()
        ))
    })?;
    let written = refined_text(
        &original,
        &refinement.boundaries,
        mission_given,
        &args.scenario,
    )?;
    ccmt_engine::fsutil::write_atomic(&args.output, written.as_bytes())
        .map_err(|e| ExitError::Failure(format!("cannot write {}: {e}", args.output.display())))?;
    let last = refinement.rounds.last();
    if text {
        let how = if refinement.ending == Ending::Converged {
            "Converged".to_string()
        } else {
            format!("Stopped: {}", refinement.ending)
        };
        let _ = writeln!(stdout, "{how}; wrote {}", args.output.display());
    } else {
        let rounds: Vec<serde_json::Value> = refinement
            .rounds
            .iter()
            .map(|r| {
                serde_json::json!({
                    "round": r.round,
                    "cells": r.partitions.iter().zip(&names).map(|(n, name)| (name.clone(), serde_json::json!(*n))).collect::<serde_json::Map<String, serde_json::Value>>(),
                    "cells_mapped": r.cells_mapped,
                    "cells_simulated": r.cells_simulated,
                    "seconds": r.seconds,
                    "p_top_event": r.p_top_event,
                    "top_weights": r.top_weights,
                    "change": r.change.map(|(dp, dw)| serde_json::json!({ "p_top_event": dp, "weights": dw })),
                    "split": r.split,
                })
            })
            .collect();
        let value = serde_json::json!({
            "scenario": model.name,
            "top_event": event,
            "mission_steps": mission,
            "tolerance": settings.tolerance,
            "converged": refinement.ending == Ending::Converged,
            "ending": refinement.ending.to_string(),
            "output": args.output.display().to_string(),
            "rounds": rounds,
        });
        let _ = stdout.write_all(pretty(&value).as_bytes());
    }
    drop(stdout);
    if refinement.ending == Ending::Converged {
        return Ok(());
    }
    if !quiet {
        eprintln!(
            "note: P({event}) moved by {} in the last round",
            last.and_then(|r| r.change)
                .map_or("-".to_string(), |(dp, _)| format!("{:.1}%", 100.0 * dp))
        );
    }
    Err(ExitError::Failure(format!(
        "{}; the refined scenario of the last round is written to {}",
        refinement.ending,
        args.output.display()
    )))
}

/// The original scenario with each variable's partition replaced by its refined boundaries
/// and, when `--mission-time` was given (the span and its text), `analysis.mission_time` set
/// to it; comments and the rest of the file as they were.
fn refined_text(
    original: &str,
    boundaries: &[Vec<f64>],
    mission: Option<(Span, &str)>,
    path: &std::path::Path,
) -> Result<String, ExitError> {
    let mut doc: DocumentMut = original
        .parse()
        .map_err(|e| ExitError::Failure(format!("cannot edit {}: {e}", path.display())))?;
    set_partitions(&mut doc, boundaries)
        .map_err(|e| ExitError::Failure(format!("{}: {e}", path.display())))?;
    if let Some((span, text)) = mission {
        set_mission_time(&mut doc, span, text)
            .map_err(|e| ExitError::Failure(format!("{}: {e}", path.display())))?;
    }
    Ok(doc.to_string())
}

/// Sets `analysis.mission_time` in `doc`: whole steps as a number, a time as the text given
/// (the time step is not refined, so it means the same steps), comments kept.
fn set_mission_time(doc: &mut DocumentMut, span: Span, text: &str) -> Result<(), String> {
    let value = match span {
        Span::Steps(n) => toml_edit::Value::from(i64::try_from(n).map_err(|e| e.to_string())?),
        Span::Time(_) => toml_edit::Value::from(text),
    };
    let key = KeyPath::root().key("analysis").key("mission_time");
    document::set_value(doc, &key, value)
}
