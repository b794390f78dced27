//! Keys: the actions of the explorer, the default keymap embedded from `assets/keymap.toml`, a
//! user file merged over it, and the lists the key bar and the help overlay are drawn from, so
//! that neither can disagree with the keys that work.

use std::collections::BTreeMap;
use std::fmt;

use ccmt_engine::scenario::{KeyPath, Problem, SourceMap};
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

mod check;

pub const DEFAULT_KEYMAP: &str = include_str!("../../../assets/keymap.toml");

/// Where an action applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Context {
    Global,
    Editor,
    Tree,
    Grid,
    Chart,
    /// The step-by-step BPA of the teaching view.
    Teach,
    /// Help and messages over the panes. No global key applies there.
    Popup,
    /// A yes-or-no question over the panes.
    Confirm,
    /// Typing a value or an answer: every other key is text.
    Input,
}

impl Context {
    pub const ALL: [Context; 9] = [
        Context::Global,
        Context::Editor,
        Context::Tree,
        Context::Grid,
        Context::Chart,
        Context::Teach,
        Context::Popup,
        Context::Confirm,
        Context::Input,
    ];

    pub fn table(self) -> &'static str {
        match self {
            Context::Global => "global",
            Context::Editor => "editor",
            Context::Tree => "tree",
            Context::Grid => "grid",
            Context::Chart => "chart",
            Context::Teach => "teach",
            Context::Popup => "popup",
            Context::Confirm => "confirm",
            Context::Input => "input",
        }
    }

    pub fn title(self) -> &'static str {
        match self {
            Context::Global => "Everywhere",
            Context::Editor => "Scenario editor",
            Context::Tree => "Sequence tree",
            Context::Grid => "Cell grid",
            Context::Chart => "Chart",
            Context::Teach => "BPA step by step",
            Context::Popup => "Help and messages",
            Context::Confirm => "Questions",
            Context::Input => "Typing a value or an answer",
        }
    }

    /// Whether keys of the global context apply here too when this context has none.
    fn falls_back_to_global(self) -> bool {
        !matches!(self, Context::Popup | Context::Confirm | Context::Input)
    }
}

macro_rules! actions {
    ($( $variant:ident => $name:literal, $ctx:ident, $doc:literal; )*) => {
        /// Everything a key can do.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Action { $( $variant, )* }

        impl Action {
            pub const ALL: &[Action] = &[ $( Action::$variant, )* ];

            /// The key of the action in keymap files.
            pub fn name(self) -> &'static str {
                match self { $( Action::$variant => $name, )* }
            }

            pub fn context(self) -> Context {
                match self { $( Action::$variant => Context::$ctx, )* }
            }

            /// What it does, for the help overlay and the key bar.
            pub fn describe(self) -> &'static str {
                match self { $( Action::$variant => $doc, )* }
            }
        }
    };
}

