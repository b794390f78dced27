//! JSON of a BPA run: the stable schema the README documents (scenario, depth, truncation,
//! map figures, coverage, ranked sequences with decoded steps and events, and the tree).

use serde_json::{Map as JsonMap, Value, json};

use super::{RunContext, SequenceView, StepView, children, ranked_sequences};
use crate::bpa::ROOT;

pub fn run(ctx: &RunContext<'_>) -> Value {
    let tree = ctx.tree;
    let map = ctx.chain.map;
    let sequences: Vec<Value> = ranked_sequences(ctx.chain, tree, ctx.top)
        .iter()
        .map(sequence)
        .collect();
    json!({
        "scenario": ctx.model.name,
        "system": ctx.model.system_kind,
        "top_event": ctx.event_name(),
        "depth": tree.params.depth,
        "truncation": tree.params.truncation,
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
        "coverage": {
            "kept": tree.coverage.kept,
            "exact": tree.coverage.exact,
            "per_depth": tree.coverage.per_depth.iter().map(|d| json!({
                "depth": d.depth, "nodes": d.nodes, "kept": d.kept, "exact": d.exact,
            })).collect::<Vec<_>>(),
        },
        "nodes": tree.nodes.len(),
        "pruned": tree.pruned,
        "sequence_count": tree.nodes.len(),
        "sequences": sequences,
        "tree": {
            "top_event": ctx.event_name(),
            "children": subtree(ctx, ROOT),
        },
    })
}

/// The tree as nested JSON, built bottom-up without recursion: children always come after
/// their parent in the node array, so a reverse sweep finishes every child first.
fn subtree(ctx: &RunContext<'_>, node: u32) -> Vec<Value> {
    let nodes = &ctx.tree.nodes;
    let mut built: Vec<Option<Value>> = vec![None; nodes.len()];
    for i in (0..nodes.len()).rev() {
        let n = &nodes[i];
        let cell = ctx.chain.cell(n.state as usize);
        let kids: Vec<Value> = n
            .children()
            .map(|c| built[c].take().unwrap_or(Value::Null))
            .collect();
        built[i] = Some(json!({
            "cell": ctx.chain.map.space().describe(cell).one_based(),
            "step_probability": n.step_probability,
            "path_probability": n.path_probability,
            "children": kids,
        }));
    }
    children(ctx.tree, node)
        .map(|c| built[c].take().unwrap_or(Value::Null))
        .collect()
}

pub fn sequence(s: &SequenceView) -> Value {
    json!({
        "rank": s.rank,
        "path_probability": s.path_probability,
        "steps": s.steps.iter().map(step).collect::<Vec<_>>(),
        "events": s.events,
    })
}

pub fn step(s: &StepView) -> Value {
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
    json!({
        "cell": s.vector,
        "step_probability": s.step_probability,
        "ranges": ranges,
        "components": pairs(&s.components),
        "modes": pairs(&s.modes),
    })
}
