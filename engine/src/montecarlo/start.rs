//! Where a Monte Carlo run starts: the scenario's initial state (a point, or a cell when the
//! scenario gives a cell), or a cell the user names; several entries are chosen by probability.
//!
//! "Uniformly inside a cell" means as the scenario's quadrature spreads points over it: uniform
//! along every variable, except that a variable whose grid has a single point is held at the
//! cell's midpoint, as the map holds it (the car's one-cell lateral variables: a uniform start
//! over the whole road and ±60° of yaw would be another scenario than the one mapped).

use crate::map::Quadrature;
use crate::model::Model;
use crate::scenario::ParsedScenario;
use crate::space::{Cell, RegionKind};

use super::stream::Stream;

/// One way to start.
#[derive(Debug, Clone, PartialEq)]
pub struct StartEntry {
    /// The start cell: its partitions (for a uniform start), modes and configuration.
    pub cell: Cell,
    /// The exact state, in variable order; `None`: uniform in the cell.
    pub point: Option<Vec<f64>>,
    pub probability: f64,
}

/// The start distribution of the runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    pub entries: Vec<StartEntry>,
    /// Per variable: whether a uniform start spreads along it (else: the cell's midpoint).
    spread: Vec<bool>,
}

/// The state a run starts in.
#[derive(Debug, Clone, PartialEq)]
pub struct StartState {
    pub state: Vec<f64>,
    pub modes: Vec<u32>,
    pub components: Vec<u32>,
}

impl Start {
    /// The scenario's initial entries, with the exact point where an entry gives `state`.
    pub fn from_scenario(parsed: &ParsedScenario, model: &Model) -> Self {
        let entries = model
            .initial
            .iter()
            .zip(&parsed.doc.initial.0)
            .map(|(&(cell, probability), doc)| StartEntry {
                cell,
                point: doc.state.as_ref().map(|point| {
                    model
                        .space
                        .variables
                        .iter()
                        .map(|v| point.get(&v.name).map_or(f64::NAN, |r| r.value))
                        .collect()
                }),
                probability,
            })
            .collect();
        Self::with_entries(model, entries)
    }

    /// Uniformly inside one regular cell.
    pub fn cell(model: &Model, cell: Cell) -> Result<Self, String> {
        if model.space.region_kind(cell.region) != RegionKind::Regular {
            return Err("a run cannot start in a sink".to_string());
        }
        Ok(Self::with_entries(
            model,
            vec![StartEntry {
                cell,
                point: None,
                probability: 1.0,
            }],
        ))
    }

    fn with_entries(model: &Model, entries: Vec<StartEntry>) -> Self {
        let spread = match &model.quadrature {
            Quadrature::Grid { points } => points.iter().map(|&n| n > 1).collect(),
            Quadrature::Random { .. } => vec![true; model.space.variables.len()],
        };
        Self { entries, spread }
    }

    /// Draws the start of one run.
    pub fn sample(&self, model: &Model, stream: &mut Stream) -> StartState {
        let space = &model.space;
        let entry = if self.entries.len() == 1 {
            &self.entries[0]
        } else {
            let u = stream.uniform();
            let mut cumulative = 0.0;
            self.entries
                .iter()
                .find(|e| {
                    cumulative += e.probability;
                    u < cumulative
                })
                .unwrap_or(&self.entries[self.entries.len() - 1])
        };
        let mut partitions = vec![0; space.variables.len()];
        let mut modes = vec![0; space.modes.len()];
        space.decode_region(entry.cell.region, &mut partitions, &mut modes);
        let state = match &entry.point {
            Some(point) => point.clone(),
            None => space
                .variables
                .iter()
                .zip(&partitions)
                .zip(&self.spread)
                .map(|((v, &j), &spread)| {
                    let (lo, hi) = v.range(j);
                    if spread {
                        let x = lo + stream.uniform() * (hi - lo);
                        if x >= hi { hi.next_down() } else { x }
                    } else {
                        0.5 * (lo + hi)
                    }
                })
                .collect(),
        };
        StartState {
            state,
            modes,
            components: space.config_states(entry.cell.config),
        }
    }
}
