//! Text of a BPA run for a terminal: a summary, the tree drawn as the paper's Figures 7-8 (the
//! Top Event at the root, each node with its cell vector and probability), and the ranked
//! sequences with every cell decoded into ranges and states.

use std::fmt::Write;

use super::{RunContext, SequenceView, children, fmt_probability, fmt_range, ranked_sequences};
use crate::bpa::ROOT;
use crate::model::human_bytes;

pub fn run(ctx: &RunContext<'_>) -> String {
    let mut out = String::new();
    summary(ctx, &mut out);
    out.push('\n');
    tree(ctx, &mut out);
    out.push('\n');
    sequences(ctx, &mut out);
    out
}

fn summary(ctx: &RunContext<'_>, out: &mut String) {
    let m = ctx.model;
    let map = ctx.chain.map;
    let t = ctx.tree;
    let _ = writeln!(out, "Scenario   {} (system `{}`)", m.name, m.system_kind);
    let _ = writeln!(
        out,
        "Map        {} cells mapped, {} transitions, {} samples per cell, {} numerical failures, {:.2} s ({})",
        map.stats.cells_mapped,
        map.stats.transitions,
        map.samples_per_cell(),
        map.stats.numerical_failures,
        map.stats.seconds,
        human_bytes(map.memory_bytes() as u64),
    );
    let _ = writeln!(
        out,
        "Top Event  {} ({} cells in the space)",
        ctx.event_name(),
        ctx.event_cells()
    );
    let _ = writeln!(
        out,
        "BPA        depth {}, truncation {}: {} nodes, {} pruned, {:.3} s",
        t.params.depth,
        fmt_probability(t.params.truncation),
        t.nodes.len(),
        t.pruned,
        t.seconds
    );
    let _ = writeln!(
        out,
        "Coverage   kept {} of the exact total {} ({:.4}%)",
        fmt_probability(t.coverage.kept),
        fmt_probability(t.coverage.exact),
        100.0 * t.coverage.fraction()
    );
    if let Some(stop) = &t.stop {
        let _ = writeln!(out, "WARNING    {stop}");
    }
}

fn tree(ctx: &RunContext<'_>, out: &mut String) {
    let t = ctx.tree;
    let space = ctx.chain.map.space();
    let _ = writeln!(out, "{} (Top Event)", ctx.event_name());
    if t.nodes.is_empty() {
        let _ = writeln!(
            out,
            "  (no sequence reaches the Top Event with probability >= {} within {} steps)",
            fmt_probability(t.params.truncation),
            t.params.depth
        );
        return;
    }
    // Depth-first, children in the tree's order (highest path probability first).
    let limit = if ctx.tree_nodes == 0 {
        usize::MAX
    } else {
        ctx.tree_nodes
    };
    let mut printed = 0usize;
    let mut stack: Vec<(u32, String, bool)> = Vec::new();
    let push_children = |stack: &mut Vec<(u32, String, bool)>, node: u32, prefix: &str| {
        let kids: Vec<usize> = children(t, node).collect();
        for (k, &c) in kids.iter().enumerate().rev() {
            stack.push((c as u32, prefix.to_string(), k + 1 == kids.len()));
        }
    };
    push_children(&mut stack, ROOT, "");
    while let Some((node, prefix, last)) = stack.pop() {
        if printed == limit {
            let _ = writeln!(
                out,
                "… {} more nodes (raise --tree-nodes, or 0 for all)",
                t.nodes.len() - printed
            );
            break;
        }
        let n = &t.nodes[node as usize];
        let cell = ctx.chain.cell(n.state as usize);
        let _ = writeln!(
            out,
            "{prefix}{}{}  P={}  path={}",
            if last { "└─ " } else { "├─ " },
            space.vector(cell),
            fmt_probability(n.step_probability),
            fmt_probability(n.path_probability)
        );
        printed += 1;
        let child_prefix = format!("{prefix}{}", if last { "   " } else { "│  " });
        push_children(&mut stack, node, &child_prefix);
    }
}

fn sequences(ctx: &RunContext<'_>, out: &mut String) {
    let t = ctx.tree;
    let list = ranked_sequences(ctx.chain, t, ctx.top);
    let _ = writeln!(
        out,
        "Ranked sequences ({} of {})",
        list.len(),
        t.nodes.len()
    );
    for s in &list {
        sequence(ctx, s, out);
    }
    if list.len() < t.nodes.len() {
        let _ = writeln!(
            out,
            "… {} more sequences (raise --top, or 0 for all)",
            t.nodes.len() - list.len()
        );
    }
}

/// One ranked sequence, each cell on its own line with its ranges and states.
pub fn sequence(ctx: &RunContext<'_>, s: &SequenceView, out: &mut String) {
    let events = if s.events.is_empty() {
        "no component change".to_string()
    } else {
        s.events.join(", ")
    };
    let _ = writeln!(
        out,
        "#{:<3} path probability {}  ({} step{}; {events})",
        s.rank,
        fmt_probability(s.path_probability),
        s.steps.len(),
        if s.steps.len() == 1 { "" } else { "s" }
    );
    for (i, step) in s.steps.iter().enumerate() {
        let ranges: Vec<String> = step
            .ranges
            .iter()
            .map(|r| format!("{} {}", r.label, fmt_range(r)))
            .collect();
        let states: Vec<String> = step
            .modes
            .iter()
            .chain(&step.components)
            .map(|(k, v)| format!("{k}: {v}"))
            .collect();
        let _ = writeln!(
            out,
            "     k={i} {}  {}  |  {}  → P={}",
            step.vector_text,
            ranges.join(", "),
            states.join(", "),
            fmt_probability(step.step_probability)
        );
    }
    let _ = writeln!(out, "     k={} {}", s.steps.len(), ctx.event_name());
}
