//! JSON of a BPA run: the stable schema the README documents (scenario, depth, truncation,
//! mission, map figures, coverage, ranked sequences with their weights, decoded steps with
//! `q = h × g`, timed events, and the tree).
//!
//! The document is streamed: the header fields, then one sequence at a time, then the tree
//! node by node without recursion, so a tree of millions of nodes never sits in memory twice.

use std::io::Write;

use serde_json::{Map as JsonMap, Value, json};

use super::{RunContext, SequenceView, StepSplit, StepView, children, for_each_ranked};
use crate::bpa::ROOT;

/// Every field but the sequences and the tree.
fn header(ctx: &RunContext<'_>) -> JsonMap<String, Value> {
    let tree = ctx.tree;
    let map = ctx.chain.map;
    let w = &ctx.weights.coverage;
    let value = json!({
        "scenario": ctx.model.name,
        "system": ctx.model.system_kind,
        "top_event": ctx.event_name(),
        "depth": tree.params.depth,
        "truncation": tree.params.truncation.threshold(),
        "truncate_by": tree.params.truncation.rule().name(),
        "node_cap": tree.params.node_cap,
        "complete": tree.is_complete(),
        "stopped": tree.stop.as_ref().map(ToString::to_string),
        "cells_mapped": map.stats.cells_mapped,
        "top_event_cells": ctx.event_cells(),
        "map": {
            "transitions": map.stats.transitions,
            "samples_per_cell": map.samples_per_cell(),
            "samples": map.stats.samples,
            "numerical_failures": map.stats.numerical_failures,
            "seconds": map.stats.seconds,
        },
        "mission_steps": ctx.weights.mission_steps,
        "mission_time": ctx.mission_time(),
        "time_unit": ctx.time_unit(),
        "dt": ctx.model.dt_in_unit(),
        "rank": ctx.rank.name(),
        "coverage": {
            "kept": w.kept,
            "exact": w.exact,
            "with_component_events": w.with_component_events,
            "kept_with_component_events": w.kept_with_component_events,
            "after_component_events": w.after_component_events,
            "pruned": w.pruned,
            "pruned_by_depth": tree.coverage.per_depth.iter().map(|d| d.pruned_weight).collect::<Vec<_>>(),
            "conditional_sum": {
                "kept": tree.coverage.kept,
                "exact": tree.coverage.exact,
                "per_depth": tree.coverage.per_depth.iter().map(|d| json!({
                    "depth": d.depth, "nodes": d.nodes, "kept": d.kept, "exact": d.exact,
                })).collect::<Vec<_>>(),
            },
        },
        "nodes": tree.nodes.len(),
        "pruned": tree.pruned,
        "sequence_count": ctx.listed_count(),
    });
    let Value::Object(mut fields) = value else {
        return JsonMap::new();
    };
    if let Some(table) = ctx.importance {
        fields.insert("importance".into(), importance(ctx, table));
    }
    if let Some(report) = ctx.scenarios {
        let classes = super::classes::ClassContext {
            model: ctx.model,
            chain: ctx.chain,
            report,
            verdicts: None,
            top: 0,
            sequences: usize::MAX,
        };
        fields.insert("scenarios".into(), super::classes::json(&classes));
    }
    if let Some(u) = ctx.uncertainty {
        fields.insert("uncertainty".into(), uncertainty(u));
    }
    if let Some(c) = ctx.confirmation {
        fields.insert("confirmation".into(), confirmation_summary(c));
        let space = &ctx.model.space;
        fields.insert(
            "missed".into(),
            Value::Array(
                c.result
                    .missed
                    .iter()
                    .map(|m| {
                        json!({
                            "cells": m.cells.iter().map(|&cell| space.describe(cell).one_based()).collect::<Vec<_>>(),
                            "mapped": m.mapped,
                            "estimate": check(&m.check),
                        })
                    })
                    .collect(),
            ),
        );
    }
    let value = Value::Object(fields);
    let Value::Object(fields) = value else {
        return JsonMap::new();
    };
    fields
}

