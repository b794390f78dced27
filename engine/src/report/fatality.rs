//! The fatality map of a configuration (semantics §11 and §12): `R_m(·, c)`, the probability
//! of entering the Top Event within `m` steps with no further component change, over the cells
//! of two user-facing variables (or of one, as a strip), with its staircase contour at a level,
//! and its CSV, JSON, SVG and PNG forms (the pictures in `fatality/picture.rs`).
//!
//! A chain state is a region (every variable's partition and the controller modes) under a
//! configuration; the map shows two of the variables, so each of its 2-D cells *collapses* the
//! live states of the configuration whose partitions of those two variables are its own, over
//! every other variable and mode. Its value is the **maximum** of `R_m` over them (the worst
//! case in the cell, so that a cell drawn safe is safe in all of them), `None` where no mapped,
//! live state of the configuration projects there, and each cell says how many states it
//! collapses. The Top Event's own cells are absorbing, not live: they carry no value and are
//! marked by how much of them lies in the event.

use std::io::Write;
use std::path::Path;

use serde_json::{Value, json};

use crate::decompose::fatality;
use crate::format::fmt_time;
use crate::markov::Chain;
use crate::model::Model;
use crate::space::{CellSpace, ConfigId, RegionKind};
use crate::topevent::TopEvent;

mod glyphs;
mod picture;

pub use picture::{
    PictureFormat, PictureOptions, colour_of, render_png, render_svg, write_picture,
};

/// The level a contour is drawn at when none is asked for.
pub const DEFAULT_LEVEL: f64 = 0.5;

/// Why a fatality map, its contour or its picture cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FatalityError {
    #[error("the scenario has {count} Top Events; there is no event {event}")]
    NoSuchEvent { event: usize, count: usize },
    #[error("the scenario has {count} configurations; there is no configuration {config}")]
    NoSuchConfig { config: u32, count: u32 },
    #[error("the scenario has {count} variables; there is no variable {variable}")]
    NoSuchVariable { variable: usize, count: usize },
    #[error("the two axes are the same variable `{0}`; choose two different variables")]
    SameVariable(String),
    #[error(
        "a fatality map over two variables needs two variables with more than one cell; {}",
        if names.is_empty() {
            "this space has none".to_string()
        } else {
            format!("this space has only `{}`: draw it as a strip over that variable", names.join("`, `"))
        }
    )]
    TooFewVariables { names: Vec<String> },
    #[error("R was given for {given} regions; the chain has {regions}")]
    WrongLength { given: usize, regions: usize },
    #[error("the contour level is {0}; a level lies strictly between 0 and 1")]
    BadLevel(f64),
    #[error(
        "`{}`: a fatality map is drawn as .svg or .png (by the file's extension)",
        path
    )]
    UnknownPicture { path: String },
    #[error("{0} × {1} pixels is too small or too large for a picture; use 320 to 8000 a side")]
    BadSize(u32, u32),
    #[error(
        "the range [{lo}, {hi}] of `{axis}` is not a range; give two finite numbers, the lower first"
    )]
    BadRange { axis: String, lo: f64, hi: f64 },
    #[error("the picture could not be drawn: {0}")]
    Drawing(String),
}

/// The two variables a map is drawn over, by index into the space's variables: `y = None` draws
/// a strip over `x` alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Axes {
    pub x: usize,
    pub y: Option<usize>,
}

impl Axes {
    /// The two variables with the most cells, the one with more on the x axis (ties: the one
    /// listed first in the scenario): distance `x` and speed `u` for the car. Refused when fewer
    /// than two variables have more than one cell.
    pub fn default_pair(space: &CellSpace) -> Result<Axes, FatalityError> {
        let ranked = ranked_variables(space);
        match ranked[..] {
            [x, y, ..] => Ok(Axes { x, y: Some(y) }),
            _ => Err(FatalityError::TooFewVariables {
                names: ranked
                    .iter()
                    .map(|&v| space.variables[v].name.clone())
                    .collect(),
            }),
        }
    }

