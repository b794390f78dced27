//! The `[quadrature]` table: a grid of points per variable, or seeded random points.

use super::names::{unknown_name, variable_names};
use crate::map::Quadrature;
use crate::scenario::de::PerVariable;
use crate::scenario::doc::QuadratureDoc;
use crate::scenario::source::{KeyPath, Problem};
use crate::space::CellSpace;

/// Largest number of sample points per cell.
pub const MAX_SAMPLES_PER_CELL: u64 = 1 << 24;

pub(super) fn quadrature(doc: &QuadratureDoc, space: &CellSpace) -> Result<Quadrature, Problem> {
    let key = KeyPath::root().key("quadrature");
    let q = match (&doc.points, doc.random) {
        (Some(_), Some(_)) => {
            return Err(Problem::new(
                key.key("random"),
                "give `points` (a grid per variable) or `random` (a count of random points), not both",
            ));
        }
        (None, None) => {
            return Err(Problem::new(
                key,
                "give `points` (a grid per variable, e.g. points = { x = 4 }) or `random` (a count of random points)",
            ));
        }
        (Some(points), None) => {
            if doc.seed.is_some() {
                return Err(Problem::new(
                    key.key("seed"),
                    "`seed` applies to `random` points; a grid has no seed",
                ));
            }
            let mut per = vec![1i64; space.variables.len()];
            match points {
                PerVariable::List(list) => {
                    if list.len() != space.variables.len() {
                        return Err(Problem::new(
                            key.key("points"),
                            format!(
                                "gives {} counts; there are {} variables ({})",
                                list.len(),
                                space.variables.len(),
                                variable_names(space)
                            ),
                        ));
                    }
                    per.clone_from(list);
                }
                PerVariable::ByName(map) => {
                    for (name, &n) in map {
                        let Some(i) = space.variables.iter().position(|v| &v.name == name) else {
                            return Err(unknown_name(
                                key.key("points").key(name),
                                "variable",
                                name,
                                space.variables.iter().map(|v| v.name.as_str()),
                            ));
                        };
                        per[i] = n;
                    }
                }
            }
            for (i, &n) in per.iter().enumerate() {
                if n < 1 {
                    let k = match points {
                        PerVariable::List(_) => key.key("points").index(i),
                        PerVariable::ByName(_) => key.key("points").key(&space.variables[i].name),
                    };
                    return Err(Problem::new(
                        k,
                        format!(
                            "variable `{}` gets {n} points; each variable needs at least 1",
                            space.variables[i].name
                        ),
                    ));
                }
            }
            let total = per
                .iter()
                .try_fold(1u64, |acc, &n| acc.checked_mul(n as u64))
                .unwrap_or(u64::MAX);
            if total > MAX_SAMPLES_PER_CELL {
                return Err(Problem::new(
                    key.key("points"),
                    format!("{total} points per cell; at most {MAX_SAMPLES_PER_CELL} are allowed"),
                ));
            }
            Quadrature::Grid {
                points: per.iter().map(|&n| n as u32).collect(),
            }
        }
        (None, Some(count)) => {
            if count < 1 || count as u64 > MAX_SAMPLES_PER_CELL {
                return Err(Problem::new(
                    key.key("random"),
                    format!(
                        "{count} points per cell; give a whole number from 1 to {MAX_SAMPLES_PER_CELL}"
                    ),
                ));
            }
            let seed = doc.seed.unwrap_or(0);
            if seed < 0 {
                return Err(Problem::new(
                    key.key("seed"),
                    "the seed is a whole number >= 0",
                ));
            }
            Quadrature::Random {
                count: count as u32,
                seed: seed as u64,
            }
        }
    };
    Ok(q)
}
