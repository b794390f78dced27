//! The sequence tree pane: the Top Event at the root as in the paper's Figures 7-8, each node
//! with its cell vector, step probability and path probability. Only the rows in the window
//! are drawn.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use ratatui::layout::{Constraint, Layout};

use super::{Theme, explain_note, figures, focused};
use crate::tui::app::confirm::Mark;
use crate::tui::app::{App, Focus};
use crate::tui::tree::SortOrder;
use ccmt_engine::bpa::ROOT;
use ccmt_engine::report::{children, fmt_probability};

const NOTE: &str = "Each node is a cell from which the Top Event is reached along the path to the root. P is the probability of the step towards the parent (q = h × g); path is the product up to the root, given a start in the node's cell. weight is the probability that the system, started as the scenario says, enters the Top Event within the mission time through exactly that sequence: the figure to rank risks by. Paths below ε are pruned and not shown.";

pub fn render(frame: &mut Frame<'_>, app: &mut App, theme: Theme, area: Rect) {
    let stale = if app.analysis.is_some() && !app.analysis_is_current() {
        " · STALE: settings changed"
    } else {
        ""
    };
    let title = match &app.analysis {
        Some(a) => format!(
            " Sequence tree · {} nodes · K={} ε={} · ranked by {}{stale} ",
            a.tree.nodes.len(),
            a.params.depth,
            fmt_probability(a.params.truncation),
            match app.tree.sort {
                SortOrder::Weight => "weight",
                SortOrder::Probability => "path",
                SortOrder::Cell => "cell",
            },
        ),
        None => " Sequence tree ".to_string(),
    };
    let block = theme.block(title, focused(app, Focus::Main));
    let mut inner = block.inner(area);
    frame.render_widget(block, area);
    if app.explain {
        inner = explain_note(frame, theme, inner, NOTE);
    }
    let (Some(analysis), Some(map)) = (app.analysis.clone(), app.map.clone()) else {
        let text = if app.busy() {
            "working: the tree appears when the map and the BPA are done"
        } else {
            "no results yet: press m to build the map"
        };
        frame.render_widget(Paragraph::new(text).style(theme.dim()), inner);
        return;
    };
    let tree = &analysis.tree;
    let space = map.space();
    if inner.height > 3 {
        let [top, rest] =
            Layout::vertical([Constraint::Length(1), Constraint::Min(1)]).areas(inner);
        frame.render_widget(
            Paragraph::new(figures::legend(&app.model, &analysis)).style(theme.dim()),
            top,
        );
        inner = rest;
    }
    let height = inner.height as usize;
    app.tree_height = height;
    app.tree.scroll_into_view(height);
    let matches: std::collections::HashSet<u32> = app
        .tree
        .search
        .as_ref()
        .map(|s| s.matches.iter().copied().collect())
        .unwrap_or_default();
    let event_name = &app.model.top_events[analysis.params.event].name;
    let mut lines = Vec::with_capacity(height);
    let rows = app.tree.rows();
    for (i, row) in rows.iter().enumerate().skip(app.tree.offset).take(height) {
        let selected = i == app.tree.selected;
        let mut spans = Vec::new();
        if row.node == ROOT {
            spans.push(Span::styled(
                format!("◆ {event_name} (Top Event)"),
                theme.event(),
            ));
            if tree.nodes.is_empty() {
                spans.push(Span::styled(
                    format!(
                        "  no sequence with probability ≥ {} within {} steps",
                        fmt_probability(tree.params.truncation),
                        tree.params.depth
                    ),
                    theme.good(),
                ));
            }
        } else {
            let mut prefix = String::new();
            for level in 1..row.level {
                let last = level <= 64 && row.last_mask & (1 << (level - 1)) != 0;
                prefix.push_str(if last { "   " } else { "│  " });
            }
            prefix.push_str(if row.last { "└─" } else { "├─" });
            let n = &tree.nodes[row.node as usize];
            let has_children = !children(tree, row.node).is_empty();
            let marker = if !has_children {
                "  "
            } else if app.tree.is_expanded(row.node) {
                "▾ "
            } else {
                "▸ "
            };
            spans.push(Span::styled(prefix, theme.dim()));
            spans.push(Span::raw(marker));
            if let Some(mark) = app.mark(row.node) {
                spans.push(Span::styled(
                    format!("{} ", mark.glyph()),
                    mark_style(mark, theme),
                ));
            }
            let cell = map.state_cell(n.state as usize);
            let vector = space.vector(cell).to_string();
            let style = if matches.contains(&row.node) {
                theme.accent()
            } else {
                ratatui::style::Style::default()
            };
            spans.push(Span::styled(vector, style));
            spans.push(Span::raw(format!(
                "  P={}  path={}",
                fmt_probability(n.step_probability),
                fmt_probability(n.path_probability)
            )));
            if let Some(&w) = analysis.weights.node.get(row.node as usize) {
                spans.push(Span::raw(format!("  weight={}", fmt_probability(w))));
            }
            if has_children && !app.tree.is_expanded(row.node) {
                spans.push(Span::styled(format!("  (+{})", n.child_count), theme.dim()));
            }
        }
        let mut line = Line::from(spans);
        if selected {
            line = line.style(theme.selected());
        }
        lines.push(line);
    }
    frame.render_widget(Paragraph::new(lines), inner);
}

/// A verdict's colour; the glyph carries the meaning without it.
fn mark_style(mark: Mark, theme: Theme) -> ratatui::style::Style {
    match mark {
        Mark::Confirmed => theme.good(),
        Mark::Artifact => theme.error(),
        Mark::Inconclusive | Mark::Pending => theme.dim(),
    }
}