    /// `default_pair`, or a strip over the one variable with more than one cell (the drift's
    /// position, the tank's level); refused when no variable has more than one cell.
    pub fn default_for(space: &CellSpace) -> Result<Axes, FatalityError> {
        match ranked_variables(space)[..] {
            [x] => Ok(Axes { x, y: None }),
            _ => Self::default_pair(space),
        }
    }

    fn check(&self, space: &CellSpace) -> Result<(), FatalityError> {
        let count = space.variables.len();
        for v in std::iter::once(self.x).chain(self.y) {
            if v >= count {
                return Err(FatalityError::NoSuchVariable { variable: v, count });
            }
        }
        if self.y == Some(self.x) {
            return Err(FatalityError::SameVariable(
                space.variables[self.x].name.clone(),
            ));
        }
        Ok(())
    }
}

/// The variables with more than one cell, most cells first, ties in the scenario's order.
fn ranked_variables(space: &CellSpace) -> Vec<usize> {
    let mut ranked: Vec<usize> = (0..space.variables.len())
        .filter(|&v| space.variables[v].cells > 1)
        .collect();
    ranked.sort_by_key(|&v| std::cmp::Reverse(space.variables[v].cells));
    ranked
}

/// One axis of a map: a variable and its cell boundaries (`cells + 1` of them, increasing; a
/// non-uniform partition has cells of different widths).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Index of the variable in the space.
    pub variable: usize,
    pub name: String,
    pub label: String,
    pub unit: String,
    pub edges: Vec<f64>,
}

impl Axis {
    fn of(space: &CellSpace, variable: usize) -> Self {
        let v = &space.variables[variable];
        Axis {
            variable,
            name: v.name.clone(),
            label: v.label.clone(),
            unit: v.unit.clone(),
            edges: (0..=v.cells).map(|k| v.boundary(k)).collect(),
        }
    }

    pub fn cells(&self) -> usize {
        self.edges.len() - 1
    }

    /// `[lo, hi)` of cell `i`.
    pub fn range(&self, i: usize) -> (f64, f64) {
        (self.edges[i], self.edges[i + 1])
    }

    /// `x-Pos [m]`, or the label alone without a unit.
    pub fn title(&self) -> String {
        if self.unit.is_empty() {
            self.label.clone()
        } else {
            format!("{} [{}]", self.label, self.unit)
        }
    }

    /// The cell that holds `value` (`None` outside the axis).
    pub fn cell_of(&self, value: f64) -> Option<usize> {
        if !(value >= self.edges[0] && value < self.edges[self.cells()]) {
            return None;
        }
        Some(self.edges.partition_point(|&e| e <= value) - 1)
    }
}

/// How much of a 2-D cell lies in the Top Event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventCover {
    /// None of the regions that project there.
    Outside,
    /// Some: the event bounds the other variables or the modes more narrowly.
    Part,
    /// Every region that projects there, under this configuration.
    Whole,
}

impl EventCover {
    pub fn name(self) -> &'static str {
        match self {
            EventCover::Outside => "no",
            EventCover::Part => "part",
            EventCover::Whole => "yes",
        }
    }

    pub fn is_inside(self) -> bool {
        self != EventCover::Outside
    }
}

/// One 2-D cell of a map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapCell {
    /// The maximum of `R_m` over the live states that project here; `None` without one.
    pub value: Option<f64>,
    /// How many live states project here (the states the maximum is over).
    pub states: u32,
    pub event: EventCover,
}

