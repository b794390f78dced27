//! The Top Event (semantics §4): a box over the continuous variables with allowed modes and
//! configurations, and/or named sinks. A regular cell belongs to it when its centre lies in the
//! box (bounds inclusive) and its modes and configuration are allowed.

use crate::space::{Cell, CellSpace, RegionId, RegionKind};

#[derive(Debug, Clone, PartialEq)]
pub struct TopEvent {
    pub name: String,
    /// Inclusive 0-based partition ranges per variable whose centres lie in the event bounds;
    /// `None` when the event has no box.
    pub partitions: Option<Vec<(u32, u32)>>,
    /// The event bounds as written, per variable (for reports).
    pub bounds: Option<Vec<(f64, f64)>>,
    /// Allowed values per mode.
    pub modes: Vec<Vec<bool>>,
    /// Allowed states per component.
    pub components: Vec<Vec<bool>>,
    /// Sink regions that belong to the event.
    pub sinks: Vec<RegionId>,
}

impl TopEvent {
    /// Partition ranges whose centres lie in `[lo, hi]`, per variable; `None` for a variable
    /// where no centre does.
    pub fn centre_ranges(space: &CellSpace, bounds: &[(f64, f64)]) -> Vec<Option<(u32, u32)>> {
        space
            .variables
            .iter()
            .zip(bounds)
            .map(|(v, &(lo, hi))| {
                // The first and the last, without listing every partition in between (a
                // variable may have 10^9 of them).
                let inside = |j: &u32| {
                    let c = v.centre(*j);
                    c >= lo && c <= hi
                };
                Some(((0..v.cells).find(inside)?, (0..v.cells).rev().find(inside)?))
            })
            .collect()
    }

    fn config_allowed(&self, space: &CellSpace, cell: Cell) -> bool {
        let states = space.config_states(cell.config);
        self.components
            .iter()
            .zip(&states)
            .all(|(allowed, &s)| allowed[s as usize])
    }

    pub fn contains(&self, space: &CellSpace, cell: Cell) -> bool {
        match space.region_kind(cell.region) {
            RegionKind::Regular => {
                let Some(ranges) = &self.partitions else {
                    return false;
                };
                let d = space.describe(cell);
                ranges
                    .iter()
                    .zip(&d.partitions)
                    .all(|(&(a, b), &j)| j >= a && j <= b)
                    && self
                        .modes
                        .iter()
                        .zip(&d.modes)
                        .all(|(allowed, &m)| allowed[m as usize])
                    && self.config_allowed(space, cell)
            }
            _ => self.sinks.contains(&cell.region) && self.config_allowed(space, cell),
        }
    }

    /// Regular cells in the event, counted without enumerating them.
    pub fn regular_cell_count(&self) -> u64 {
        let Some(ranges) = &self.partitions else {
            return 0;
        };
        let boxes: u64 = ranges.iter().map(|&(a, b)| u64::from(b - a + 1)).product();
        boxes * self.allowed(&self.modes) * self.allowed(&self.components)
    }

    /// Sink cells in the event.
    pub fn sink_cell_count(&self) -> u64 {
        self.sinks.len() as u64 * self.allowed(&self.components)
    }

    fn allowed(&self, sets: &[Vec<bool>]) -> u64 {
        sets.iter()
            .map(|s| s.iter().filter(|&&b| b).count() as u64)
            .product()
    }
}
