//! Text of a BPA run for a terminal: a summary (with the probability of the Top Event within the
//! mission time and the coverage of the tree in that currency), the tree drawn as the paper's
//! Figures 7-8 (the Top Event at the root, each node with its cell vector, probabilities and
//! weight), and the ranked sequences with every cell decoded into ranges, states and times.

use std::fmt::Write;

use super::{
    Rank, RunContext, SequenceView, children, fmt_number, fmt_probability, fmt_range, fmt_time,
    ranked_sequences,
};
use crate::bpa::ROOT;
use crate::importance::ImportanceTable;
use crate::resources::human_bytes;
use crate::uncertainty::Uncertainty;

pub fn run(ctx: &RunContext<'_>) -> String {
    let mut out = String::new();
    summary(ctx, &mut out);
    out.push('\n');
    if let Some(table) = ctx.importance {
        importance(ctx, table, &mut out);
        out.push('\n');
    }
    if let Some(u) = ctx.uncertainty {
        uncertainty(ctx, u, &mut out);
        out.push('\n');
    }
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
        "BPA        depth {}, truncation {} by {}: {} nodes, {} pruned, {:.3} s",
        t.params.depth,
        fmt_probability(t.params.truncation.threshold()),
        t.params.truncation.rule().figure(),
        t.nodes.len(),
        t.pruned,
        t.seconds
    );
    let w = &ctx.weights.coverage;
    let unit = ctx.time_unit();
    let mission = format!("{} {unit}", fmt_time(ctx.mission_time()));
    let _ = writeln!(
        out,
        "Mission    {} steps ({mission}) from the initial state: P({} within {mission}) = {} by forward evolution",
        ctx.weights.mission_steps,
        ctx.event_name(),
        fmt_probability(w.exact),
    );
    match w.pruned {
        Some(pruned) => {
            let _ = writeln!(
                out,
                "Coverage   the kept depth-1 nodes carry {} of it ({:.4}%); the truncation pruned {} of it",
                fmt_probability(w.kept),
                100.0 * w.fraction(),
                fmt_probability(pruned),
            );
        }
        None => {
            let _ = writeln!(
                out,
                "Coverage   the kept depth-1 nodes carry {} of it ({:.4}%)",
                fmt_probability(w.kept),
                100.0 * w.fraction()
            );
        }
    }
    let _ = writeln!(
        out,
        "Faults     {} of it enters through a sequence of at most {} steps with a component change; the tree keeps {} of that ({:.4}%); {} follows a component change at any time",
        fmt_probability(w.with_component_events),
        t.params.depth,
        fmt_probability(w.kept_with_component_events),
        100.0 * w.component_events_fraction(),
        fmt_probability(w.after_component_events),
    );
    let _ = writeln!(
        out,
        "Given      the start cell of each sequence, its path probabilities sum to {} of the exact {} ({:.4}%); a sum over different start cells, not a probability",
        fmt_probability(t.coverage.kept),
        fmt_probability(t.coverage.exact),
        100.0 * t.coverage.fraction()
    );
    if let Some(stop) = &t.stop {
        let _ = writeln!(out, "WARNING    {stop}");
    }
    if let Some(report) = ctx.scenarios {
        for line in super::classes::summary(ctx.model, report, 3) {
            let _ = writeln!(out, "{line}");
        }
    }
    if let Some(c) = ctx.confirmation {
        let r = c.result;
        let e = &r.top_event;
        let _ = writeln!(
            out,
            "Confirmed  by {} runs of the continuous system (seed {}, failure bias {}), factor {}, at least {} hits: P({} within {} {}) = {} [{}, {}] ({} hits) against the chain's {}",
            r.runs,
            r.seed,
            fmt_number(r.bias),
            fmt_number(r.factor),
            r.min_hits,
            ctx.event_name(),
            fmt_time(ctx.mission_time()),
            ctx.time_unit(),
            fmt_probability(e.estimate),
            fmt_probability(e.low),
            fmt_probability(e.high),
            e.hits,
            fmt_probability(w.exact),
        );
        if let Some(warning) = c.warning() {
            let _ = writeln!(out, "WARNING    {warning}");
        }
    }
}

