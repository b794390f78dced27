//! The `[initial]` table(s): the initial distribution over cells, given as points or cell
//! vectors with modes, component states and probabilities.

use super::names::{discrete_value, unknown_name, variable_names};
use crate::components::ROW_SUM_TOLERANCE;
use crate::scenario::doc::InitialDoc;
use crate::scenario::source::{KeyPath, Problem};
use crate::space::{Cell, CellSpace};
use crate::system::System;

pub(super) fn initial(
    docs: &[InitialDoc],
    space: &CellSpace,
    system: &dyn System,
) -> Result<Vec<(Cell, f64)>, Problem> {
    let key = KeyPath::root().key("initial");
    if docs.is_empty() {
        return Err(Problem::new(
            key,
            "no initial state; add an [initial] table",
        ));
    }
    let given = docs.iter().filter(|d| d.probability.is_some()).count();
    if given != 0 && given != docs.len() {
        return Err(Problem::new(
            key,
            "give `probability` for every initial entry or for none (then they share it equally)",
        ));
    }
    let mut out = Vec::with_capacity(docs.len());
    for (i, d) in docs.iter().enumerate() {
        let k = if docs.len() == 1 {
            key.clone()
        } else {
            key.index(i)
        };
        let default_modes = system.default_modes();
        let modes = discrete_value(
            &space.modes,
            &d.modes,
            &k.key("modes"),
            "mode",
            &default_modes,
        )?;
        let states = discrete_value(
            &space.components,
            &d.components,
            &k.key("components"),
            "component",
            &vec![0; space.components.len()],
        )?;
        let partitions = match (&d.state, &d.cell) {
            (Some(_), Some(_)) => {
                return Err(Problem::new(
                    k.key("cell"),
                    "give `state` (a point) or `cell` (a 1-based cell vector), not both",
                ));
            }
            (None, None) => {
                return Err(Problem::new(
                    k,
                    format!(
                        "give `state`, a point by variable name ({}), or `cell`, a 1-based vector of partitions",
                        variable_names(space)
                    ),
                ));
            }
            (Some(point), None) => {
                for name in point.keys() {
                    if !space.variables.iter().any(|v| &v.name == name) {
                        return Err(unknown_name(
                            k.key("state").key(name),
                            "variable",
                            name,
                            space.variables.iter().map(|v| v.name.as_str()),
                        ));
                    }
                }
                let mut partitions = Vec::with_capacity(space.variables.len());
                for v in &space.variables {
                    let Some(x) = point.get(&v.name) else {
                        return Err(Problem::new(
                            k.key("state"),
                            format!("the initial state gives no value for variable `{}`", v.name),
                        ));
                    };
                    match v.position(x.value) {
                        crate::space::Position::Cell(j) => partitions.push(j),
                        _ => {
                            return Err(Problem::new(
                                k.key("state").key(&v.name),
                                format!(
                                    "the initial {} = {} lies outside the variable's bounds [{}, {})",
                                    v.name, x.value, v.lower, v.upper
                                ),
                            ));
                        }
                    }
                }
                partitions
            }
            (None, Some(vector)) => {
                if vector.len() != space.variables.len() {
                    return Err(Problem::new(
                        k.key("cell"),
                        format!(
                            "gives {} indices; there are {} variables ({})",
                            vector.len(),
                            space.variables.len(),
                            variable_names(space)
                        ),
                    ));
                }
                let mut partitions = Vec::with_capacity(vector.len());
                for (j, (v, &n)) in space.variables.iter().zip(vector).enumerate() {
                    if n < 1 || n > i64::from(v.cells) {
                        return Err(Problem::new(
                            k.key("cell").index(j),
                            format!(
                                "variable `{}` has cells 1 to {}; the vector gives {n}",
                                v.name, v.cells
                            ),
                        ));
                    }
                    partitions.push((n - 1) as u32);
                }
                partitions
            }
        };
        let probability = match &d.probability {
            None => 1.0 / docs.len() as f64,
            Some(p) => {
                if !(p.value > 0.0 && p.value <= 1.0) {
                    return Err(Problem::new(
                        k.key("probability"),
                        format!("probability {} must lie in (0, 1]", p.value),
                    ));
                }
                p.value
            }
        };
        out.push((
            Cell {
                region: space.region_of(&partitions, &modes),
                config: space.config_of(&states),
            },
            probability,
        ));
    }
    let total: f64 = out.iter().map(|(_, p)| p).sum();
    if (total - 1.0).abs() > ROW_SUM_TOLERANCE {
        return Err(Problem::new(
            key,
            format!("the initial probabilities sum to {total}; they must sum to 1"),
        ));
    }
    Ok(out)
}
