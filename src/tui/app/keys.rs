//! Keys: what a key does where the focus is (from the keymap), and each action of the panes.
//! Ctrl-C reaches quit from anywhere, popups and typing included.

use std::path::Path;

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::{App, EXPAND_ALL_LIMIT, Focus, Pending, Popup, PromptFor, View};
use crate::tui::keymap::Action;
use crate::tui::tree::{SortOrder, TreeView};
use ccmt_engine::map::Map;

impl App {
    pub(super) fn on_key(&mut self, key: KeyEvent) {
        let ctrl_c =
            key.code == KeyCode::Char('c') && key.modifiers.contains(KeyModifiers::CONTROL);
        if self.popup.is_some() {
            if ctrl_c
                && matches!(
                    self.popup,
                    Some(Popup::Confirm {
                        then: Pending::Quit,
                        ..
                    })
                )
            {
                self.quit = true;
                return;
            }
            if ctrl_c {
                self.popup = None;
                self.request_quit();
                return;
            }
            self.on_popup_key(key);
            return;
        }
        if self.editor.editing.is_some() {
            if ctrl_c {
                self.editor.editing = None;
                self.request_quit();
                return;
            }
            self.on_editing_key(key);
            return;
        }
        let Some(action) = self.keymap.action(self.context(), &key) else {
            return;
        };
        self.perform(action);
    }

    pub(super) fn request_quit(&mut self) {
        if self.document.is_dirty() {
            self.popup = Some(Popup::Confirm {
                message: "The scenario has unsaved edits. Quit without saving? (y/n)".into(),
                then: Pending::Quit,
            });
        } else {
            self.quit = true;
        }
    }

    pub fn perform(&mut self, action: Action) {
        use Action::*;
        match action {
            Quit | ForceQuit => self.request_quit(),
            Help => self.popup = Some(Popup::Help { scroll: 0 }),
            // The teaching view fills the screen: no other pane to move to.
            FocusNext | FocusPrev if self.view == View::Teach => {
                self.status = format!(
                    "the step-by-step BPA fills the screen; {} returns to the tree and its panes",
                    self.keymap.first(ViewTree)
                );
            }
            FocusNext | FocusPrev => {
                let order = [Focus::Editor, Focus::Main, Focus::Detail];
                let at = order.iter().position(|f| *f == self.focus).unwrap_or(1);
                let next = if action == FocusNext {
                    at + 1
                } else {
                    at + order.len() - 1
                };
                self.focus = order[next % order.len()];
            }
            BuildMap => self.start_map(false),
            RunBpa => self.start_analysis(),
            Cancel => {
                if self.busy() {
                    self.cancel_jobs(None);
                    self.status = "cancelling…".into();
                } else {
                    self.status = "nothing to cancel".into();
                }
            }
            ToggleAutoRebuild => {
                self.auto_rebuild = !self.auto_rebuild;
                self.status = format!(
                    "auto-rebuild {}",
                    if self.auto_rebuild { "on" } else { "off" }
                );
                if self.auto_rebuild && !self.map_is_current() && !self.busy() {
                    self.start_map(false);
                }
            }
            Explain => self.explain = !self.explain,
            Save => self.save(),
            Open => self.prompt("Open scenario file", "", PromptFor::Open),
            Export => {
                let stem = self
                    .document
                    .path
                    .as_deref()
                    .and_then(Path::file_stem)
                    .map_or("scenario".to_string(), |s| s.to_string_lossy().to_string());
                self.prompt(
                    "Export the tree to (.json, .csv or .dot)",
                    &format!("{stem}-tree.json"),
                    PromptFor::Export,
                );
            }
            ViewTree => {
                self.view = View::Tree;
                self.focus = Focus::Main;
            }
            ViewGrid => {
                self.view = View::Grid;
                self.focus = Focus::Main;
            }
            ViewChart => {
                self.view = View::Chart;
                self.focus = Focus::Main;
            }
            ViewImportance => self.show_importance(),
            ViewTeach => self.open_teaching(),
            UncertaintyBand => self.toggle_band(),
            Refine => self.start_refine(),
            ConfirmVisible => self.confirm_visible(),
            TeachNext => self.teach_step(true),
            TeachBack => self.teach_step(false),
            TeachDown => self.teach_scroll(1),
            TeachUp => self.teach_scroll(-1),
            EditorUp => self.move_field(-1),
            EditorDown => self.move_field(1),
            EditorTop => self.editor.selected = 0,
            EditorBottom => self.editor.selected = self.fields.len().saturating_sub(1),
            EditorPageUp => self.move_field(-10),
            EditorPageDown => self.move_field(10),
            Increase => self.step_field(true),
            Decrease => self.step_field(false),
            Edit => self.begin_edit(),
            TreeUp | TreeDown | TreeTop | TreeBottom | TreePageUp | TreePageDown
                if self.focus == Focus::Detail =>
            {
                self.detail_scroll = match action {
                    TreeUp => self.detail_scroll.saturating_sub(1),
                    TreeDown => self.detail_scroll.saturating_add(1),
                    TreePageUp => self.detail_scroll.saturating_sub(10),
                    TreePageDown => self.detail_scroll.saturating_add(10),
                    _ => 0,
                };
            }
            Search => self.prompt("Search cells (vector or state name)", "", PromptFor::Search),
            XAxis | YAxis => self.next_axis(action == XAxis),
            ConfigFilter => {
                let n = self.model.space.configs();
                self.grid.config = match self.grid.config {
                    None => Some(0),
                    Some(c) if c + 1 < n => Some(c + 1),
                    Some(_) => None,
                };
            }
            _ => self.tree_action(action),
        }
    }