/// The importance table: one row per component event.
fn importance(ctx: &RunContext<'_>, table: &ImportanceTable, out: &mut String) {
    let mission = format!("{} {}", fmt_time(ctx.mission_time()), ctx.time_unit());
    let _ = writeln!(
        out,
        "Importance of each component event for P({} within {mission}) = {}",
        ctx.event_name(),
        fmt_probability(table.risk)
    );
    let _ = writeln!(
        out,
        "  R0: the event impossible (its probability 0); R1: the event certain (whenever possible, it happens at the next step)"
    );
    let names: Vec<String> = table
        .events
        .iter()
        .map(|i| ctx.component_event(&i.event))
        .collect();
    let width = names
        .iter()
        .map(|n| n.chars().count())
        .max()
        .unwrap_or(5)
        .max(5);
    let _ = writeln!(
        out,
        "  {:<width$}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}",
        "event", "FV", "RAW", "RRW", "Birnbaum", "R0", "R1"
    );
    let opt = |x: Option<f64>| x.map_or("-".to_string(), fmt_probability);
    for (i, name) in table.events.iter().zip(&names) {
        let _ = writeln!(
            out,
            "  {name:<width$}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}",
            opt(i.fussell_vesely),
            opt(i.raw),
            opt(i.rrw),
            fmt_probability(i.birnbaum),
            fmt_probability(i.impossible),
            fmt_probability(i.certain),
        );
    }
    if table.events.is_empty() {
        let _ = writeln!(out, "  (no component can change state)");
    }
}

