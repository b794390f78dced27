//! The `[[variables]]` tables: names, bounds and partitions of the continuous variables. A
//! variable has equal cells (`lower`, `upper`, `cells`), equal cells refined in sub-ranges
//! (`refine`), or the cells between listed `boundaries`.

use std::collections::HashSet;

use super::names::unique_name;
use crate::format::fmt_number;
use crate::scenario::de::Real;
use crate::scenario::doc::{RefineDoc, VariableDoc};
use crate::scenario::source::{KeyPath, Problem};
use crate::space::{MAX_LISTED_CELLS, PartitionError, Variable};

/// How far, in cell widths, a sub-range's end may lie from a boundary of the equal cells and
/// still be that boundary (expressions such as "1/3" or decimals of a repeating fraction).
const GRID_TOLERANCE: f64 = 1e-9;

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
        let variable = match &v.boundaries {
            Some(list) => listed(v, list, &k)?,
            None => equal(v, &k)?,
        };
        out.push(variable.labelled(
            v.label.as_deref().unwrap_or(&v.name),
            v.unit.as_deref().unwrap_or_default(),
        ));
    }
    Ok(out)
}

/// `boundaries = [...]`: the list alone fixes the bounds and the cells.
fn listed(v: &VariableDoc, list: &[Real], k: &KeyPath) -> Result<Variable, Problem> {
    for (present, name) in [
        (v.lower.is_some(), "lower"),
        (v.upper.is_some(), "upper"),
        (v.cells.is_some(), "cells"),
    ] {
        if present {
            return Err(Problem::new(
                k.key(name),
                format!(
                    "variable `{}` lists its `boundaries`, which fix its lower, upper and cells; leave `{name}` out",
                    v.name
                ),
            ));
        }
    }
    if v.refine.is_some() {
        return Err(Problem::new(
            k.key("refine"),
            format!(
                "variable `{}` lists its `boundaries`; `refine` cuts equal cells: put the finer cells in the list, or give lower, upper and cells instead of boundaries",
                v.name
            ),
        ));
    }
    let values: Vec<f64> = list.iter().map(|b| b.value).collect();
    Variable::with_boundaries(&v.name, values).map_err(|e| {
        let at = match e {
            PartitionError::NotFinite { index, .. }
            | PartitionError::NotIncreasing { index, .. } => k.key("boundaries").index(index),
            PartitionError::TooFew(_) | PartitionError::TooMany(_) => k.key("boundaries"),
        };
        Problem::new(at, format!("variable `{}`: {e}", v.name))
    })
}

/// `lower`, `upper`, `cells`, and the sub-ranges of `refine`.
fn equal(v: &VariableDoc, k: &KeyPath) -> Result<Variable, Problem> {
    let missing = |name: &str| {
        Problem::new(
            k.clone(),
            format!(
                "variable `{}`: missing key `{name}`; give lower, upper and cells (equal cells), or boundaries (the cells between them)",
                v.name
            ),
        )
    };
    let lower = v.lower.as_ref().ok_or_else(|| missing("lower"))?.value;
    let upper = v.upper.as_ref().ok_or_else(|| missing("upper"))?.value;
    let cells = v.cells.ok_or_else(|| missing("cells"))?;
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
    if cells < 1 || cells > i64::from(u32::MAX) {
        return Err(Problem::new(
            k.key("cells"),
            format!(
                "variable `{}` has {cells} cells; give a whole number from 1 to {}",
                v.name,
                u32::MAX
            ),
        ));
    }
    let grid = Variable::uniform(&v.name, lower, upper, cells as u32);
    match &v.refine {
        Some(subs) if !subs.is_empty() => refined(&grid, subs, &k.key("refine")),
        _ => Ok(grid),
    }
}

/// One sub-range placed on the grid: boundaries `a..b` of the equal cells, cut into `n` cells.
#[derive(Debug, Clone, Copy)]
struct SubRange {
    entry: usize,
    a: u32,
    b: u32,
    n: u32,
}

