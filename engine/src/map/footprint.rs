//! The footprints of a map: per simulated cell, what its sample points touched while they were
//! stepped (`system::footprint`), kept with the map so that an edit of a system parameter
//! re-simulates only the cells it can change (`map::incremental`), and collected by the build.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::space::Cell;
use crate::system::System;
use crate::system::footprint::Footprint;

/// The footprints of a map's simulated cells and the system they were recorded under.
#[derive(Clone)]
pub struct MapTrace {
    pub system: Arc<dyn System>,
    pub cells: HashMap<Cell, Footprint>,
}

impl std::fmt::Debug for MapTrace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "MapTrace({} cells, {})",
            self.cells.len(),
            self.system.kind()
        )
    }
}

impl MapTrace {
    /// The footprints in cell order, for comparison and storage.
    pub fn sorted(&self) -> Vec<(Cell, Footprint)> {
        let mut v: Vec<(Cell, Footprint)> = self.cells.iter().map(|(&c, &f)| (c, f)).collect();
        v.sort_unstable_by_key(|&(c, _)| (c.config, c.region));
        v
    }
}

/// A map's trace as the map carries it. It says how the map was built, not what `g` is: two
/// maps with equal rows are equal whether or not either carries a trace.
#[derive(Clone, Default)]
pub struct TraceSlot(pub Option<Arc<MapTrace>>);

impl PartialEq for TraceSlot {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for TraceSlot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.0 {
            Some(t) => t.fmt(f),
            None => f.write_str("no trace"),
        }
    }
}

/// Where a build collects the footprints of the cells it simulates, chunk by chunk.
#[derive(Default)]
pub struct FootprintSink {
    cells: Mutex<HashMap<Cell, Footprint>>,
}

impl FootprintSink {
    pub fn record(&self, cell: Cell, footprint: &Footprint) {
        let mut cells = self.cells.lock().unwrap_or_else(|e| e.into_inner());
        cells
            .entry(cell)
            .and_modify(|f| f.join(footprint))
            .or_insert(*footprint);
    }

    pub fn into_cells(self) -> HashMap<Cell, Footprint> {
        self.cells.into_inner().unwrap_or_else(|e| e.into_inner())
    }
}
