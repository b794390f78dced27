//! Component state transitions (semantics §2): each component's per-step matrix `H_m`, built from
//! per-step probabilities or converted exactly from rates, and their product `h(n | n')` over
//! configurations, kept sparse in both directions.

use crate::space::{CellSpace, ConfigId};

/// Largest difference from 1 that a row of a per-step matrix may have.
pub const ROW_SUM_TOLERANCE: f64 = 1e-12;

/// A square per-step transition matrix, row `from`, column `to`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepMatrix {
    n: usize,
    p: Vec<f64>,
}

/// Why a matrix is not a valid per-step transition matrix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MatrixError {
    #[error("has {rows} rows; it needs one per state ({states})")]
    RowCount { rows: usize, states: usize },
    #[error("row {row} has {len} entries; it needs one per state ({states})")]
    RowLength {
        row: usize,
        len: usize,
        states: usize,
    },
    #[error("row {row}, column {col} is {value}; a probability lies in [0, 1]")]
    OutOfRange { row: usize, col: usize, value: f64 },
    #[error("row {row} sums to {sum}; each row must sum to 1 (within 1e-12)")]
    RowSum { row: usize, sum: f64 },
    #[error("row {row}, column {col} is a rate of {value}; rates are finite and >= 0")]
    BadRate { row: usize, col: usize, value: f64 },
    #[error(
        "row {row}, column {row} (the diagonal) is {value}; give only the rates of leaving a state, the diagonal is 0"
    )]
    RateDiagonal { row: usize, value: f64 },
}

impl StepMatrix {
    /// Checks a matrix of per-step probabilities: square, entries in `[0, 1]`, rows summing to 1.
    pub fn from_rows(rows: &[Vec<f64>], states: usize) -> Result<Self, MatrixError> {
        check_shape(rows, states)?;
        let mut p = Vec::with_capacity(states * states);
        for (i, row) in rows.iter().enumerate() {
            for (j, &value) in row.iter().enumerate() {
                if !(0.0..=1.0).contains(&value) {
                    return Err(MatrixError::OutOfRange {
                        row: i + 1,
                        col: j + 1,
                        value,
                    });
                }
            }
            let sum: f64 = row.iter().sum();
            if (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
                return Err(MatrixError::RowSum { row: i + 1, sum });
            }
            p.extend_from_slice(row);
        }
        Ok(Self { n: states, p })
    }

    /// Converts transition rates (per unit of time) into per-step probabilities over `dt` of the
    /// same unit, exactly as semantics §2 says: with the total exit rate `Λ` of state `s`,
    /// `P(s→s) = exp(-Λ dt)` and `P(s→s') = λ_ss'/Λ · (1 - exp(-Λ dt))`.
    pub fn from_rates(rates: &[Vec<f64>], states: usize, dt: f64) -> Result<Self, MatrixError> {
        check_shape(rates, states)?;
        let mut p = vec![0.0; states * states];
        for (i, row) in rates.iter().enumerate() {
            for (j, &value) in row.iter().enumerate() {
                if !value.is_finite() || value < 0.0 {
                    return Err(MatrixError::BadRate {
                        row: i + 1,
                        col: j + 1,
                        value,
                    });
                }
                if i == j && value != 0.0 {
                    return Err(MatrixError::RateDiagonal { row: i + 1, value });
                }
            }
            let total: f64 = row.iter().sum();
            if total == 0.0 {
                p[i * states + i] = 1.0;
                continue;
            }
            // 1 - exp(-Λ dt) by expm1, which keeps its digits for small Λ dt.
            let leave = -(-total * dt).exp_m1();
            for (j, &value) in row.iter().enumerate() {
                p[i * states + j] = if i == j {
                    (-total * dt).exp()
                } else {
                    value / total * leave
                };
            }
        }
        Ok(Self { n: states, p })
    }

    pub fn identity(states: usize) -> Self {
        let mut p = vec![0.0; states * states];
        for i in 0..states {
            p[i * states + i] = 1.0;
        }
        Self { n: states, p }
    }

    pub fn states(&self) -> usize {
        self.n
    }

    pub fn get(&self, from: usize, to: usize) -> f64 {
        self.p[from * self.n + to]
    }

