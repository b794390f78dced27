//! The scenario editor pane: the size of the scenario, then every editable field under its
//! group, the selected one in reverse video; the field being typed into shows its input and,
//! beneath it, why the text cannot be accepted or what the scenario would become.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{Theme, explain_note, focused};
use crate::tui::app::{App, Focus, size_line};
use crate::tui::editor as doc;
use ccmt_engine::scenario::document::value_text;

const NOTE: &str = "Each field is a value of the scenario file. A change to a failure probability, K or ε re-runs the BPA on the same map; a change to the dynamics, cells, dt or points rebuilds the map.";

pub fn render(frame: &mut Frame<'_>, app: &mut App, theme: Theme, area: Rect) {
    let block = theme.block(" Scenario ", focused(app, Focus::Editor));
    let mut inner = block.inner(area);
    frame.render_widget(block, area);
    if app.explain {
        inner = explain_note(frame, theme, inner, NOTE);
    }
    let width = inner.width as usize;
    let mut lines: Vec<Line<'_>> = Vec::new();
    let mut selected_line = 0usize;
    lines.push(Line::styled(
        clip(&size_line(&app.model), width),
        theme.dim(),
    ));
    // The selected field in full, above the list and never scrolled away: its group, its
    // whole name and its unit.
    let mut head: Vec<Line<'_>> = Vec::new();
    if let Some(field) = app.selected_field() {
        let unit = doc::field_unit(field, &app.model).map_or(String::new(), |u| format!(" [{u}]"));
        for chunk in wrap(&format!("▸ {} · {}{unit}", field.group, field.label), width)
            .into_iter()
            .take(2)
        {
            head.push(Line::styled(chunk, theme.accent()));
        }
    }
    let [head_area, inner] = ratatui::layout::Layout::vertical([
        ratatui::layout::Constraint::Length(head.len() as u16),
        ratatui::layout::Constraint::Min(1),
    ])
    .areas(inner);
    frame.render_widget(Paragraph::new(head), head_area);
    let label_width = width.saturating_sub(12).clamp(8, 30);
    let mut group = String::new();
    for (i, field) in app.fields.iter().enumerate() {
        if field.group != group {
            group.clone_from(&field.group);
            lines.push(Line::styled(clip(&group, width), theme.title()));
        }
        let selected = i == app.editor.selected;
        if selected {
            selected_line = lines.len();
        }
        let live = if field.live { "•" } else { " " };
        let editing = selected && app.editor.editing.is_some();
        let value = match (&app.editor.editing, editing) {
            (Some(e), true) => format!("{}▏", e.input.value()),
            _ => value_text(&app.document.doc, &field.key),
        };
        let value = if let (true, doc::FieldKind::Choice(names)) = (value.is_empty(), field.kind) {
            // Absent, a choice is its first name (the default).
            names[0].to_string()
        } else if value.is_empty() && field.kind == doc::FieldKind::Span {
            format!("{} (horizon)", app.model.analysis.mission_steps)
        } else {
            value
        };
        let label = format!("{live}{:<label_width$}", clip(&field.label, label_width));
        // Typing keeps the cursor's end of a long value (a list) in view.
        let text = if editing {
            clip_front_of_value(&label, &value, width)
        } else {
            clip(&format!("{label} {value}"), width)
        };
        let style = if selected && focused(app, Focus::Editor) {
            theme.selected()
        } else if selected {
            theme.title()
        } else {
            ratatui::style::Style::default()
        };
        lines.push(Line::styled(format!("{text:<width$}"), style));
        if selected {
            let problem = app
                .editor
                .editing
                .as_ref()
                .and_then(|e| e.problem.clone())
                .or_else(|| app.editor.problem.clone());
            if let Some(p) = problem {
                for chunk in wrap(&format!("✗ {p}"), width) {
                    lines.push(Line::styled(chunk, theme.error()));
                }
            } else if let Some(preview) =
                app.editor.editing.as_ref().and_then(|e| e.preview.clone())
            {
                for chunk in wrap(&format!("✓ {preview}"), width) {
                    lines.push(Line::styled(chunk, theme.good()));
                }
            }
        }
    }
    if app.fields.is_empty() {
        lines.push(Line::from(Span::styled(
            "(no editable values)",
            theme.dim(),
        )));
    }
    // Keep the selected field and its message in view.
    let height = inner.height as usize;
    let offset = &mut app.editor.offset;
    if selected_line < *offset + 1 {
        *offset = selected_line.saturating_sub(1);
    } else if selected_line + 2 >= *offset + height {
        *offset = (selected_line + 3).saturating_sub(height);
    }
    let visible: Vec<Line<'_>> = lines.into_iter().skip(*offset).take(height).collect();
    frame.render_widget(Paragraph::new(visible), inner);
}

fn clip(s: &str, width: usize) -> String {
    if s.chars().count() <= width {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(width.saturating_sub(1)).collect();
        t.push('…');
        t
    }
}

/// `label value`, the value losing its first characters (for `…`) where the line is too narrow.
fn clip_front_of_value(label: &str, value: &str, width: usize) -> String {
    let whole = format!("{label} {value}");
    let room = width.saturating_sub(label.chars().count() + 2);
    let n = value.chars().count();
    if whole.chars().count() <= width || room == 0 {
        return clip(&whole, width);
    }
    let tail: String = value.chars().skip(n - room).collect();
    format!("{label} …{tail}")
}

fn wrap(s: &str, width: usize) -> Vec<String> {
    let width = width.max(8);
    let mut out = Vec::new();
    let mut line = String::new();
    for word in s.split(' ') {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            out.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        out.push(line);
    }
    out
}
