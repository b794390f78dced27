//! JSON of a BPA run: the stable schema the README documents (scenario, depth, truncation,
//! map figures, coverage, ranked sequences with decoded steps and events, and the tree).
//!
//! The document is streamed: the header fields, then one sequence at a time, then the tree
//! node by node without recursion, so a tree of millions of nodes never sits in memory twice.

use std::io::Write;

use serde_json::{Map as JsonMap, Value, json};

use super::{RunContext, SequenceView, StepView, children, for_each_ranked};
use crate::bpa::ROOT;

/// Every field but the sequences and the tree.
fn header(ctx: &RunContext<'_>) -> JsonMap<String, Value> {
    let tree = ctx.tree;
    let map = ctx.chain.map;
    let value = json!({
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
    });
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
    for_each_ranked(ctx.chain, ctx.tree, ctx.top, |s| {
        out.write_all(if first { b"\n    " } else { b",\n    " })?;
        first = false;
        serde_json::to_writer(&mut *out, &sequence(&s))?;
        Ok(())
    })?;
    out.write_all(b"\n  ],\n  \"tree\": {\"top_event\": ")?;
    serde_json::to_writer(&mut *out, ctx.event_name())?;
    out.write_all(b", \"children\": ")?;
    write_tree(ctx, out)?;
    out.write_all(b"}\n}\n")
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
                    "\n{{\"cell\":{},\"step_probability\":{},\"path_probability\":{},\"children\":[",
                    Value::from(space.describe(cell).one_based()),
                    Value::from(n.step_probability),
                    Value::from(n.path_probability),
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
