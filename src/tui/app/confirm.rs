//! Confirmation of the visible sequences by the continuous system (semantics §10) and
//! refinement of the partition until the answer converges, both in the background.
//!
//! A key confirms the tree rows on screen that have no verdict yet: their conditional checks
//! (runs from each sequence's first cell) and one unconditional check (runs from the initial
//! state), by the simulator, never by the chain. Verdicts are kept with the key of the
//! analysis they judge. When the sequences judged artifacts carry more than `WARN_SHARE` of
//! the judged rows' weight, the header says so and names the key that refines. Refinement runs
//! the engine's rounds on the scenario as edited, reports each round, and offers to load the
//! refined scenario into the editor and save it.

use std::collections::{HashMap, HashSet};
use std::path::Path;
use std::sync::Arc;

use super::{AnalysisKey, App, AppEvent, Pending, Popup, PromptFor};
use crate::tui::keymap::Action;
use ccmt_engine::analysis::Analysis;
use ccmt_engine::analysis::Pipeline;
use ccmt_engine::bpa::ROOT;
use ccmt_engine::confirm::{
    self, Check, ConfirmError, ConfirmRequest, ConfirmResult, Confirmation, Verdict,
};
use ccmt_engine::jobs::{Job, JobControl, JobKind};
use ccmt_engine::map::Map;
use ccmt_engine::model::Model;
use ccmt_engine::montecarlo::Start;
use ccmt_engine::refine::{self, RefineError, RefineSettings, Refinement, Round};

/// Runs per check: from each sequence's first cell, and from the initial state.
pub const CONFIRM_RUNS: u64 = 1000;
/// The seed of the confirmation runs.
pub const CONFIRM_SEED: u64 = 1;
/// A chain figure within this factor of the simulator's interval is confirmed.
pub const CONFIRM_FACTOR: f64 = 3.0;
/// Fewer hits than this leave a check inconclusive.
pub const CONFIRM_MIN_HITS: u64 = 10;
/// The header warns when artifacts carry more than this share of the judged rows' weight.
pub const WARN_SHARE: f64 = 0.1;
/// The most rows one confirmation takes (a tall terminal shows more).
const MAX_ROWS: usize = 100;

/// A confirmation's or a refinement's job reported.
#[derive(Debug)]
pub enum ConfirmEvent {
    Confirm {
        job: u64,
        key: AnalysisKey,
        nodes: Vec<u32>,
        result: Result<ConfirmResult, String>,
    },
    RefineRound {
        job: u64,
        round: Round,
    },
    RefineDone {
        job: u64,
        result: Result<Refinement, RefineError>,
    },
}

/// The verdicts of one analysis's sequences.
#[derive(Debug, Default)]
pub struct ConfirmState {
    /// The analysis the verdicts judge.
    pub key: Option<AnalysisKey>,
    pub done: HashMap<u32, Confirmation>,
    /// Nodes being confirmed now.
    pub pending: HashSet<u32>,
    /// The last unconditional check of P(TE by T).
    pub top_event: Option<Check>,
    latest_job: u64,
}

/// What refinement has done so far.
#[derive(Debug, Default)]
pub struct RefineState {
    pub rounds: Vec<Round>,
    pub result: Option<Result<Refinement, String>>,
    latest_job: u64,
}

/// A row's mark: a glyph, so that it reads without colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    Confirmed,
    Artifact,
    Inconclusive,
    Pending,
}

impl Mark {
    pub fn glyph(self) -> &'static str {
        match self {
            Mark::Confirmed => "✓",
            Mark::Artifact => "✗",
            Mark::Inconclusive => "?",
            Mark::Pending => "…",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Mark::Confirmed => "confirmed",
            Mark::Artifact => "artifact",
            Mark::Inconclusive => "inconclusive",
            Mark::Pending => "being confirmed",
        }
    }
}

impl App {
    fn confirm_is_for_screen(&self) -> bool {
        self.figures.confirm.key.is_some()
            && self.figures.confirm.key.as_ref() == self.analysis_key()
    }

    /// The verdict of a node of the tree on screen, or that it is being computed.
    pub fn mark(&self, node: u32) -> Option<Mark> {
        if !self.confirm_is_for_screen() {
            return None;
        }
        let c = &self.figures.confirm;
        if let Some(done) = c.done.get(&node) {
            return Some(match done.verdict {
                Verdict::Confirmed => Mark::Confirmed,
                Verdict::Artifact => Mark::Artifact,
                Verdict::Inconclusive => Mark::Inconclusive,
            });
        }
        c.pending.contains(&node).then_some(Mark::Pending)
    }

    pub fn confirmation(&self, node: u32) -> Option<&Confirmation> {
        if !self.confirm_is_for_screen() {
            return None;
        }
        self.figures.confirm.done.get(&node)
    }