pub fn write(ctx: &RunContext<'_>, out: &mut dyn Write) -> std::io::Result<()> {
    out.write_all(b"{\n")?;
    for (key, value) in header(ctx) {
        writeln!(out, "  {}: {},", Value::String(key), value)?;
    }
    out.write_all(b"  \"sequences\": [")?;
    let mut first = true;
    let unit = ctx.time_unit();
    let dt = ctx.model.dt_in_unit();
    for_each_ranked(ctx, |s| {
        out.write_all(if first { b"\n    " } else { b",\n    " })?;
        first = false;
        let mut v = sequence(&s, dt, unit);
        if let (Some(c), Value::Object(m)) = (
            ctx.confirmation
                .and_then(|c| c.result.sequences.get(s.rank - 1)),
            &mut v,
        ) {
            m.insert("confirmation".into(), confirmation(c));
        }
        serde_json::to_writer(&mut *out, &v)?;
        Ok(())
    })?;
    out.write_all(b"\n  ],\n  \"tree\": {\"top_event\": ")?;
    serde_json::to_writer(&mut *out, ctx.event_name())?;
    out.write_all(b", \"children\": ")?;
    write_tree(ctx, out)?;
    out.write_all(b"}\n}\n")
}

/// Roughly the bytes `write` produces, known before it starts: about 144 bytes per tree node
/// and 400 per step of a listed sequence (a step carries its cell's ranges, components and Top
/// Event entries), measured on the paper's scenarios at depths 2 to 6, where it lands within
/// 15 % of the written size (tests/cli/cli.rs checks 25 %).
pub fn estimated_bytes(ctx: &RunContext<'_>) -> u64 {
    let limit = if ctx.top == 0 { usize::MAX } else { ctx.top };
    let steps: u64 = ctx
        .listed()
        .take(limit)
        .map(|n| ctx.tree.depth(n) as u64)
        .sum();
    4096 + 144 * ctx.tree.nodes.len() as u64 + 400 * steps
}

/// The tree as nested JSON, depth first with an explicit stack.
fn write_tree(ctx: &RunContext<'_>, out: &mut dyn Write) -> std::io::Result<()> {
    let space = ctx.chain.map.space();
    let mut stack: Vec<(std::ops::Range<usize>, bool)> = vec![(children(ctx.tree, ROOT), true)];
    out.write_all(b"[")?;
    while let Some((range, first)) = stack.last_mut() {
        match range.next() {
            Some(i) => {
                if !*first {
                    out.write_all(b",")?;
                }
                *first = false;
                let n = &ctx.tree.nodes[i];
                let cell = ctx.chain.cell(n.state as usize);
                write!(
                    out,
                    "\n{{\"cell\":{},\"step_probability\":{},\"path_probability\":{},\"weight\":{},\"children\":[",
                    Value::from(space.describe(cell).one_based()),
                    Value::from(n.step_probability),
                    Value::from(n.path_probability),
                    Value::from(ctx.weights.node[i]),
                )?;
                stack.push((n.children(), true));
            }
            None => {
                stack.pop();
                out.write_all(b"]")?;
                if !stack.is_empty() {
                    out.write_all(b"}")?;
                }
            }
        }
    }
    Ok(())
}

fn importance(ctx: &RunContext<'_>, table: &crate::importance::ImportanceTable) -> Value {
    let space = &ctx.model.space;
    Value::Array(
        table
            .events
            .iter()
            .map(|i| {
                let c = &space.components[i.event.component];
                json!({
                    "component": c.name,
                    "from": c.values[i.event.from as usize],
                    "to": c.values[i.event.to as usize],
                    "fussell_vesely": i.fussell_vesely,
                    "raw": i.raw,
                    "rrw": i.rrw,
                    "birnbaum": i.birnbaum,
                    "risk_impossible": i.impossible,
                    "risk_certain": i.certain,
                })
            })
            .collect(),
    )
}

