//! Background jobs shared by the front ends: a map build or an analysis (BPA, forward
//! evolution, first passage) on its own thread, with progress in shared state, a cancel flag,
//! and the result handed to a callback. The TUI polls the progress to draw it; the CLI runs
//! the same work in the foreground.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::bpa::{self, BpaParams, Tree};
use crate::map::incremental::{self, Before};
use crate::map::{BuildControl, Map, MapError, MapIdentity, MapOrigin, MapProgress};
use crate::markov::{Chain, ChainError, ForwardStep};
use crate::model::Model;
use crate::weight::{self, WeightError, Weights};

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// What a job does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    Map,
    Analysis,
    /// The importance of each component event.
    Importance,
    /// Sampling the failure data for the band of P(TE by step k).
    Uncertainty,
    /// Confirming sequences by the continuous system.
    Confirm,
    /// Rounds of partition refinement.
    Refine,
}

impl JobKind {
    pub fn name(self) -> &'static str {
        match self {
            JobKind::Map => "map build",
            JobKind::Analysis => "BPA + forward",
            JobKind::Importance => "importance",
            JobKind::Uncertainty => "uncertainty",
            JobKind::Confirm => "confirmation",
            JobKind::Refine => "refinement",
        }
    }
}

/// Progress of a job, as its thread last reported it.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// Units done and known so far (cells for a map, levels for an analysis).
    pub done: u64,
    pub known: u64,
    /// Sample points simulated (map builds).
    pub samples: u64,
    pub elapsed: Duration,
    pub note: String,
}

impl Progress {
    pub fn ratio(&self) -> f64 {
        if self.known == 0 {
            0.0
        } else {
            (self.done as f64 / self.known as f64).clamp(0.0, 1.0)
        }
    }

    pub fn samples_per_second(&self) -> f64 {
        let s = self.elapsed.as_secs_f64();
        if s > 0.0 {
            self.samples as f64 / s
        } else {
            0.0
        }
    }

    /// Time left at the current rate. For a reachable map the total grows as the build
    /// unfolds, so this is a lower bound until the last level.
    pub fn eta(&self) -> Option<Duration> {
        if self.done == 0 || self.known <= self.done {
            return None;
        }
        let per = self.elapsed.as_secs_f64() / self.done as f64;
        Some(Duration::from_secs_f64(
            per * (self.known - self.done) as f64,
        ))
    }
}

/// What a job's thread shares with whoever watches it.
#[derive(Debug, Clone)]
pub struct JobControl {
    pub cancel: Arc<AtomicBool>,
    pub progress: Arc<Mutex<Progress>>,
    started: Instant,
}

impl Default for JobControl {
    fn default() -> Self {
        Self::new()
    }
}

impl JobControl {
    pub fn new() -> Self {
        Self {
            cancel: Arc::new(AtomicBool::new(false)),
            progress: Arc::new(Mutex::new(Progress {
                done: 0,
                known: 0,
                samples: 0,
                elapsed: Duration::ZERO,
                note: String::new(),
            })),
            started: Instant::now(),
        }
    }

    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    pub fn set(&self, done: u64, known: u64, samples: u64, note: &str) {
        if let Ok(mut p) = self.progress.lock() {
            p.done = done;
            p.known = known;
            p.samples = samples;
            p.elapsed = self.started.elapsed();
            p.note = note.to_string();
        }
    }
}

/// A running (or finished) job.
#[derive(Debug)]
pub struct Job {
    pub id: u64,
    pub kind: JobKind,
    pub control: JobControl,
    thread: Option<JoinHandle<()>>,
}

impl Job {
    /// Starts `work` on its own thread. `work` reports through the control it is given and
    /// delivers its result itself (through a channel, say).
    pub fn spawn(kind: JobKind, work: impl FnOnce(u64, &JobControl) + Send + 'static) -> Self {
        let id = NEXT_ID.fetch_add(1, Ordering::Relaxed);
        let control = JobControl::new();
        let theirs = control.clone();
        let thread = std::thread::Builder::new()
            .name(format!("ccmt-{}", kind.name()))
            .spawn(move || work(id, &theirs))
            .expect("the OS starts a thread");
        Self {
            id,
            kind,
            control,
            thread: Some(thread),
        }
    }

