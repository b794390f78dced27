//! The teaching view: the BPA one depth at a time, over the whole body of the screen so that
//! it reads on a projector at 80×24. Each level lists its candidates with the cell they step
//! into, `q`, the path probability and the test against ε (kept ✓ or pruned ✗ and why), and
//! the foot shows the coverage growing as levels are added.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{Theme, explain_note, focused};
use crate::tui::app::{App, Focus};
use crate::tui::keymap::Action;
use ccmt_engine::report::fmt_probability;

const NOTE: &str = "The BPA searches backwards from the Top Event: depth 1 holds the cells that enter it in one step; depth d the cells one step before a kept cell of depth d−1. A candidate's path probability is its parent's times q; below ε it is pruned and not searched further.";

fn bar(ratio: f64, width: usize) -> String {
    let full = ((ratio.clamp(0.0, 1.0)) * width as f64).round() as usize;
    format!("{}{}", "█".repeat(full), "░".repeat(width - full))
}

pub fn render(frame: &mut Frame<'_>, app: &mut App, theme: Theme, area: Rect) {
    let Some(t) = &app.teach else {
        let block = theme.block(" BPA step by step ", focused(app, Focus::Main));
        let inner = block.inner(area);
        frame.render_widget(block, area);
        frame.render_widget(Paragraph::new(app.status.clone()).style(theme.dim()), inner);
        return;
    };
    let shown = t.shown.min(t.levels.len());
    let title = format!(
        " BPA step by step · depth {shown} of K={} · ε={} ",
        t.depth,
        fmt_probability(t.truncation.threshold())
    );
    let block = theme.block(title, focused(app, Focus::Main));
    let mut inner = block.inner(area);
    frame.render_widget(block, area);
    if app.explain {
        inner = explain_note(frame, theme, inner, NOTE);
    }
    if let Some(problem) = &t.problem {
        frame.render_widget(Paragraph::new(problem.clone()).style(theme.warn()), inner);
        return;
    }
    let (Some(level), Some(map)) = (t.current(), app.map.as_ref()) else {
        frame.render_widget(
            Paragraph::new("No cell enters the Top Event in one step: the tree is empty.")
                .style(theme.good()),
            inner,
        );
        return;
    };
    let space = map.space();
    let event = &app.model.top_events[t.key.params.event].name;
    let [head, table, foot] = Layout::vertical([
        Constraint::Length(2),
        Constraint::Min(3),
        Constraint::Length(3),
    ])
    .areas(inner);
    let from = if level.depth == 1 {
        format!("the cells that enter {event} in one step")
    } else {
        let before = &t.levels[level.depth - 2];
        format!(
            "one step before each of the {} kept cells of depth {}",
            before.kept.len(),
            level.depth - 1
        )
    };
    frame.render_widget(
        Paragraph::new(vec![
            Line::raw(format!("Depth {}: {from}.", level.depth)),
            Line::from(vec![
                Span::raw(format!("{} candidates: ", level.candidates.len())),
                Span::styled(format!("✓ {} kept", level.kept.len()), theme.good()),
                Span::raw(" (path ≥ ε), "),
                Span::styled(format!("✗ {} pruned", level.pruned()), theme.warn()),
                Span::raw(format!(
                    " (path < ε, Σ {})",
                    fmt_probability(level.pruned_probability())
                )),
            ]),
        ]),
        head,
    );
    let rows = table.height.saturating_sub(1) as usize;
    let scroll = t
        .scroll
        .min(level.candidates.len().saturating_sub(rows.max(1)));
    let mut lines = vec![Line::styled(
        format!(
            "  {:<14} {:<14} {:>10} {:>10}  test",
            "cell", "steps into", "q", "path"
        ),
        theme.title(),
    )];
    let before = level.depth.checked_sub(2).map(|d| &t.levels[d]);
    for c in level.candidates.iter().skip(scroll).take(rows) {
        let cell = space.vector(map.state_cell(c.state as usize)).to_string();
        let into = match (c.parent, before) {
            (Some(p), Some(b)) => space
                .vector(map.state_cell(b.candidates[p as usize].state as usize))
                .to_string(),
            _ => event.clone(),
        };
        let (glyph, test, style) = if c.kept {
            ("✓", "≥ ε kept", theme.good())
        } else {
            ("✗", "< ε pruned", theme.warn())
        };
        lines.push(Line::from(vec![
            Span::styled(format!("{glyph} "), style),
            Span::raw(format!(
                "{:<14} {:<14} {:>10} {:>10}  ",
                cell,
                into,
                fmt_probability(c.step),
                fmt_probability(c.path)
            )),
            Span::styled(test, style),
        ]));
    }
    let hidden = level.candidates.len().saturating_sub(scroll + rows);
    if hidden > 0 && lines.len() > 1 {
        lines.pop();
        lines.push(Line::styled(
            format!(
                "  … {} more ({} scrolls)",
                hidden + 1,
                app.keymap.label(Action::TeachDown)
            ),
            theme.dim(),
        ));
    }
    frame.render_widget(Paragraph::new(lines), table);
    let (kept, exact) = t.coverage();
    let ratio = if exact > 0.0 { kept / exact } else { 1.0 };
    let per_depth: Vec<String> = t.levels[..shown]
        .iter()
        .map(|l| {
            let r = if l.exact > 0.0 {
                l.kept_probability / l.exact
            } else {
                1.0
            };
            format!("d{} {:.2}%", l.depth, 100.0 * r)
        })
        .collect();
    let last = if shown == t.levels.len() {
        let nodes: usize = t.levels.iter().map(|l| l.kept.len()).sum();
        Line::styled(
            format!("Search complete: the {nodes} kept cells of all depths are the BPA's tree."),
            theme.good(),
        )
    } else {
        Line::styled(
            format!(
                "{} next depth · {} back",
                app.keymap.label(Action::TeachNext),
                app.keymap.label(Action::TeachBack)
            ),
            theme.dim(),
        )
    };
    frame.render_widget(
        Paragraph::new(vec![
            Line::raw(format!(
                "Coverage {} {:.2}% · Σ kept {} of exact {} to depth {}",
                bar(ratio, 12),
                100.0 * ratio,
                fmt_probability(kept),
                fmt_probability(exact),
                t.levels.len()
            )),
            Line::raw(format!("  per depth: {}", per_depth.join(" · "))),
            last,
        ]),
        foot,
    );
}
