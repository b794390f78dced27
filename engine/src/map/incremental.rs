//! The rebuild after an edit: a map built with footprints (`map::footprint`) lends every row
//! the edit provably leaves alone, and only the other cells are simulated again.
//!
//! The new map is built by the ordinary breadth-first build, from scratch, with the lent rows
//! standing in for simulation: regions are numbered in the order that build meets them, cells
//! that are no longer reachable are left out, newly reachable ones are simulated, and the
//! result is the map a full rebuild gives, bit for bit (`Map::same_as`). A row can be lent
//! when the map it comes from has the same cells, time step and quadrature (what a row
//! depends on besides the system) and either the system is unchanged (an edit of the Top
//! Event, the start or the failure data) or the system says the edit cannot reach the
//! cell's footprint. A cell without a footprint is simulated again.

use std::collections::HashMap;
use std::sync::Arc;

use super::footprint::{FootprintSink, MapTrace};
use super::{Arrivals, BuildControl, BuildExtras, Map, MapError, MapIdentity, MapRequest};
use crate::space::Cell;
use crate::system::System;
use crate::system::footprint::{EditReach, Footprint};

/// A map and the identity it was built for: what an edit starts from.
#[derive(Clone, Copy)]
pub struct Before<'a> {
    pub map: &'a Map,
    pub identity: &'a MapIdentity,
}

/// What a rebuild did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RebuildCounts {
    /// Cells simulated.
    pub simulated: u64,
    /// Cells whose rows were lent by the earlier map.
    pub reused: u64,
}

/// Whether rows of a map built for `before` can stand for rows of `after` at all.
pub fn rows_carry_over(before: &MapIdentity, after: &MapIdentity) -> bool {
    before.system_kind == after.system_kind
        && before.space == after.space
        && before.dt == after.dt
        && before.quadrature == after.quadrature
}

/// Builds the map of `request` recording footprints (`system` is the request's system),
/// lending rows of `before` where the edit provably leaves them alone.
pub fn build_traced(
    request: &MapRequest<'_>,
    system: &Arc<dyn System>,
    control: &BuildControl<'_>,
    before: Option<Before<'_>>,
) -> Result<(Map, RebuildCounts), MapError> {
    let after = MapIdentity::of(request);
    let lender = before
        .filter(|b| rows_carry_over(b.identity, &after) && b.map.space() == request.space)
        .and_then(|b| Lender::new(b, &after, request.system));
    let sink = FootprintSink::default();
    let reuse = |cell: Cell| lender.as_ref().and_then(|l| l.arrivals(cell));
    let extras = BuildExtras {
        reuse: lender
            .as_ref()
            .map(|_| &reuse as &(dyn Fn(Cell) -> Option<Arrivals> + Sync)),
        footprints: Some(&sink),
    };
    let map = super::build_map_with(request, control, &extras, None)?;
    let mut fresh = sink.into_cells();
    let simulated = fresh.len() as u64;
    let mut cells = HashMap::with_capacity(map.stats.cells_mapped as usize);
    let mut reused = 0;
    for (i, config) in map.simulated_cells() {
        let cell = Cell {
            region: map.region(i),
            config,
        };
        if let Some(f) = fresh.remove(&cell) {
            cells.insert(cell, f);
        } else {
            reused += 1;
            if let Some(f) = lender.as_ref().and_then(|l| l.footprint(cell)) {
                cells.insert(cell, f);
            }
        }
    }
    let trace = MapTrace {
        system: Arc::clone(system),
        cells,
    };
    Ok((
        map.with_trace(Some(Arc::new(trace))),
        RebuildCounts { simulated, reused },
    ))
}

/// Lends the rows of an earlier map.
struct Lender<'a> {
    map: &'a Map,
    /// `None`: the system is unchanged and every row may be lent.
    trace: Option<(&'a MapTrace, EditReach)>,
}

impl<'a> Lender<'a> {
    fn new(before: Before<'a>, after: &MapIdentity, system: &dyn System) -> Option<Self> {
        if before.identity.system == after.system {
            return Some(Self {
                map: before.map,
                trace: None,
            });
        }
        let trace = before.map.trace()?;
        let reach = system.edit_reach(trace.system.as_ref())?;
        Some(Self {
            map: before.map,
            trace: Some((trace.as_ref(), reach)),
        })
    }

    fn footprint(&self, cell: Cell) -> Option<Footprint> {
        match &self.trace {
            Some((trace, _)) => trace.cells.get(&cell).copied(),
            None => self.map.trace().and_then(|t| t.cells.get(&cell).copied()),
        }
    }

    fn arrivals(&self, cell: Cell) -> Option<Arrivals> {
        let map = self.map;
        let i = map.index_of(cell.region)?;
        if !map.is_simulated(i, cell.config) {
            return None;
        }
        if let Some((trace, reach)) = &self.trace {
            let footprint = trace.cells.get(&cell)?;
            let components = map.space().config_states(cell.config);
            if reach(footprint, &components) {
                return None;
            }
        }
        let row = map.row(i, cell.config);
        let mut arrivals: Arrivals = row
            .targets
            .iter()
            .enumerate()
            .map(|(k, &t)| (map.region(t), row.count(k)))
            .collect();
        arrivals.sort_unstable_by_key(|&(r, _)| r);
        Some(arrivals)
    }
}
