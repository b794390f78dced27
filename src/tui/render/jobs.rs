//! The jobs pane: a progress line per running job (bar, cells, samples per second, elapsed
//! time, a bound on the time left), or the last status message and what is stale.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::Theme;
use crate::tui::app::App;
use ccmt_engine::jobs::Progress;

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

/// The share of the whole build done, at least: the cells mapped against every regular cell
/// of the space (the reachable ones are found as the build goes, so the true total is not
/// known before the end; a build from the cache is done).
pub fn map_ratio(p: &Progress, upper: u64) -> f64 {
    if p.known > 0 && p.done >= p.known && p.note == "from the cache" {
        return 1.0;
    }
    if upper == 0 {
        return 0.0;
    }
    (p.done as f64 / upper as f64).clamp(0.0, 1.0)
}

/// "270 cells mapped of at most 2250 · 300 found so far · level 3 · 1.2e5 samples/s · elapsed
/// 1.0 s · at most 7.3 s left": the time left is an upper bound, every regular cell mapped at
/// the rate so far; before a first cell is done there is no rate to estimate it from.
pub fn map_detail(p: &Progress, upper: u64) -> String {
    let left = if p.done == 0 {
        "time left unknown until the first cells are done".to_string()
    } else {
        let per = p.elapsed.as_secs_f64() / p.done as f64;
        let bound = per * upper.saturating_sub(p.done) as f64;
        format!(
            "at most {} left",
            seconds(std::time::Duration::from_secs_f64(bound))
        )
    };
    format!(
        "{} cells mapped of at most {upper} · {} found so far · {} · {:.0} samples/s · elapsed {} · {left}",
        p.done,
        p.known,
        p.note,
        p.samples_per_second(),
        seconds(p.elapsed)
    )
}

pub fn render(frame: &mut Frame<'_>, app: &App, theme: Theme, area: Rect) {
    let running: Vec<_> = app.jobs.iter().filter(|j| !j.is_finished()).collect();
    let mut lines = Vec::new();
    for job in &running {
        let p = job.progress();
        let (ratio, detail) = match job.kind {
            ccmt_engine::jobs::JobKind::Map => {
                let upper = app.model.space.regular_cells();
                (map_ratio(&p, upper), map_detail(&p, upper))
            }
            ccmt_engine::jobs::JobKind::Analysis => (
                p.ratio(),
                format!("{} · elapsed {}", p.note, seconds(p.elapsed)),
            ),
            _ => (
                p.ratio(),
                format!(
                    "{}/{} · {} · elapsed {} · ETA {}",
                    p.done,
                    p.known,
                    p.note,
                    seconds(p.elapsed),
                    p.eta().map_or("…".to_string(), seconds)
                ),
            ),
        };
        let mut spans = vec![
            Span::styled(format!(" {:<14}", job.kind.name()), theme.title()),
            Span::raw(bar(ratio, 20)),
            Span::raw(format!(" {:>3.0}% ", 100.0 * ratio)),
        ];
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn progress(done: u64, known: u64, secs: f64, note: &str) -> Progress {
        Progress {
            done,
            known,
            samples: done * 16,
            elapsed: Duration::from_secs_f64(secs),
            note: note.into(),
        }
    }

    #[test]
    fn the_whole_build_is_estimated_not_the_front() {
        // The front is 98 % done, the space holds ten times the cells mapped.
        let p = progress(100, 102, 2.0, "level 4");
        assert_eq!(p.ratio(), 100.0 / 102.0);
        assert_eq!(map_ratio(&p, 1000), 0.1);
        // 2 s for 100 cells: the 900 left take at most 18 s at that rate.
        let text = map_detail(&p, 1000);
        assert!(text.contains("100 cells mapped of at most 1000"), "{text}");
        assert!(text.contains("at most 18.0 s left"), "{text}");
    }

    #[test]
    fn no_estimate_before_the_first_cells() {
        let p = progress(0, 40, 0.5, "level 0");
        assert_eq!(map_ratio(&p, 1000), 0.0);
        assert!(map_detail(&p, 1000).contains("time left unknown"));
        assert_eq!(map_ratio(&progress(1, 1, 0.1, "from the cache"), 1000), 1.0);
    }
}
