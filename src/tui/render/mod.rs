//! Drawing the explorer: the layout, the theme (colour, or none under `NO_COLOR`: selection is
//! reverse video and marks are glyphs, so nothing depends on colour alone), and one module per
//! pane, each `fn render(frame, app, area)`.

mod chart;
mod detail;
mod editor;
pub mod figures;
mod grid;
mod importance;
mod jobs;
mod popup;
mod teach;
mod tree;

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, BorderType, Borders, Paragraph, Wrap};

use super::app::{App, Focus, View};
use super::keymap::{Action, Context};

/// Smallest terminal the layout fits.
pub const MIN_WIDTH: u16 = 80;
pub const MIN_HEIGHT: u16 = 24;

/// Styles, with or without colour.
#[derive(Debug, Clone, Copy)]
pub struct Theme {
    pub color: bool,
}

impl Theme {
    /// Colour unless `NO_COLOR` is set (to anything non-empty).
    pub fn from_env() -> Self {
        Self {
            color: std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
        }
    }

    fn fg(&self, c: Color) -> Style {
        if self.color {
            Style::default().fg(c)
        } else {
            Style::default()
        }
    }

    pub fn selected(&self) -> Style {
        Style::default().add_modifier(Modifier::REVERSED)
    }

    pub fn title(&self) -> Style {
        self.fg(Color::Cyan).add_modifier(Modifier::BOLD)
    }

    pub fn dim(&self) -> Style {
        if self.color {
            Style::default().fg(Color::DarkGray)
        } else {
            Style::default()
        }
    }

    pub fn error(&self) -> Style {
        self.fg(Color::Red).add_modifier(Modifier::BOLD)
    }

    pub fn warn(&self) -> Style {
        self.fg(Color::Yellow).add_modifier(Modifier::BOLD)
    }

    pub fn good(&self) -> Style {
        self.fg(Color::Green)
    }

    pub fn event(&self) -> Style {
        self.fg(Color::Red).add_modifier(Modifier::BOLD)
    }

    pub fn key(&self) -> Style {
        self.fg(Color::Yellow).add_modifier(Modifier::BOLD)
    }

    pub fn accent(&self) -> Style {
        self.fg(Color::Magenta)
    }

    /// A pane's frame: double and bold when it has the focus.
    pub fn block<'a>(&self, title: impl Into<Line<'a>>, focused: bool) -> Block<'a> {
        let block = Block::default()
            .borders(Borders::ALL)
            .title(title)
            .title_style(self.title());
        if focused {
            block
                .border_type(BorderType::Double)
                .border_style(Style::default().add_modifier(Modifier::BOLD))
        } else {
            block.border_style(self.dim())
        }
    }
}

/// Draws the whole screen.
pub fn draw(frame: &mut Frame<'_>, app: &mut App, theme: Theme) {
    let area = frame.area();
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        let text = format!(
            "The terminal is {}×{}; ccmt needs at least {MIN_WIDTH}×{MIN_HEIGHT}.\nEnlarge the window, or press q to quit.",
            area.width, area.height
        );
        frame.render_widget(
            Paragraph::new(text)
                .wrap(Wrap { trim: true })
                .style(theme.warn()),
            area,
        );
        return;
    }
    let jobs_height = jobs::height(app);
    let warning = app.artifact_warning();
    let [header, body, status, keys] = Layout::vertical([
        Constraint::Length(1 + u16::from(warning.is_some())),
        Constraint::Min(10),
        Constraint::Length(jobs_height),
        Constraint::Length(1),
    ])
    .areas(area);
    render_header(frame, app, theme, header);
    if let Some(warning) = warning {
        let [_, line] =
            Layout::vertical([Constraint::Length(1), Constraint::Length(1)]).areas(header);
        frame.render_widget(Paragraph::new(warning).style(theme.warn()), line);
    }
    if app.view == View::Teach {
        // The whole body, for a projector.
        teach::render(frame, app, theme, body);
        jobs::render(frame, app, theme, status);
        render_keybar(frame, app, theme, keys);
        popup::render(frame, app, theme, area);
        return;
    }
    let editor_width = 34.min(body.width / 3);
    if body.width >= 140 {
        let [left, main, right] = Layout::horizontal([
            Constraint::Length(editor_width),
            Constraint::Min(40),
            Constraint::Length(48),
        ])
        .areas(body);
        editor::render(frame, app, theme, left);
        render_main(frame, app, theme, main);
        detail::render(frame, app, theme, right);
    } else {
        let [left, rest] =
            Layout::horizontal([Constraint::Length(editor_width), Constraint::Min(40)]).areas(body);
        let detail_height = (rest.height / 2).clamp(8, 13);
        let [main, bottom] =
            Layout::vertical([Constraint::Min(6), Constraint::Length(detail_height)]).areas(rest);
        editor::render(frame, app, theme, left);
        render_main(frame, app, theme, main);
        detail::render(frame, app, theme, bottom);
    }
    jobs::render(frame, app, theme, status);
    render_keybar(frame, app, theme, keys);
    popup::render(frame, app, theme, area);
}

fn render_main(frame: &mut Frame<'_>, app: &mut App, theme: Theme, area: Rect) {
    match app.view {
        View::Tree => tree::render(frame, app, theme, area),
        View::Grid => grid::render(frame, app, theme, area),
        View::Chart => chart::render(frame, app, theme, area),
        View::Importance => importance::render(frame, app, theme, area),
        View::Teach => teach::render(frame, app, theme, area),
    }
}

