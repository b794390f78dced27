//! The importance view: one row per component event with Fussell-Vesely, RAW, RRW and
//! Birnbaum for P(TE by T) (semantics §9), computed on the same map after the analysis.

use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Cell, Paragraph, Row, Table};

use super::{Theme, explain_note, figures, focused};
use crate::tui::app::{App, Focus};
use ccmt_engine::report::fmt_probability;

const NOTE: &str = "For each change of a component's state a → b, with R = P(TE by T): R0 is the risk with the change impossible, R1 with it certain (whenever in a, in b one step later). FV = (R − R0)/R: the share of the risk that needs the change. RAW = R1/R, RRW = R/R0, Birnbaum = R1 − R0. Each is a forward evolution on the same map: no simulation.";

fn ratio(x: Option<f64>) -> String {
    x.map_or("undefined".to_string(), fmt_probability)
}

pub fn render(frame: &mut Frame<'_>, app: &App, theme: Theme, area: Rect) {
    let title = match &app.analysis {
        Some(a) => format!(
            " Importance of the component events · P(TE ≤ {}) ",
            figures::mission_text(&app.model, a.weights.mission_steps)
        ),
        None => " Importance of the component events ".to_string(),
    };
    let block = theme.block(title, focused(app, Focus::Main));
    let mut inner = block.inner(area);
    frame.render_widget(block, area);
    if app.explain {
        inner = explain_note(frame, theme, inner, NOTE);
    }
    let table = match app.importance() {
        None => {
            let text = if app.analysis.is_some() && app.busy() {
                "computing: the importance follows the analysis"
            } else {
                "no results yet: press m to build the map"
            };
            frame.render_widget(Paragraph::new(text).style(theme.dim()), inner);
            return;
        }
        Some(Err(e)) => {
            frame.render_widget(Paragraph::new(e.clone()).style(theme.error()), inner);
            return;
        }
        Some(Ok(t)) => t,
    };
    if table.events.is_empty() {
        frame.render_widget(
            Paragraph::new(
                "The scenario's components never change state: no component event to rank.",
            )
            .style(theme.dim()),
            inner,
        );
        return;
    }
    let space = &app.model.space;
    let header = Row::new(["component event", "FV", "RAW", "RRW", "Birnbaum"]).style(theme.title());
    let rows: Vec<Row<'_>> = table
        .events
        .iter()
        .map(|i| {
            let c = &space.components[i.event.component];
            let name = format!(
                "{}: {} → {}",
                c.label, c.values[i.event.from as usize], c.values[i.event.to as usize]
            );
            Row::new([
                Cell::from(name),
                Cell::from(ratio(i.fussell_vesely)),
                Cell::from(ratio(i.raw)),
                Cell::from(ratio(i.rrw)),
                Cell::from(fmt_probability(i.birnbaum)),
            ])
        })
        .collect();
    let [top, body] =
        ratatui::layout::Layout::vertical([Constraint::Length(1), Constraint::Min(1)]).areas(inner);
    frame.render_widget(
        Paragraph::new(Line::raw(format!(
            "R = {} · FV: share of the risk needing the event · RAW = R1/R · RRW = R/R0 · B = R1 − R0",
            fmt_probability(table.risk)
        )))
        .style(theme.dim()),
        top,
    );
    let widths = [
        Constraint::Min(24),
        Constraint::Length(11),
        Constraint::Length(11),
        Constraint::Length(11),
        Constraint::Length(11),
    ];
    frame.render_widget(Table::new(rows, widths).header(header), body);
}
