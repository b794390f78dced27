//! A model's map the way every front end gets it: the map store (`map::store`: cache, build,
//! footprints, the rows an edit leaves alone) with the guard on memory that stops a reachable
//! map, level by level, before it outgrows what this process may use, and the message that
//! says so in the figures a user can act on.

use std::sync::atomic::AtomicBool;

use super::Model;
use crate::map::{
    BuildControl, CacheNote, LoadedMap, MapError, MapIdentity, MapProgress, MapSource,
    load_or_build,
};

impl Model {
    /// This model's map (`identity` is `self.map_identity()`, which a front end keeps), from
    /// `source`, built under the guard on memory; `progress` sees every finished chunk of a
    /// build, `note` what the cache has to say.
    pub fn load_or_build_map(
        &self,
        identity: &MapIdentity,
        source: &MapSource<'_>,
        cancel: Option<&AtomicBool>,
        progress: Option<&(dyn Fn(&MapProgress) + Sync)>,
        note: &mut dyn FnMut(CacheNote),
    ) -> Result<LoadedMap, MapError> {
        let control = BuildControl {
            cancel,
            progress,
            max_cells: self.max_map_cells(),
            ..Default::default()
        };
        load_or_build(
            &self.map_request(),
            identity,
            &self.system,
            source,
            &control,
            note,
        )
    }

    /// The most cells a map of this model may hold in the memory this process may use (`None`
    /// when no limit can be read).
    pub fn max_map_cells(&self) -> Option<u64> {
        let per_cell = self.map_bytes_per_cell();
        crate::resources::memory_limit().map(|l| l.bytes / per_cell.max(1))
    }

    fn map_bytes_per_cell(&self) -> u64 {
        let estimate = self.memory_estimate();
        estimate.bytes / estimate.cells.max(1)
    }

    /// A map error in words; the guard on memory's with the memory it stands for.
    pub fn describe_map_error(&self, e: &MapError) -> String {
        match e {
            MapError::TooManyCells {
                reached, levels, ..
            } => format!(
                "the reachable map grew past {reached} cells after {levels} levels, about {} of memory; {}. Coarsen the partition, use fewer points, or narrow the bounds",
                crate::resources::human_bytes(reached.saturating_mul(self.map_bytes_per_cell())),
                crate::resources::memory_limit().map_or_else(String::new, |l| l.describe())
            ),
            e => e.to_string(),
        }
    }
}