actions! {
    Quit => "quit", Global, "quit (asks when there are unsaved edits)";
    ForceQuit => "force_quit", Global, "quit from anywhere";
    Help => "help", Global, "this help";
    FocusNext => "focus_next", Global, "next pane";
    FocusPrev => "focus_prev", Global, "previous pane";
    BuildMap => "build_map", Global, "build the map";
    RunBpa => "run_bpa", Global, "run the BPA";
    Cancel => "cancel", Global, "cancel the running jobs";
    ToggleAutoRebuild => "toggle_auto_rebuild", Global, "rebuild a stale map by itself";
    Explain => "explain", Global, "explain each pane";
    Save => "save", Global, "save the scenario";
    Open => "open", Global, "open another scenario";
    Export => "export", Global, "export the tree (.json, .csv, .dot)";
    PinReference => "pin_reference", Global, "pin the results as the reference; again: unpin";
    NextEvent => "next_event", Global, "analyse the next Top Event";
    ViewTree => "view_tree", Global, "show the sequence tree";
    ViewGrid => "view_grid", Global, "show the cell grid";
    ViewChart => "view_chart", Global, "show P(Top Event by step k)";
    ViewImportance => "view_importance", Global, "show the importance of each component event";
    ViewTeach => "view_teach", Global, "walk the BPA one depth at a time (for teaching)";
    UncertaintyBand => "uncertainty_band", Global, "5–95 % band of the failure data on the chart";
    Refine => "refine", Global, "refine the partition until the answer converges";
    EditorUp => "up", Editor, "previous field";
    EditorDown => "down", Editor, "next field";
    EditorTop => "top", Editor, "first field";
    EditorBottom => "bottom", Editor, "last field";
    EditorPageUp => "page_up", Editor, "a page up";
    EditorPageDown => "page_down", Editor, "a page down";
    Increase => "increase", Editor, "step the value up";
    Decrease => "decrease", Editor, "step the value down";
    Edit => "edit", Editor, "type a value (Enter keeps it, Esc drops it)";
    TreeUp => "up", Tree, "previous row";
    TreeDown => "down", Tree, "next row";
    TreeTop => "top", Tree, "the Top Event";
    TreeBottom => "bottom", Tree, "last row";
    TreePageUp => "page_up", Tree, "a page up";
    TreePageDown => "page_down", Tree, "a page down";
    Expand => "expand", Tree, "expand, or go to the first child";
    Collapse => "collapse", Tree, "collapse, or go to the parent";
    Toggle => "toggle", Tree, "expand or collapse";
    ToggleAll => "toggle_all", Tree, "expand every node, or close them all";
    Parent => "parent", Tree, "go to the parent";
    NextSibling => "next_sibling", Tree, "next sibling";
    PrevSibling => "prev_sibling", Tree, "previous sibling";
    Search => "search", Tree, "search by cell vector or state name";
    NextMatch => "next_match", Tree, "next match";
    PrevMatch => "prev_match", Tree, "previous match";
    Sort => "sort", Tree, "rank children by weight, by path probability or by cell";
    ConfirmVisible => "confirm_visible", Tree, "confirm the visible sequences by the continuous system";
    XAxis => "x_axis", Grid, "next variable across";
    YAxis => "y_axis", Grid, "next variable down";
    ConfigFilter => "config_filter", Grid, "show one configuration, or all";
    ZoomIn => "zoom_in", Grid, "zoom in across, around the middle";
    ZoomOut => "zoom_out", Grid, "zoom out";
    PanLeft => "pan_left", Grid, "move the zoomed window left";
    PanRight => "pan_right", Grid, "move the zoomed window right";
    CursorLeft => "cursor_left", Chart, "move the cursor a step back";
    CursorRight => "cursor_right", Chart, "move the cursor a step on";
    CursorStart => "cursor_start", Chart, "the cursor to step 0";
    CursorEnd => "cursor_end", Chart, "the cursor to the last step";
    TeachNext => "next_level", Teach, "search one depth further";
    TeachBack => "previous_level", Teach, "back one depth";
    TeachDown => "down", Teach, "scroll the candidates down";
    TeachUp => "up", Teach, "scroll the candidates up";
    Yes => "yes", Confirm, "answer yes";
    No => "no", Confirm, "answer no";
    Close => "close", Popup, "close help or a message";
    ScrollDown => "scroll_down", Popup, "scroll the help down";
    ScrollUp => "scroll_up", Popup, "scroll the help up";
    Accept => "accept", Input, "keep what was typed";
    Discard => "discard", Input, "drop what was typed";
}

/// One key with its modifiers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Key {
    pub code: KeyCode,
    pub ctrl: bool,
    pub alt: bool,
}

impl Key {
    pub fn from_event(e: &KeyEvent) -> Self {
        // Shift is part of the character ("G"), or of the code (BackTab).
        Self {
            code: e.code,
            ctrl: e.modifiers.contains(KeyModifiers::CONTROL),
            alt: e.modifiers.contains(KeyModifiers::ALT),
        }
    }

    pub fn parse(text: &str) -> Result<Self, String> {
        let mut rest = text;
        let (mut ctrl, mut alt) = (false, false);
        loop {
            if let Some(r) = rest.strip_prefix("ctrl-") {
                ctrl = true;
                rest = r;
            } else if let Some(r) = rest.strip_prefix("alt-") {
                alt = true;
                rest = r;
            } else {
                break;
            }
        }
        let code = match rest {
            "enter" => KeyCode::Enter,
            "esc" => KeyCode::Esc,
            "tab" => KeyCode::Tab,
            "backtab" => KeyCode::BackTab,
            "space" => KeyCode::Char(' '),
            "backspace" => KeyCode::Backspace,
            "up" => KeyCode::Up,
            "down" => KeyCode::Down,
            "left" => KeyCode::Left,
            "right" => KeyCode::Right,
            "home" => KeyCode::Home,
            "end" => KeyCode::End,
            "pageup" => KeyCode::PageUp,
            "pagedown" => KeyCode::PageDown,
            f if f.starts_with('f') && f.len() > 1 && f[1..].parse::<u8>().is_ok() => {
                KeyCode::F(f[1..].parse().unwrap_or(1))
            }
            c if c.chars().count() == 1 => KeyCode::Char(c.chars().next().unwrap_or(' ')),
            _ => return Err(format!("`{text}` is not a key")),
        };
        Ok(Self { code, ctrl, alt })
    }
}

