//! The cell grid: the cell space projected on two variables (across: the one with the most
//! cells, x for the car; down: the next), marking the Top Event cells, the mapped cells, the
//! probability of reaching the Top Event within `K` steps from each (a glyph ramp, coloured when
//! colour is on), and the selected sequence as its step numbers. Several cells that share a
//! screen position show the largest probability among them.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{Theme, explain_note, focused};
use crate::tui::app::{App, Focus};
use ccmt_engine::bpa::ROOT;
use ccmt_engine::space::RegionKind;

/// Glyphs from below 1e-8 (first) to at least 0.1 (last).
pub const RAMP: [char; 9] = ['.', ':', '-', '=', '+', '*', '#', '%', '@'];

const NOTE: &str = "Each character is a column of cells with these two values (others summed out). X: Top Event; ·: mapped, the event not reachable within K steps; . to @: probability of reaching it within K steps, by decade (. < 1e-8, @ ≥ 0.1); digits: the selected sequence, step by step.";

/// The glyph of a probability of reaching the event.
pub fn glyph(p: f64) -> char {
    if p <= 0.0 {
        return '·';
    }
    let decade = p.log10().floor() as i32; // -1 for [0.1, 1)
    let index = (decade + 9).clamp(0, 8) as usize;
    RAMP[index]
}