    /// The share of the judged sequences' weight that artifacts carry, and how many
    /// sequences have a verdict.
    pub fn artifact_share(&self) -> Option<(f64, usize)> {
        if !self.confirm_is_for_screen() || self.figures.confirm.done.is_empty() {
            return None;
        }
        let analysis = self.analysis()?;
        let (mut all, mut artifacts) = (0.0, 0.0);
        for (&node, c) in &self.figures.confirm.done {
            let w = analysis
                .weights
                .node
                .get(node as usize)
                .copied()
                .unwrap_or(0.0);
            all += w;
            if c.verdict == Verdict::Artifact {
                artifacts += w;
            }
        }
        let share = if all > 0.0 { artifacts / all } else { 0.0 };
        Some((share, self.figures.confirm.done.len()))
    }

    /// The header's warning, when artifacts carry more than `WARN_SHARE` of the confirmed
    /// weight.
    pub fn artifact_warning(&self) -> Option<String> {
        let (share, n) = self.artifact_share()?;
        (share > WARN_SHARE).then(|| {
            format!(
                "⚠ artifacts of the partition carry {:.1}% of the weight of the {n} judged sequences (above {:.0}%): press {} to refine",
                100.0 * share,
                100.0 * WARN_SHARE,
                self.keymap.first(Action::Refine)
            )
        })
    }

    /// Confirms the tree rows on screen that have no verdict yet.
    pub fn confirm_visible(&mut self) {
        let Some((analysis, map, key)) = self.screen_parts() else {
            self.status = "no tree to confirm yet".into();
            return;
        };
        if !self.analysis_is_current() {
            self.status = "the tree is stale: confirm it once the analysis is current".into();
            return;
        }
        if self.figures.confirm.key.as_ref() != Some(&key) {
            self.figures.confirm = ConfirmState {
                key: Some(key.clone()),
                latest_job: self.figures.confirm.latest_job,
                ..ConfirmState::default()
            };
        }
        let height = self.tree_height.max(1);
        let nodes: Vec<u32> = self
            .tree
            .rows()
            .iter()
            .skip(self.tree.offset)
            .take(height)
            .map(|r| r.node)
            .filter(|&n| n != ROOT && !self.figures.confirm.done.contains_key(&n))
            .take(MAX_ROWS)
            .collect();
        if nodes.is_empty() {
            self.status = "every visible sequence has its verdict".into();
            return;
        }
        let parsed = match self.document.parsed() {
            Ok(p) => p,
            Err(e) => {
                self.status = format!("cannot confirm: {}", e.message);
                return;
            }
        };
        self.cancel_jobs(Some(JobKind::Confirm));
        let start = Start::from_scenario(&parsed, &self.model);
        self.figures.confirm.pending = nodes.iter().copied().collect();
        let model = Arc::clone(&self.model);
        let tx = self.tx.clone();
        let job = Job::spawn(JobKind::Confirm, move |id, control| {
            let result = confirm_nodes(&model, &map, &analysis, &nodes, &start, control);
            let _ = tx.send(AppEvent::Confirm(ConfirmEvent::Confirm {
                job: id,
                key,
                nodes,
                result,
            }));
        });
        self.figures.confirm.latest_job = job.id;
        self.jobs.push(job);
        self.status = format!(
            "confirming {} sequences by {CONFIRM_RUNS} runs each of the continuous system",
            self.figures.confirm.pending.len()
        );
    }

    pub(super) fn on_confirm_event(&mut self, event: ConfirmEvent) {
        match event {
            ConfirmEvent::Confirm {
                job,
                key,
                nodes,
                result,
            } => self.on_confirmed(job, key, nodes, result),
            ConfirmEvent::RefineRound { job, round } => self.on_refine_round(job, round),
            ConfirmEvent::RefineDone { job, result } => self.on_refined(job, result),
        }
    }

    fn on_confirmed(
        &mut self,
        job: u64,
        key: AnalysisKey,
        nodes: Vec<u32>,
        result: Result<ConfirmResult, String>,
    ) {
        if job != self.figures.confirm.latest_job {
            return;
        }
        let c = &mut self.figures.confirm;
        c.pending.clear();
        if c.key.as_ref() != Some(&key) {
            return;
        }
        match result {
            Ok(r) => {
                for (&node, verdict) in nodes.iter().zip(&r.sequences) {
                    c.done.insert(node, *verdict);
                }
                c.top_event = Some(r.top_event);
                let count = |v: Verdict| r.sequences.iter().filter(|s| s.verdict == v).count();
                self.status = format!(
                    "confirmed by the simulator: {} confirmed, {} artifacts, {} inconclusive",
                    count(Verdict::Confirmed),
                    count(Verdict::Artifact),
                    count(Verdict::Inconclusive)
                );
            }
            Err(e) if e == CANCELLED => self.status = "confirmation cancelled".into(),
            Err(e) => {
                self.popup = Some(Popup::Message {
                    title: "Confirmation failed".into(),
                    text: e,
                });
            }
        }
    }