/// The fatality map `R_m(·, c)` of one configuration over one or two variables.
#[derive(Debug, Clone, PartialEq)]
pub struct FatalityMap {
    pub event: usize,
    pub event_name: String,
    pub config: ConfigId,
    /// The configuration's component states: `Brake State: Major Brake Fault`, joined by ", ".
    pub config_name: String,
    /// `m`, the remaining horizon in steps.
    pub steps: usize,
    /// One step in `time_unit`.
    pub dt: f64,
    pub time_unit: String,
    pub x: Axis,
    /// `None`: a strip over `x`.
    pub y: Option<Axis>,
    /// Row by row: cell `(i, j)` (x cell `i`, y cell `j`) is `cells[j * x.cells() + i]`.
    pub cells: Vec<MapCell>,
    /// The names of the variables and modes each cell collapses (neither axis, and more than
    /// one cell or value), for a reader.
    pub collapsed: Vec<String>,
}

/// A contour's piece: the edge between two neighbouring cells, one at or above the level and
/// the other below, in the variables' units and as grid vertices (`[i, j]`: the corner at x
/// boundary `i` and y boundary `j`; a strip's y runs over `[0, 1]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub from: [f64; 2],
    pub to: [f64; 2],
    pub from_vertex: [usize; 2],
    pub to_vertex: [usize; 2],
}

/// Where a row of the map (one y cell) first reaches the level, scanning x upwards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowCrossing {
    pub row: usize,
    /// The row's y range (`[0, 1]` for a strip).
    pub y: (f64, f64),
    /// The first x cell with a value at or above the level.
    pub cell: Option<usize>,
    /// Its lower x boundary: below it the row's cells are below the level (or have no value).
    pub x: Option<f64>,
}

/// The staircase contour of a map at a level: exact for the piecewise-constant map, never an
/// interpolation between cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Contour {
    pub level: f64,
    /// Vertical edges row by row, then horizontal edges row by row, each from its lower corner.
    pub segments: Vec<Segment>,
    /// The segments joined end to end, as grid vertices.
    pub polylines: Vec<Vec<[usize; 2]>>,
    pub crossings: Vec<RowCrossing>,
}

impl FatalityMap {
    /// `R_m` of `config` (`decompose::fatality`), projected onto `axes`. `dt` and `time_unit`
    /// give the horizon in time (a model's `dt_in_unit()` and unit symbol).
    pub fn build(
        chain: &Chain<'_>,
        event: usize,
        config: ConfigId,
        steps: usize,
        axes: Axes,
        dt: f64,
        time_unit: &str,
    ) -> Result<Self, FatalityError> {
        check_event_and_config(chain, event, config)?;
        axes.check(chain.map.space())?;
        let r = fatality(chain, event, config, steps);
        Self::from_values(chain, event, config, steps, &r, axes, dt, time_unit)
    }

    /// `build` with a model's clock, and `default_for` its space when `axes` is `None`.
    pub fn for_model(
        model: &Model,
        chain: &Chain<'_>,
        event: usize,
        config: ConfigId,
        steps: usize,
        axes: Option<Axes>,
    ) -> Result<Self, FatalityError> {
        let axes = match axes {
            Some(a) => a,
            None => Axes::default_for(&model.space)?,
        };
        Self::build(
            chain,
            event,
            config,
            steps,
            axes,
            model.dt_in_unit(),
            model.time_unit.symbol(),
        )
    }

