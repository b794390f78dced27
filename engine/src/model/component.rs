//! The `[[components]]` tables: each component's states and its per-step matrix, given as
//! probabilities per step (with `"rest"`) or as rates converted exactly over `dt`.

use std::collections::HashSet;

use super::names::unique_name;
use super::time::TimeUnit;
use super::{Component, MatrixSource};
use crate::components::{MatrixError, ROW_SUM_TOLERANCE, StepMatrix};
use crate::scenario::de::MatrixEntry;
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
            for (i, row) in rows.iter().enumerate() {
                let rests = row.iter().filter(|e| **e == MatrixEntry::Rest).count();
                if rests > 1 {
                    return Err(Problem::new(
                        key.key("per_step").index(i),
                        "\"rest\" may appear once in a row",
                    ));
                }
                let given: f64 = row
                    .iter()
                    .filter_map(|e| match e {
                        MatrixEntry::Value(r) => Some(r.value),
                        MatrixEntry::Rest => None,
                    })
                    .sum();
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
                        .map(|e| match e {
                            MatrixEntry::Value(r) => r.value,
                            MatrixEntry::Rest => rest.max(0.0),
                        })
                        .collect::<Vec<f64>>(),
                );
            }
            let matrix = StepMatrix::from_rows(&resolved, states)
                .map_err(|e| matrix_problem("per_step", e))?;
            Ok(Component {
                matrix,
                source: MatrixSource::PerStep,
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
            let rates: Vec<Vec<f64>> = rows
                .iter()
                .map(|r| r.iter().map(|x| x.value).collect())
                .collect();
            // Rates per unit, over dt in the same unit.
            let matrix = StepMatrix::from_rates(&rates, states, dt / unit.seconds())
                .map_err(|e| matrix_problem("rates", e))?;
            Ok(Component {
                matrix,
                source: MatrixSource::Rates { unit, rates },
            })
        }
    }
}