pub fn render(frame: &mut Frame<'_>, app: &App, theme: Theme, area: Rect) {
    // What the grid reads: the results with their own map and model, or, before any results,
    // the latest map when it was built for the current model.
    let (model, map, analysis) = match &app.results {
        Some(r) => (&*r.model, Some(&*r.map), Some(&*r.analysis)),
        None => (
            &*app.model,
            app.map.as_deref().filter(|_| app.map_is_current()),
            None,
        ),
    };
    let space = &model.space;
    let xv = &space.variables[app.grid.x];
    let yv = app.grid.y.map(|y| &space.variables[y]);
    let config = match app.grid.config {
        None => "all configurations".to_string(),
        Some(c) => {
            let states = space.config_states(ccmt_engine::space::ConfigId(c));
            space
                .components
                .iter()
                .zip(&states)
                .map(|(comp, &s)| comp.values[s as usize].clone())
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let down = yv.map_or("configuration", |v| v.label.as_str());
    let stale = if app.results.is_some() && !app.analysis_is_current() {
        " · STALE: settings changed"
    } else {
        ""
    };
    let title = format!(
        " Cell grid · {} across, {down} down · {config}{stale} ",
        xv.label
    );
    let block = theme.block(title, focused(app, Focus::Main));
    let mut inner = block.inner(area);
    frame.render_widget(block, area);
    if app.explain {
        inner = explain_note(frame, theme, inner, NOTE);
    }
    let [plot, legend] = Layout::vertical([Constraint::Min(3), Constraint::Length(2)]).areas(inner);
    // Rows of configurations are named by their component states; a whole number of
    // characters for the widest name, within a third of the pane.
    let config_name = |c: u32| -> String {
        let states = space.config_states(ccmt_engine::space::ConfigId(c));
        space
            .components
            .iter()
            .zip(&states)
            .map(|(comp, &s)| comp.values[s as usize].clone())
            .collect::<Vec<_>>()
            .join(",")
    };
    let widest = match yv {
        None => (0..space.configs())
            .map(|c| config_name(c).chars().count())
            .max(),
        Some(v) => (0..v.cells)
            .map(|j| {
                ccmt_engine::report::fmt_number(v.range(j).0)
                    .chars()
                    .count()
            })
            .max(),
    };
    let label_chars = widest
        .unwrap_or(8)
        .clamp(8, (plot.width / 3).max(8) as usize);
    let label_width = label_chars as u16 + 1;
    let cols = plot.width.saturating_sub(label_width).max(1) as usize;
    let rows = plot.height.saturating_sub(1).max(1) as usize;
    let nx = xv.cells as usize;
    // The zoomed window across: cells x0 .. x0 + wx.
    let wx = nx.div_ceil(app.grid.zoom.max(1) as usize).max(1).min(nx);
    let x0 = (app.grid.first as usize).min(nx - wx);
    let ny = yv.map_or(space.configs() as usize, |v| v.cells as usize);
    // The row coordinate of a cell: its partition of the variable down, or its configuration.
    let y_of = |partitions: &[u32], config: u32| -> usize {
        match app.grid.y {
            Some(y) => partitions[y] as usize,
            None => config as usize,
        }
    };
    // Values per cell of the projection first, then per screen character: a character
    // covers one or more cells (a wide space) or a cell covers several characters (a narrow one).
    let cell_at = |jx: usize, jy: usize| jy * nx + jx;
    let mut reach = vec![f64::NAN; nx * ny]; // NaN: nothing mapped here
    let mut event = vec![false; nx * ny];
    let mut path: Vec<Option<usize>> = vec![None; nx * ny];
    // The Top Event box, from its partitions (whatever the map holds).
    let e = &model.top_events[analysis.map_or(0, |a| a.params.event)];
    if let Some(ranges) = &e.partitions {
        let (ax, bx) = ranges[app.grid.x];
        let rows_in_event: Vec<usize> = match app.grid.y {
            Some(y) => (ranges[y].0..=ranges[y].1).map(|j| j as usize).collect(),
            None => (0..space.configs())
                .filter(|&c| {
                    let states = space.config_states(ccmt_engine::space::ConfigId(c));
                    e.components
                        .iter()
                        .zip(&states)
                        .all(|(allowed, &s)| allowed[s as usize])
                })
                .map(|c| c as usize)
                .collect(),
        };
        for jx in ax..=bx {
            for &jy in &rows_in_event {
                event[cell_at(jx as usize, jy)] = true;
            }
        }
    }
    if let Some(map) = map {
        let mut partitions = vec![0u32; space.variables.len()];
        let mut modes = vec![0u32; space.modes.len()];
        for (region, cfg) in map.simulated_cells() {
            if app.grid.config.is_some_and(|c| c != cfg.0) {
                continue;
            }
            let id = map.region(region);
            if space.region_kind(id) != RegionKind::Regular {
                continue;
            }
            space.decode_region(id, &mut partitions, &mut modes);
            let at = cell_at(partitions[app.grid.x] as usize, y_of(&partitions, cfg.0));
            let state = map.state(region, cfg);
            let p = analysis
                .and_then(|a| a.reach.get(state).copied())
                .unwrap_or(0.0);
            reach[at] = if reach[at].is_nan() {
                p
            } else {
                reach[at].max(p)
            };
        }
        if let (Some(a), Some(node)) = (analysis, app.tree.selected_node())
            && node != ROOT
        {
            for (k, &i) in a.tree.path(node).iter().enumerate() {
                let cell = map.state_cell(a.tree.nodes[i as usize].state as usize);
                if space.region_kind(cell.region) != RegionKind::Regular {
                    continue;
                }
                space.decode_region(cell.region, &mut partitions, &mut modes);
                let at = cell_at(
                    partitions[app.grid.x] as usize,
                    y_of(&partitions, cell.config.0),
                );
                path[at].get_or_insert(k);
            }
        }
    }
    let width = cols;
    let height = ny.min(rows);
    // The cells under screen column `c` (row `r`, counted from the top).
    let span = |c: usize, n: usize, screen: usize| -> std::ops::Range<usize> {
        let a = c * n / screen;
        let b = ((c + 1) * n / screen).max(a + 1).min(n);
        a..b
    };
    let mut lines = Vec::with_capacity(height + 1);
    for r in 0..height {
        let ys = span(height - 1 - r, ny, height);
        let label = match yv {
            Some(v) => ccmt_engine::report::fmt_number(v.range(ys.start as u32).0),
            None => config_name(ys.start as u32),
        };
        let mut spans = vec![Span::styled(
            format!("{:>label_chars$} ", clip_left(&label, label_chars)),
            theme.dim(),
        )];
        for c in 0..width {
            let xs = span(c, wx, width);
            let xs = xs.start + x0..xs.end + x0;
            let mut step: Option<usize> = None;
            let mut in_event = false;
            let mut p = f64::NAN;
            for jy in ys.clone() {
                for jx in xs.clone() {
                    let at = cell_at(jx, jy);
                    if let Some(k) = path[at] {
                        step = Some(step.map_or(k, |s: usize| s.min(k)));
                    }
                    in_event |= event[at];
                    if !reach[at].is_nan() {
                        p = if p.is_nan() {
                            reach[at]
                        } else {
                            p.max(reach[at])
                        };
                    }
                }
            }
            let (ch, style) = if let Some(k) = step {
                (
                    char::from_digit((k % 10) as u32, 10).unwrap_or('?'),
                    theme.selected(),
                )
            } else if in_event {
                ('X', theme.event())
            } else if p.is_nan() {
                (' ', Style::default())
            } else {
                (glyph(p), ramp_style(theme, p))
            };
            spans.push(Span::styled(ch.to_string(), style));
        }
        lines.push(Line::from(spans));
    }
    let (lo, _) = xv.range(x0 as u32);
    let (_, hi) = xv.range((x0 + wx - 1) as u32);
    let (lo, hi) = (
        ccmt_engine::report::fmt_number(lo),
        ccmt_engine::report::fmt_number(hi),
    );
    let zoom = if wx < nx {
        format!(
            " ({}×, cells {}–{} of {nx})",
            app.grid.zoom,
            x0 + 1,
            x0 + wx
        )
    } else {
        String::new()
    };
    let units = format!("{} {}{zoom}", xv.unit, "");
    let middle = width.saturating_sub(lo.chars().count() + hi.chars().count());
    lines.push(Line::styled(
        format!(
            "{:>label_chars$} {lo}{:^middle$}{hi}",
            "",
            clip_left(units.trim_end(), middle.saturating_sub(2)),
        ),
        theme.dim(),
    ));
    frame.render_widget(Paragraph::new(lines), plot);
    let legend_text = vec![
        Line::from(vec![
            Span::styled("X", theme.event()),
            Span::raw(" Top Event  "),
            Span::raw("· mapped, unreachable in K  "),
            Span::styled("0-9", theme.selected()),
            Span::raw(" selected sequence"),
        ]),
        Line::raw(format!(
            "P(event within K): {}  (< 1e-8 … ≥ 0.1)   [{} {}: axes, {}: configuration]",
            RAMP.iter().collect::<String>(),
            app.keymap.label(crate::tui::keymap::Action::XAxis),
            app.keymap.label(crate::tui::keymap::Action::YAxis),
            app.keymap.label(crate::tui::keymap::Action::ConfigFilter),
        )),
    ];
    frame.render_widget(Paragraph::new(legend_text), legend);
}

fn clip_left(s: &str, width: usize) -> String {
    let n = s.chars().count();
    if n <= width {
        s.to_string()
    } else {
        s.chars().skip(n - width).collect()
    }
}

fn ramp_style(theme: Theme, p: f64) -> Style {
    if !theme.color || p <= 0.0 {
        return Style::default();
    }
    let decade = (p.log10().floor() as i32).clamp(-9, -1);
    let color = match decade {
        -1 => Color::Red,
        -2 | -3 => Color::LightRed,
        -4 | -5 => Color::Yellow,
        -6 | -7 => Color::Green,
        _ => Color::Blue,
    };
    Style::default().fg(color)
}