fn check(c: &crate::confirm::Check) -> Value {
    json!({ "estimate": c.estimate, "low": c.low, "high": c.high, "hits": c.hits })
}

fn confirmation_summary(c: &super::Confirmed<'_>) -> Value {
    let r = c.result;
    json!({
        "runs": r.runs,
        "seed": r.seed,
        "bias": r.bias,
        "factor": r.factor,
        "min_hits": r.min_hits,
        "sequences": r.sequences.len(),
        "top_event": check(&r.top_event),
        "largest_weight": r.largest_weight,
        "artifact_share": c.artifact_share,
        "warning": c.warning(),
    })
}

/// A sequence's confirmation.
pub fn confirmation(c: &crate::confirm::Confirmation) -> Value {
    json!({
        "conditional": check(&c.conditional),
        "unconditional": check(&c.unconditional),
        "ratio": c.ratio,
        "verdict": c.verdict.name(),
    })
}

fn quantiles(q: &crate::uncertainty::Quantiles) -> Value {
    json!({ "mean": q.mean, "p05": q.p05, "p50": q.p50, "p95": q.p95 })
}

fn uncertainty(u: &crate::uncertainty::Uncertainty) -> Value {
    json!({
        "samples": u.samples,
        "seed": u.seed,
        "uncertain_entries": u.entries,
        "redrawn": u.redrawn,
        "top_event": quantiles(&u.top_event),
        "sequences": u.sequences.iter().enumerate().map(|(k, q)| {
            let mut v = quantiles(q);
            if let Value::Object(m) = &mut v {
                m.insert("rank".into(), json!(k + 1));
            }
            v
        }).collect::<Vec<_>>(),
    })
}

/// One sequence: its rank, weight and path probability, its steps from the start cell, and
/// its component changes in words and as data.
pub fn sequence(s: &SequenceView, dt: f64, unit: &str) -> Value {
    let last = s.steps.len().saturating_sub(1);
    json!({
        "rank": s.rank,
        "weight": s.weight,
        "path_probability": s.path_probability,
        "steps": s.steps.iter().enumerate().map(|(k, st)| step(st, k, k as f64 * dt, k == last)).collect::<Vec<_>>(),
        "events": s.events.iter().map(|e| e.words(unit)).collect::<Vec<_>>(),
        "component_events": s.events.iter().map(|e| json!({
            "component": e.component,
            "from": e.from,
            "to": e.to,
            "k": e.k,
            "t": e.time,
        })).collect::<Vec<_>>(),
    })
}

fn split(term: &StepSplit) -> Value {
    json!({ "cell": term.to, "g": { "points": term.points, "of": term.of }, "h": term.h })
}

/// One cell of a sequence: `k` and its time `t` from the sequence's start, its step's
/// probability split into `q = h × g` (for the last step, one term per cell of the Top Event
/// it can enter), its ranges and states.
pub fn step(s: &StepView, k: usize, t: f64, last: bool) -> Value {
    let mut ranges = JsonMap::new();
    for r in &s.ranges {
        ranges.insert(r.name.clone(), json!([r.lo, r.hi]));
    }
    let pairs = |items: &[(String, String)]| -> Value {
        Value::Object(
            items
                .iter()
                .map(|(k, v)| (k.clone(), Value::String(v.clone())))
                .collect(),
        )
    };
    let mut value = json!({
        "k": k,
        "t": t,
        "cell": s.vector,
        "step_probability": s.step_probability,
    });
    if let Value::Object(fields) = &mut value {
        if last {
            fields.insert(
                "top_event_entries".into(),
                Value::Array(s.split.iter().map(split).collect()),
            );
        } else if let Some(term) = s.split.first() {
            fields.insert("g".into(), json!({ "points": term.points, "of": term.of }));
            fields.insert("h".into(), json!(term.h));
        }
        fields.insert("ranges".into(), Value::Object(ranges));
        fields.insert("components".into(), pairs(&s.components));
        fields.insert("modes".into(), pairs(&s.modes));
    }
    value
}
