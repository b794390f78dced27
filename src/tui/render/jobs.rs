//! The jobs pane: a progress line per running job (bar, cells, samples per second, elapsed
//! time, ETA), or the last status message and what is stale.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::Theme;
use crate::tui::app::App;

/// Lines the pane needs: one per running job, at least one.
pub fn height(app: &App) -> u16 {
    app.jobs.iter().filter(|j| !j.is_finished()).count().max(1) as u16
}

fn bar(ratio: f64, width: usize) -> String {
    let full = (ratio * width as f64).round() as usize;
    format!(
        "{}{}",
        "█".repeat(full.min(width)),
        "░".repeat(width - full.min(width))
    )
}

fn seconds(d: std::time::Duration) -> String {
    format!("{:.1} s", d.as_secs_f64())
}

pub fn render(frame: &mut Frame<'_>, app: &App, theme: Theme, area: Rect) {
    let running: Vec<_> = app.jobs.iter().filter(|j| !j.is_finished()).collect();
    let mut lines = Vec::new();
    for job in &running {
        let p = job.progress();
        let eta = p.eta().map_or("…".to_string(), seconds);
        let mut spans = vec![
            Span::styled(format!(" {:<14}", job.kind.name()), theme.title()),
            Span::raw(bar(p.ratio(), 20)),
            Span::raw(format!(" {:>3.0}% ", 100.0 * p.ratio())),
        ];
        let detail = match job.kind {
            ccmt_engine::jobs::JobKind::Map => format!(
                "{}/{} cells · {:.0} samples/s · {} · elapsed {} · ETA {eta}",
                p.done,
                p.known,
                p.samples_per_second(),
                p.note,
                seconds(p.elapsed)
            ),
            ccmt_engine::jobs::JobKind::Analysis => {
                format!("{} · elapsed {}", p.note, seconds(p.elapsed))
            }
            _ => format!(
                "{}/{} · {} · elapsed {} · ETA {eta}",
                p.done,
                p.known,
                p.note,
                seconds(p.elapsed)
            ),
        };
        spans.push(Span::raw(detail));
        spans.push(Span::styled(
            format!(
                "  [{}] cancel",
                app.keymap.label(crate::tui::keymap::Action::Cancel)
            ),
            theme.dim(),
        ));
        lines.push(Line::from(spans));
    }
    if running.is_empty() {
        let mut spans = vec![Span::raw(format!(" {}", app.status))];
        if app.map.is_some() && !app.map_is_current() {
            spans.push(Span::styled(
                format!(
                    "  · map stale: [{}] rebuild",
                    app.keymap.label(crate::tui::keymap::Action::BuildMap)
                ),
                theme.warn(),
            ));
        }
        lines.push(Line::from(spans));
    }
    frame.render_widget(Paragraph::new(lines), area);
}
