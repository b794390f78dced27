//! The `[[components]]` tables: each component's states and its per-step matrix, given as
//! probabilities per step (with `"rest"`) or as rates converted exactly over `dt`, and the
//! uncertainty of its entries (an error factor or bounds beside a value).

use std::collections::HashSet;

use super::names::unique_name;
use super::time::TimeUnit;
use super::{Component, MatrixSource};
use crate::components::{MatrixError, ROW_SUM_TOLERANCE, StepMatrix};
use crate::scenario::de::{MatrixEntry, Spread};
use crate::scenario::doc::ComponentDoc;
use crate::scenario::source::{KeyPath, Problem};
use crate::space::Discrete;

pub(super) fn component_dimensions(docs: &[ComponentDoc]) -> Result<Vec<Discrete>, Problem> {
    let key = KeyPath::root().key("components");
    let mut names = HashSet::new();
    let mut out = Vec::with_capacity(docs.len());
    for (i, c) in docs.iter().enumerate() {
        let k = key.index(i);
        unique_name(&mut names, &c.name, &k.key("name"), "component")?;
        if c.states.is_empty() {
            return Err(Problem::new(
                k.key("states"),
                "a component needs at least one state",
            ));
        }
        let mut states = HashSet::new();
        for (j, s) in c.states.iter().enumerate() {
            if s.trim().is_empty() {
                return Err(Problem::new(
                    k.key("states").index(j),
                    "a state name cannot be empty",
                ));
            }
            if !states.insert(s) {
                return Err(Problem::new(
                    k.key("states").index(j),
                    format!("state `{s}` is listed twice; state names must be unique"),
                ));
            }
        }
        out.push(Discrete {
            name: c.name.clone(),
            label: c.label.clone().unwrap_or_else(|| c.name.clone()),
            values: c.states.clone(),
        });
    }
    Ok(out)
}

