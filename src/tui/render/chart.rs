//! The chart of `P(Top Event by step k)` from forward evolution, on a log scale, for the
//! current design and the one before it, so that a change of thresholds shows as a moving
//! curve.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Span;
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Paragraph};

use super::{Theme, explain_note, focused};
use crate::tui::app::{App, Focus, curve};
use ccmt_engine::report::fmt_probability;

const NOTE: &str = "Forward evolution P(k+1) = Q P(k) from the initial cell, with the Top Event absorbing: the probability of having reached it by step k. The dotted curve is the design before the last edit.";

/// Probabilities below this are drawn at it.
const FLOOR: f64 = 1e-16;

fn points(values: &[f64]) -> Vec<(f64, f64)> {
    values
        .iter()
        .enumerate()
        .map(|(k, &p)| (k as f64, p.max(FLOOR).log10()))
        .collect()
}

pub fn render(frame: &mut Frame<'_>, app: &App, theme: Theme, area: Rect) {
    let event = &app.model.top_events[0].name;
    let block = theme.block(
        format!(" P({event} by step k) · forward evolution "),
        focused(app, Focus::Main),
    );
    let mut inner = block.inner(area);
    frame.render_widget(block, area);
    if app.explain {
        inner = explain_note(frame, theme, inner, NOTE);
    }
    let Some(analysis) = &app.analysis else {
        frame.render_widget(Paragraph::new("no results yet").style(theme.dim()), inner);
        return;
    };
    let values = curve(analysis);
    if values.iter().all(|&p| p == 0.0) {
        frame.render_widget(
            Paragraph::new(format!(
                "The Top Event is not reached within {} steps ({} {}) from the initial state.",
                values.len().saturating_sub(1),
                ccmt_engine::report::fmt_number(
                    values.len().saturating_sub(1) as f64 * app.model.dt_in_unit()
                ),
                app.model.time_unit.symbol()
            ))
            .style(theme.good()),
            inner,
        );
        return;
    }
    let current = points(&values);
    let previous = app.previous_curve.as_deref().map(points);
    let all = current.iter().chain(previous.iter().flatten());
    let lowest = all
        .clone()
        .map(|p| p.1)
        .fold(0.0f64, f64::min)
        .floor()
        .min(-1.0);
    let steps = current.len().saturating_sub(1).max(1) as f64;
    let final_p = curve(analysis).last().copied().unwrap_or(0.0);
    let stale = if app.analysis_is_current() {
        ""
    } else {
        " (stale)"
    };
    let mut datasets = vec![
        Dataset::default()
            .name(format!(
                "current{stale}: {} at k={}",
                fmt_probability(final_p),
                steps as usize
            ))
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(if theme.color {
                Style::default().fg(Color::Cyan)
            } else {
                Style::default()
            })
            .data(&current),
    ];
    if let Some(prev) = &previous {
        let last = 10f64.powf(prev.last().map_or(FLOOR.log10(), |p| p.1));
        datasets.push(
            Dataset::default()
                .name(format!("previous: {}", fmt_probability(last)))
                .marker(Marker::Dot)
                .graph_type(GraphType::Scatter)
                .style(if theme.color {
                    Style::default().fg(Color::Magenta)
                } else {
                    Style::default()
                })
                .data(prev),
        );
    }
    let y_labels: Vec<Span<'_>> = [lowest, lowest / 2.0, 0.0]
        .iter()
        .map(|&e| Span::raw(format!("1e{}", e.round() as i32)))
        .collect();
    let chart = Chart::new(datasets)
        .x_axis(
            Axis::default()
                .title(format!(
                    "step k (dt = {} {})",
                    ccmt_engine::report::fmt_number(app.model.dt_in_unit()),
                    app.model.time_unit.symbol()
                ))
                .bounds([0.0, steps])
                .labels(vec![
                    Span::raw("0"),
                    Span::raw(format!("{}", (steps / 2.0) as usize)),
                    Span::raw(format!("{}", steps as usize)),
                ]),
        )
        .y_axis(
            Axis::default()
                .title("P (log)")
                .bounds([lowest, 0.0])
                .labels(y_labels),
        );
    frame.render_widget(chart, inner);
}
