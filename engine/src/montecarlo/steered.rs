//! Failure biasing that changes with the step: each step of the mission has its own laws of
//! change, and a transition out of a state its own factor, so that a run's component changes
//! can be steered to the times and kinds an importance function asks for (the class
//! confirmation steers them by the chain's decomposition, `confirm::classes::steering`).
//!
//! The law of each step is a failure bias as `laws.rs` defines it, and a run carries the same
//! exact likelihood ratio `Π true / biased` over its draws:
//!
//! - a per-step component at the boundary ending step `k` leaves `s` for `s'` with probability
//!   `F_k(s → s') p(s → s')` (the stay probability takes the rest, kept at least
//!   `1 − MAX_LEAVE`), each draw weighted by `ln(p / biased)`;
//! - a rate component has one factor per step (the law's `Rates` factor): the rate-weighted
//!   mean of its transitions' factors. Its next change is drawn again at each step boundary at
//!   the new rate; the exponential forgets the time already waited, so the times are those of
//!   the piecewise-constant biased rates, and the ratio is `-ln F_k` per change and
//!   `(F_k − 1) Λ(s) τ` per time `τ` in `s` during step `k`.
//!
//! Every factor is positive, so every history the true laws allow keeps a positive
//! probability, and the weighted mean is unbiased whatever the factors. Runs draw from the
//! streams of the seed as unsteered runs do (the draws differ from theirs once a rate
//! component's clock is drawn again).

use crate::model::{MatrixSource, Model};

use super::{
    BiasError, Law, RunObserver, SimulationControl, SimulationError, SimulationRequest,
    simulate_scheduled,
};

/// The largest probability of leaving a state in one step under a schedule: a stay keeps at
/// least a tenth, so its ratio stays finite and modest.
pub const MAX_LEAVE: f64 = 0.9;

/// The laws of change of every step of a mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// `laws[k][m]`: component `m`'s law during step `k` (drawn at the boundary ending it).
    laws: Vec<Vec<Law>>,
}

impl Schedule {
    /// The laws of `steps` steps of `model`'s components, with `factor(k, m, s, s')` the bias of
    /// component `m`'s transition `s → s'` during step `k` (finite and > 0; a transition the
    /// true law does not allow is never asked for). Per-step rows whose biased leaving
    /// probability would pass `MAX_LEAVE` are scaled down to it.
    pub fn new(
        model: &Model,
        steps: usize,
        factor: impl Fn(usize, usize, u32, u32) -> f64,
    ) -> Result<Self, BiasError> {
        let unbiased = Law::for_model(model, 1.0)?;
        let mut laws = Vec::with_capacity(steps);
        for k in 0..steps {
            let mut step = Vec::with_capacity(unbiased.len());
            for (m, law) in unbiased.iter().enumerate() {
                let component = &model.components[m];
                let f = |s: usize, j: usize| {
                    let f = factor(k, m, s as u32, j as u32);
                    if f.is_finite() && f > 0.0 {
                        Ok(f)
                    } else {
                        Err(BiasError::NotPositive(f))
                    }
                };
                step.push(match (&component.source, law) {
                    (MatrixSource::PerStep { .. }, _) => {
                        let n = component.matrix.states();
                        let mut biased = Vec::with_capacity(n);
                        let mut log_ratio = Vec::with_capacity(n);
                        for s in 0..n {
                            let row = component.matrix.row(s);
                            let mut b = row.to_vec();
                            if row[s] > 0.0 {
                                let mut leave = 0.0;
                                for j in (0..n).filter(|&j| j != s && row[j] > 0.0) {
                                    b[j] = f(s, j)? * row[j];
                                    leave += b[j];
                                }
                                if leave > MAX_LEAVE {
                                    for j in (0..n).filter(|&j| j != s) {
                                        b[j] *= MAX_LEAVE / leave;
                                    }
                                    leave = MAX_LEAVE;
                                }
                                if leave > 0.0 {
                                    b[s] = 1.0 - leave;
                                }
                            }
                            log_ratio.push(
                                row.iter()
                                    .zip(&b)
                                    .map(|(&p, &q)| if p > 0.0 { (p / q).ln() } else { 0.0 })
                                    .collect(),
                            );
                            biased.push(b);
                        }
                        Law::PerStep { biased, log_ratio }
                    }
                    (_, Law::Rates { rates, exit, .. }) => {
                        let (mut weighted, mut total) = (0.0, 0.0);
                        for (s, row) in rates.iter().enumerate() {
                            for (j, &r) in row.iter().enumerate() {
                                if j != s && r > 0.0 {
                                    weighted += r * f(s, j)?;
                                    total += r;
                                }
                            }
                        }
                        Law::Rates {
                            rates: rates.clone(),
                            exit: exit.clone(),
                            factor: if total > 0.0 { weighted / total } else { 1.0 },
                        }
                    }
                    (_, per_step) => per_step.clone(),
                });
            }
            laws.push(step);
        }
        Ok(Self { laws })
    }

    /// The steps it covers.
    pub fn steps(&self) -> usize {
        self.laws.len()
    }

    /// Component `m`'s law during step `k`.
    pub fn law(&self, k: usize, m: usize) -> &Law {
        &self.laws[k][m]
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SteeredError {
    #[error("the schedule covers {schedule} steps; the simulation needs {steps}")]
    TooShort { schedule: usize, steps: usize },
    #[error("{0}")]
    Simulation(#[from] SimulationError),
}

/// `simulate_observed` under `schedule`: the request's bias is not used (give 1), every run
/// is weighted by its likelihood ratio under the schedule, and each block's observer is
/// returned in block order.
pub fn simulate_steered<O: RunObserver + Send>(
    request: &SimulationRequest<'_>,
    schedule: &Schedule,
    control: &SimulationControl<'_>,
    observer: impl Fn() -> O + Sync,
) -> Result<Vec<O>, SteeredError> {
    if schedule.steps() < request.steps {
        return Err(SteeredError::TooShort {
            schedule: schedule.steps(),
            steps: request.steps,
        });
    }
    let (_, observers) = simulate_scheduled(request, Some(&schedule.laws), control, observer)?;
    Ok(observers)
}
