//! The explorer's background work: map builds and analyses on their own threads, their
//! results taken only from the latest job of each kind, and what is current: a map is current
//! when it was built for the model's identity, an analysis when it was computed for the model's
//! key.

use std::sync::Arc;
use std::time::Duration;

use super::{App, AppEvent, Popup, Results};
use ccmt_engine::bpa::BpaParams;
use ccmt_engine::components::StepMatrix;
use ccmt_engine::jobs::{self, Analysis, AnalysisError, Job, JobKind};
use ccmt_engine::map::{Map, MapError, MapIdentity};
use ccmt_engine::model::Model;

/// Everything an analysis depends on: the map's identity, the component matrices, the BPA's
/// settings, the chart's horizon and the mission time. Equal keys give equal analyses.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisKey {
    pub map: MapIdentity,
    pub matrices: Vec<StepMatrix>,
    pub params: BpaParams,
    pub horizon: usize,
    pub mission_steps: usize,
}

impl AnalysisKey {
    pub fn of(model: &Model, identity: &MapIdentity, event: usize) -> Self {
        Self {
            map: identity.clone(),
            matrices: model.components.iter().map(|c| c.matrix.clone()).collect(),
            params: params_of(model, event),
            horizon: model.analysis.horizon,
            mission_steps: model.analysis.mission_steps,
        }
    }
}

/// The BPA settings of a model for its Top Event `event`.
fn params_of(model: &Model, event: usize) -> BpaParams {
    let a = model.analysis;
    BpaParams {
        event,
        depth: a.depth,
        truncation: a.truncation,
        node_cap: a.node_cap,
    }
}

impl App {
    /// The BPA settings of the current model.
    pub fn params(&self) -> BpaParams {
        params_of(&self.model, self.event)
    }

    pub fn map_is_current(&self) -> bool {
        self.map.is_some() && self.map_identity.as_ref() == Some(&self.model_identity)
    }

    pub fn analysis_is_current(&self) -> bool {
        self.results
            .as_ref()
            .is_some_and(|r| r.key == self.model_key)
    }

    /// The analysis on screen (current or stale).
    pub fn analysis(&self) -> Option<&Arc<Analysis>> {
        self.results.as_ref().map(|r| &r.analysis)
    }

    /// The key of the analysis on screen.
    pub fn analysis_key(&self) -> Option<&AnalysisKey> {
        self.results.as_ref().map(|r| &r.key)
    }

    /// The analysis on screen with the map it was computed on and its key, for a job.
    pub(super) fn screen_parts(&self) -> Option<(Arc<Analysis>, Arc<Map>, AnalysisKey)> {
        self.results
            .as_ref()
            .map(|r| (Arc::clone(&r.analysis), Arc::clone(&r.map), r.key.clone()))
    }

    pub fn busy(&self) -> bool {
        self.jobs.iter().any(|j| !j.is_finished())
    }

    pub(super) fn cancel_jobs(&mut self, kind: Option<JobKind>) {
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
        let identity = self.model_identity.clone();
        // The map on screen lends the rows the edit leaves alone (all of them when only the
        // reachable configurations grew).
        let before = self.map.clone().zip(self.map_identity.clone());
        if resume {
            self.counters.map_resumes += 1;
        } else {
            self.counters.map_builds += 1;
        }
        let tx = self.tx.clone();
        let cache = self.cache.clone();
        let job = Job::spawn(JobKind::Map, move |id, control| {
            let result =
                jobs::load_or_build_map(&model, &identity, before, control, cache.as_deref());
            let _ = tx.send(AppEvent::MapDone {
                job: id,
                identity,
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
        self.cancel_figure_jobs();
        self.counters.analyses += 1;
        let model = Arc::clone(&self.model);
        let params = self.params();
        let key = self.model_key.clone();
        let design = super::Design {
            label: self.design_label(),
            edits: self.edits.clone(),
            text: self.document.text(),
        };
        let tx = self.tx.clone();
        let job = Job::spawn(JobKind::Analysis, move |id, control| {
            let horizon = model.analysis.horizon;
            let result = jobs::analyse(&model, &map, params, horizon, control)
                .map(|analysis| Results::new(analysis, map, model, key, design));
            let _ = tx.send(AppEvent::AnalysisDone { job: id, result });
        });
        self.latest_analysis_job = job.id;
        self.jobs.push(job);
    }

    pub(super) fn on_map_done(
        &mut self,
        job: u64,
        identity: MapIdentity,
        result: Result<Map, MapError>,
    ) {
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
                self.map_identity = Some(identity);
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

    pub(super) fn on_analysis_done(&mut self, job: u64, result: Result<Results, AnalysisError>) {
        if job != self.latest_analysis_job {
            return;
        }
        match result {
            Ok(results) => {
                let analysis = Arc::clone(&results.analysis);
                let n = analysis.tree.nodes.len();
                self.tree.set_weights(analysis.weights.node.clone());
                self.tree.reset(&analysis.tree, &results.map);
                self.status = match &analysis.tree.stop {
                    None => format!(
                        "BPA: {n} sequences, coverage {:.4}%",
                        100.0 * analysis.tree.coverage.fraction()
                    ),
                    Some(stop) => format!("BPA: {n} sequences; {stop}"),
                };
                if let Some(at) = self.edited_at.take() {
                    self.status.push_str(&format!(
                        " · current {:.2} s after the edit",
                        at.elapsed().as_secs_f64()
                    ));
                }
                self.results = Some(results);
                self.on_new_analysis();
            }
            Err(AnalysisError::Cancelled) => self.status = "analysis cancelled".into(),
            Err(e) => {
                self.popup = Some(Popup::Message {
                    title: "Analysis failed".into(),
                    text: e.to_string(),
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
