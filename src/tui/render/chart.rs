//! The chart of `P(Top Event by step k)` from forward evolution, on a log scale with a tick
//! at every decade (or every few where they would crowd), for the current design and a
//! pinned reference; a cursor reads both curves at one step, and a table below compares the
//! two designs' figures. The legend is a line of its own, so it shows at any width.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Paragraph};

use super::{Theme, explain_note, focused};
use crate::tui::app::{App, Figures, Focus};
use crate::tui::keymap::Action;
use ccmt_engine::report::{fmt_number, fmt_probability};

const NOTE: &str = "Forward evolution P(k+1) = Q P(k) from the initial cell, with the Top Event absorbing: the probability of having reached it by step k. The dotted curve is the pinned reference design (P pins the current one); the vertical line is the cursor (h/l). With the band on (u), the 5 % and 95 % curves come from sampling the failure data's error factors or bounds on the same map.";

/// Probabilities below this are drawn at it.
const FLOOR: f64 = 1e-16;

fn points(values: &[f64]) -> Vec<(f64, f64)> {
    values
        .iter()
        .enumerate()
        .map(|(k, &p)| (k as f64, p.max(FLOOR).log10()))
        .collect()
}

/// The decades the y axis is labelled at, from `lowest` (a negative whole number, a multiple
/// of the step) to 0, evenly spaced so that ratatui's evenly spread labels sit on them; at
/// most `room` labels.
pub fn decade_ticks(lowest: i32, room: usize) -> (i32, Vec<i32>) {
    let span = lowest.unsigned_abs().max(1);
    let room = room.max(2) as u32;
    let step = (1..=span)
        .find(|s| span.div_ceil(*s) < room)
        .unwrap_or(span);
    let bottom = -((span.div_ceil(step) * step) as i32);
    let step = step as i32;
    (
        bottom,
        (0..=(-bottom / step)).map(|i| bottom + i * step).collect(),
    )
}

fn curve_style(theme: Theme, color: Color) -> Style {
    if theme.color {
        Style::default().fg(color)
    } else {
        Style::default()
    }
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
    let event = app.results.as_ref().map_or_else(
        || app.model.top_events[app.event].name.clone(),
        |r| r.figures.event.clone(),
    );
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
    let Some(results) = &app.results else {
        frame.render_widget(Paragraph::new("no results yet").style(theme.dim()), inner);
        return;
    };
    let model = &results.model;
    let figures = &results.figures;
    let values = &figures.curve;
    let reference = app.reference.as_ref().map(|r| &*r.figures);
    if values.iter().all(|&p| p == 0.0) && reference.is_none() {
        frame.render_widget(
            Paragraph::new(format!(
                "The Top Event is not reached within {} steps ({} {}) from the initial state.",
                values.len().saturating_sub(1),
                fmt_number(values.len().saturating_sub(1) as f64 * model.dt_in_unit()),
                model.time_unit.symbol()
            ))
            .style(theme.good()),
            inner,
        );
        return;
    }
    let table_height = if reference.is_some() { 9 } else { 0 };
    let table_height = table_height.min(inner.height.saturating_sub(8));
    let [legend_area, plot, readout, table] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(5),
        Constraint::Length(1),
        Constraint::Length(table_height),
    ])
    .areas(inner);
    let current = points(values);
    let pinned = reference.map(|f| points(&f.curve));
    let band = band_points(app);
    let lowest = current
        .iter()
        .chain(pinned.iter().flatten())
        .chain(band.iter().flat_map(|(lo, hi)| lo.iter().chain(hi)))
        .map(|p| p.1)
        .fold(0.0f64, f64::min)
        .floor()
        .min(-1.0) as i32;
    let (bottom, ticks) = decade_ticks(lowest, (plot.height as usize / 2).max(2));
    let steps = current
        .len()
        .max(pinned.as_ref().map_or(0, Vec::len))
        .saturating_sub(1)
        .max(1);
    let last = values.len().saturating_sub(1);
    let cursor = app.chart_cursor.unwrap_or(last).min(last);
    let cursor_line = [(cursor as f64, f64::from(bottom)), (cursor as f64, 0.0)];
    let stale = if app.analysis_is_current() {
        ""
    } else {
        " (stale)"
    };
    let mut legend = vec![
        Span::styled("━ ", curve_style(theme, Color::Cyan)),
        Span::raw(format!(
            "current{stale}: {} at k={last}",
            fmt_probability(figures.p_horizon())
        )),
    ];
    let mut datasets = vec![
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(curve_style(theme, Color::Cyan))
            .data(&current),
    ];
    match (&pinned, app.reference.as_ref()) {
        (Some(prev), Some(r)) => {
            legend.push(Span::styled("   ∙ ", curve_style(theme, Color::Magenta)));
            legend.push(Span::raw(format!(
                "reference: {} ({})",
                fmt_probability(r.figures.p_horizon()),
                r.label
            )));
            datasets.push(
                Dataset::default()
                    .marker(Marker::Dot)
                    .graph_type(GraphType::Scatter)
                    .style(curve_style(theme, Color::Magenta))
                    .data(prev),
            );
        }
        _ => legend.push(Span::styled(
            format!(
                "   [{}] pins this design as the reference",
                app.keymap.label(Action::PinReference)
            ),
            theme.dim(),
        )),
    }
    if let Some((low, high)) = &band {
        let style = curve_style(theme, Color::Yellow);
        let at = |p: &Points| 10f64.powf(p.last().map_or(FLOOR.log10(), |p| p.1));
        legend.push(Span::styled("   · ", style));
        legend.push(Span::raw(format!(
            "5–95 %: {} – {}",
            fmt_probability(at(low)),
            fmt_probability(at(high))
        )));
        for data in [high, low] {
            datasets.push(
                Dataset::default()
                    .marker(Marker::Dot)
                    .graph_type(GraphType::Line)
                    .style(style)
                    .data(data),
            );
        }
    }
    datasets.push(
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(theme.dim())
            .data(&cursor_line),
    );
    frame.render_widget(Paragraph::new(Line::from(legend)), legend_area);
    let y_labels: Vec<Span<'_>> = ticks
        .iter()
        .map(|&e| Span::raw(if e == 0 { "1".into() } else { format!("1e{e}") }))
        .collect();
    let chart = Chart::new(datasets)
        .x_axis(
            Axis::default()
                .title(format!(
                    "step k (dt = {} {})",
                    fmt_number(model.dt_in_unit()),
                    model.time_unit.symbol()
                ))
                .bounds([0.0, steps as f64])
                .labels(vec![
                    Span::raw("0"),
                    Span::raw(format!("{}", steps / 2)),
                    Span::raw(format!("{steps}")),
                ]),
        )
        .y_axis(
            Axis::default()
                .title("P")
                .bounds([f64::from(bottom), 0.0])
                .labels(y_labels),
        );
    frame.render_widget(chart, plot);
    frame.render_widget(
        Paragraph::new(readout_line(app, figures, reference, cursor)),
        readout,
    );
    if let Some(r) = reference
        && table.height > 0
    {
        frame.render_widget(Paragraph::new(comparison(r, figures, model, theme)), table);
    }
}