impl fmt::Display for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.ctrl {
            f.write_str("Ctrl-")?;
        }
        if self.alt {
            f.write_str("Alt-")?;
        }
        match self.code {
            KeyCode::Char(' ') => f.write_str("Space"),
            KeyCode::Char(c) => write!(f, "{c}"),
            KeyCode::Enter => f.write_str("Enter"),
            KeyCode::Esc => f.write_str("Esc"),
            KeyCode::Tab => f.write_str("Tab"),
            KeyCode::BackTab => f.write_str("Shift-Tab"),
            KeyCode::Backspace => f.write_str("Backspace"),
            KeyCode::Up => f.write_str("↑"),
            KeyCode::Down => f.write_str("↓"),
            KeyCode::Left => f.write_str("←"),
            KeyCode::Right => f.write_str("→"),
            KeyCode::Home => f.write_str("Home"),
            KeyCode::End => f.write_str("End"),
            KeyCode::PageUp => f.write_str("PgUp"),
            KeyCode::PageDown => f.write_str("PgDn"),
            KeyCode::F(n) => write!(f, "F{n}"),
            other => write!(f, "{other:?}"),
        }
    }
}

/// The keys of every action.
#[derive(Debug, Clone, PartialEq)]
pub struct Keymap {
    keys: BTreeMap<Action, Vec<Key>>,
}

impl Keymap {
    /// The embedded default.
    pub fn default_keys() -> Self {
        let mut map = Self {
            keys: BTreeMap::new(),
        };
        map.merge(DEFAULT_KEYMAP, "the embedded keymap")
            .expect("the embedded keymap is valid");
        map
    }

    /// The default with a user file merged over it: each action the file names gets exactly
    /// the keys the file gives.
    pub fn with_user_file(text: &str, origin: &str) -> Result<Self, String> {
        let mut map = Self::default_keys();
        map.merge(text, origin)?;
        Ok(map)
    }

    fn merge(&mut self, text: &str, origin: &str) -> Result<(), String> {
        let root = toml::de::DeTable::parse(text).map_err(|e| {
            SourceMap::without_spans(origin, text)
                .at_span(
                    e.span(),
                    String::new(),
                    format!(
                        "TOML syntax error: {}",
                        e.message().lines().next().unwrap_or("").trim()
                    ),
                )
                .to_string()
        })?;
        let source = SourceMap::new(origin, text, root.get_ref());
        let fail = |key: KeyPath, message: String| source.locate(Problem::new(key, message));
        let table: toml::Table =
            toml::from_str(text).map_err(|e| format!("{origin}: {}", e.message()))?;
        let mut named = Vec::new();
        for (section, value) in table {
            let at = KeyPath::root().key(&section);
            let Some(context) = Context::ALL.into_iter().find(|c| c.table() == section) else {
                return Err(fail(
                    at,
                    format!(
                        "unknown section [{section}] (valid: {})",
                        Context::ALL.map(Context::table).join(", ")
                    ),
                )
                .to_string());
            };
            let toml::Value::Table(actions) = value else {
                return Err(fail(at, format!("[{section}] must be a table")).to_string());
            };
            for (name, keys) in actions {
                let at = at.key(&name);
                let Some(&action) = Action::ALL
                    .iter()
                    .find(|a| a.context() == context && a.name() == name)
                else {
                    let valid: Vec<&str> = Action::ALL
                        .iter()
                        .filter(|a| a.context() == context)
                        .map(|a| a.name())
                        .collect();
                    return Err(fail(
                        at,
                        format!(
                            "[{section}] has no action `{name}` (valid: {})",
                            valid.join(", ")
                        ),
                    )
                    .to_string());
                };
                let toml::Value::Array(list) = keys else {
                    return Err(fail(at, "must be an array of keys".into()).to_string());
                };
                let mut parsed = Vec::with_capacity(list.len());
                for (i, k) in list.into_iter().enumerate() {
                    let toml::Value::String(s) = k else {
                        return Err(fail(at.index(i), "keys are strings".into()).to_string());
                    };
                    parsed.push(Key::parse(&s).map_err(|e| fail(at.index(i), e).to_string())?);
                }
                self.keys.insert(action, parsed);
                named.push(action);
            }
        }
        check::check(self).map_err(|problem| {
            // Point at the binding the file gives, else at the first one.
            let at = |a: Action| KeyPath::root().key(a.context().table()).key(a.name());
            let action = problem
                .actions
                .iter()
                .copied()
                .find(|&a| named.contains(&a))
                .unwrap_or(problem.actions[0]);
            fail(at(action), problem.message).to_string()
        })
    }

