//! The explorer's state and what each event does to it, kept apart from drawing so that a
//! test can drive it key by key without a terminal.
//!
//! What an edit invalidates: the map depends on everything `Model::map_inputs` lists. An edit
//! that leaves those unchanged (a failure probability, `K`, `ε`) re-runs the analysis on the
//! existing map at once; one that changes only which configurations are reachable resumes the
//! build, simulating only the new cells; any other marks the map stale and rebuilds it when
//! auto-rebuild is on. Results are labelled stale whenever they no longer match the settings.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::Sender;
use std::time::Duration;

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use tui_input::Input;
use tui_input::backend::crossterm::EventHandler;

use super::editor::{self, Field, ScenarioDocument};
use super::keymap::{Action, Context, Keymap};
use super::tree::{SortOrder, TreeView};
use crate::bpa::BpaParams;
use crate::jobs::{self, Analysis, Job, JobKind};
use crate::map::{Map, MapError};
use crate::model::Model;

/// Largest tree whose nodes can all be expanded at once.
pub const EXPAND_ALL_LIMIT: usize = 1_000_000;

/// What the main loop feeds the app.
#[derive(Debug)]
pub enum AppEvent {
    Key(KeyEvent),
    Resize,
    MapDone {
        job: u64,
        inputs: String,
        result: Result<Map, MapError>,
    },
    AnalysisDone {
        job: u64,
        signature: String,
        result: Result<Analysis, String>,
    },
    Tick,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Focus {
    Editor,
    Main,
    Detail,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    Tree,
    Grid,
    Chart,
}

/// What a confirmation leads to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Pending {
    Quit,
    Overwrite(PathBuf),
    Open(PathBuf),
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

/// The field being typed into.
#[derive(Debug)]
pub struct Editing {
    pub input: Input,
    /// Why the current text cannot be accepted, if it cannot.
    pub problem: Option<String>,
    /// Cells and memory the scenario would have with the current text.
    pub preview: Option<String>,
}

#[derive(Debug, Default)]
pub struct EditorState {
    pub selected: usize,
    pub offset: usize,
    pub editing: Option<Editing>,
    /// The last refused step or entry, shown under the field.
    pub problem: Option<String>,
}

/// Which variables the grid shows and for which configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GridAxes {
    /// The variable across.
    pub x: usize,
    /// The variable down, or `None` for the configurations down.
    pub y: Option<usize>,
    /// `None`: every configuration together.
    pub config: Option<u32>,
}

/// Counts of work started, for tests and the status line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    pub map_builds: u32,
    pub map_resumes: u32,
    pub analyses: u32,
}

pub struct App {
    pub document: ScenarioDocument,
    pub model: Arc<Model>,
    pub fields: Vec<Field>,
    pub editor: EditorState,
    pub map: Option<Arc<Map>>,
    /// `Model::map_inputs` of the model the map was built for.
    pub map_inputs: String,
    pub analysis: Option<Arc<Analysis>>,
    pub analysis_signature: String,
    /// The curve of the design before the current one, for comparison.
    pub previous_curve: Option<Vec<f64>>,
    pub jobs: Vec<Job>,
    latest_map_job: u64,
    latest_analysis_job: u64,
    pub tree: TreeView,
    pub focus: Focus,
    pub view: View,
    pub popup: Option<Popup>,
    pub explain: bool,
    pub auto_rebuild: bool,
    pub status: String,
    pub keymap: Keymap,
    pub grid: GridAxes,
    pub detail_scroll: u16,
    pub quit: bool,
    pub counters: Counters,
    /// Rows the tree pane showed at the last draw, for page moves.
    pub tree_height: usize,
    /// The map cache's directory (`None`: no cache).
    pub cache: Option<PathBuf>,
    tx: Sender<AppEvent>,
}

impl App {
    pub fn new(
        document: ScenarioDocument,
        model: Model,
        keymap: Keymap,
        tx: Sender<AppEvent>,
    ) -> Self {
        Self::with_cache(document, model, keymap, tx, None)
    }

