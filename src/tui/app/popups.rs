//! Popups over the panes (help, questions, prompts, messages) and what their answers do. Their
//! keys come from the keymap's `popup`, `confirm` and `input` contexts.

use std::path::{Path, PathBuf};

use crossterm::event::KeyEvent;
use tui_input::Input;
use tui_input::backend::crossterm::EventHandler;

use super::{App, Focus, View};
use crate::tui::keymap::{Action, Context};

/// What a confirmation leads to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Pending {
    Quit,
    Overwrite(PathBuf),
    Open(PathBuf),
    /// Load the refined scenario of the last refinement into the editor.
    LoadRefined,
}

/// What a prompt's answer is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PromptFor {
    SaveAs,
    Open,
    Export,
    Search,
}

#[derive(Debug)]
pub enum Popup {
    Help {
        scroll: u16,
    },
    Confirm {
        message: String,
        then: Pending,
    },
    Prompt {
        title: String,
        input: Input,
        purpose: PromptFor,
    },
    Message {
        title: String,
        text: String,
    },
}

impl App {
    pub(super) fn prompt(&mut self, title: &str, initial: &str, purpose: PromptFor) {
        self.popup = Some(Popup::Prompt {
            title: title.to_string(),
            input: Input::new(initial.to_string()),
            purpose,
        });
    }

    pub(super) fn on_popup_key(&mut self, key: KeyEvent) {
        let Some(popup) = self.popup.take() else {
            return;
        };
        match popup {
            Popup::Help { scroll } => {
                self.popup = match self.keymap.action(Context::Popup, &key) {
                    Some(Action::Close) => None,
                    Some(Action::ScrollDown) => Some(Popup::Help {
                        scroll: scroll.saturating_add(1),
                    }),
                    Some(Action::ScrollUp) => Some(Popup::Help {
                        scroll: scroll.saturating_sub(1),
                    }),
                    _ => Some(Popup::Help { scroll }),
                };
            }
            Popup::Message { .. } => {
                if self.keymap.action(Context::Popup, &key) != Some(Action::Close) {
                    self.popup = Some(popup);
                }
            }
            Popup::Confirm { message, then } => match self.keymap.action(Context::Confirm, &key) {
                Some(Action::Yes) => self.confirmed(then),
                Some(Action::No) => self.status = "nothing done".into(),
                _ => self.popup = Some(Popup::Confirm { message, then }),
            },
            Popup::Prompt {
                title,
                mut input,
                purpose,
            } => match self.keymap.action(Context::Input, &key) {
                Some(Action::Discard) => {}
                Some(Action::Accept) => {
                    self.prompt_answered(purpose, input.value().trim().to_string())
                }
                _ => {
                    input.handle_event(&crossterm::event::Event::Key(key));
                    self.popup = Some(Popup::Prompt {
                        title,
                        input,
                        purpose,
                    });
                }
            },
        }
    }

    pub(super) fn confirmed(&mut self, then: Pending) {
        match then {
            Pending::Quit => self.quit = true,
            Pending::Overwrite(path) => self.write(&path),
            Pending::Open(path) => self.open_now(&path),
            Pending::LoadRefined => self.load_refined(),
        }
    }

    pub(super) fn prompt_answered(&mut self, purpose: PromptFor, answer: String) {
        if answer.is_empty() && purpose != PromptFor::Search {
            return;
        }
        match purpose {
            PromptFor::SaveAs => self.save_to(PathBuf::from(answer)),
            PromptFor::Open => {
                let path = PathBuf::from(answer);
                if self.document.is_dirty() {
                    self.popup = Some(Popup::Confirm {
                        message:
                            "The scenario has unsaved edits. Open another and drop them? (y/n)"
                                .into(),
                        then: Pending::Open(path),
                    });
                } else {
                    self.open_now(&path);
                }
            }
            PromptFor::Export => self.export(Path::new(&answer)),
            PromptFor::Search => {
                let (Some(analysis), Some(map)) = (self.analysis.clone(), self.map.clone()) else {
                    self.status = "no tree to search yet".into();
                    return;
                };
                let n = self.tree.search(&analysis.tree, &map, &answer);
                self.view = View::Tree;
                self.focus = Focus::Main;
                self.status = format!("{n} nodes match `{answer}`");
            }
        }
    }
}