/// "cursor k = 12 (0.6 s): current 1.2e-6 · reference 3.0e-7 · ×4.0"
fn readout_line<'a>(
    app: &App,
    current: &Figures,
    reference: Option<&Figures>,
    k: usize,
) -> Line<'a> {
    let model = app.results.as_ref().map_or(&*app.model, |r| &*r.model);
    let at = |f: &Figures| f.curve.get(k).copied();
    let mut text = format!(
        "cursor k = {k} ({} {}): current {}",
        fmt_number(k as f64 * model.dt_in_unit()),
        model.time_unit.symbol(),
        at(current).map_or("–".into(), fmt_probability)
    );
    if let Some(r) = reference {
        text.push_str(&format!(
            " · reference {}",
            at(r).map_or("– (beyond its horizon)".into(), fmt_probability)
        ));
        if let (Some(c), Some(p)) = (at(current), at(r))
            && p > 0.0
        {
            text.push_str(&format!(" · ×{}", fmt_number(c / p)));
        }
    }
    Line::raw(text)
}

/// The figures of the reference and the current design side by side.
fn comparison<'a>(
    r: &Figures,
    c: &Figures,
    model: &ccmt_engine::model::Model,
    theme: Theme,
) -> Vec<Line<'a>> {
    let mission = format!(
        "{} {}",
        fmt_number(c.mission_steps as f64 * model.dt_in_unit()),
        model.time_unit.symbol()
    );
    let rows: Vec<(String, String, String)> = vec![
        ("Top Event".into(), r.event.clone(), c.event.clone()),
        (
            "P(TE by the last step)".to_string(),
            fmt_probability(r.p_horizon()),
            fmt_probability(c.p_horizon()),
        ),
        (
            format!("P(TE within {mission})"),
            fmt_probability(r.p_mission),
            fmt_probability(c.p_mission),
        ),
        (
            "fault sequences".into(),
            r.fault_sequences.to_string(),
            c.fault_sequences.to_string(),
        ),
        (
            "  their weight".into(),
            fmt_probability(r.fault_weight),
            fmt_probability(c.fault_weight),
        ),
        ("nodes".into(), r.nodes.to_string(), c.nodes.to_string()),
        (
            "coverage".into(),
            format!("{:.4}%", 100.0 * r.coverage),
            format!("{:.4}%", 100.0 * c.coverage),
        ),
        (
            "K · ε".into(),
            format!(
                "{} · {}",
                r.depth,
                fmt_probability(r.truncation.threshold())
            ),
            format!(
                "{} · {}",
                c.depth,
                fmt_probability(c.truncation.threshold())
            ),
        ),
    ];
    let mut out = vec![Line::styled(
        format!("{:<24} {:>16} {:>16}", "", "reference", "current"),
        theme.title(),
    )];
    for (what, a, b) in rows {
        let mark = if a == b { " " } else { "≠" };
        out.push(Line::raw(format!("{what:<24} {a:>16} {b:>16} {mark}")));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::decade_ticks;

    #[test]
    fn every_decade_while_they_fit_else_evenly_every_few() {
        assert_eq!(decade_ticks(-3, 10), (-3, vec![-3, -2, -1, 0]));
        // Sixteen decades in five labels: every fourth.
        assert_eq!(decade_ticks(-16, 5), (-16, vec![-16, -12, -8, -4, 0]));
        // Seven decades in four labels: every third, the bottom moved down to -9.
        assert_eq!(decade_ticks(-7, 4), (-9, vec![-9, -6, -3, 0]));
        assert_eq!(decade_ticks(0, 4), (-1, vec![-1, 0]));
    }
}
