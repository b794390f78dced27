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

/// Marks a search match in the tree.
pub const MATCH_GLYPH: &str = "»";
/// Marks a step that changes a component's state.
pub const CHANGE_GLYPH: &str = "↯";

const NOTE: &str = "Each node is a cell from which the Top Event is reached along the path to the root. P is the probability of the step towards the parent (q = h × g); path is the product up to the root, given a start in the node's cell. weight is the probability that the system, started as the scenario says, enters the Top Event within the mission time through exactly that sequence: the figure to rank risks by. Paths below ε are pruned and not shown. ↯: the step changes a component's state; »: a search match.";

pub fn render(frame: &mut Frame<'_>, app: &mut App, theme: Theme, area: Rect) {
    let title = title(app);
    let block = theme.block(title, focused(app, Focus::Main));
    let mut inner = block.inner(area);
    frame.render_widget(block, area);
    if app.explain {
        inner = explain_note(frame, theme, inner, NOTE);
    }
    // The Arcs only: the frame must not copy the results' key.
    let Some((analysis, map, model)) = app.results.as_ref().map(|r| {
        (
            std::sync::Arc::clone(&r.analysis),
            std::sync::Arc::clone(&r.map),
            std::sync::Arc::clone(&r.model),
        )
    }) else {
        let text = if app.busy() {
            "working: the tree appears when the map and the BPA are done"
        } else {
            "no results yet: press m to build the map"
        };
        frame.render_widget(Paragraph::new(text).style(theme.dim()), inner);
        return;
    };
    if let Some(line) = summary(app) {
        let [top, rest] = ratatui::layout::Layout::vertical([
            ratatui::layout::Constraint::Length(1),
            ratatui::layout::Constraint::Min(1),
        ])
        .areas(inner);
        frame.render_widget(Paragraph::new(line).style(theme.dim()), top);
        inner = rest;
    }
    let tree = &analysis.tree;
    let space = map.space();
    if inner.height > 3 {
        let [top, rest] =
            Layout::vertical([Constraint::Length(1), Constraint::Min(1)]).areas(inner);
        frame.render_widget(
            Paragraph::new(figures::legend(&model, &analysis)).style(theme.dim()),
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
    let event_name = &model.top_events[analysis.params.event].name;
    // Guide lines take at most a third of the pane; deeper rows show their depth instead.
    let guide_room = (inner.width as usize / 3 / 3).max(4);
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
                        fmt_probability(tree.params.truncation.threshold()),
                        tree.params.depth
                    ),
                    theme.good(),
                ));
            }
        } else {
            let prefix = guides(row, guide_room);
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
            // Marks are glyphs as well as colours: » a search match, ↯ a step that changes
            // a component's state.
            if matches.contains(&row.node) {
                spans.push(Span::styled(
                    format!("{MATCH_GLYPH}{vector}"),
                    theme.accent(),
                ));
            } else {
                spans.push(Span::raw(vector));
            }
            if crate::tui::app::step_changes_component(tree, &map, row.node) {
                spans.push(Span::styled(format!(" {CHANGE_GLYPH}"), theme.warn()));
            }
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

/// The title: the tree's size, K and ε, and whether the results are stale.
fn title(app: &App) -> String {
    let Some(results) = &app.results else {
        return " Sequence tree ".to_string();
    };
    let f = &results.figures;
    let stale = if app.analysis_is_current() {
        ""
    } else {
        " · STALE: settings changed"
    };
    format!(
        " Sequence tree{stale} · {} nodes · K={} ε={} · ranked by {} ",
        f.nodes,
        f.depth,
        fmt_probability(f.truncation.threshold()),
        match app.tree.sort {
            SortOrder::Weight => "weight",
            SortOrder::Probability => "path",
            SortOrder::Cell => "cell",
        },
    )
}

/// The line above the rows: the fault sequences and their weight, the search position, and
/// the pinned reference's figures beside them.
fn summary(app: &App) -> Option<String> {
    let f = &app.results.as_ref()?.figures;
    let mut out = format!(
        "{} fault sequences, weight {}",
        f.fault_sequences,
        fmt_probability(f.fault_weight)
    );
    if let Some(search) = &app.tree.search {
        if search.matches.is_empty() {
            out.push_str(&format!(" · no match for `{}`", search.query));
        } else {
            out.push_str(&format!(
                " · match {} of {}",
                search.current + 1,
                search.matches.len()
            ));
        }
    }
    if let Some(r) = &app.reference {
        let rf = &r.figures;
        out.push_str(&format!(
            " · reference {} nodes, {} fault sequences, weight {}",
            rf.nodes,
            rf.fault_sequences,
            fmt_probability(rf.fault_weight)
        ));
    }
    Some(out)
}

/// The guide lines in front of a row. At most `room` levels of guides are drawn; a deeper
/// row shows its depth and the guides of its last levels ("‹23›│  │  └─").
fn guides(row: &crate::tui::tree::Row, room: usize) -> String {
    let level = row.level as usize;
    let mut prefix = String::new();
    let first = if level > room {
        prefix.push_str(&format!("‹{level}›"));
        level - room + 1
    } else {
        1
    };
    for l in first..level {
        let last = l <= 64 && row.last_mask & (1 << (l - 1)) != 0;
        prefix.push_str(if last { "   " } else { "│  " });
    }
    prefix.push_str(if row.last { "└─" } else { "├─" });
    prefix
}

/// A verdict's colour; the glyph carries the meaning without it.
fn mark_style(mark: Mark, theme: Theme) -> ratatui::style::Style {
    match mark {
        Mark::Confirmed => theme.good(),
        Mark::Artifact => theme.error(),
        Mark::Inconclusive | Mark::Pending => theme.dim(),
    }
}
