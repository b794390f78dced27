//! Files of the explorer: saving the scenario (atomically, asking before it overwrites a file
//! changed on disk or another one), opening another, exporting the tree.

use std::path::{Path, PathBuf};

use super::{App, EditorState, Pending, Popup, PromptFor, default_axes};
use crate::tui::editor;
use crate::tui::tree::TreeView;
use ccmt_engine::scenario::ScenarioDocument;

impl App {
    pub(super) fn save(&mut self) {
        match self.document.path.clone() {
            None => self.prompt("Save the scenario as", "scenario.toml", PromptFor::SaveAs),
            Some(path) => self.save_to(path),
        }
    }

    pub(super) fn save_to(&mut self, path: PathBuf) {
        let same_file = self.document.path.as_deref() == Some(path.as_path());
        let changed = if same_file {
            self.document.changed_on_disk()
        } else {
            path.exists()
        };
        if changed {
            let why = if same_file {
                "changed on disk since it was opened"
            } else {
                "already exists"
            };
            self.popup = Some(Popup::Confirm {
                message: format!("{} {why}. Overwrite it? (y/n)", path.display()),
                then: Pending::Overwrite(path),
            });
            return;
        }
        self.write(&path);
    }

    pub(super) fn write(&mut self, path: &Path) {
        match self.document.save_to(path) {
            Ok(()) => {
                self.edits.clear();
                self.status = format!("saved {}", path.display());
            }
            Err(e) => {
                self.popup = Some(Popup::Message {
                    title: "Save failed".into(),
                    text: format!(
                        "cannot write {}: {e}; the scenario is unchanged on disk",
                        path.display()
                    ),
                });
            }
        }
    }

    pub(super) fn open_now(&mut self, path: &Path) {
        match ScenarioDocument::open(path) {
            Ok((document, model)) => {
                self.cancel_jobs(None);
                self.document = document;
                self.map = None;
                self.map_identity = None;
                self.results = None;
                self.edits.clear();
                self.event = 0;
                self.tree = TreeView::default();
                self.editor = EditorState::default();
                self.grid = default_axes(&model);
                self.fields = editor::fields(&self.document.doc, &model);
                self.set_model(model);
                self.status = format!("opened {}", path.display());
                self.start_map(false);
            }
            Err(e) => {
                self.popup = Some(Popup::Message {
                    title: "Cannot open the scenario".into(),
                    text: e.to_string(),
                });
            }
        }
    }

    pub(super) fn export(&mut self, path: &Path) {
        let Some(results) = self.results.clone() else {
            self.status = "no tree to export yet".into();
            return;
        };
        let (analysis, map, model) = (&results.analysis, &results.map, &results.model);
        let chain = match model.chain(map) {
            Ok(c) => c,
            Err(e) => {
                self.status = e.to_string();
                return;
            }
        };
        let ctx = ccmt_engine::report::RunContext {
            scenarios: None,
            model,
            chain: &chain,
            tree: &analysis.tree,
            weights: &analysis.weights,
            rank: ccmt_engine::report::Rank::Weight,
            filter: &ccmt_engine::report::SequenceFilter::default(),
            importance: None,
            uncertainty: None,
            confirmation: None,
            top: 0,
            tree_nodes: 0,
        };
        let Some(format) = ccmt_engine::report::RunFormat::from_extension(path) else {
            self.popup = Some(Popup::Message {
                title: "Export".into(),
                text: format!(
                    "`{}`: give a file ending in .json, .csv, .dot or .txt",
                    path.display()
                ),
            });
            return;
        };
        let design = &results.design;
        let written = super::export::report_bytes(&ctx, format, design).and_then(|bytes| {
            ccmt_engine::fsutil::write_atomic(path, &bytes)?;
            if let Some(copy) = super::export::scenario_copy_path(path, format) {
                ccmt_engine::fsutil::write_atomic(&copy, design.text.as_bytes())?;
            }
            Ok(())
        });
        match written {
            Ok(()) => {
                let stale = if self.analysis_is_current() {
                    ""
                } else {
                    " (stale results)"
                };
                self.status = format!(
                    "exported {} nodes to {}{stale}",
                    analysis.tree.nodes.len(),
                    path.display()
                );
            }
            Err(e) => {
                self.popup = Some(Popup::Message {
                    title: "Export failed".into(),
                    text: format!("cannot write {}: {e}", path.display()),
                });
            }
        }
    }
}
