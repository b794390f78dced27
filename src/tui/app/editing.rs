//! The scenario editor: moving between fields, stepping and typing values (each checked by the
//! same code that reads scenario files), and what an accepted edit invalidates: nothing but the
//! analysis, the cells of newly reachable configurations, or the whole map.

use std::sync::Arc;

use crossterm::event::KeyEvent;
use tui_input::Input;
use tui_input::backend::crossterm::EventHandler;

use super::{AnalysisKey, App, Editing, default_axes, size_line};
use crate::tui::editor::{self, Field};
use crate::tui::keymap::{Action, Context};
use ccmt_engine::map::IdentityChange;
use ccmt_engine::model::Model;
use ccmt_engine::scenario::document;

impl App {
    pub(super) fn move_field(&mut self, delta: isize) {
        let last = self.fields.len().saturating_sub(1) as isize;
        self.editor.selected = (self.editor.selected as isize + delta).clamp(0, last) as usize;
        self.editor.problem = None;
    }

    pub fn selected_field(&self) -> Option<&Field> {
        self.fields.get(self.editor.selected)
    }

    pub(super) fn step_field(&mut self, up: bool) {
        let Some(field) = self.selected_field().cloned() else {
            return;
        };
        if field.kind == editor::FieldKind::List {
            self.editor.problem = Some(format!(
                "a list is typed, not stepped: press {} to edit it",
                self.keymap.label(Action::Edit)
            ));
            return;
        }
        if let editor::FieldKind::Choice(names) = field.kind {
            let current = document::value_text(&self.document.doc, &field.key);
            let current = if current.is_empty() {
                names[0]
            } else {
                &current
            };
            let value = editor::step_choice(names, current, up);
            self.accept(&field, value);
            return;
        }
        let x = match document::value_number(&self.document.doc, &field.key) {
            Some(x) => x,
            // A mission time given as a time ("60 s"), or left to the horizon: its steps.
            None if field.kind == editor::FieldKind::Span => {
                self.model.analysis.mission_steps as f64
            }
            None => return,
        };
        let value = match field.step {
            Some(by) => editor::step_by(x, by, up),
            None => editor::step(field.kind, x, up),
        };
        self.accept(&field, value);
    }

    pub(super) fn begin_edit(&mut self) {
        let Some(field) = self.selected_field() else {
            return;
        };
        let text = document::value_text(&self.document.doc, &field.key);
        self.editor.editing = Some(Editing {
            input: Input::new(text),
            problem: None,
            preview: None,
        });
        self.editor.problem = None;
    }

    /// Starts typing a new value into the selected field with its first character.
    pub(super) fn begin_typing(&mut self, first: char) {
        let Some(field) = self.selected_field().cloned() else {
            return;
        };
        self.editor.editing = Some(Editing {
            input: Input::new(first.to_string()),
            problem: None,
            preview: None,
        });
        self.editor.problem = None;
        self.check_typing(&field);
    }

    pub(super) fn on_editing_key(&mut self, key: KeyEvent) {
        let Some(field) = self.selected_field().cloned() else {
            self.editor.editing = None;
            return;
        };
        match self.keymap.action(Context::Input, &key) {
            Some(Action::Discard) => {
                self.editor.editing = None;
            }
            Some(Action::Accept) => {
                let text = self
                    .editor
                    .editing
                    .as_ref()
                    .map(|e| e.input.value().to_string())
                    .unwrap_or_default();
                match editor::parse_input(field.kind, &text) {
                    Ok(value) => {
                        if self.accept(&field, value) {
                            self.editor.editing = None;
                        } else if let Some(e) = &mut self.editor.editing {
                            e.problem = self.editor.problem.take();
                        }
                    }
                    Err(problem) => {
                        if let Some(e) = &mut self.editor.editing {
                            e.problem = Some(problem);
                        }
                    }
                }
            }
            _ => {
                if let Some(editing) = &mut self.editor.editing {
                    editing
                        .input
                        .handle_event(&crossterm::event::Event::Key(key));
                }
                self.check_typing(&field);
            }
        }
    }

    /// Checks what is being typed, as it is typed.
    pub(super) fn check_typing(&mut self, field: &Field) {
        let Some(editing) = &self.editor.editing else {
            return;
        };
        let text = editing.input.value().to_string();
        let (problem, preview) = match editor::parse_input(field.kind, &text) {
            Err(p) => (Some(p), None),
            Ok(value) => match self.document.try_value(&field.key, value) {
                Err(p) => (Some(p), None),
                Ok((_, model)) => (None, Some(size_line(&model))),
            },
        };
        if let Some(e) = &mut self.editor.editing {
            e.problem = problem;
            e.preview = preview;
        }
    }

    /// Puts a value into the document if the scenario stays valid; reacts to what it changes.
    /// Returns false (and explains) when the value is refused.
    pub(super) fn accept(&mut self, field: &Field, value: toml_edit::Value) -> bool {
        match self.document.try_value(&field.key, value) {
            Err(problem) => {
                self.editor.problem = Some(problem);
                false
            }
            Ok((doc, model)) => {
                self.document.doc = doc;
                self.editor.problem = None;
                self.edited_at = Some(std::time::Instant::now());
                self.on_model_changed(model);
                true
            }
        }
    }

    pub(super) fn on_model_changed(&mut self, model: Model) {
        self.set_model(model);
        self.fields = editor::fields(&self.document.doc, &self.model);
        self.edits = super::edits::edits(&self.document, &self.fields);
        self.editor.selected = self
            .editor
            .selected
            .min(self.fields.len().saturating_sub(1));
        let vars = self.model.space.variables.len();
        if self.grid.x >= vars || self.grid.y.is_some_and(|y| y >= vars) {
            self.grid = default_axes(&self.model);
        }
        if self.map.is_none() {
            if !self.busy() || self.auto_rebuild {
                self.start_map(false);
            }
            return;
        }
        let change = match &self.map_identity {
            Some(built_for) => built_for.change_to(&self.model_identity),
            None => IdentityChange::Map,
        };
        match change {
            IdentityChange::None => self.start_analysis(),
            IdentityChange::Support => self.start_map(true),
            IdentityChange::Map if self.auto_rebuild => self.start_map(false),
            IdentityChange::Map => {
                self.cancel_jobs(None);
                self.status = "the map is stale for these settings: press m to rebuild".into();
            }
        }
    }

    /// Makes `model` the current one, with its identity and analysis key computed once here.
    pub(super) fn set_model(&mut self, model: Model) {
        self.event = self.event.min(model.top_events.len().saturating_sub(1));
        self.model_identity = model.map_identity();
        self.model_key = AnalysisKey::of(&model, &self.model_identity, self.event);
        self.model = Arc::new(model);
    }
}
