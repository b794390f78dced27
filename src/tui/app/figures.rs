//! The risk figures computed after an analysis, each by a job of its own in the background
//! and kept with the key of the analysis it belongs to, so that a figure of an older design is
//! never shown as the current one's: the importance of each component event (after each
//! analysis while its view is open, or when the view opens: it re-runs forward evolution twice
//! per component event, seconds on the tank, which edits with the view closed need not wait
//! for), and the uncertainty band of P(TE by step k) (seeded and cancellable, while the band is
//! on).

use std::sync::Arc;

use super::{AnalysisKey, App, AppEvent};
use ccmt_engine::analysis::Pipeline;
use ccmt_engine::bpa::BpaParams;
use ccmt_engine::importance::{ImportanceError, ImportanceTable};
use ccmt_engine::jobs::{Job, JobControl, JobKind};
use ccmt_engine::map::Map;
use ccmt_engine::model::Model;
use ccmt_engine::uncertainty::{Uncertainty, UncertaintyError, UncertaintyRequest};

/// Samples of the failure data behind the band: enough for steady 5 and 95 % points, few
/// enough to come back within a second or two on the shipped scenarios.
pub const BAND_SAMPLES: usize = 200;
/// The seed of the band's samples: the same band for the same design, every time.
pub const BAND_SEED: u64 = 1;

/// A figure with the key of the analysis it was computed for.
#[derive(Debug, Clone)]
pub struct Keyed<T> {
    pub key: AnalysisKey,
    pub value: T,
}

/// The figures of the explorer beyond the tree and the curve.
#[derive(Debug, Default)]
pub struct Figures {
    pub importance: Option<Keyed<Result<ImportanceTable, String>>>,
    /// Whether the chart draws the uncertainty band.
    pub band: bool,
    pub uncertainty: Option<Keyed<Result<Uncertainty, String>>>,
    latest_uncertainty_job: u64,
    latest_importance_job: u64,
    pub confirm: super::confirm::ConfirmState,
    pub refine: super::confirm::RefineState,
}

/// A figure's job finished.
#[derive(Debug)]
pub enum FiguresEvent {
    Importance {
        job: u64,
        key: AnalysisKey,
        result: Result<ImportanceTable, ImportanceError>,
    },
    Uncertainty {
        job: u64,
        key: AnalysisKey,
        result: Result<Uncertainty, UncertaintyError>,
    },
}

/// The importance table of the analysis's Top Event over its mission time, on the same map.
fn importance_of(
    model: &Model,
    map: &Map,
    params: BpaParams,
    control: &JobControl,
) -> Result<ImportanceTable, ImportanceError> {
    let pipeline = Pipeline::new(model, map, params, model.analysis.mission_steps)?;
    control.set(0, 1, 0, "forward evolution per component event");
    let table = pipeline.importance(Some(&control.cancel));
    control.set(1, 1, 0, "done");
    table
}

impl App {
    /// The importance table of the analysis on screen, if computed for it.
    pub fn importance(&self) -> Option<&Result<ImportanceTable, String>> {
        let keyed = self.figures.importance.as_ref()?;
        (self.analysis_key() == Some(&keyed.key)).then_some(&keyed.value)
    }

    /// The uncertainty of the analysis on screen, if computed for it.
    pub fn uncertainty(&self) -> Option<&Result<Uncertainty, String>> {
        let keyed = self.figures.uncertainty.as_ref()?;
        (self.analysis_key() == Some(&keyed.key)).then_some(&keyed.value)
    }

    /// Whether the scenario's failure data carry error factors or bounds.
    pub fn has_uncertain_data(&self) -> bool {
        self.model
            .components
            .iter()
            .any(|c| !c.uncertain.is_empty())
    }

    pub(super) fn on_figures(&mut self, event: FiguresEvent) {
        match event {
            FiguresEvent::Importance { job, key, result } => {
                if job != self.figures.latest_importance_job
                    || matches!(result, Err(ImportanceError::Cancelled))
                {
                    return;
                }
                self.figures.importance = Some(Keyed {
                    key,
                    value: result.map_err(|e| e.to_string()),
                });
            }
            FiguresEvent::Uncertainty { job, key, result } => {
                if job != self.figures.latest_uncertainty_job {
                    return;
                }
                match result {
                    Err(UncertaintyError::Cancelled) => {
                        self.status = "uncertainty sampling cancelled".into();
                    }
                    result => {
                        self.status = match &result {
                            Ok(u) => format!(
                                "uncertainty band: {} samples of {} uncertain entries (seed {})",
                                u.samples, u.entries, u.seed
                            ),
                            Err(e) => format!("no uncertainty band: {e}"),
                        };
                        self.figures.uncertainty = Some(Keyed {
                            key,
                            value: result.map_err(|e| e.to_string()),
                        });
                    }
                }
            }
        }
    }

