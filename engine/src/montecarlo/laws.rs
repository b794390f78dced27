//! How each component changes state in a Monte Carlo run: at step boundaries from its per-step
//! matrix, or at exact exponential times from its rates; optionally biased, with the factor
//! that each draw contributes to the run's likelihood ratio.
//!
//! Biasing by a factor `F` multiplies every transition out of a state: per-step probabilities
//! `p(s→s')` become `F p(s→s')` (the stay probability takes the rest, which must stay above 0),
//! rates `λ(s→s')` become `F λ(s→s')`. The run is sampled under the biased laws and carries the
//! log of `Π true / biased` over its draws: `ln(p/p')` per boundary, and for rates `-ln F` per
//! transition and `(F - 1) Λ(s) τ` per time `τ` spent in state `s` (the survival ratio).

use crate::model::{MatrixSource, Model};
use crate::space::CellSpace;

/// One component's law of change.
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// Per-step probabilities, drawn at each step boundary: `biased[s]` is the row sampled,
    /// `log_ratio[s][s']` is `ln(true / biased)`.
    PerStep {
        biased: Vec<Vec<f64>>,
        log_ratio: Vec<Vec<f64>>,
    },
    /// Rates per second: `rates[s][s']` true; the biased rates are `factor` times them.
    Rates {
        rates: Vec<Vec<f64>>,
        exit: Vec<f64>,
        factor: f64,
    },
}

/// Why a bias factor cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BiasError {
    #[error("the bias factor is {0}; it must be a finite number > 0")]
    NotPositive(f64),
    #[error(
        "a bias of {factor} makes component `{component}` leave state `{state}` with probability {biased:.3} per step ({factor} × {leave:e}); it must stay below 1: use a bias below {limit:e}"
    )]
    TooLarge {
        factor: f64,
        component: String,
        state: String,
        leave: f64,
        biased: f64,
        limit: f64,
    },
}

impl Law {
    /// The law of every component of a model, biased by `factor` (1: plain sampling).
    pub fn for_model(model: &Model, factor: f64) -> Result<Vec<Law>, BiasError> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(BiasError::NotPositive(factor));
        }
        model
            .components
            .iter()
            .enumerate()
            .map(|(m, c)| match &c.source {
                MatrixSource::Rates { unit, rates } => {
                    let per_second: Vec<Vec<f64>> = rates
                        .iter()
                        .map(|row| row.iter().map(|r| r / unit.seconds()).collect())
                        .collect();
                    let exit = per_second.iter().map(|row| row.iter().sum()).collect();
                    Ok(Law::Rates {
                        rates: per_second,
                        exit,
                        factor,
                    })
                }
                MatrixSource::PerStep { .. } => {
                    let n = c.matrix.states();
                    let mut biased = Vec::with_capacity(n);
                    let mut log_ratio = Vec::with_capacity(n);
                    for s in 0..n {
                        let row = c.matrix.row(s);
                        let leave: f64 = (0..n).filter(|&j| j != s).map(|j| row[j]).sum();
                        let mut b = row.to_vec();
                        // A state that cannot stay (or cannot leave) is sampled as it is.
                        if leave > 0.0 && row[s] > 0.0 && factor != 1.0 {
                            if factor * leave >= 1.0 {
                                return Err(too_large(&model.space, m, s, factor, leave));
                            }
                            for (j, slot) in b.iter_mut().enumerate() {
                                if j != s {
                                    *slot = factor * row[j];
                                }
                            }
                            b[s] = 1.0 - factor * leave;
                        }
                        let ratio = row
                            .iter()
                            .zip(&b)
                            .map(|(&p, &q)| if p > 0.0 { (p / q).ln() } else { 0.0 })
                            .collect();
                        biased.push(b);
                        log_ratio.push(ratio);
                    }
                    Ok(Law::PerStep { biased, log_ratio })
                }
            })
            .collect()
    }

    pub fn is_per_step(&self) -> bool {
        matches!(self, Law::PerStep { .. })
    }

    /// The biased total exit rate of state `s` (0 for a per-step law).
    pub fn biased_exit(&self, s: u32) -> f64 {
        match self {
            Law::Rates { exit, factor, .. } => factor * exit[s as usize],
            Law::PerStep { .. } => 0.0,
        }
    }

    /// `ln(true / biased survival)` per second spent in state `s`: `(F - 1) Λ(s)`.
    pub fn log_survival_ratio(&self, s: u32) -> f64 {
        match self {
            Law::Rates { exit, factor, .. } => (factor - 1.0) * exit[s as usize],
            Law::PerStep { .. } => 0.0,
        }
    }

    /// The state a rate transition out of `s` goes to for a uniform `u` in `[0, 1)`, with the
    /// log of its likelihood ratio (`-ln F`; the target proportions are not biased).
    pub fn jump(&self, s: u32, u: f64) -> (u32, f64) {
        match self {
            Law::Rates {
                rates,
                exit,
                factor,
            } => {
                let row = &rates[s as usize];
                let target = pick(row, u * exit[s as usize], s);
                (target, -factor.ln())
            }
            Law::PerStep { .. } => (s, 0.0),
        }
    }

    /// The state after a step boundary from `s` for a uniform `u`, with its log ratio.
    pub fn boundary(&self, s: u32, u: f64) -> (u32, f64) {
        match self {
            Law::PerStep { biased, log_ratio } => {
                let row = &biased[s as usize];
                let target = pick(row, u, s);
                (target, log_ratio[s as usize][target as usize])
            }
            Law::Rates { .. } => (s, 0.0),
        }
    }
}

/// The first index whose cumulative weight exceeds `mark`; the last positive one when
/// rounding leaves `mark` beyond the sum; `fallback` when every weight is 0.
fn pick(weights: &[f64], mark: f64, fallback: u32) -> u32 {
    let mut cumulative = 0.0;
    let mut last = None;
    for (j, &w) in weights.iter().enumerate() {
        if w > 0.0 {
            cumulative += w;
            last = Some(j as u32);
            if mark < cumulative {
                return j as u32;
            }
        }
    }
    last.unwrap_or(fallback)
}

fn too_large(space: &CellSpace, m: usize, s: usize, factor: f64, leave: f64) -> BiasError {
    let c = &space.components[m];
    BiasError::TooLarge {
        factor,
        component: c.name.clone(),
        state: c.values[s].clone(),
        leave,
        biased: factor * leave,
        limit: 1.0 / leave,
    }
}
