//! The `[[variables]]` tables: names, bounds and partitions of the continuous variables.

use std::collections::HashSet;

use super::names::unique_name;
use crate::scenario::doc::VariableDoc;
use crate::scenario::source::{KeyPath, Problem};
use crate::space::Variable;

pub(super) fn variables(docs: &[VariableDoc]) -> Result<Vec<Variable>, Problem> {
    let key = KeyPath::root().key("variables");
    if docs.is_empty() {
        return Err(Problem::new(
            key,
            "no variables; add at least one [[variables]] table with name, lower, upper and cells",
        ));
    }
    let mut names = HashSet::new();
    let mut out = Vec::with_capacity(docs.len());
    for (i, v) in docs.iter().enumerate() {
        let k = key.index(i);
        unique_name(&mut names, &v.name, &k.key("name"), "variable")?;
        let (lower, upper) = (v.lower.value, v.upper.value);
        if !lower.is_finite() {
            return Err(Problem::new(k.key("lower"), "must be a finite number"));
        }
        if !upper.is_finite() {
            return Err(Problem::new(k.key("upper"), "must be a finite number"));
        }
        if lower >= upper {
            return Err(Problem::new(
                k.key("upper"),
                format!(
                    "variable `{}`: upper ({upper}) must be greater than lower ({lower})",
                    v.name
                ),
            ));
        }
        if v.cells < 1 || v.cells > i64::from(u32::MAX) {
            return Err(Problem::new(
                k.key("cells"),
                format!(
                    "variable `{}` has {} cells; give a whole number from 1 to {}",
                    v.name,
                    v.cells,
                    u32::MAX
                ),
            ));
        }
        out.push(Variable {
            name: v.name.clone(),
            label: v.label.clone().unwrap_or_else(|| v.name.clone()),
            unit: v.unit.clone().unwrap_or_default(),
            lower,
            upper,
            cells: v.cells as u32,
        });
    }
    Ok(out)
}