/// The sampled uncertainty of P(TE by T); the sequences' bands are on their own lines.
fn uncertainty(ctx: &RunContext<'_>, u: &Uncertainty, out: &mut String) {
    let mission = format!("{} {}", fmt_time(ctx.mission_time()), ctx.time_unit());
    let q = &u.top_event;
    let _ = writeln!(
        out,
        "Uncertainty of the failure data: {} samples of {} uncertain entries (seed {}{})",
        u.samples,
        u.entries,
        u.seed,
        if u.redrawn > 0 {
            format!(
                "; {} draws taken again for leaving a row invalid",
                u.redrawn
            )
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        out,
        "  P({} within {mission}): mean {}, 5% {}, median {}, 95% {}",
        ctx.event_name(),
        fmt_probability(q.mean),
        fmt_probability(q.p05),
        fmt_probability(q.p50),
        fmt_probability(q.p95)
    );
}

fn tree(ctx: &RunContext<'_>, out: &mut String) {
    let t = ctx.tree;
    let space = ctx.chain.map.space();
    let _ = writeln!(out, "{} (Top Event)", ctx.event_name());
    if t.nodes.is_empty() {
        let _ = writeln!(
            out,
            "  (no sequence reaches the Top Event with {} >= {} within {} steps)",
            t.params.truncation.rule().figure(),
            fmt_probability(t.params.truncation.threshold()),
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
            "{prefix}{}{}  P={}  path={}  weight={}",
            if last { "└─ " } else { "├─ " },
            space.vector(cell),
            fmt_probability(n.step_probability),
            fmt_probability(n.path_probability),
            fmt_probability(ctx.weights.node[node as usize])
        );
        printed += 1;
        let child_prefix = format!("{prefix}{}", if last { "   " } else { "│  " });
        push_children(&mut stack, node, &child_prefix);
    }
}

fn sequences(ctx: &RunContext<'_>, out: &mut String) {
    let list = ranked_sequences(ctx);
    let listed = ctx.listed_count();
    let unit = ctx.time_unit();
    let mission = format!("{} {unit}", fmt_time(ctx.mission_time()));
    let order = match ctx.rank {
        Rank::Weight => "by weight",
        Rank::Path => "by path probability",
    };
    let filtered = if ctx.filter.is_empty() {
        String::new()
    } else {
        format!("; {listed} of {} pass the filter", ctx.tree.nodes.len())
    };
    let _ = writeln!(
        out,
        "Ranked sequences, {order} ({} of {listed}{filtered})",
        list.len()
    );
    let _ = writeln!(
        out,
        "  weight: the probability that the system, started as the scenario says, enters {} within {mission} through exactly this sequence",
        ctx.event_name()
    );
    let _ = writeln!(
        out,
        "  path:   the probability of following the sequence into {} given a start in its first cell",
        ctx.event_name()
    );
    for s in &list {
        sequence(ctx, s, out);
    }
    if list.len() < listed {
        let _ = writeln!(
            out,
            "… {} more sequences (raise --top, or 0 for all)",
            listed - list.len()
        );
    }
    if let Some(c) = ctx.confirmation
        && !c.result.missed.is_empty()
    {
        let space = &ctx.model.space;
        let _ = writeln!(
            out,
            "\nEntry sequences of the continuous system that the tree does not hold (largest weight first)"
        );
        for m in &c.result.missed {
            let cells: Vec<String> = m
                .cells
                .iter()
                .map(|&cell| space.vector(cell).to_string())
                .collect();
            let _ = writeln!(
                out,
                "  weight {} [{}, {}] ({} hits)  {} → {}{}",
                fmt_probability(m.check.estimate),
                fmt_probability(m.check.low),
                fmt_probability(m.check.high),
                m.check.hits,
                cells.join(" → "),
                ctx.event_name(),
                if m.mapped {
                    ""
                } else {
                    "  (a cell the map never reached)"
                }
            );
        }
    }
}

/// One ranked sequence, each cell on its own line with its time, ranges and states.
pub fn sequence(ctx: &RunContext<'_>, s: &SequenceView, out: &mut String) {
    let unit = ctx.time_unit();
    let events = if s.events.is_empty() {
        "no component change".to_string()
    } else {
        s.events
            .iter()
            .map(|e| e.words(unit))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        out,
        "#{:<3} weight {}  path {}  ({} step{}; {events})",
        s.rank,
        fmt_probability(s.weight),
        fmt_probability(s.path_probability),
        s.steps.len(),
        if s.steps.len() == 1 { "" } else { "s" }
    );
    if let Some(c) = ctx
        .confirmation
        .and_then(|c| c.result.sequences.get(s.rank.wrapping_sub(1)))
    {
        let show = |k: &crate::confirm::Check| {
            format!(
                "{} [{}, {}] ({} hits)",
                fmt_probability(k.estimate),
                fmt_probability(k.low),
                fmt_probability(k.high),
                k.hits
            )
        };
        let _ = writeln!(
            out,
            "     {}: path given the first cell {}; weight from the initial state {}",
            c.verdict.name(),
            show(&c.conditional),
            show(&c.unconditional)
        );
    }
    if let Some(q) = ctx
        .uncertainty
        .and_then(|u| u.sequences.get(s.rank.wrapping_sub(1)))
    {
        let _ = writeln!(
            out,
            "     weight sampled: mean {}, 5% {}, median {}, 95% {}",
            fmt_probability(q.mean),
            fmt_probability(q.p05),
            fmt_probability(q.p50),
            fmt_probability(q.p95)
        );
    }
    let dt = ctx.model.dt_in_unit();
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
            "     k={i} t={} {unit} {}  {}  |  {}  → P={}",
            fmt_time(i as f64 * dt),
            step.vector_text,
            ranges.join(", "),
            states.join(", "),
            fmt_probability(step.step_probability)
        );
    }
    let _ = writeln!(
        out,
        "     k={} t={} {unit} {}",
        s.steps.len(),
        fmt_time(s.steps.len() as f64 * dt),
        ctx.event_name()
    );
}
