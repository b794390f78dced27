//! The `[analysis.classes]` table: how the fault terms are gathered into scenario classes (the
//! window of the change's time, the bins of the state at the change, whether the controller's
//! regime there counts), checked. What the table leaves out is chosen from the chain
//! (`classes::ClassSpec`).

use super::names::unknown_name;
use super::time::{Span, TimeUnit};
use crate::scenario::de::{BinsText, SpanText};
use crate::scenario::doc::ClassesDoc;
use crate::scenario::source::{KeyPath, Problem};
use crate::space::Variable;

/// The most bins a variable may be cut into for the classes: a region is one bin of each
/// binned variable, and a person reads a table of them.
pub const MAX_CLASS_BINS: usize = 64;

/// One variable's bins as the scenario gives them.
#[derive(Debug, Clone, PartialEq)]
pub enum Bins {
    /// Equal bins over the variable's bounds.
    Count(usize),
    /// The bins' edges, increasing; a centre below the first or at or above the last falls in
    /// a bin of its own beyond them.
    Edges(Vec<f64>),
}

/// The scenario classes' settings, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassSettings {
    /// The width of a window of the change's time, in steps (`None`: chosen from the mission).
    pub window_steps: Option<usize>,
    /// The binned variables by index, with their bins (`None`: the default bins).
    pub bins: Option<Vec<(usize, Bins)>>,
    /// Whether the controller's regime at the cell's centre is part of a class's region.
    pub regimes: bool,
}

impl Default for ClassSettings {
    fn default() -> Self {
        Self {
            window_steps: None,
            bins: None,
            regimes: true,
        }
    }
}

pub(super) fn classes(
    doc: Option<&ClassesDoc>,
    variables: &[Variable],
    dt: f64,
    unit: TimeUnit,
) -> Result<ClassSettings, Problem> {
    let Some(doc) = doc else {
        return Ok(ClassSettings::default());
    };
    let key = KeyPath::root().key("analysis").key("classes");
    let window_steps = match &doc.window {
        None => None,
        Some(given) => {
            let k = key.key("window");
            let span = match given {
                SpanText::Steps(n) => Span::Steps(u64::try_from(*n).unwrap_or(0)),
                SpanText::Text(text) => {
                    Span::parse(text).map_err(|e| Problem::new(k.clone(), e))?
                }
            };
            let steps = span.steps(dt);
            if !(1..=super::MAX_HORIZON as u64).contains(&steps) {
                return Err(Problem::new(
                    k,
                    format!(
                        "window {} is not valid; a window is from 1 to {} steps of {} {}",
                        match span {
                            Span::Steps(n) => format!("{n} steps"),
                            Span::Time(t) => format!(
                                "{} {}",
                                crate::format::fmt_time(t / unit.seconds()),
                                unit.symbol()
                            ),
                        },
                        super::MAX_HORIZON,
                        crate::format::fmt_number(dt / unit.seconds()),
                        unit.symbol()
                    ),
                ));
            }
            Some(steps as usize)
        }
    };
    let bins = match &doc.bins {
        None => None,
        Some(table) => {
            let mut out = Vec::new();
            for (name, given) in table {
                let k = key.key("bins").key(name);
                let Some(index) = variables.iter().position(|v| &v.name == name) else {
                    return Err(unknown_name(
                        k,
                        "variable",
                        name,
                        variables.iter().map(|v| v.name.as_str()),
                    ));
                };
                out.push((index, bins_of(given, &variables[index], &k)?));
            }
            out.sort_by_key(|(i, _)| *i);
            Some(out)
        }
    };
    Ok(ClassSettings {
        window_steps,
        bins,
        regimes: doc.regimes.unwrap_or(true),
    })
}

fn bins_of(given: &BinsText, v: &Variable, key: &KeyPath) -> Result<Bins, Problem> {
    match given {
        BinsText::Count(n) => {
            if (1..=MAX_CLASS_BINS as i64).contains(n) {
                Ok(Bins::Count(*n as usize))
            } else {
                Err(Problem::new(
                    key.clone(),
                    format!(
                        "{n} bins is not valid; give 1 to {MAX_CLASS_BINS} equal bins, or their edges as a list"
                    ),
                ))
            }
        }
        BinsText::Edges(edges) => {
            let x: Vec<f64> = edges.iter().map(|r| r.value).collect();
            if x.len() < 2 || x.len() > MAX_CLASS_BINS + 1 {
                return Err(Problem::new(
                    key.clone(),
                    format!(
                        "{} edges is not valid; give 2 to {} increasing edges (or a number of equal bins)",
                        x.len(),
                        MAX_CLASS_BINS + 1
                    ),
                ));
            }
            if let Some(w) = x
                .windows(2)
                .find(|w| w[0] >= w[1] || w[0].is_nan() || w[1].is_nan())
            {
                return Err(Problem::new(
                    key.clone(),
                    format!(
                        "the edges must increase: {} is not below {}",
                        crate::format::fmt_number(w[0]),
                        crate::format::fmt_number(w[1])
                    ),
                ));
            }
            let (lo, hi) = (v.lower, v.upper);
            if x[x.len() - 1] <= lo || x[0] >= hi {
                return Err(Problem::new(
                    key.clone(),
                    format!(
                        "the edges lie outside the variable's bounds [{}, {}): no cell's centre can fall between them",
                        crate::format::fmt_number(lo),
                        crate::format::fmt_number(hi)
                    ),
                ));
            }
            Ok(Bins::Edges(x))
        }
    }
}