    /// An app that reads and writes built maps in a cache directory.
    pub fn with_cache(
        document: ScenarioDocument,
        model: Model,
        keymap: Keymap,
        tx: Sender<AppEvent>,
        cache: Option<PathBuf>,
    ) -> Self {
        let fields = editor::fields(&document.doc, &model);
        let grid = default_axes(&model);
        let mut app = Self {
            document,
            model: Arc::new(model),
            fields,
            editor: EditorState::default(),
            map: None,
            map_inputs: String::new(),
            analysis: None,
            analysis_signature: String::new(),
            previous_curve: None,
            jobs: Vec::new(),
            latest_map_job: 0,
            latest_analysis_job: 0,
            tree: TreeView::default(),
            focus: Focus::Main,
            view: View::Tree,
            popup: None,
            explain: false,
            auto_rebuild: true,
            status: String::new(),
            keymap,
            grid,
            detail_scroll: 0,
            quit: false,
            counters: Counters::default(),
            tree_height: 20,
            cache,
            tx,
        };
        app.start_map(false);
        app
    }

    /// The BPA settings of the current model.
    pub fn params(&self) -> BpaParams {
        let a = self.model.analysis;
        BpaParams {
            event: 0,
            depth: a.depth,
            truncation: a.truncation,
            node_cap: a.node_cap,
        }
    }

    /// Everything the analysis depends on, as text.
    pub fn signature(&self) -> String {
        let h: Vec<String> = self
            .model
            .components
            .iter()
            .map(|c| format!("{:?}", c.matrix))
            .collect();
        format!(
            "{}\nh={}\nparams={:?}\nforward={}",
            self.model.map_inputs(),
            h.join(";"),
            self.params(),
            self.model.analysis.horizon
        )
    }

    pub fn map_is_current(&self) -> bool {
        self.map.is_some() && self.map_inputs == self.model.map_inputs()
    }

    pub fn analysis_is_current(&self) -> bool {
        self.analysis.is_some() && self.analysis_signature == self.signature()
    }

    pub fn busy(&self) -> bool {
        self.jobs.iter().any(|j| !j.is_finished())
    }

    fn cancel_jobs(&mut self, kind: Option<JobKind>) {
        for job in &self.jobs {
            if kind.is_none_or(|k| job.kind == k) {
                job.cancel();
            }
        }
    }

    /// Starts a map build (resuming from the current map when `resume`).
    pub fn start_map(&mut self, resume: bool) {
        self.cancel_jobs(None);
        let model = Arc::clone(&self.model);
        let inputs = model.map_inputs();
        let previous = if resume {
            self.map.as_deref().cloned()
        } else {
            None
        };
        if resume {
            self.counters.map_resumes += 1;
        } else {
            self.counters.map_builds += 1;
        }
        let tx = self.tx.clone();
        let cache = self.cache.clone();
        let job = Job::spawn(JobKind::Map, move |id, control| {
            let result = jobs::cached_map(&model, previous, control, cache.as_deref());
            let _ = tx.send(AppEvent::MapDone {
                job: id,
                inputs,
                result,
            });
        });
        self.latest_map_job = job.id;
        self.jobs.push(job);
        self.status = if resume {
            "extending the map to the newly reachable configurations…".into()
        } else {
            "building the map…".into()
        };
    }

    /// Starts the BPA and forward evolution on the current map.
    pub fn start_analysis(&mut self) {
        let Some(map) = self.map.clone() else {
            self.status = "no map yet: press m to build it".into();
            return;
        };
        if !self.map_is_current() {
            self.status = "the map is stale: press m to rebuild it first".into();
            return;
        }
        self.cancel_jobs(Some(JobKind::Analysis));
        self.counters.analyses += 1;
        let model = Arc::clone(&self.model);
        let params = self.params();
        let signature = self.signature();
        let tx = self.tx.clone();
        let job = Job::spawn(JobKind::Analysis, move |id, control| {
            let horizon = model.analysis.horizon;
            let result = jobs::analyse(&model, &map, params, horizon, control);
            let _ = tx.send(AppEvent::AnalysisDone {
                job: id,
                signature,
                result,
            });
        });
        self.latest_analysis_job = job.id;
        self.jobs.push(job);
    }