    pub fn row(&self, from: usize) -> &[f64] {
        &self.p[from * self.n..(from + 1) * self.n]
    }

    /// The matrix with the transition `from → to` made impossible: its probability moves onto
    /// staying in `from`, so the row still sums to 1 (the PRA convention for "event
    /// impossible").
    pub fn without(&self, from: usize, to: usize) -> Self {
        let mut m = self.clone();
        let p = m.p[from * m.n + to];
        m.p[from * m.n + to] = 0.0;
        m.p[from * m.n + from] += p;
        m
    }

    /// The matrix with the transition `from → to` certain: whenever the component is in
    /// `from`, it is in `to` one step later.
    pub fn certain(&self, from: usize, to: usize) -> Self {
        let mut m = self.clone();
        for j in 0..m.n {
            m.p[from * m.n + j] = f64::from(u8::from(j == to));
        }
        m
    }

    /// Every transition between two different states with a probability above 0, in row
    /// order.
    pub fn changes(&self) -> Vec<(usize, usize)> {
        (0..self.n)
            .flat_map(|i| (0..self.n).map(move |j| (i, j)))
            .filter(|&(i, j)| i != j && self.get(i, j) > 0.0)
            .collect()
    }
}

fn check_shape(rows: &[Vec<f64>], states: usize) -> Result<(), MatrixError> {
    if rows.len() != states {
        return Err(MatrixError::RowCount {
            rows: rows.len(),
            states,
        });
    }
    for (i, row) in rows.iter().enumerate() {
        if row.len() != states {
            return Err(MatrixError::RowLength {
                row: i + 1,
                len: row.len(),
                states,
            });
        }
    }
    Ok(())
}

/// One transition between configurations with its probability.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConfigStep {
    pub config: ConfigId,
    pub probability: f64,
}

/// `h(n | n')` for every pair of configurations with a non-zero probability, as the product of
/// the components' matrices (components fail independently). Forward rows list the successors
/// `n` of each `n'`; backward rows list the predecessors `n'` of each `n`.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigTransitions {
    forward_ptr: Vec<usize>,
    forward: Vec<ConfigStep>,
    backward_ptr: Vec<usize>,
    backward: Vec<ConfigStep>,
}

impl ConfigTransitions {
    pub fn new(space: &CellSpace, matrices: &[StepMatrix]) -> Self {
        assert_eq!(matrices.len(), space.components.len());
        let n = space.configs() as usize;
        let mut forward_ptr = Vec::with_capacity(n + 1);
        let mut forward = Vec::new();
        forward_ptr.push(0);
        let mut from_states = vec![0u32; matrices.len()];
        for from in 0..n {
            space.decode_config(ConfigId(from as u32), &mut from_states);
            // Cartesian product of each component's non-zero successors.
            let mut partial: Vec<(u32, f64)> = vec![(0, 1.0)];
            for (m, matrix) in matrices.iter().enumerate() {
                let row = matrix.row(from_states[m] as usize);
                let radix = matrix.states() as u32;
                let mut next = Vec::with_capacity(partial.len() * 2);
                for &(id, p) in &partial {
                    for (to, &pm) in row.iter().enumerate() {
                        if pm > 0.0 {
                            next.push((id * radix + to as u32, p * pm));
                        }
                    }
                }
                partial = next;
            }
            partial.sort_by_key(|&(id, _)| id);
            forward.extend(partial.into_iter().map(|(id, p)| ConfigStep {
                config: ConfigId(id),
                probability: p,
            }));
            forward_ptr.push(forward.len());
        }
        // Transpose.
        let mut counts = vec![0usize; n + 1];
        for step in &forward {
            counts[step.config.0 as usize + 1] += 1;
        }
        for i in 0..n {
            counts[i + 1] += counts[i];
        }
        let backward_ptr = counts.clone();
        let mut fill = counts;
        let mut backward = vec![
            ConfigStep {
                config: ConfigId(0),
                probability: 0.0
            };
            forward.len()
        ];
        for from in 0..n {
            for step in &forward[forward_ptr[from]..forward_ptr[from + 1]] {
                let to = step.config.0 as usize;
                backward[fill[to]] = ConfigStep {
                    config: ConfigId(from as u32),
                    probability: step.probability,
                };
                fill[to] += 1;
            }
        }
        Self {
            forward_ptr,
            forward,
            backward_ptr,
            backward,
        }
    }