    /// The action of a key in a context, or else in the global context (except over popups
    /// and while typing, where only their own keys act).
    pub fn action(&self, context: Context, event: &KeyEvent) -> Option<Action> {
        let key = Key::from_event(event);
        let find = |ctx: Context| {
            self.keys
                .iter()
                .find(|(a, keys)| a.context() == ctx && keys.contains(&key))
                .map(|(a, _)| *a)
        };
        find(context).or_else(|| {
            context
                .falls_back_to_global()
                .then(|| find(Context::Global))
                .flatten()
        })
    }

    /// The action of a key in the context itself, without the global fallback.
    pub fn own_action(&self, context: Context, event: &KeyEvent) -> Option<Action> {
        let key = Key::from_event(event);
        self.keys
            .iter()
            .find(|(a, keys)| a.context() == context && keys.contains(&key))
            .map(|(a, _)| *a)
    }

    /// The first key of an action, as popups name it in their titles ("y/n").
    pub fn first(&self, action: Action) -> String {
        self.keys(action)
            .first()
            .map_or_else(|| "(unbound)".to_string(), ToString::to_string)
    }

    pub fn keys(&self, action: Action) -> &[Key] {
        self.keys.get(&action).map_or(&[], Vec::as_slice)
    }

    /// "j/↓" for an action: its keys joined.
    pub fn label(&self, action: Action) -> String {
        self.keys(action)
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("/")
    }

    /// The help lines of a context: `(keys, what it does)`.
    pub fn help(&self, context: Context) -> Vec<(String, &'static str)> {
        Action::ALL
            .iter()
            .filter(|a| a.context() == context && !self.keys(**a).is_empty())
            .map(|&a| (self.label(a), a.describe()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn press(c: char) -> KeyEvent {
        KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE)
    }

    #[test]
    fn defaults_resolve_by_context_then_global() {
        let k = Keymap::default_keys();
        assert_eq!(k.action(Context::Tree, &press('j')), Some(Action::TreeDown));
        assert_eq!(
            k.action(Context::Editor, &press('j')),
            Some(Action::EditorDown)
        );
        assert_eq!(k.action(Context::Tree, &press('q')), Some(Action::Quit));
        let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(k.action(Context::Editor, &ctrl_c), Some(Action::ForceQuit));
        assert_eq!(k.action(Context::Tree, &press('c')), Some(Action::Cancel));
    }

    #[test]
    fn a_user_file_replaces_the_keys_it_names() {
        let k = Keymap::with_user_file("[tree]\ndown = [\"ctrl-n\"]\n", "user").unwrap();
        assert_eq!(k.action(Context::Tree, &press('j')), None);
        let ctrl_n = KeyEvent::new(KeyCode::Char('n'), KeyModifiers::CONTROL);
        assert_eq!(k.action(Context::Tree, &ctrl_n), Some(Action::TreeDown));
        assert!(
            k.help(Context::Tree)
                .iter()
                .any(|(keys, _)| keys == "Ctrl-n")
        );
        let bad = Keymap::with_user_file("[tree]\ndwn = [\"j\"]\n", "user").unwrap_err();
        assert!(bad.contains("no action `dwn`"), "{bad}");
        assert!(Keymap::with_user_file("[tree]\ndown = [\"ctrl-\"]\n", "user").is_err());
    }

    #[test]
    fn every_action_has_a_default_key() {
        let k = Keymap::default_keys();
        for &a in Action::ALL {
            assert!(!k.keys(a).is_empty(), "{a:?} has no key");
        }
    }
}