pub(super) fn component(doc: &ComponentDoc, key: &KeyPath, dt: f64) -> Result<Component, Problem> {
    let states = doc.states.len();
    let matrix_problem = |which: &str, e: MatrixError| -> Problem {
        let k = match &e {
            MatrixError::RowLength { row, .. }
            | MatrixError::RowSum { row, .. }
            | MatrixError::RateDiagonal { row, .. } => key.key(which).index(row - 1),
            MatrixError::OutOfRange { row, col, .. } | MatrixError::BadRate { row, col, .. } => {
                key.key(which).index(row - 1).index(col - 1)
            }
            MatrixError::RowCount { .. } => key.key(which),
        };
        Problem::new(k, format!("component `{}`: the matrix {e}", doc.name))
    };
    match (&doc.per_step, &doc.rates) {
        (Some(_), Some(_)) => Err(Problem::new(
            key.key("rates"),
            format!(
                "component `{}` gives both `per_step` and `rates`; give one of them",
                doc.name
            ),
        )),
        (None, None) => Err(Problem::new(
            key.clone(),
            format!(
                "component `{}` needs `per_step` (a matrix of per-step probabilities) or `rates` with `rate_unit`",
                doc.name
            ),
        )),
        (Some(rows), None) => {
            if doc.rate_unit.is_some() {
                return Err(Problem::new(
                    key.key("rate_unit"),
                    "`rate_unit` applies to `rates`; per-step probabilities have no unit",
                ));
            }
            let mut resolved = Vec::with_capacity(rows.len());
            let mut rest_columns = Vec::with_capacity(rows.len());
            for (i, row) in rows.iter().enumerate() {
                let rests = row.iter().filter(|e| **e == MatrixEntry::Rest).count();
                rest_columns.push(row.iter().position(|e| *e == MatrixEntry::Rest));
                if rests > 1 {
                    return Err(Problem::new(
                        key.key("per_step").index(i),
                        "\"rest\" may appear once in a row",
                    ));
                }
                let given: f64 = row.iter().filter_map(MatrixEntry::value).sum();
                let rest = 1.0 - given;
                if rests == 1 && rest < -ROW_SUM_TOLERANCE {
                    return Err(Problem::new(
                        key.key("per_step").index(i),
                        format!(
                            "component `{}`: the other entries of row {} sum to {given}, leaving nothing for \"rest\"; they must sum to at most 1",
                            doc.name,
                            i + 1
                        ),
                    ));
                }
                resolved.push(
                    row.iter()
                        .map(|e| e.value().unwrap_or(rest.max(0.0)))
                        .collect::<Vec<f64>>(),
                );
            }
            let matrix = StepMatrix::from_rows(&resolved, states)
                .map_err(|e| matrix_problem("per_step", e))?;
            let uncertain =
                uncertain_entries(doc, rows, &key.key("per_step"), Some(&rest_columns))?;
            Ok(Component {
                matrix,
                source: MatrixSource::PerStep { rest: rest_columns },
                uncertain,
            })
        }
        (None, Some(rows)) => {
            let Some(unit_text) = &doc.rate_unit else {
                return Err(Problem::new(
                    key.key("rates"),
                    format!(
                        "component `{}` gives rates without `rate_unit` (valid: {})",
                        doc.name,
                        TimeUnit::valid_list("1/")
                    ),
                ));
            };
            let unit = unit_text
                .strip_prefix("1/")
                .and_then(TimeUnit::parse)
                .ok_or_else(|| {
                    Problem::new(
                        key.key("rate_unit"),
                        format!(
                            "unknown rate unit \"{unit_text}\" (valid: {})",
                            TimeUnit::valid_list("1/")
                        ),
                    )
                })?;
            let mut rates: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
            for (i, row) in rows.iter().enumerate() {
                let mut values = Vec::with_capacity(row.len());
                for (j, e) in row.iter().enumerate() {
                    let Some(v) = e.value() else {
                        return Err(Problem::new(
                            key.key("rates").index(i).index(j),
                            "\"rest\" applies to per-step probabilities; a rate matrix gives only the rates of leaving a state (the diagonal is 0)",
                        ));
                    };
                    values.push(v);
                }
                rates.push(values);
            }
            // Rates per unit, over dt in the same unit.
            let matrix = StepMatrix::from_rates(&rates, states, dt / unit.seconds())
                .map_err(|e| matrix_problem("rates", e))?;
            let uncertain = uncertain_entries(doc, rows, &key.key("rates"), None)?;
            Ok(Component {
                matrix,
                source: MatrixSource::Rates { unit, rates },
                uncertain,
            })
        }
    }
}

/// An entry of a component's matrix whose value is uncertain.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertain {
    /// 0-based row (from-state) and column (to-state) of the entry.
    pub row: usize,
    pub col: usize,
    pub law: FailureLaw,
}

/// The distribution of an uncertain probability or rate, as PRA practice states it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FailureLaw {
    /// Lognormal with this median and error factor `p95 / p50` (so `σ = ln(EF) / 1.645`).
    Lognormal { median: f64, error_factor: f64 },
    /// Log-uniform between two bounds.
    LogUniform { low: f64, high: f64 },
}

impl FailureLaw {
    /// The value at a standard normal draw `z` (lognormal) or a uniform draw `u` in [0, 1)
    /// (log-uniform); each law uses the draw it needs.
    pub fn at(&self, z: f64, u: f64) -> f64 {
        match *self {
            FailureLaw::Lognormal {
                median,
                error_factor,
            } => median * (error_factor.ln() / Z_UPPER_95 * z).exp(),
            FailureLaw::LogUniform { low, high } => (low.ln() + u * (high.ln() - low.ln())).exp(),
        }
    }
}

/// The 95th percentile of the standard normal distribution (one-sided): an error factor is
/// the ratio of a lognormal's 95th percentile to its median, so `σ = ln(EF) / Z_UPPER_95`.
/// (The two-sided 95 % interval's 1.960 is `montecarlo::interval`'s.)
pub const Z_UPPER_95: f64 = 1.644_853_626_951_472_2;