    /// Shows the importance view, computing its table when the analysis on screen lacks it.
    pub fn show_importance(&mut self) {
        self.view = super::View::Importance;
        self.focus = super::Focus::Main;
        self.start_importance();
    }

    /// Computes the importance table of the analysis on screen when its view is open, the
    /// analysis current and the table missing.
    pub(super) fn start_importance(&mut self) {
        if self.view != super::View::Importance
            || !self.analysis_is_current()
            || self.importance().is_some()
        {
            return;
        }
        let Some((analysis, map, key)) = self.screen_parts() else {
            return;
        };
        self.cancel_jobs(Some(JobKind::Importance));
        let model = Arc::clone(&self.model);
        let tx = self.tx.clone();
        let params = analysis.params;
        let job = Job::spawn(JobKind::Importance, move |id, control| {
            let result = importance_of(&model, &map, params, control);
            let _ = tx.send(AppEvent::Figures(FiguresEvent::Importance {
                job: id,
                key,
                result,
            }));
        });
        self.figures.latest_importance_job = job.id;
        self.jobs.push(job);
    }

    /// Turns the chart's uncertainty band on or off; on, samples it when it is missing.
    pub fn toggle_band(&mut self) {
        self.figures.band = !self.figures.band;
        if !self.figures.band {
            self.cancel_jobs(Some(JobKind::Uncertainty));
            self.status = "uncertainty band off".into();
            return;
        }
        if !self.has_uncertain_data() {
            self.status = "no band: the failure data carry no error factor or bounds; write an entry as { value = 2e-7, error_factor = 3 }".into();
            return;
        }
        self.status = "uncertainty band on".into();
        self.start_band();
    }

    /// Samples the band for the analysis on screen when it is on, current and not yet sampled.
    pub(super) fn start_band(&mut self) {
        if !self.figures.band || !self.has_uncertain_data() || !self.analysis_is_current() {
            return;
        }
        if self.uncertainty().is_some() {
            return;
        }
        let Some((analysis, map, key)) = self.screen_parts() else {
            return;
        };
        self.cancel_jobs(Some(JobKind::Uncertainty));
        let model = Arc::clone(&self.model);
        let tx = self.tx.clone();
        let job = Job::spawn(JobKind::Uncertainty, move |id, control| {
            let result = sample_band(&model, &map, &analysis, control);
            let _ = tx.send(AppEvent::Figures(FiguresEvent::Uncertainty {
                job: id,
                key,
                result,
            }));
        });
        self.figures.latest_uncertainty_job = job.id;
        self.jobs.push(job);
    }
}

fn sample_band(
    model: &Model,
    map: &Map,
    analysis: &ccmt_engine::analysis::Analysis,
    control: &JobControl,
) -> Result<Uncertainty, UncertaintyError> {
    let pipeline = Pipeline::new(model, map, analysis.params, analysis.weights.mission_steps)?;
    let request = UncertaintyRequest {
        samples: BAND_SAMPLES,
        seed: BAND_SEED,
        mission_steps: analysis.weights.mission_steps,
        nodes: &[],
        curve_steps: model.analysis.horizon,
    };
    let all = BAND_SAMPLES as u64;
    let progress = |done: u64| control.set(done, all, 0, "sampling the failure data");
    pipeline.uncertainty(
        &analysis.tree,
        &request,
        Some(&control.cancel),
        Some(&progress),
    )
}

impl App {
    /// Cancels the jobs whose figures belong to the analysis on screen.
    pub(super) fn cancel_figure_jobs(&mut self) {
        self.cancel_jobs(Some(JobKind::Importance));
        self.cancel_jobs(Some(JobKind::Uncertainty));
        self.cancel_jobs(Some(JobKind::Confirm));
    }

    /// A new analysis is on screen: its importance and band follow when their views are on,
    /// and a teaching walk of the older tree starts again on the new one (or is dropped when
    /// its view is not shown).
    pub(super) fn on_new_analysis(&mut self) {
        self.start_importance();
        self.start_band();
        if self.view == super::View::Teach {
            self.open_teaching();
        } else {
            self.teach = None;
        }
    }
}