    /// Starts refinement rounds of the scenario as edited.
    pub fn start_refine(&mut self) {
        let parsed = match self.document.parsed() {
            Ok(p) => p,
            Err(e) => {
                self.status = format!("cannot refine: {}", e.message);
                return;
            }
        };
        self.cancel_jobs(Some(JobKind::Refine));
        let settings = RefineSettings {
            mission_steps: self.model.analysis.mission_steps,
            ..RefineSettings::default()
        };
        let rounds = settings.max_rounds as u64;
        let tx = self.tx.clone();
        let job = Job::spawn(JobKind::Refine, move |id, control| {
            let mut report = |round: &Round| {
                control.set(
                    round.round as u64,
                    rounds,
                    0,
                    &format!(
                        "round {}: {} cells, P(TE) {}",
                        round.round,
                        round.cells_mapped,
                        ccmt_engine::report::fmt_probability(round.p_top_event)
                    ),
                );
                let _ = tx.send(AppEvent::Confirm(ConfirmEvent::RefineRound {
                    job: id,
                    round: round.clone(),
                }));
            };
            control.set(0, rounds, 0, "round 1: mapping");
            let result = refine::refine(&parsed, &settings, Some(&control.cancel), &mut report);
            let _ = tx.send(AppEvent::Confirm(ConfirmEvent::RefineDone {
                job: id,
                result,
            }));
        });
        self.figures.refine = RefineState {
            latest_job: job.id,
            ..RefineState::default()
        };
        self.jobs.push(job);
        self.status = "refining the partition until P(TE) and the best weights converge".into();
    }

    fn on_refine_round(&mut self, job: u64, round: Round) {
        if job == self.figures.refine.latest_job {
            self.figures.refine.rounds.push(round);
        }
    }

    fn on_refined(&mut self, job: u64, result: Result<Refinement, RefineError>) {
        if job != self.figures.refine.latest_job {
            return;
        }
        match result {
            Ok(r) => {
                let last = r.rounds.last();
                let cells: u64 = last.map_or(0, |l| l.cells_mapped);
                let p = last.map_or(0.0, |l| l.p_top_event);
                self.popup = Some(Popup::Confirm {
                    message: format!(
                        "Refinement: {} after {} rounds ({cells} cells mapped, P(TE) {}). Load the refined scenario into the editor, to save it next? (y/n)",
                        r.ending,
                        r.rounds.len(),
                        ccmt_engine::report::fmt_probability(p)
                    ),
                    then: Pending::LoadRefined,
                });
                self.figures.refine.result = Some(Ok(r));
            }
            Err(RefineError::Cancelled) => self.status = "refinement cancelled".into(),
            Err(e) => {
                self.figures.refine.result = Some(Err(e.to_string()));
                self.popup = Some(Popup::Message {
                    title: "Refinement failed".into(),
                    text: e.to_string(),
                });
            }
        }
    }

    /// Puts the refined partitions into the document and offers to save it under a new name.
    pub(super) fn load_refined(&mut self) {
        let Some(Ok(r)) = &self.figures.refine.result else {
            return;
        };
        let mut doc = self.document.doc.clone();
        if let Err(e) = ccmt_engine::scenario::document::set_partitions(&mut doc, &r.boundaries) {
            self.status = e;
            return;
        }
        let before = std::mem::replace(&mut self.document.doc, doc);
        match self.document.model() {
            Ok(model) => self.on_model_changed(model),
            Err(e) => {
                self.document.doc = before;
                self.status = format!("the refined scenario is not valid: {}", e.message);
                return;
            }
        }
        let stem = self
            .document
            .path
            .as_deref()
            .and_then(Path::file_stem)
            .map_or("scenario".to_string(), |s| s.to_string_lossy().to_string());
        let beside = self.document.base_dir.join(format!("{stem}-refined.toml"));
        self.prompt(
            "Save the refined scenario as (Esc: keep it unsaved)",
            &beside.display().to_string(),
            PromptFor::SaveAs,
        );
    }
}

fn confirm_nodes(
    model: &Model,
    map: &Map,
    analysis: &Analysis,
    nodes: &[u32],
    start: &Start,
    control: &JobControl,
) -> Result<ConfirmResult, String> {
    let mission = analysis.weights.mission_steps;
    let pipeline =
        Pipeline::new(model, map, analysis.params, mission).map_err(|e| e.to_string())?;
    let request = ConfirmRequest {
        runs: CONFIRM_RUNS,
        seed: CONFIRM_SEED,
        bias: confirm::default_bias(model, mission),
        factor: CONFIRM_FACTOR,
        min_hits: CONFIRM_MIN_HITS,
        mission_steps: mission,
        nodes,
        missed: 0,
        start,
    };
    let progress = |done: u64, all: u64| control.set(done, all, 0, "runs of the simulator");
    pipeline
        .confirm(
            &analysis.tree,
            &analysis.weights,
            &request,
            Some(&control.cancel),
            Some(&progress),
        )
        .map_err(|e| match e {
            ConfirmError::Cancelled => CANCELLED.to_string(),
            e => e.to_string(),
        })
}

/// What a cancelled confirmation reports.
const CANCELLED: &str = "cancelled";