    pub fn configs(&self) -> usize {
        self.forward_ptr.len() - 1
    }

    /// Configurations `n` reachable in one step from `from`, with `h(n | from)`.
    pub fn successors(&self, from: ConfigId) -> &[ConfigStep] {
        let i = from.0 as usize;
        &self.forward[self.forward_ptr[i]..self.forward_ptr[i + 1]]
    }

    /// Configurations `n'` that reach `to` in one step, with `h(to | n')`.
    pub fn predecessors(&self, to: ConfigId) -> &[ConfigStep] {
        let i = to.0 as usize;
        &self.backward[self.backward_ptr[i]..self.backward_ptr[i + 1]]
    }

    pub fn probability(&self, from: ConfigId, to: ConfigId) -> f64 {
        self.successors(from)
            .iter()
            .find(|s| s.config == to)
            .map_or(0.0, |s| s.probability)
    }

    /// Only the steps `keep(from, to)` accepts, with their probabilities unchanged: a
    /// substochastic `h` whose missing mass is the probability of the steps left out (no
    /// component change: `keep = from == to`).
    pub fn filtered(&self, keep: impl Fn(ConfigId, ConfigId) -> bool) -> Self {
        let configs = self.configs();
        let mut forward_ptr = Vec::with_capacity(configs + 1);
        let mut forward = Vec::new();
        forward_ptr.push(0);
        for from in 0..configs {
            let n = ConfigId(from as u32);
            forward.extend(self.successors(n).iter().filter(|s| keep(n, s.config)));
            forward_ptr.push(forward.len());
        }
        let mut backward_ptr = Vec::with_capacity(configs + 1);
        let mut backward = Vec::new();
        backward_ptr.push(0);
        for to in 0..configs {
            let n = ConfigId(to as u32);
            backward.extend(self.predecessors(n).iter().filter(|s| keep(s.config, n)));
            backward_ptr.push(backward.len());
        }
        Self {
            forward_ptr,
            forward,
            backward_ptr,
            backward,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_convert_by_exponential() {
        let rates = vec![
            vec![0.0, 2.0, 1.0],
            vec![0.0, 0.0, 0.0],
            vec![0.5, 0.0, 0.0],
        ];
        let m = StepMatrix::from_rates(&rates, 3, 0.1).unwrap();
        let stay = (-0.3f64).exp();
        assert!((m.get(0, 0) - stay).abs() < 1e-16);
        assert!((m.get(0, 1) - 2.0 / 3.0 * (1.0 - stay)).abs() < 1e-16);
        assert!((m.get(0, 2) - 1.0 / 3.0 * (1.0 - stay)).abs() < 1e-16);
        assert_eq!(m.row(1), &[0.0, 1.0, 0.0]);
        assert!((m.get(2, 0) - (1.0 - (-0.05f64).exp())).abs() < 1e-16);
        for i in 0..3 {
            assert!((m.row(i).iter().sum::<f64>() - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn bad_rows_are_rejected() {
        let short = vec![vec![0.5, 0.5], vec![1.0]];
        assert!(matches!(
            StepMatrix::from_rows(&short, 2),
            Err(MatrixError::RowLength { row: 2, .. })
        ));
        let off = vec![vec![0.5, 0.4], vec![0.0, 1.0]];
        assert!(matches!(
            StepMatrix::from_rows(&off, 2),
            Err(MatrixError::RowSum { row: 1, .. })
        ));
        let negative = vec![vec![1.1, -0.1], vec![0.0, 1.0]];
        assert!(matches!(
            StepMatrix::from_rows(&negative, 2),
            Err(MatrixError::OutOfRange { row: 1, col: 1, .. })
        ));
        let diagonal = vec![vec![-1.0, 1.0], vec![0.0, 0.0]];
        assert!(matches!(
            StepMatrix::from_rates(&diagonal, 2, 1.0),
            Err(MatrixError::BadRate { .. })
        ));
    }
}
