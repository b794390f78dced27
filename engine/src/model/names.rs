//! Names in a scenario: what may be a name, uniqueness, and the "no X is named Y: did you mean
//! Z?" message for a name that refers to nothing.

use std::collections::{BTreeMap, HashSet};

use crate::scenario::source::{KeyPath, Problem, nearest};
use crate::space::{CellSpace, Discrete};

pub(super) fn check_name(name: &str, key: &KeyPath) -> Result<(), Problem> {
    if name.is_empty()
        || name.contains(char::is_whitespace)
        || name.contains(char::is_control)
        || name.contains(['.', '[', ']'])
    {
        return Err(Problem::new(
            key.clone(),
            format!(
                "`{name}` cannot be a name; use letters, digits, `_` or `-` (labels may have spaces)"
            ),
        ));
    }
    Ok(())
}

/// A name that can be used as a key and is not yet taken by another `what`.
pub(super) fn unique_name(
    names: &mut HashSet<String>,
    name: &str,
    key: &KeyPath,
    what: &str,
) -> Result<(), Problem> {
    check_name(name, key)?;
    if !names.insert(name.to_string()) {
        return Err(Problem::new(
            key.clone(),
            format!("a {what} named `{name}` is already defined; names must be unique"),
        ));
    }
    Ok(())
}

pub(super) fn variable_names(space: &CellSpace) -> String {
    space
        .variables
        .iter()
        .map(|v| format!("`{}`", v.name))
        .collect::<Vec<_>>()
        .join(", ")
}

pub(super) fn unknown_name<'a>(
    key: KeyPath,
    what: &str,
    name: &str,
    valid: impl Iterator<Item = &'a str> + Clone,
) -> Problem {
    let list = valid
        .clone()
        .map(|v| format!("`{v}`"))
        .collect::<Vec<_>>()
        .join(", ");
    let hint = match nearest(name, valid) {
        Some(best) => format!(": did you mean `{best}`?"),
        None => String::new(),
    };
    let list = if list.is_empty() {
        "none".to_string()
    } else {
        list
    };
    Problem::new(
        key,
        format!("no {what} is named `{name}`{hint} (valid: {list})"),
    )
}

pub(super) fn discrete_value(
    dims: &[Discrete],
    given: &BTreeMap<String, String>,
    key: &KeyPath,
    what: &str,
    defaults: &[u32],
) -> Result<Vec<u32>, Problem> {
    let mut values = defaults.to_vec();
    for (name, value) in given {
        let Some(i) = dims.iter().position(|d| &d.name == name) else {
            return Err(unknown_name(
                key.key(name),
                what,
                name,
                dims.iter().map(|d| d.name.as_str()),
            ));
        };
        let Some(v) = dims[i].index_of(value) else {
            return Err(unknown_name(
                key.key(name),
                &format!("value of {what} `{name}`"),
                value,
                dims[i].values.iter().map(String::as_str),
            ));
        };
        values[i] = v;
    }
    Ok(values)
}

pub(super) fn allowed_set(
    dims: &[Discrete],
    given: &BTreeMap<String, Vec<String>>,
    key: &KeyPath,
    what: &str,
) -> Result<Vec<Vec<bool>>, Problem> {
    let mut sets: Vec<Vec<bool>> = dims.iter().map(|d| vec![true; d.values.len()]).collect();
    for (name, values) in given {
        let Some(i) = dims.iter().position(|d| &d.name == name) else {
            return Err(unknown_name(
                key.key(name),
                what,
                name,
                dims.iter().map(|d| d.name.as_str()),
            ));
        };
        if values.is_empty() {
            return Err(Problem::new(
                key.key(name),
                format!("the list of allowed values of {what} `{name}` is empty"),
            ));
        }
        let mut set = vec![false; dims[i].values.len()];
        for (j, value) in values.iter().enumerate() {
            let Some(v) = dims[i].index_of(value) else {
                return Err(unknown_name(
                    key.key(name).index(j),
                    &format!("value of {what} `{name}`"),
                    value,
                    dims[i].values.iter().map(String::as_str),
                ));
            };
            set[v as usize] = true;
        }
        sets[i] = set;
    }
    Ok(sets)
}