/// The equal cells of `grid`, with each sub-range cut into cells of its own.
fn refined(grid: &Variable, subs: &[RefineDoc], key: &KeyPath) -> Result<Variable, Problem> {
    let mut placed = Vec::with_capacity(subs.len());
    for (j, sub) in subs.iter().enumerate() {
        placed.push(place(grid, sub, j, &key.index(j))?);
    }
    placed.sort_by_key(|s| s.a);
    for pair in placed.windows(2) {
        let (first, second) = (pair[0], pair[1]);
        if second.a < first.b {
            // Name the entry that comes later in the file.
            let (early, late) = if first.entry < second.entry {
                (first, second)
            } else {
                (second, first)
            };
            return Err(Problem::new(
                key.index(late.entry).key("lower"),
                format!(
                    "variable `{}`: the sub-range {} overlaps refine[{}] {}; sub-ranges must not overlap (they may touch)",
                    grid.name,
                    range_text(grid, late),
                    early.entry + 1,
                    range_text(grid, early)
                ),
            ));
        }
    }
    let total: u64 = u64::from(grid.cells)
        - placed.iter().map(|s| u64::from(s.b - s.a)).sum::<u64>()
        + placed.iter().map(|s| u64::from(s.n)).sum::<u64>();
    if total > u64::from(MAX_LISTED_CELLS) {
        return Err(Problem::new(
            key.clone(),
            format!(
                "refined, variable `{}` has {total} cells; a refined variable has at most {MAX_LISTED_CELLS}",
                grid.name
            ),
        ));
    }
    let mut edges = Vec::with_capacity(total as usize + 1);
    let mut k = 0;
    for s in &placed {
        edges.extend((k..s.a).map(|i| grid.boundary(i)));
        let (lo, hi) = (grid.boundary(s.a), grid.boundary(s.b));
        // The sub-range's own equal cells, multiplied before dividing as the grid's are.
        edges.extend((0..s.n).map(|i| lo + (hi - lo) * f64::from(i) / f64::from(s.n)));
        k = s.b;
    }
    edges.extend((k..=grid.cells).map(|i| grid.boundary(i)));
    Variable::with_boundaries(&grid.name, edges).map_err(|e| {
        Problem::new(
            key.clone(),
            format!(
                "variable `{}`: the refined cells are too narrow for 64-bit numbers at their values ({e})",
                grid.name
            ),
        )
    })
}

fn range_text(grid: &Variable, s: SubRange) -> String {
    format!(
        "[{}, {})",
        fmt_number(grid.boundary(s.a)),
        fmt_number(grid.boundary(s.b))
    )
}

/// A sub-range's ends as boundaries of the equal cells, and its number of cells.
fn place(grid: &Variable, sub: &RefineDoc, entry: usize, k: &KeyPath) -> Result<SubRange, Problem> {
    let name = &grid.name;
    let (lower, upper) = (sub.lower.value, sub.upper.value);
    for (x, side) in [(lower, "lower"), (upper, "upper")] {
        if !x.is_finite() {
            return Err(Problem::new(k.key(side), "must be a finite number"));
        }
        if x < grid.lower || x > grid.upper {
            return Err(Problem::new(
                k.key(side),
                format!(
                    "variable `{name}`: the sub-range's {side} end {} lies outside the variable's bounds, {} to {}",
                    fmt_number(x),
                    fmt_number(grid.lower),
                    fmt_number(grid.upper)
                ),
            ));
        }
    }
    if lower >= upper {
        return Err(Problem::new(
            k.key("upper"),
            format!(
                "variable `{name}`: the sub-range's upper end ({}) must be greater than its lower end ({})",
                fmt_number(upper),
                fmt_number(lower)
            ),
        ));
    }
    let a = on_grid(grid, lower, &k.key("lower"))?;
    let b = on_grid(grid, upper, &k.key("upper"))?;
    let (lo, hi) = (grid.boundary(a), grid.boundary(b));
    let span = hi - lo;
    let n = match (&sub.width, sub.cells) {
        (None, None) => {
            return Err(Problem::new(
                k.clone(),
                format!(
                    "variable `{name}`: give the sub-range [{}, {}) a `width` (of its cells) or a number of `cells`",
                    fmt_number(lo),
                    fmt_number(hi)
                ),
            ));
        }
        (Some(_), Some(_)) => {
            return Err(Problem::new(
                k.key("cells"),
                format!("variable `{name}`: give the sub-range a `width` or `cells`, not both"),
            ));
        }
        (None, Some(cells)) => {
            if cells < 1 || cells > i64::from(MAX_LISTED_CELLS) {
                return Err(Problem::new(
                    k.key("cells"),
                    format!(
                        "variable `{name}`: the sub-range has {cells} cells; give a whole number from 1 to {MAX_LISTED_CELLS}"
                    ),
                ));
            }
            cells as u32
        }
        (Some(width), None) => cells_of_width(name, lo, hi, width.value, &k.key("width"))?,
    };
    debug_assert!(span > 0.0);
    Ok(SubRange { entry, a, b, n })
}