    /// The map of values `r` already computed by region index (`r[i]` for region index `i`
    /// under `config`, as `decompose::fatality` and `fatality_horizons` give them).
    #[allow(clippy::too_many_arguments)]
    pub fn from_values(
        chain: &Chain<'_>,
        event: usize,
        config: ConfigId,
        steps: usize,
        r: &[f64],
        axes: Axes,
        dt: f64,
        time_unit: &str,
    ) -> Result<Self, FatalityError> {
        check_event_and_config(chain, event, config)?;
        let space = chain.map.space();
        axes.check(space)?;
        if r.len() != chain.regions() {
            return Err(FatalityError::WrongLength {
                given: r.len(),
                regions: chain.regions(),
            });
        }
        let x = Axis::of(space, axes.x);
        let y = axes.y.map(|v| Axis::of(space, v));
        let (nx, ny) = (x.cells(), y.as_ref().map_or(1, Axis::cells));
        let top = &chain.top_events[event];
        let mut cells: Vec<MapCell> = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| MapCell {
                value: None,
                states: 0,
                event: event_cover(space, top, config, axes, i as u32, j as u32),
            })
            .collect();
        let mut partitions = vec![0u32; space.variables.len()];
        let mut modes = vec![0u32; space.modes.len()];
        for (index, &value) in r.iter().enumerate() {
            let state = chain.state(index as u32, config);
            if !chain.is_live(state) {
                continue;
            }
            let region = chain.map.region(index as u32);
            if space.region_kind(region) != RegionKind::Regular {
                continue;
            }
            space.decode_region(region, &mut partitions, &mut modes);
            let i = partitions[axes.x] as usize;
            let j = axes.y.map_or(0, |v| partitions[v] as usize);
            let cell = &mut cells[j * nx + i];
            cell.states += 1;
            cell.value = Some(cell.value.map_or(value, |v: f64| v.max(value)));
        }
        let collapsed = space
            .variables
            .iter()
            .enumerate()
            .filter(|&(v, var)| v != axes.x && Some(v) != axes.y && var.cells > 1)
            .map(|(_, var)| var.name.clone())
            .chain(
                space
                    .modes
                    .iter()
                    .filter(|m| m.len() > 1)
                    .map(|m| m.name.clone()),
            )
            .collect();
        Ok(FatalityMap {
            event,
            event_name: top.name.clone(),
            config,
            config_name: config_name(space, config),
            steps,
            dt,
            time_unit: time_unit.to_string(),
            x,
            y,
            cells,
            collapsed,
        })
    }

    /// Cells along x and along y (1 for a strip).
    pub fn size(&self) -> (usize, usize) {
        (self.x.cells(), self.y.as_ref().map_or(1, Axis::cells))
    }

    pub fn cell(&self, i: usize, j: usize) -> &MapCell {
        &self.cells[j * self.x.cells() + i]
    }

    /// The horizon in time: `steps · dt`.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// `60 s (90 steps)`.
    pub fn horizon_text(&self) -> String {
        let steps = if self.steps == 1 { "step" } else { "steps" };
        format!(
            "{} {} ({} {steps})",
            fmt_time(self.time()),
            self.time_unit,
            self.steps
        )
    }

    /// The y boundaries, `[0, 1]` for a strip.
    pub fn y_edges(&self) -> Vec<f64> {
        self.y
            .as_ref()
            .map_or_else(|| vec![0.0, 1.0], |a| a.edges.clone())
    }

    /// The staircase contour at `level` (in `(0, 1)`): every edge between two neighbouring
    /// cells with values, one at or above the level and the other below, and per row the first
    /// cell at or above it. Cells without a value take no part.
    pub fn contour(&self, level: f64) -> Result<Contour, FatalityError> {
        if !(level > 0.0 && level < 1.0) {
            return Err(FatalityError::BadLevel(level));
        }
        let above = |i: usize, j: usize| self.cell(i, j).value.map(|v| v >= level);
        let segments = self.edges_between(above);
        let polylines = join(&segments);
        let (nx, ny) = self.size();
        let ye = self.y_edges();
        let crossings = (0..ny)
            .map(|j| {
                let cell = (0..nx).find(|&i| above(i, j) == Some(true));
                RowCrossing {
                    row: j,
                    y: (ye[j], ye[j + 1]),
                    cell,
                    x: cell.map(|i| self.x.edges[i]),
                }
            })
            .collect();
        Ok(Contour {
            level,
            segments,
            polylines,
            crossings,
        })
    }

    /// The edges between neighbouring cells that `side` puts on different sides (`None`: on
    /// neither, no edge): vertical edges row by row, then horizontal ones.
    pub(crate) fn edges_between(
        &self,
        side: impl Fn(usize, usize) -> Option<bool>,
    ) -> Vec<Segment> {
        let (nx, ny) = self.size();
        let xe = &self.x.edges;
        let ye = self.y_edges();
        let differ =
            |a: Option<bool>, b: Option<bool>| matches!((a, b), (Some(p), Some(q)) if p != q);
        let mut out = Vec::new();
        for j in 0..ny {
            for i in 0..nx.saturating_sub(1) {
                if differ(side(i, j), side(i + 1, j)) {
                    out.push(Segment {
                        from: [xe[i + 1], ye[j]],
                        to: [xe[i + 1], ye[j + 1]],
                        from_vertex: [i + 1, j],
                        to_vertex: [i + 1, j + 1],
                    });
                }
            }
        }
        for j in 0..ny.saturating_sub(1) {
            for i in 0..nx {
                if differ(side(i, j), side(i, j + 1)) {
                    out.push(Segment {
                        from: [xe[i], ye[j + 1]],
                        to: [xe[i + 1], ye[j + 1]],
                        from_vertex: [i, j + 1],
                        to_vertex: [i + 1, j + 1],
                    });
                }
            }
        }
        out
    }

    /// One row per 2-D cell, row by row along x: its x and y ranges, the value (empty without
    /// one; every bit kept), the states it collapses and whether it lies in the Top Event
    /// (`no`, `part`, `yes`). A strip has empty y columns.
    pub fn write_csv(&self, out: &mut dyn Write) -> std::io::Result<()> {
        let mut w = csv::Writer::from_writer(out);
        let io = |e: csv::Error| std::io::Error::other(e.to_string());
        w.write_record(CSV_HEADER).map_err(io)?;
        let (nx, ny) = self.size();
        for j in 0..ny {
            for i in 0..nx {
                let c = self.cell(i, j);
                let (x_lo, x_hi) = self.x.range(i);
                let (y_lo, y_hi) = match &self.y {
                    Some(a) => {
                        let (lo, hi) = a.range(j);
                        (lo.to_string(), hi.to_string())
                    }
                    None => (String::new(), String::new()),
                };
                w.write_record([
                    i.to_string(),
                    j.to_string(),
                    x_lo.to_string(),
                    x_hi.to_string(),
                    y_lo,
                    y_hi,
                    c.value.map(|v| v.to_string()).unwrap_or_default(),
                    c.states.to_string(),
                    c.event.name().to_string(),
                ])
                .map_err(io)?;
            }
        }
        w.flush()
    }

    /// The map as JSON: what it shows, the axes, the values row by row (`null` without a
    /// value), the states collapsed, the Top Event's cells, and the contour at `contour.level`.
    pub fn to_json(&self, contour: &Contour) -> Value {
        let axis = |a: &Axis| {
            json!({
                "variable": a.name,
                "label": a.label,
                "unit": a.unit,
                "edges": a.edges,
            })
        };
        let (nx, ny) = self.size();
        let rows = |f: &dyn Fn(&MapCell) -> Value| -> Value {
            (0..ny)
                .map(|j| (0..nx).map(|i| f(self.cell(i, j))).collect::<Vec<_>>())
                .collect::<Vec<_>>()
                .into()
        };
        json!({
            "what": "fatality map: P(Top Event within the horizon with no further component change) from each cell, the maximum over the states each cell collapses",
            "top_event": self.event_name,
            "configuration": self.config_name,
            "horizon": {
                "steps": self.steps,
                "time": self.time(),
                "unit": self.time_unit,
                "dt": self.dt,
            },
            "x": axis(&self.x),
            "y": self.y.as_ref().map(axis),
            "collapsed": self.collapsed,
            "values": rows(&|c| c.value.map_or(Value::Null, Value::from)),
            "states": rows(&|c| c.states.into()),
            "in_top_event": rows(&|c| c.event.name().into()),
            "contour": {
                "level": contour.level,
                "kind": "staircase along cell edges",
                "segments": contour.segments.iter().map(|s| json!({
                    "from": s.from,
                    "to": s.to,
                    "from_vertex": s.from_vertex,
                    "to_vertex": s.to_vertex,
                })).collect::<Vec<_>>(),
                "polylines": contour.polylines,
                "crossings": contour.crossings.iter().map(|c| json!({
                    "row": c.row,
                    "y": [c.y.0, c.y.1],
                    "cell": c.cell,
                    "x": c.x,
                })).collect::<Vec<_>>(),
            },
        })
    }

    /// `to_json`, pretty, with a final newline.
    pub fn write_json(&self, contour: &Contour, out: &mut dyn Write) -> std::io::Result<()> {
        serde_json::to_writer_pretty(&mut *out, &self.to_json(contour))?;
        out.write_all(b"\n")
    }

    /// Writes the picture that `path`'s extension names (`.svg`, `.png`), atomically.
    pub fn save_picture(&self, path: &Path, options: &PictureOptions) -> Result<(), SaveError> {
        write_picture(self, path, options)
    }
}

