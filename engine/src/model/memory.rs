//! How much memory a map over every cell would need, checked against this machine before a
//! full map is built.

use crate::map::Quadrature;
use crate::scenario::source::{KeyPath, Problem};
use crate::space::CellSpace;

/// A rough upper bound of the memory a map build needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryEstimate {
    /// Cells that may be simulated: every regular cell for a full map (an upper bound for a
    /// reachable one).
    pub cells: u64,
    /// Assumed transitions per cell: the samples, or two cells per split dimension if fewer.
    pub transitions_per_cell: u64,
    pub bytes: u64,
}

/// The memory a map over every regular cell would need, roughly.
pub fn estimate_memory(space: &CellSpace, quadrature: &Quadrature) -> MemoryEstimate {
    let cells = space.regular_cells();
    let split = space.variables.iter().filter(|v| v.cells > 1).count() as u32;
    let fanout = u64::from(quadrature.samples_per_cell()).min(2u64.saturating_pow(split));
    // Per cell: row pointers of g and its transpose, the simulated flag, two probability
    // vectors and the region table; per transition: target and count, both directions.
    let per_cell = 16 + 1 + 16 + 32;
    let per_transition = 16;
    let bytes = cells.saturating_mul(per_cell + fanout * per_transition);
    MemoryEstimate {
        cells,
        transitions_per_cell: fanout,
        bytes,
    }
}

pub(super) fn check_memory(space: &CellSpace, quadrature: &Quadrature) -> Result<(), Problem> {
    let estimate = estimate_memory(space, quadrature);
    if let Some(limit) = crate::resources::memory_limit()
        && estimate.bytes > limit.bytes
    {
        return Err(Problem::new(
            KeyPath::root().key("variables"),
            format!(
                "a full map of {} cells needs about {} of memory; {}. Use fewer cells, fewer points, or extent = \"reachable\"",
                estimate.cells,
                crate::resources::human_bytes(estimate.bytes),
                limit.describe()
            ),
        ));
    }
    if space.regular_regions() + space.sink_count() > u64::from(u32::MAX) {
        return Err(Problem::new(
            KeyPath::root().key("variables"),
            format!(
                "a full map of {} regions exceeds the 2^32 regions a map can index; use fewer cells or extent = \"reachable\"",
                space.regular_regions()
            ),
        ));
    }
    Ok(())
}