/// The boundary index of the equal cells that `x` is (within `GRID_TOLERANCE` of a width).
fn on_grid(grid: &Variable, x: f64, key: &KeyPath) -> Result<u32, Problem> {
    let width = (grid.upper - grid.lower) / f64::from(grid.cells);
    let near = ((x - grid.lower) / width)
        .round()
        .clamp(0.0, f64::from(grid.cells)) as u32;
    if (grid.boundary(near) - x).abs() <= GRID_TOLERANCE * width {
        return Ok(near);
    }
    let below = ((x - grid.lower) / width)
        .floor()
        .clamp(0.0, f64::from(grid.cells)) as u32;
    let above = (below + 1).min(grid.cells);
    Err(Problem::new(
        key.clone(),
        format!(
            "variable `{}`: {} is not a boundary of its {} equal cells of {}; a sub-range starts and ends on one (the nearest are {} and {})",
            grid.name,
            fmt_number(x),
            grid.cells,
            fmt_number(width),
            fmt_number(grid.boundary(below)),
            fmt_number(grid.boundary(above))
        ),
    ))
}

/// How many cells of `width` fill `[lo, hi)`: a whole number within a relative 1e-9.
fn cells_of_width(name: &str, lo: f64, hi: f64, width: f64, key: &KeyPath) -> Result<u32, Problem> {
    let span = hi - lo;
    if !(width.is_finite() && width > 0.0) {
        return Err(Problem::new(
            key.clone(),
            format!(
                "variable `{name}`: the width of the cells is {}; give a positive number",
                fmt_number(width)
            ),
        ));
    }
    let ratio = span / width;
    let n = ratio.round();
    if n >= 1.0 && (ratio - n).abs() <= 1e-9 * n {
        if n > f64::from(MAX_LISTED_CELLS) {
            return Err(Problem::new(
                key.clone(),
                format!(
                    "variable `{name}`: cells of {} make {n} cells of the sub-range [{}, {}); a refined variable has at most {MAX_LISTED_CELLS}",
                    fmt_number(width),
                    fmt_number(lo),
                    fmt_number(hi)
                ),
            ));
        }
        return Ok(n as u32);
    }
    let fewer = ratio.floor().max(1.0);
    let more = fewer + 1.0;
    let suggestion = if ratio < 1.0 {
        format!("the widest is {} (one cell)", fmt_number(span))
    } else {
        format!(
            "{fewer} cells are {} wide, {more} cells {}",
            fmt_number(span / fewer),
            fmt_number(span / more)
        )
    };
    Err(Problem::new(
        key.clone(),
        format!(
            "variable `{name}`: the sub-range [{}, {}) ({} wide) is not a whole number of cells of {}; {suggestion}",
            fmt_number(lo),
            fmt_number(hi),
            fmt_number(span),
            fmt_number(width)
        ),
    ))
}
