//! The explorer's state and what each event does to it, kept apart from drawing so that a
//! test can drive it key by key without a terminal. One file per concern: `jobs` (map builds
//! and analyses in the background, and what is current), `keys` (key routing and actions),
//! `editing` (the scenario editor and what an edit invalidates), `popups` (help, questions,
//! prompts and messages) and `files` (save, open, export).

pub mod confirm;
mod editing;
mod edits;
mod export;
pub mod figures;
mod files;
mod jobs;
mod keys;
mod popups;
mod results;
pub mod teach;

pub use edits::Edit;
pub use popups::{Pending, Popup, PromptFor};
pub use results::AnalysisKey;
pub use results::{Design, Figures, Reference, Results, step_changes_component};

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::Sender;

use crossterm::event::KeyEvent;
use tui_input::Input;

use super::editor::{self, Field};
use super::keymap::{Context, Keymap};
use super::tree::TreeView;
use ccmt_engine::analysis::{Analysis, AnalysisError};
use ccmt_engine::jobs::Job;
use ccmt_engine::map::{Map, MapIdentity};
use ccmt_engine::model::Model;
use ccmt_engine::scenario::ScenarioDocument;

/// Largest tree whose nodes can all be expanded at once.
pub const EXPAND_ALL_LIMIT: usize = 1_000_000;

/// What the main loop feeds the app.
#[derive(Debug)]
pub enum AppEvent {
    Key(KeyEvent),
    Resize,
    MapDone {
        job: u64,
        identity: MapIdentity,
        result: Result<Map, jobs::MapFailure>,
        /// What the cache had to say.
        notes: Vec<String>,
    },
    AnalysisDone {
        job: u64,
        result: Result<Results, AnalysisError>,
    },
    /// A figure computed after the analysis (importance, uncertainty).
    Figures(figures::FiguresEvent),
    /// A confirmation's or a refinement's job reported.
    Confirm(confirm::ConfirmEvent),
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
    /// The importance of each component event.
    Importance,
    /// The BPA one depth at a time, for teaching.
    Teach,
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
    /// Zoom across: the window shows `1 / zoom` of the variable's cells (1: all).
    pub zoom: u32,
    /// The first cell across in the window.
    pub first: u32,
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
    /// The identity of the current model's map and the key of its analysis, computed once
    /// per change of the model.
    pub model_identity: MapIdentity,
    pub model_key: AnalysisKey,
    /// The latest map built (the one the next analysis runs on).
    pub map: Option<Arc<Map>>,
    /// The identity of the model the map was built for.
    pub map_identity: Option<MapIdentity>,
    /// The results on screen, read through their own map and model.
    pub results: Option<Results>,
    /// The design pinned for comparison.
    pub reference: Option<Reference>,
    /// The Top Event analysed (index into the model's events).
    pub event: usize,
    /// The values changed since the scenario was opened or saved.
    pub edits: Vec<Edit>,
    pub jobs: Vec<Job>,
    latest_map_job: u64,
    latest_analysis_job: u64,
    pub tree: TreeView,
    pub focus: Focus,
    pub view: View,
    pub popup: Option<Popup>,
    pub explain: bool,
    pub auto_rebuild: bool,
    /// When the model last changed by an edit, until the tree is current again: the status
    /// then says how long the rebuild took, from the keystroke to the tree.
    pub edited_at: Option<std::time::Instant>,
    pub status: String,
    pub keymap: Keymap,
    pub grid: GridAxes,
    pub detail_scroll: u16,
    /// The chart's cursor: a step, or `None` for the last one.
    pub chart_cursor: Option<usize>,
    pub quit: bool,
    pub counters: Counters,
    /// Rows the tree pane showed at the last draw, for page moves.
    pub tree_height: usize,
    /// The map cache's directory (`None`: no cache).
    pub cache: Option<PathBuf>,
    /// Importance, uncertainty, confirmation and refinement.
    pub figures: figures::Figures,
    /// The step-by-step BPA of the teaching view.
    pub teach: Option<teach::Teaching>,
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
        let model_identity = model.map_identity();
        let model_key = AnalysisKey::of(&model, &model_identity, 0);
        let mut app = Self {
            document,
            model: Arc::new(model),
            model_identity,
            model_key,
            fields,
            editor: EditorState::default(),
            map: None,
            map_identity: None,
            results: None,
            reference: None,
            event: 0,
            edits: Vec::new(),
            jobs: Vec::new(),
            latest_map_job: 0,
            latest_analysis_job: 0,
            tree: TreeView::default(),
            focus: Focus::Main,
            view: View::Tree,
            popup: None,
            explain: false,
            auto_rebuild: true,
            edited_at: None,
            status: String::new(),
            keymap,
            grid,
            detail_scroll: 0,
            chart_cursor: None,
            quit: false,
            counters: Counters::default(),
            tree_height: 20,
            cache,
            figures: figures::Figures::default(),
            teach: None,
            tx,
        };
        app.start_map(false);
        app
    }

    pub fn handle(&mut self, event: AppEvent) {
        match event {
            AppEvent::Key(key) => self.on_key(key),
            AppEvent::Resize | AppEvent::Tick => {}
            AppEvent::MapDone {
                job,
                identity,
                result,
                notes,
            } => self.on_map_done(job, identity, result, notes),
            AppEvent::AnalysisDone { job, result } => self.on_analysis_done(job, result),
            AppEvent::Figures(event) => self.on_figures(event),
            AppEvent::Confirm(event) => self.on_confirm_event(event),
        }
        self.jobs.retain(|j| !j.is_finished());
    }

    /// "modified: dt 0.5, …" after edits, `None` without.
    pub fn edits_summary(&self) -> Option<String> {
        edits::summary(&self.edits, self.document.is_dirty())
    }

    /// "drift-analytic", or "drift-analytic · modified: dt 0.5" after edits.
    pub fn design_label(&self) -> String {
        match self.edits_summary() {
            Some(s) => format!("{} · {s}", self.model.name),
            None => self.model.name.clone(),
        }
    }

    /// The context whose keys apply now.
    pub fn context(&self) -> Context {
        match self.focus {
            Focus::Editor => Context::Editor,
            Focus::Main => match self.view {
                View::Tree => Context::Tree,
                View::Grid => Context::Grid,
                View::Chart => Context::Chart,
                View::Importance => Context::Global,
                View::Teach => Context::Teach,
            },
            Focus::Detail => Context::Tree,
        }
    }
}

/// "2250 cells · 16 points per cell · full map ≤ 1.2 MiB": the size of a model.
pub fn size_line(model: &Model) -> String {
    let m = model.memory_estimate();
    format!(
        "{} cells · {} points/cell · full map ≤ {}",
        model.space.regular_cells(),
        model.quadrature.samples_per_cell(),
        ccmt_engine::resources::human_bytes(m.bytes)
    )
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
pub(super) fn default_axes(model: &Model) -> GridAxes {
    let vars = &model.space.variables;
    let mut order: Vec<usize> = (0..vars.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(vars[i].cells));
    GridAxes {
        x: order[0],
        y: order.get(1).copied().filter(|&i| vars[i].cells > 1),
        config: None,
        zoom: 1,
        first: 0,
    }
}
