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

const NOTE: &str = "Forward evolution P(k+1) = Q P(k) from the initial cell, with the Top Event absorbing: the probability of having reached it by step k. The dotted curve is the design before the last edit. With the band on (u), the 5 % and 95 % curves come from sampling the failure data's error factors or bounds on the same map.";

/// Probabilities below this are drawn at it.
const FLOOR: f64 = 1e-16;

fn points(values: &[f64]) -> Vec<(f64, f64)> {
    values
        .iter()
        .enumerate()
        .map(|(k, &p)| (k as f64, p.max(FLOOR).log10()))
        .collect()
}

/// A curve as the chart draws it: (step, log10 P).
type Points = Vec<(f64, f64)>;

/// The 5 and 95 % curves of the failure data's uncertainty, when the band is on and sampled
/// for the analysis on screen.
fn band_points(app: &App) -> Option<(Points, Points)> {
    if !app.figures.band {
        return None;
    }
    let Some(Ok(u)) = app.uncertainty() else {
        return None;
    };
    let low: Vec<f64> = u.curve.iter().map(|q| q.p05).collect();
    let high: Vec<f64> = u.curve.iter().map(|q| q.p95).collect();
    Some((points(&low), points(&high)))
}

/// What the title says of the band.
fn band_note(app: &App) -> String {
    if !app.figures.band {
        return String::new();
    }
    match app.uncertainty() {
        Some(Ok(u)) => format!(" · 5–95 % band of {} samples", u.samples),
        Some(Err(_)) => " · no band (see the status line)".to_string(),
        None if !app.has_uncertain_data() => " · no band: no uncertain failure data".to_string(),
        None => " · sampling the band…".to_string(),
    }
}

pub fn render(frame: &mut Frame<'_>, app: &App, theme: Theme, area: Rect) {
    let event = &app.model.top_events[0].name;
    let block = theme.block(
        format!(
            " P({event} by step k) · forward evolution{} ",
            band_note(app)
        ),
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
    let band = band_points(app);
    let all = current
        .iter()
        .chain(previous.iter().flatten())
        .chain(band.iter().flat_map(|(lo, hi)| lo.iter().chain(hi)));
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
    if let Some((low, high)) = &band {
        let style = if theme.color {
            Style::default().fg(Color::Yellow)
        } else {
            Style::default()
        };
        let at = |p: &Vec<(f64, f64)>| 10f64.powf(p.last().map_or(FLOOR.log10(), |p| p.1));
        for (name, data) in [
            (format!("95 %: {}", fmt_probability(at(high))), high),
            (format!("5 %: {}", fmt_probability(at(low))), low),
        ] {
            datasets.push(
                Dataset::default()
                    .name(name)
                    .marker(Marker::Dot)
                    .graph_type(GraphType::Line)
                    .style(style)
                    .data(data),
            );
        }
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
