//! The risk figures of an analysis in words, shared by the header, the tree and the Detail:
//! the mission time, each node's weight beside its path probability, and the coverage in the
//! currency of weights (semantics §8).

use ratatui::text::{Line, Span};

use super::Theme;
use crate::tui::app::App;
use ccmt_engine::analysis::Analysis;
use ccmt_engine::model::Model;
use ccmt_engine::report::{fmt_probability, fmt_time};

/// "60 s": a number of steps as a time in the scenario's unit.
pub fn mission_text(model: &Model, steps: usize) -> String {
    format!(
        "{} {}",
        fmt_time(steps as f64 * model.dt_in_unit()),
        model.time_unit.symbol()
    )
}

/// The tree's legend: which figure is which, in words.
pub fn legend(model: &Model, analysis: &Analysis) -> String {
    let mission = mission_text(model, analysis.weights.mission_steps);
    format!(
        "weight: from the initial state, within {mission} · path: from the sequence's first cell"
    )
}

/// The header's coverage: P(TE by T), the share the kept tree carries, and the part that
/// enters through a component change (with the share of it the tree keeps).
pub fn header_coverage<'a>(app: &App, theme: Theme) -> Vec<Span<'a>> {
    let Some(a) = app.analysis() else {
        return Vec::new();
    };
    let w = &a.weights.coverage;
    let mission = mission_text(&app.model, a.weights.mission_steps);
    vec![
        Span::raw(" · "),
        Span::styled(
            format!("P(TE ≤ {mission}) {}", fmt_probability(w.exact)),
            theme.title(),
        ),
        Span::raw(format!(
            " · kept {:.1}% · with component events {} (kept {:.1}%)",
            100.0 * w.fraction(),
            fmt_probability(w.with_component_events),
            100.0 * w.component_events_fraction()
        )),
    ]
}

/// The Detail's weight line for a node, said in words beside the path probability.
pub fn weight_lines<'a>(app: &App, analysis: &Analysis, node: u32, theme: Theme) -> Vec<Line<'a>> {
    let Some(&w) = analysis.weights.node.get(node as usize) else {
        return Vec::new();
    };
    let mission = mission_text(&app.model, analysis.weights.mission_steps);
    let event = app
        .model
        .top_events
        .get(analysis.params.event)
        .map_or("the Top Event", |e| e.name.as_str());
    vec![
        Line::styled(format!("Weight {}", fmt_probability(w)), theme.title()),
        Line::raw(format!(
            "  P(from the initial state, enter {event} within {mission} through exactly this sequence)"
        )),
    ]
}

/// The Detail's confirmation figures for a node: the verdict, both checks by the simulator
/// against the chain's figures, and their ratio.
pub fn confirmation_lines<'a>(
    app: &App,
    analysis: &Analysis,
    node: u32,
    theme: Theme,
) -> Vec<Line<'a>> {
    let Some(mark) = app.mark(node) else {
        return vec![Line::styled(
            format!(
                "Not confirmed yet: {} confirms the visible rows by the continuous system",
                app.keymap.first(crate::tui::keymap::Action::ConfirmVisible)
            ),
            theme.dim(),
        )];
    };
    let Some(c) = app.confirmation(node) else {
        return vec![Line::styled(
            format!(
                "{} {}: runs of the simulator under way",
                mark.glyph(),
                mark.name()
            ),
            theme.dim(),
        )];
    };
    let n = &analysis.tree.nodes[node as usize];
    let w = analysis
        .weights
        .node
        .get(node as usize)
        .copied()
        .unwrap_or(0.0);
    let check = |what: &str, chain: f64, k: &ccmt_engine::confirm::Check| {
        Line::raw(format!(
            "  {what}: simulator {} [{}, {}] ({} hits) · chain {}",
            fmt_probability(k.estimate),
            fmt_probability(k.low),
            fmt_probability(k.high),
            k.hits,
            fmt_probability(chain)
        ))
    };
    let mut out = vec![
        Line::styled(
            format!("Confirmation {} {}", mark.glyph(), mark.name()),
            theme.title(),
        ),
        check("from the first cell", n.path_probability, &c.conditional),
        check("from the initial state", w, &c.unconditional),
    ];
    out.push(Line::raw(match c.ratio {
        Some(r) => format!("  chain ÷ simulator {}", fmt_probability(r)),
        None => "  chain ÷ simulator: undefined (no hit)".to_string(),
    }));
    out
}