    pub(super) fn tree_action(&mut self, action: Action) {
        use Action::*;
        let (Some(analysis), Some(map)) = (self.analysis.clone(), self.map.clone()) else {
            return;
        };
        let tree = &analysis.tree;
        let page = self.tree_height.max(1) as isize;
        match action {
            TreeUp => self.tree.move_by(-1),
            TreeDown => self.tree.move_by(1),
            TreeTop => self.tree.top(),
            TreeBottom => self.tree.bottom(),
            TreePageUp => self.tree.move_by(-page),
            TreePageDown => self.tree.move_by(page),
            Expand => self.tree.expand(tree, &map),
            Collapse => self.tree.collapse(tree, &map),
            Toggle => self.tree.toggle(tree, &map),
            ToggleAll => self.status = toggle_all_status(&mut self.tree, tree, &map),
            Parent => self.tree.parent(tree),
            NextSibling => self.tree.sibling(tree, &map, true),
            PrevSibling => self.tree.sibling(tree, &map, false),
            NextMatch => self.tree.next_match(tree, &map, true),
            PrevMatch => self.tree.next_match(tree, &map, false),
            Sort => {
                let next = self.tree.next_sort();
                self.tree.set_sort(next, tree, &map);
                self.status = format!(
                    "children ranked by {}",
                    match next {
                        SortOrder::Weight =>
                            "weight (from the initial state, within the mission time)",
                        SortOrder::Probability =>
                            "path probability (from the sequence's first cell)",
                        SortOrder::Cell => "cell",
                    }
                );
            }
            _ => {}
        }
        self.detail_scroll = 0;
    }

    /// Cycles the variable across, or the axis down through the other variables and the
    /// configurations.
    pub(super) fn next_axis(&mut self, across: bool) {
        let n = self.model.space.variables.len();
        if across {
            if n < 2 {
                return;
            }
            let mut x = (self.grid.x + 1) % n;
            if Some(x) == self.grid.y {
                x = (x + 1) % n;
            }
            self.grid.x = x;
        } else {
            // Down: each other variable in turn, then the configurations.
            let choices: Vec<Option<usize>> = (0..n)
                .filter(|&v| v != self.grid.x)
                .map(Some)
                .chain(std::iter::once(None))
                .collect();
            let at = choices.iter().position(|&c| c == self.grid.y).unwrap_or(0);
            self.grid.y = choices[(at + 1) % choices.len()];
        }
    }
}

/// Opens or closes every node; says so when the tree is too large for it.
fn toggle_all_status(view: &mut TreeView, tree: &ccmt_engine::bpa::Tree, map: &Map) -> String {
    if view.toggle_all(tree, map, EXPAND_ALL_LIMIT) {
        String::new()
    } else {
        format!(
            "the tree has {} nodes; expanding all is limited to {EXPAND_ALL_LIMIT}",
            tree.nodes.len()
        )
    }
}
