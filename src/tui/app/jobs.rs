//! The explorer's background work: map builds and analyses on their own threads, their
//! results taken only from the latest job of each kind, and what is current: a map is current
//! when it was built for the model's identity, an analysis when it was computed for the model's
//! key.

use std::sync::Arc;
use std::time::Duration;

use super::{AnalysisKey, App, AppEvent, Popup, Results};
use ccmt_engine::analysis::{ANALYSIS_STAGES, Analysis, AnalysisError, analyse};
use ccmt_engine::bpa::BpaParams;
use ccmt_engine::jobs::{Job, JobKind};
use ccmt_engine::map::incremental::Before;
use ccmt_engine::map::{Map, MapError, MapIdentity, MapOrigin, MapProgress, MapSource};

/// Why a map build gave no map.
#[derive(Debug, Clone, PartialEq)]
pub enum MapFailure {
    Cancelled,
    /// The build failed: the message to show.
    Failed(String),
}

impl App {
    /// The BPA settings of the current model.
    pub fn params(&self) -> BpaParams {
        self.model.bpa_params(self.event)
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
            let report = |p: &MapProgress| {
                control.set(
                    p.cells_done,
                    p.cells_known,
                    p.samples_done,
                    &format!("level {}", p.level),
                );
            };
            let mut notes = Vec::new();
            let source = MapSource {
                cache: cache.as_deref(),
                before: before
                    .as_ref()
                    .map(|(map, identity)| Before { map, identity }),
                footprints: true,
            };
            let result = model
                .load_or_build_map(
                    &identity,
                    &source,
                    Some(&control.cancel),
                    Some(&report),
                    &mut |note| notes.push(note.to_string()),
                )
                .map(|loaded| {
                    if loaded.origin == MapOrigin::Cache {
                        control.set(1, 1, 0, "from the cache");
                    }
                    loaded.map
                })
                .map_err(|e| match e {
                    MapError::Cancelled => MapFailure::Cancelled,
                    e => MapFailure::Failed(model.describe_map_error(&e)),
                });
            let _ = tx.send(AppEvent::MapDone {
                job: id,
                identity,
                result,
                notes,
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
            let stage = |k: usize| {
                let n = ANALYSIS_STAGES.len();
                control.set(
                    k as u64,
                    n as u64,
                    0,
                    ANALYSIS_STAGES.get(k).unwrap_or(&"done"),
                );
            };
            let result = analyse(&model, &map, params, horizon, Some(&control.cancel), &stage)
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
        result: Result<Map, MapFailure>,
        notes: Vec<String>,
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
                for note in &notes {
                    self.status.push_str(" · ");
                    self.status.push_str(note);
                }
                self.map = Some(Arc::new(map));
                self.map_identity = Some(identity);
                if self.map_is_current() {
                    self.start_analysis();
                }
            }
            Err(MapFailure::Cancelled) => self.status = "map build cancelled".into(),
            Err(MapFailure::Failed(text)) => {
                self.status = "the map build failed".into();
                self.popup = Some(Popup::Message {
                    title: "Map build failed".into(),
                    text,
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
