//! Popups over the panes: help generated from the live keymap, confirmations, prompts and
//! messages.

use ratatui::Frame;
use ratatui::layout::{Constraint, Flex, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph, Wrap};

use super::Theme;
use crate::tui::app::{App, Popup};
use crate::tui::keymap::{Action, Context};

fn centred(area: Rect, width: u16, height: u16) -> Rect {
    let [v] = Layout::vertical([Constraint::Length(height.min(area.height))])
        .flex(Flex::Center)
        .areas(area);
    let [h] = Layout::horizontal([Constraint::Length(width.min(area.width))])
        .flex(Flex::Center)
        .areas(v);
    h
}

pub fn render(frame: &mut Frame<'_>, app: &mut App, theme: Theme, area: Rect) {
    let help_lines = if matches!(app.popup, Some(Popup::Help { .. })) {
        help_lines(app, theme)
    } else {
        Vec::new()
    };
    let Some(popup) = &mut app.popup else { return };
    match popup {
        Popup::Help { scroll } => {
            let lines = help_lines;
            let rect = centred(area, 76, area.height.saturating_sub(4));
            // The help scrolls no further than its last line at the bottom of the box.
            let width = rect.width.saturating_sub(2).max(1) as usize;
            let rows: usize = lines
                .iter()
                // A wrapped line may take one row more than its width needs (words move
                // whole to the next row).
                .map(|l| match l.width() {
                    w if w <= width => 1,
                    w => w.div_ceil(width) + 1,
                })
                .sum();
            let max = rows.saturating_sub(rect.height.saturating_sub(2) as usize);
            *scroll = (*scroll).min(max as u16);
            let scroll = *scroll;
            frame.render_widget(Clear, rect);
            frame.render_widget(
                Paragraph::new(lines)
                    .block(theme.block(
                        format!(
                            " Help · {} closes · {}/{} scroll ",
                            app.keymap.first(Action::Close),
                            app.keymap.first(Action::ScrollDown),
                            app.keymap.first(Action::ScrollUp)
                        ),
                        true,
                    ))
                    .wrap(Wrap { trim: false })
                    .scroll((scroll, 0)),
                rect,
            );
        }
        Popup::Confirm { message, .. } => {
            let rect = centred(area, 64, 5);
            frame.render_widget(Clear, rect);
            frame.render_widget(
                Paragraph::new(message.as_str())
                    .wrap(Wrap { trim: true })
                    .block(theme.block(
                        format!(
                            " Confirm · {}/{} ",
                            app.keymap.first(Action::Yes),
                            app.keymap.first(Action::No)
                        ),
                        true,
                    )),
                rect,
            );
        }
        Popup::Prompt { title, input, .. } => {
            let rect = centred(area, 70, 3);
            frame.render_widget(Clear, rect);
            frame.render_widget(
                Paragraph::new(format!("{}▏", input.value())).block(theme.block(
                    format!(
                        " {title} · {} · {} ",
                        app.keymap.first(Action::Accept),
                        app.keymap.first(Action::Discard)
                    ),
                    true,
                )),
                rect,
            );
        }
        Popup::Message { title, text } => {
            let rect = centred(area, 72, 9);
            frame.render_widget(Clear, rect);
            frame.render_widget(
                Paragraph::new(text.as_str())
                    .wrap(Wrap { trim: true })
                    .style(theme.error())
                    .block(theme.block(
                        format!(" {title} · {} ", app.keymap.first(Action::Close)),
                        true,
                    )),
                rect,
            );
        }
    }
}

/// The help's lines: every context's keys from the live keymap.
fn help_lines(app: &App, theme: Theme) -> Vec<Line<'static>> {
    let mut lines = Vec::new();
    for context in Context::ALL {
        lines.push(Line::styled(context.title(), theme.title()));
        for (keys, what) in app.keymap.help(context) {
            lines.push(Line::from(vec![
                Span::styled(format!("  {keys:<22}"), theme.key()),
                Span::raw(what),
            ]));
        }
        lines.push(Line::raw(""));
    }
    lines.push(Line::styled(
        "Keys come from assets/keymap.toml; a user keymap (~/.config/ccmt/keymap.toml) replaces them action by action.",
        theme.dim(),
    ));
    lines
}