    pub fn handle(&mut self, event: AppEvent) {
        match event {
            AppEvent::Key(key) => self.on_key(key),
            AppEvent::Resize | AppEvent::Tick => {}
            AppEvent::MapDone {
                job,
                inputs,
                result,
            } => self.on_map_done(job, inputs, result),
            AppEvent::AnalysisDone {
                job,
                signature,
                result,
            } => self.on_analysis_done(job, signature, result),
        }
        self.jobs.retain(|j| !j.is_finished());
    }

    fn on_map_done(&mut self, job: u64, inputs: String, result: Result<Map, MapError>) {
        if job != self.latest_map_job {
            return;
        }
        match result {
            Ok(map) => {
                self.status = format!(
                    "map: {} cells, {} transitions, {} samples in {:.2} s",
                    map.stats.cells_mapped,
                    map.stats.transitions,
                    map.stats.samples,
                    map.stats.seconds
                );
                self.map = Some(Arc::new(map));
                self.map_inputs = inputs;
                if self.map_is_current() {
                    self.start_analysis();
                }
            }
            Err(MapError::Cancelled) => self.status = "map build cancelled".into(),
            Err(e) => {
                self.status = "the map build failed".into();
                self.popup = Some(Popup::Message {
                    title: "Map build failed".into(),
                    text: e.to_string(),
                });
            }
        }
    }

    fn on_analysis_done(&mut self, job: u64, signature: String, result: Result<Analysis, String>) {
        if job != self.latest_analysis_job {
            return;
        }
        match result {
            Ok(analysis) => {
                if let Some(old) = &self.analysis {
                    self.previous_curve = Some(curve(old));
                }
                let n = analysis.tree.nodes.len();
                let analysis = Arc::new(analysis);
                if let Some(map) = &self.map {
                    self.tree.reset(&analysis.tree, map);
                }
                self.status = match &analysis.tree.stop {
                    None => format!(
                        "BPA: {n} sequences, coverage {:.4}%",
                        100.0 * analysis.tree.coverage.fraction()
                    ),
                    Some(stop) => format!("BPA: {n} sequences; {stop}"),
                };
                self.analysis = Some(analysis);
                self.analysis_signature = signature;
            }
            Err(e) if e == "cancelled" => self.status = "analysis cancelled".into(),
            Err(e) => {
                self.popup = Some(Popup::Message {
                    title: "Analysis failed".into(),
                    text: e,
                });
            }
        }
    }

    /// The context whose keys apply now.
    pub fn context(&self) -> Context {
        match self.focus {
            Focus::Editor => Context::Editor,
            Focus::Main => match self.view {
                View::Tree => Context::Tree,
                View::Grid => Context::Grid,
                View::Chart => Context::Global,
            },
            Focus::Detail => Context::Tree,
        }
    }

    fn on_key(&mut self, key: KeyEvent) {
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

    fn request_quit(&mut self) {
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

    fn tree_action(&mut self, action: Action) {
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
                let next = match self.tree.sort {
                    SortOrder::Probability => SortOrder::Cell,
                    SortOrder::Cell => SortOrder::Probability,
                };
                self.tree.set_sort(next, tree, &map);
                self.status = format!(
                    "children sorted by {}",
                    if next == SortOrder::Cell {
                        "cell"
                    } else {
                        "path probability"
                    }
                );
            }
            _ => {}
        }
        self.detail_scroll = 0;
    }

