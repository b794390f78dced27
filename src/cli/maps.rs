//! The command line's way to a model's map: the engine's load-or-build path, with a progress
//! line on stderr when asked and the cache's notes as warnings.

use std::time::Duration;

use ccmt_engine::map::{
    BuildControl, CacheNote, Map, MapError, MapOrigin, MapProgress, load_or_build,
};
use ccmt_engine::model::Model;

use super::Globals;
use crate::exit::ExitError;
use crate::interrupt::INTERRUPTED;

/// The model's map and whether it came from the cache.
pub fn map_for(model: &Model, globals: &Globals) -> Result<(Map, bool), ExitError> {
    let bar = globals.progress.then(|| {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.enable_steady_tick(Duration::from_millis(100));
        bar.set_message("mapping…");
        bar
    });
    let report = |p: &MapProgress| {
        if let Some(bar) = &bar {
            bar.set_message(format!(
                "mapping: level {}, {} of {} cells, {} samples, {:.0} samples/s",
                p.level,
                p.cells_done,
                p.cells_known,
                p.samples_done,
                p.samples_per_second()
            ));
        }
    };
    // A reachable map grows level by level; it stops, before memory runs out, at the cells
    // the memory this process may use can hold.
    let estimate = model.memory_estimate();
    let per_cell = estimate.bytes / estimate.cells.max(1);
    let max_cells = ccmt_engine::resources::memory_limit().map(|l| l.bytes / per_cell.max(1));
    let control = BuildControl {
        cancel: Some(&INTERRUPTED),
        progress: Some(&report),
        max_cells,
        endpoints: None,
    };
    let quiet = globals.quiet;
    let result = load_or_build(
        &model.map_request(),
        &model.map_identity(),
        globals.cache.as_deref(),
        None,
        &control,
        &mut |note| {
            if quiet {
                return;
            }
            let line = match note {
                CacheNote::NotUsed(_) => format!("note: {note}"),
                CacheNote::NotSaved(..) => format!("warning: {note}"),
            };
            let line = crate::printable::printable(&line);
            match &bar {
                Some(bar) => bar.suspend(|| eprintln!("{line}")),
                None => eprintln!("{line}"),
            }
        },
    );
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    match result {
        Ok((map, origin)) => {
            // A run interrupted after its map was built leaves no cache entry behind.
            if origin == MapOrigin::Built
                && let Some(dir) = globals.cache.as_deref()
            {
                let key = ccmt_engine::map::cache::key(&model.map_identity());
                crate::interrupt::discard_if_interrupted(ccmt_engine::map::cache::path(dir, &key));
            }
            Ok((map, origin == MapOrigin::Cache))
        }
        Err(MapError::Cancelled) => Err(ExitError::Interrupted),
        Err(MapError::TooManyCells {
            reached, levels, ..
        }) => Err(ExitError::Input(format!(
            "the reachable map grew past {reached} cells after {levels} levels, about {} of memory; {}. Coarsen the partition, use fewer points, or narrow the bounds",
            ccmt_engine::resources::human_bytes(reached.saturating_mul(per_cell)),
            ccmt_engine::resources::memory_limit().map_or_else(String::new, |l| l.describe())
        ))),
        Err(e) => Err(ExitError::Failure(e.to_string())),
    }
}
