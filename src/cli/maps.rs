//! The command line's way to a model's map: the engine's load-or-build path, with a progress
//! line on stderr when asked and the cache's notes as warnings.

use std::time::Duration;

use ccmt_engine::map::{CacheNote, LoadedMap, Map, MapError, MapOrigin, MapProgress, MapSource};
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
    let quiet = globals.quiet;
    let cache = globals.cache.as_deref();
    // A cached map carries its footprints, so that the explorer opened on it later rebuilds
    // only what an edit changes; a map no cache keeps needs none.
    let source = MapSource {
        cache,
        before: None,
        footprints: cache.is_some(),
    };
    let result = model.load_or_build_map(
        &model.map_identity(),
        &source,
        Some(&INTERRUPTED),
        Some(&report),
        &mut |note| {
            if quiet {
                return;
            }
            let line = match note {
                CacheNote::NotUsed(_) | CacheNote::FootprintsNotUsed(_) => format!("note: {note}"),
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
        Ok(LoadedMap { map, origin, .. }) => {
            // A run interrupted after its map was built leaves no cache entry behind.
            if origin == MapOrigin::Built
                && let Some(dir) = globals.cache.as_deref()
            {
                let key = ccmt_engine::map::cache::key(&model.map_identity());
                crate::interrupt::discard_if_interrupted(ccmt_engine::map::cache::path(dir, &key));
                crate::interrupt::discard_if_interrupted(ccmt_engine::map::footprint_cache::path(
                    dir, &key,
                ));
            }
            Ok((map, origin == MapOrigin::Cache))
        }
        Err(MapError::Cancelled) => Err(ExitError::Interrupted),
        Err(e @ MapError::TooManyCells { .. }) => {
            Err(ExitError::Input(model.describe_map_error(&e)))
        }
        Err(e) => Err(ExitError::Failure(e.to_string())),
    }
}