    /// Cycles the variable across, or the axis down through the other variables and the
    /// configurations.
    fn next_axis(&mut self, across: bool) {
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

    fn move_field(&mut self, delta: isize) {
        let last = self.fields.len().saturating_sub(1) as isize;
        self.editor.selected = (self.editor.selected as isize + delta).clamp(0, last) as usize;
        self.editor.problem = None;
    }

    pub fn selected_field(&self) -> Option<&Field> {
        self.fields.get(self.editor.selected)
    }

    fn step_field(&mut self, up: bool) {
        let Some(field) = self.selected_field().cloned() else {
            return;
        };
        let Some(x) = editor::value_number(&self.document.doc, &field.key) else {
            return;
        };
        let value = editor::step(field.kind, x, up);
        self.accept(&field, value);
    }

    fn begin_edit(&mut self) {
        let Some(field) = self.selected_field() else {
            return;
        };
        let text = editor::value_text(&self.document.doc, &field.key);
        self.editor.editing = Some(Editing {
            input: Input::new(text),
            problem: None,
            preview: None,
        });
        self.editor.problem = None;
    }

    fn on_editing_key(&mut self, key: KeyEvent) {
        let Some(field) = self.selected_field().cloned() else {
            self.editor.editing = None;
            return;
        };
        match key.code {
            KeyCode::Esc => {
                self.editor.editing = None;
            }
            KeyCode::Enter => {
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
    fn check_typing(&mut self, field: &Field) {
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
    fn accept(&mut self, field: &Field, value: toml_edit::Value) -> bool {
        match self.document.try_value(&field.key, value) {
            Err(problem) => {
                self.editor.problem = Some(problem);
                false
            }
            Ok((doc, model)) => {
                self.document.doc = doc;
                self.editor.problem = None;
                self.on_model_changed(model);
                true
            }
        }
    }

    fn on_model_changed(&mut self, model: Model) {
        let old_inputs = self.map_inputs.clone();
        self.model = Arc::new(model);
        self.fields = editor::fields(&self.document.doc, &self.model);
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
        let new_inputs = self.model.map_inputs();
        if new_inputs == old_inputs {
            self.start_analysis();
        } else if same_but_support(&new_inputs, &old_inputs) {
            self.start_map(true);
        } else if self.auto_rebuild {
            self.start_map(false);
        } else {
            self.cancel_jobs(None);
            self.status = "the map is stale for these settings: press m to rebuild".into();
        }
    }

    fn prompt(&mut self, title: &str, initial: &str, purpose: PromptFor) {
        self.popup = Some(Popup::Prompt {
            title: title.to_string(),
            input: Input::new(initial.to_string()),
            purpose,
        });
    }

    fn on_popup_key(&mut self, key: KeyEvent) {
        let Some(popup) = self.popup.take() else {
            return;
        };
        match popup {
            Popup::Help { scroll } => {
                self.popup = match key.code {
                    KeyCode::Esc | KeyCode::Char('q') | KeyCode::Char('?') => None,
                    KeyCode::Down | KeyCode::Char('j') => Some(Popup::Help { scroll: scroll + 1 }),
                    KeyCode::Up | KeyCode::Char('k') => Some(Popup::Help {
                        scroll: scroll.saturating_sub(1),
                    }),
                    _ => Some(Popup::Help { scroll }),
                };
            }
            Popup::Message { .. } => {
                if !matches!(key.code, KeyCode::Esc | KeyCode::Enter | KeyCode::Char('q')) {
                    self.popup = Some(popup);
                }
            }
            Popup::Confirm { message, then } => match key.code {
                KeyCode::Char('y') | KeyCode::Char('Y') => self.confirmed(then),
                KeyCode::Char('n') | KeyCode::Char('N') | KeyCode::Esc => {
                    self.status = "nothing done".into();
                }
                _ => self.popup = Some(Popup::Confirm { message, then }),
            },
            Popup::Prompt {
                title,
                mut input,
                purpose,
            } => match key.code {
                KeyCode::Esc => {}
                KeyCode::Enter => self.prompt_answered(purpose, input.value().trim().to_string()),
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

    fn confirmed(&mut self, then: Pending) {
        match then {
            Pending::Quit => self.quit = true,
            Pending::Overwrite(path) => self.write(&path),
            Pending::Open(path) => self.open_now(&path),
        }
    }

    fn prompt_answered(&mut self, purpose: PromptFor, answer: String) {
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

    fn save(&mut self) {
        match self.document.path.clone() {
            None => self.prompt("Save the scenario as", "scenario.toml", PromptFor::SaveAs),
            Some(path) => self.save_to(path),
        }
    }

    fn save_to(&mut self, path: PathBuf) {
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

    fn write(&mut self, path: &Path) {
        match self.document.save_to(path) {
            Ok(()) => self.status = format!("saved {}", path.display()),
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

    fn open_now(&mut self, path: &Path) {
        match ScenarioDocument::open(path) {
            Ok((document, model)) => {
                self.cancel_jobs(None);
                self.document = document;
                self.map = None;
                self.map_inputs.clear();
                self.analysis = None;
                self.previous_curve = None;
                self.tree = TreeView::default();
                self.editor = EditorState::default();
                self.grid = default_axes(&model);
                self.fields = editor::fields(&self.document.doc, &model);
                self.model = Arc::new(model);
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

    fn export(&mut self, path: &Path) {
        let (Some(analysis), Some(map)) = (self.analysis.clone(), self.map.clone()) else {
            self.status = "no tree to export yet".into();
            return;
        };
        let chain = match crate::markov::Chain::new(
            &map,
            &self.model.transitions,
            &self.model.top_events,
        ) {
            Ok(c) => c,
            Err(e) => {
                self.status = e.to_string();
                return;
            }
        };
        let ctx = crate::report::RunContext {
            model: &self.model,
            chain: &chain,
            tree: &analysis.tree,
            top: 0,
            tree_nodes: 0,
        };
        let Some(format) = crate::report::RunFormat::from_extension(path) else {
            self.popup = Some(Popup::Message {
                title: "Export".into(),
                text: format!(
                    "`{}`: give a file ending in .json, .csv, .dot or .txt",
                    path.display()
                ),
            });
            return;
        };
        match crate::fsutil::write_atomic_with(path, |w| crate::report::write_run(&ctx, format, w))
        {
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

    /// Cancels every job and waits for them, at most `limit` in all.
    pub fn shutdown(&mut self, limit: Duration) -> bool {
        self.cancel_jobs(None);
        let until = std::time::Instant::now() + limit;
        let mut all = true;
        for job in &mut self.jobs {
            let left = until.saturating_duration_since(std::time::Instant::now());
            all &= job.join_within(left);
        }
        all
    }
}

/// Opens or closes every node; says so when the tree is too large for it.
fn toggle_all_status(view: &mut TreeView, tree: &crate::bpa::Tree, map: &Map) -> String {
    if view.toggle_all(tree, map, EXPAND_ALL_LIMIT) {
        String::new()
    } else {
        format!(
            "the tree has {} nodes; expanding all is limited to {EXPAND_ALL_LIMIT}",
            tree.nodes.len()
        )
    }
}

/// "2250 cells · 16 points per cell · full map ≤ 1.2 MiB": the size of a model.
pub fn size_line(model: &Model) -> String {
    let m = model.memory_estimate();
    format!(
        "{} cells · {} points/cell · full map ≤ {}",
        model.space.regular_cells(),
        model.quadrature.samples_per_cell(),
        crate::model::human_bytes(m.bytes)
    )
}

/// Whether two map descriptions differ only in which configurations are reachable.
fn same_but_support(a: &str, b: &str) -> bool {
    let strip = |s: &str| -> String {
        s.lines()
            .filter(|l| !l.starts_with("support="))
            .collect::<Vec<_>>()
            .join("\n")
    };
    !b.is_empty() && strip(a) == strip(b)
}

/// The chart's curve: P(Top Event by step k).
pub fn curve(analysis: &Analysis) -> Vec<f64> {
    analysis
        .forward
        .iter()
        .map(|s| {
            s.top_events
                .get(analysis.params.event)
                .copied()
                .unwrap_or(0.0)
        })
        .collect()
}

/// Across: the variable with the most cells (x for the car); down: the next one with more
/// than one cell (forward velocity for the car), or else the configurations.
fn default_axes(model: &Model) -> GridAxes {
    let vars = &model.space.variables;
    let mut order: Vec<usize> = (0..vars.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(vars[i].cells));
    GridAxes {
        x: order[0],
        y: order.get(1).copied().filter(|&i| vars[i].cells > 1),
        config: None,
    }
}
