//! The `[top_event]` table(s): a box over the variables (the centre rule) with allowed modes
//! and component states, and named sinks.

use std::collections::HashSet;

use super::names::{allowed_set, unknown_name};
use crate::scenario::doc::TopEventDoc;
use crate::scenario::source::{KeyPath, Problem};
use crate::space::CellSpace;
use crate::topevent::TopEvent;

pub(super) fn top_events(
    docs: &[TopEventDoc],
    space: &CellSpace,
) -> Result<Vec<TopEvent>, Problem> {
    let key = KeyPath::root().key("top_event");
    if docs.is_empty() {
        return Err(Problem::new(key, "no Top Event; add a [top_event] table"));
    }
    let mut names = HashSet::new();
    let mut out = Vec::with_capacity(docs.len());
    for (i, d) in docs.iter().enumerate() {
        let k = if docs.len() == 1 {
            key.clone()
        } else {
            key.index(i)
        };
        let name = d.name.clone().unwrap_or_else(|| {
            if docs.len() == 1 {
                "Top Event".to_string()
            } else {
                format!("Top Event {}", i + 1)
            }
        });
        if !names.insert(name.clone()) {
            return Err(Problem::new(
                k.key("name"),
                format!("a Top Event named `{name}` is already defined; names must be unique"),
            ));
        }
        let event = top_event(d, name, space, &k)?;
        if event.regular_cell_count() + event.sink_cell_count() == 0 {
            return Err(Problem::new(
                k,
                format!(
                    "Top Event `{}` selects no cell: no cell centre lies inside its bounds with an allowed configuration. A cell belongs to the event when its centre lies in the bounds",
                    event.name
                ),
            ));
        }
        out.push(event);
    }
    Ok(out)
}

fn top_event(
    d: &TopEventDoc,
    name: String,
    space: &CellSpace,
    k: &KeyPath,
) -> Result<TopEvent, Problem> {
    let components = allowed_set(
        &space.components,
        &d.components,
        &k.key("components"),
        "component",
    )?;
    let modes = allowed_set(&space.modes, &d.modes, &k.key("modes"), "mode")?;
    let mut sinks = Vec::with_capacity(d.sinks.len());
    for (j, s) in d.sinks.iter().enumerate() {
        let names = space.sink_names();
        let Some(region) = space.sink_by_name(s) else {
            return Err(unknown_name(
                k.key("sinks").index(j),
                "sink",
                s,
                names.iter().map(String::as_str),
            ));
        };
        sinks.push(region);
    }
    let (partitions, bounds) = match &d.bounds {
        None => (None, None),
        Some(given) => {
            let mut bounds: Vec<(f64, f64)> =
                space.variables.iter().map(|v| (v.lower, v.upper)).collect();
            for (var, pair) in given {
                let kk = k.key("bounds").key(var);
                let Some(i) = space.variables.iter().position(|v| &v.name == var) else {
                    return Err(unknown_name(
                        kk,
                        "variable",
                        var,
                        space.variables.iter().map(|v| v.name.as_str()),
                    ));
                };
                let v = &space.variables[i];
                let [lo, hi] = pair.as_slice() else {
                    return Err(Problem::new(
                        kk,
                        format!(
                            "give the event bounds as [lower, upper]; found {} numbers",
                            pair.len()
                        ),
                    ));
                };
                let (lo, hi) = (lo.value, hi.value);
                if !(lo.is_finite() && hi.is_finite()) || lo > hi {
                    return Err(Problem::new(
                        kk,
                        format!(
                            "event bounds [{lo}, {hi}] of `{var}` must be finite with lower <= upper"
                        ),
                    ));
                }
                if lo < v.lower || hi > v.upper || lo >= v.upper || hi <= v.lower {
                    return Err(Problem::new(
                        kk,
                        format!(
                            "event bounds [{lo}, {hi}] of `{var}` lie outside the variable's bounds [{}, {}]; they must lie inside them",
                            v.lower, v.upper
                        ),
                    ));
                }
                bounds[i] = (lo, hi);
            }
            let ranges = TopEvent::centre_ranges(space, &bounds);
            let partitions = ranges.into_iter().collect::<Option<Vec<_>>>();
            (
                Some(partitions.unwrap_or_default()).filter(|p| !p.is_empty()),
                Some(bounds),
            )
        }
    };
    // A box in which some variable has no centre selects no regular cell.
    let partitions = partitions.filter(|p| p.len() == space.variables.len());
    Ok(TopEvent {
        name,
        partitions,
        bounds,
        modes,
        components,
        sinks,
    })
}