impl Component {
    /// The matrix with the uncertain entries set to `values` (one per entry of `uncertain`, in
    /// its order): per-step rows take up the difference in their `"rest"` entry, rates are
    /// converted again over `dt` seconds.
    pub fn with_values(&self, values: &[f64], dt: f64) -> Result<StepMatrix, MatrixError> {
        let n = self.matrix.states();
        match &self.source {
            MatrixSource::PerStep { rest } => {
                let mut rows: Vec<Vec<f64>> = (0..n).map(|i| self.matrix.row(i).to_vec()).collect();
                for (u, &v) in self.uncertain.iter().zip(values) {
                    rows[u.row][u.col] = v;
                }
                for (i, row) in rows.iter_mut().enumerate() {
                    if let Some(c) = rest[i] {
                        let others: f64 = (0..n).filter(|&j| j != c).map(|j| row[j]).sum();
                        row[c] = 1.0 - others;
                    }
                }
                StepMatrix::from_rows(&rows, n)
            }
            MatrixSource::Rates { unit, rates } => {
                let mut rates = rates.clone();
                for (u, &v) in self.uncertain.iter().zip(values) {
                    rates[u.row][u.col] = v;
                }
                StepMatrix::from_rates(&rates, n, dt / unit.seconds())
            }
        }
    }
}

/// The uncertain entries of a matrix, checked: an error factor of at least 1, bounds around
/// the value with a low bound above 0, probabilities at most 1, and (per-step) a `"rest"` in
/// the row to take up the difference.
fn uncertain_entries(
    doc: &ComponentDoc,
    rows: &[Vec<MatrixEntry>],
    key: &KeyPath,
    rest: Option<&[Option<usize>]>,
) -> Result<Vec<Uncertain>, Problem> {
    let mut out = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        for (j, entry) in row.iter().enumerate() {
            let MatrixEntry::Uncertain { value, spread } = entry else {
                continue;
            };
            let k = key.index(i).index(j);
            let v = value.value;
            if rest.is_some() && i == j {
                return Err(Problem::new(
                    k,
                    format!(
                        "component `{}`: the probability of staying cannot carry the uncertainty; put it on the transitions and \"rest\" on the diagonal",
                        doc.name
                    ),
                ));
            }
            if let Some(rest) = rest
                && rest[i].is_none()
            {
                return Err(Problem::new(
                    k,
                    format!(
                        "component `{}`: row {} has an uncertain entry but no \"rest\" to take up the difference when it is sampled; write \"rest\" on the diagonal",
                        doc.name,
                        i + 1
                    ),
                ));
            }
            if !(v > 0.0 && v.is_finite()) {
                return Err(Problem::new(
                    k.key("value"),
                    format!("an uncertain value must be > 0; found {v}"),
                ));
            }
            let law = match spread {
                Spread::ErrorFactor(f) => {
                    let f = f.value;
                    if !(f.is_finite() && f >= 1.0) {
                        return Err(Problem::new(
                            k.key("error_factor"),
                            format!(
                                "error_factor {f} is not valid; it is the ratio p95 / p50 of a lognormal, a number >= 1 (3 and 10 are usual)"
                            ),
                        ));
                    }
                    FailureLaw::Lognormal {
                        median: v,
                        error_factor: f,
                    }
                }
                Spread::Bounds(b) => {
                    let [low, high] = b.as_slice() else {
                        return Err(Problem::new(
                            k.key("bounds"),
                            format!("give the bounds as [low, high]; found {} numbers", b.len()),
                        ));
                    };
                    let (low, high) = (low.value, high.value);
                    if !(low > 0.0 && low <= v && v <= high && high.is_finite()) {
                        return Err(Problem::new(
                            k.key("bounds"),
                            format!(
                                "bounds [{low}, {high}] must satisfy 0 < low <= value ({v}) <= high"
                            ),
                        ));
                    }
                    FailureLaw::LogUniform { low, high }
                }
            };
            if rest.is_some() {
                let most = match law {
                    FailureLaw::LogUniform { high, .. } => high,
                    FailureLaw::Lognormal { .. } => v,
                };
                if most > 1.0 {
                    return Err(Problem::new(
                        k,
                        format!("a per-step probability is at most 1; this entry reaches {most}"),
                    ));
                }
            }
            out.push(Uncertain {
                row: i,
                col: j,
                law,
            });
        }
    }
    Ok(out)
}