    pub fn cancel(&self) {
        self.control.cancel.store(true, Ordering::Relaxed);
    }

    pub fn progress(&self) -> Progress {
        let mut p = self
            .control
            .progress
            .lock()
            .map(|p| p.clone())
            .unwrap_or_else(|e| e.into_inner().clone());
        p.elapsed = self.control.started.elapsed();
        p
    }

    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Waits for the thread to end, at most `limit`; true when it ended.
    pub fn join_within(&mut self, limit: Duration) -> bool {
        let until = Instant::now() + limit;
        while !self.is_finished() {
            if Instant::now() >= until {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        true
    }
}

/// The model's map, from the cache when it holds a sound one for `identity` (the model's,
/// computed by the caller), else built, reporting into `control`, and saved there with its
/// footprints. `before`, the map on screen and the identity it was built for, lends every
/// row the edit since provably leaves alone (`map::incremental`): after an edit of a
/// threshold, say, only the cells near it are simulated again.
pub fn load_or_build_map(
    model: &Model,
    identity: &MapIdentity,
    before: Option<(Arc<Map>, MapIdentity)>,
    control: &JobControl,
    cache: Option<&std::path::Path>,
) -> Result<Map, MapError> {
    let report = |p: &MapProgress| {
        control.set(
            p.cells_done,
            p.cells_known,
            p.samples_done,
            &format!("level {}", p.level),
        );
    };
    let build = BuildControl {
        cancel: Some(&control.cancel),
        progress: Some(&report),
        max_cells: None,
        endpoints: None,
    };
    // A map that cannot be cached is still a map; the next open builds it again.
    let (map, origin, _) = incremental::load_or_rebuild(
        &model.map_request(),
        identity,
        &model.system,
        cache,
        before
            .as_ref()
            .map(|(map, identity)| Before { map, identity }),
        &build,
        &mut |_| {},
    )?;
    if origin == MapOrigin::Cache {
        control.set(1, 1, 0, "from the cache");
    }
    Ok(map)
}

/// Why an analysis gave no result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error("the analysis was cancelled")]
    Cancelled,
    /// The map does not fit the model (it lacks cells the transitions reach, say).
    #[error("{0}")]
    Chain(#[from] ChainError),
}

impl From<WeightError> for AnalysisError {
    fn from(e: WeightError) -> Self {
        match e {
            WeightError::Cancelled => AnalysisError::Cancelled,
            WeightError::Chain(e) => AnalysisError::Chain(e),
        }
    }
}

/// The results of an analysis on a map.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub params: BpaParams,
    pub tree: Tree,
    /// The tree's weights from the initial state over the model's mission time.
    pub weights: Weights,
    /// Forward evolution from the initial distribution.
    pub forward: Vec<ForwardStep>,
    /// Per chain state: the probability of entering the Top Event within `K` steps
    /// (the sum of the first-passage probabilities).
    pub reach: Vec<f64>,
}

/// Runs the BPA, the weights, forward evolution and first passage for one Top Event.
pub fn analyse(
    model: &Model,
    map: &Map,
    params: BpaParams,
    forward_steps: usize,
    control: &JobControl,
) -> Result<Analysis, AnalysisError> {
    let chain = Chain::new(map, &model.transitions, &model.top_events)?;
    control.set(0, 4, 0, "BPA");
    let tree = bpa::search(&chain, params, Some(&control.cancel));
    if control.is_cancelled() {
        return Err(AnalysisError::Cancelled);
    }
    control.set(1, 4, 0, "weights");
    let weights = weight::weigh(
        &chain,
        &tree,
        &model.initial,
        model.analysis.mission_steps,
        Some(&control.cancel),
    )?;
    control.set(2, 4, 0, "forward evolution");
    let forward = chain.forward(&model.initial, forward_steps);
    control.set(3, 4, 0, "first passage");
    let passage = chain.first_passage(params.event, params.depth);
    let mut reach = vec![0.0; chain.state_count()];
    for f in &passage {
        for (r, p) in reach.iter_mut().zip(f) {
            *r += p;
        }
    }
    control.set(4, 4, 0, "done");
    Ok(Analysis {
        params,
        tree,
        weights,
        forward,
        reach,
    })
}