/// The columns of `FatalityMap::write_csv`.
pub const CSV_HEADER: [&str; 9] = [
    "i",
    "j",
    "x_lo",
    "x_hi",
    "y_lo",
    "y_hi",
    "value",
    "states",
    "in_top_event",
];

/// A picture that could not be written: refused before anything was drawn, or the file.
#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    #[error(transparent)]
    Refused(#[from] FatalityError),
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

fn check_event_and_config(
    chain: &Chain<'_>,
    event: usize,
    config: ConfigId,
) -> Result<(), FatalityError> {
    if event >= chain.top_events.len() {
        return Err(FatalityError::NoSuchEvent {
            event,
            count: chain.top_events.len(),
        });
    }
    let count = chain.map.space().configs();
    if config.0 >= count {
        return Err(FatalityError::NoSuchConfig {
            config: config.0,
            count,
        });
    }
    Ok(())
}

/// `Brake State: Major Brake Fault`: each component's label (its name without one) and state,
/// joined by ", "; `no components` for a space without any.
pub fn config_name(space: &CellSpace, config: ConfigId) -> String {
    if space.components.is_empty() {
        return "no components".to_string();
    }
    space
        .components
        .iter()
        .zip(space.config_states(config))
        .map(|(c, s)| {
            let who = if c.label.is_empty() {
                &c.name
            } else {
                &c.label
            };
            format!("{who}: {}", c.values[s as usize])
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// How much of 2-D cell `(i, j)` lies in the event's box under `config`, counted from the
/// event's partition ranges (no region is enumerated).
fn event_cover(
    space: &CellSpace,
    top: &TopEvent,
    config: ConfigId,
    axes: Axes,
    i: u32,
    j: u32,
) -> EventCover {
    let Some(ranges) = &top.partitions else {
        return EventCover::Outside;
    };
    let states = space.config_states(config);
    let config_allowed = top
        .components
        .iter()
        .zip(&states)
        .all(|(allowed, &s)| allowed[s as usize]);
    let within = |v: usize, k: u32| ranges[v].0 <= k && k <= ranges[v].1;
    if !config_allowed || !within(axes.x, i) || axes.y.is_some_and(|y| !within(y, j)) {
        return EventCover::Outside;
    }
    if top.modes.iter().any(|allowed| !allowed.iter().any(|&a| a)) {
        return EventCover::Outside;
    }
    let others_whole = ranges.iter().enumerate().all(|(v, &(a, b))| {
        v == axes.x || Some(v) == axes.y || (a == 0 && b + 1 == space.variables[v].cells)
    });
    let modes_whole = top.modes.iter().all(|allowed| allowed.iter().all(|&a| a));
    if others_whole && modes_whole {
        EventCover::Whole
    } else {
        EventCover::Part
    }
}

/// Joins segments that share a corner into polylines, deterministically: first from the
/// corners where an odd number of segments meet (the ends of open lines, in order), then
/// around the closed loops that remain (from their first segment in order). At a corner where
/// four meet the walk takes the first unused segment in order.
fn join(segments: &[Segment]) -> Vec<Vec<[usize; 2]>> {
    use std::collections::BTreeMap;
    let mut at: BTreeMap<[usize; 2], Vec<usize>> = BTreeMap::new();
    for (k, s) in segments.iter().enumerate() {
        at.entry(s.from_vertex).or_default().push(k);
        at.entry(s.to_vertex).or_default().push(k);
    }
    let mut used = vec![false; segments.len()];
    let mut out = Vec::new();
    let walk = |start: [usize; 2], used: &mut Vec<bool>| {
        let mut line = vec![start];
        let mut here = start;
        while let Some(&k) = at[&here].iter().find(|&&k| !used[k]) {
            used[k] = true;
            let s = &segments[k];
            here = if s.from_vertex == here {
                s.to_vertex
            } else {
                s.from_vertex
            };
            line.push(here);
        }
        line
    };
    let odd: Vec<[usize; 2]> = at
        .iter()
        .filter(|(_, list)| list.len() % 2 == 1)
        .map(|(&v, _)| v)
        .collect();
    for v in odd {
        if at[&v].iter().any(|&k| !used[k]) {
            out.push(walk(v, &mut used));
        }
    }
    for k in 0..segments.len() {
        if !used[k] {
            out.push(walk(segments[k].from_vertex, &mut used));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(nx: usize, ny: usize, values: &[Option<f64>]) -> FatalityMap {
        let axis = |n: usize, name: &str| Axis {
            variable: 0,
            name: name.into(),
            label: name.into(),
            unit: String::new(),
            edges: (0..=n).map(|k| k as f64).collect(),
        };
        FatalityMap {
            event: 0,
            event_name: "TE".into(),
            config: ConfigId(0),
            config_name: "c".into(),
            steps: 1,
            dt: 1.0,
            time_unit: "s".into(),
            x: axis(nx, "a"),
            y: Some(axis(ny, "b")),
            cells: values
                .iter()
                .map(|&value| MapCell {
                    value,
                    states: 1,
                    event: EventCover::Outside,
                })
                .collect(),
            collapsed: Vec::new(),
        }
    }

    #[test]
    fn fatality_a_closed_square_is_one_loop_and_an_open_line_runs_end_to_end() {
        // One cell above the level in the middle of a 3 × 3 grid: four edges, one loop.
        let mut v = vec![Some(0.0); 9];
        v[4] = Some(1.0);
        let c = map(3, 3, &v).contour(0.5).unwrap();
        assert_eq!(c.segments.len(), 4);
        assert_eq!(
            c.polylines,
            vec![vec![[1, 1], [1, 2], [2, 2], [2, 1], [1, 1]]]
        );
        // A step: the right column above, so one vertical line from bottom to top.
        let v: Vec<_> = (0..9)
            .map(|k| Some(if k % 3 == 2 { 0.9 } else { 0.1 }))
            .collect();
        let c = map(3, 3, &v).contour(0.5).unwrap();
        assert_eq!(c.polylines, vec![vec![[2, 0], [2, 1], [2, 2], [2, 3]]]);
        assert!(
            c.crossings
                .iter()
                .all(|r| r.cell == Some(2) && r.x == Some(2.0))
        );
    }

    #[test]
    fn fatality_levels_outside_the_open_interval_are_refused() {
        let m = map(1, 1, &[Some(0.5)]);
        for level in [0.0, 1.0, -0.1, f64::NAN] {
            assert!(matches!(m.contour(level), Err(FatalityError::BadLevel(_))));
        }
    }
}