fn render_header(frame: &mut Frame<'_>, app: &App, theme: Theme, area: Rect) {
    let m = &app.model;
    // What matters most first: the state of the map and results; the file name last, where
    // a narrow terminal cuts it.
    let mut spans = vec![
        Span::styled(" ccmt ", theme.title()),
        Span::raw(format!("{} · ", m.name)),
    ];
    spans.push(if app.map_is_current() {
        Span::styled("map current", theme.good())
    } else if app.map.is_some() {
        Span::styled("map STALE", theme.warn())
    } else {
        Span::styled("no map", theme.dim())
    });
    spans.push(Span::raw(" · "));
    spans.push(if app.analysis_is_current() {
        Span::styled("results current", theme.good())
    } else if app.analysis.is_some() {
        Span::styled("results STALE", theme.warn())
    } else {
        Span::styled("no results", theme.dim())
    });
    if app.analysis_is_current() {
        spans.extend(figures::header_coverage(app, theme));
    }
    if app.document.is_dirty() {
        spans.push(Span::styled(" · [modified]", theme.warn()));
    }
    if app.auto_rebuild {
        spans.push(Span::styled(" · auto-rebuild", theme.dim()));
    }
    spans.push(Span::styled(
        format!(" · {} ({})", app.document.origin, m.system_kind),
        theme.dim(),
    ));
    frame.render_widget(Paragraph::new(Line::from(spans)), area);
}

/// The actions the key bar offers in a context, most useful first.
fn keybar_actions(context: Context, editing: bool) -> Vec<Action> {
    use Action::*;
    if editing {
        return Vec::new();
    }
    let mut list = match context {
        Context::Editor => vec![EditorDown, Increase, Decrease, Edit],
        Context::Tree => vec![
            TreeDown,
            Expand,
            Collapse,
            Parent,
            NextSibling,
            Search,
            Sort,
        ],
        Context::Grid => vec![XAxis, YAxis, ConfigFilter],
        Context::Teach => vec![TeachNext, TeachBack, TeachDown, ViewTree],
        Context::Global | Context::Popup | Context::Confirm | Context::Input => vec![],
    };
    list.extend([
        FocusNext, ViewGrid, BuildMap, RunBpa, Cancel, Save, Explain, Help, Quit,
    ]);
    list
}

fn render_keybar(frame: &mut Frame<'_>, app: &App, theme: Theme, area: Rect) {
    let editing = app.editor.editing.is_some();
    let mut spans = Vec::new();
    if editing {
        spans.push(Span::styled(
            format!(" {}", app.keymap.first(Action::Accept)),
            theme.key(),
        ));
        spans.push(Span::raw(" keep  "));
        spans.push(Span::styled(app.keymap.first(Action::Discard), theme.key()));
        spans.push(Span::raw(" drop  "));
        spans.push(Span::styled(
            app.keymap.first(Action::ForceQuit),
            theme.key(),
        ));
        spans.push(Span::raw(" quit"));
    } else if app.popup.is_some() {
        spans.push(Span::styled(
            format!(" {}", app.keymap.first(Action::Close)),
            theme.key(),
        ));
        spans.push(Span::raw(" close"));
    } else {
        let short = |a: Action| -> &'static str {
            match a {
                Action::EditorDown | Action::TreeDown => "move",
                Action::Increase => "up",
                Action::Decrease => "down",
                Action::Edit => "type",
                Action::Expand => "open",
                Action::Collapse => "close",
                Action::Parent => "parent",
                Action::NextSibling => "sibling",
                Action::Search => "search",
                Action::Sort => "sort",
                Action::XAxis => "across",
                Action::YAxis => "down",
                Action::ConfigFilter => "config",
                Action::TeachNext => "next depth",
                Action::TeachBack => "back",
                Action::TeachDown => "scroll",
                Action::ViewTree => "tree",
                Action::FocusNext => "pane",
                Action::ViewGrid => "grid",
                Action::BuildMap => "map",
                Action::RunBpa => "run",
                Action::Cancel => "cancel",
                Action::Save => "save",
                Action::Explain => "explain",
                Action::Help => "help",
                Action::Quit => "quit",
                _ => a.name(),
            }
        };
        for a in keybar_actions(app.context(), editing) {
            let Some(key) = app.keymap.keys(a).first() else {
                continue;
            };
            let label = if matches!(a, Action::EditorDown | Action::TreeDown | Action::TeachDown) {
                "j/k".to_string()
            } else {
                key.to_string()
            };
            spans.push(Span::styled(format!(" {label}"), theme.key()));
            spans.push(Span::raw(format!(" {}", short(a))));
        }
    }
    frame.render_widget(Paragraph::new(Line::from(spans)), area);
}

/// A plain-language note shown under a pane when explanations are on.
pub fn explain_note(frame: &mut Frame<'_>, theme: Theme, area: Rect, text: &str) -> Rect {
    let lines = (text.len() as u16 / area.width.max(1))
        .saturating_add(2)
        .min(area.height / 2);
    let [top, note] = Layout::vertical([Constraint::Min(1), Constraint::Length(lines)]).areas(area);
    frame.render_widget(
        Paragraph::new(text.to_string())
            .wrap(Wrap { trim: true })
            .style(theme.accent()),
        note,
    );
    top
}

pub fn focused(app: &App, focus: Focus) -> bool {
    app.focus == focus && app.popup.is_none()
}
