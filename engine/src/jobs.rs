//! Background jobs: work on its own thread (a map build, an analysis, a figure), with
//! progress in shared state, a cancel flag, and the result handed on by the work itself. The
//! explorer polls the progress to draw it; the work is the engine's (`analysis`, `map`), which
//! the command line calls in the foreground.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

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
