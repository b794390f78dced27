//! The one way to a model's map, for every front end: from the cache when it holds a sound map
//! of the same identity (with its footprints when they were cached beside it and pass their
//! checks), else built, lending the rows of the map before an edit that the edit provably
//! leaves alone (`map::incremental`), recording footprints when asked, and then cached with
//! them. What the cache has to say comes back as notes; what a front end makes of them is its
//! own. The guard on memory is the build's `max_cells` (`model::Model::load_or_build_map`
//! sets it for every front end).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::Ordering;

use super::cache::{self, CacheMiss};
use super::footprint::MapTrace;
use super::footprint_cache::{self, TraceMiss};
use super::incremental::{Before, RebuildCounts, build_traced};
use super::{BuildControl, Map, MapError, MapIdentity, MapRequest, build_map};
use crate::system::System;

/// Where a map came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapOrigin {
    /// Read from the cache: no sample was simulated.
    Cache,
    /// Built now (and cached when a cache was given and the write succeeded).
    Built,
}

/// Something about the cache a user may want to know; the map is sound either way.
#[derive(Debug)]
pub enum CacheNote {
    /// A cache file was found but not used (stale, corrupted, another format).
    NotUsed(CacheMiss),
    /// The cached map was used but its footprints could not be: the next edit of a system
    /// parameter re-simulates every cell.
    FootprintsNotUsed(TraceMiss),
    /// The built map could not be written to the cache.
    NotSaved(PathBuf, std::io::Error),
}

impl std::fmt::Display for CacheNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CacheNote::NotUsed(miss) => write!(f, "{miss}"),
            CacheNote::FootprintsNotUsed(miss) => {
                write!(f, "{miss}; an edit will re-simulate every cell")
            }
            CacheNote::NotSaved(dir, e) => {
                write!(f, "the map was not cached in {}: {e}", dir.display())
            }
        }
    }
}

/// Where a map may come from and what is kept with it.
#[derive(Clone, Copy, Default)]
pub struct MapSource<'a> {
    /// The cache's folder: read first, written after a build. `None`: neither.
    pub cache: Option<&'a Path>,
    /// The map of the design before an edit, which lends the rows the edit leaves alone.
    pub before: Option<Before<'a>>,
    /// Record the footprints of the cells simulated (and cache them), so that a later edit of
    /// a system parameter rebuilds only the cells it can change; a system that records none
    /// (`System::records_footprints`) is built without. It costs build time (about half as
    /// much again on the car); a map for one run that no cache keeps needs none.
    pub footprints: bool,
}

/// A map and how it was had.
#[derive(Debug)]
pub struct LoadedMap {
    pub map: Map,
    pub origin: MapOrigin,
    /// Cells simulated and cells lent by the map before the edit.
    pub counts: RebuildCounts,
}

/// The map of `request` (`system` is the request's system, shared): cached, or built and then
/// saved to the cache (unless the build was cancelled by then: an interrupted build leaves no
/// entry).
pub fn load_or_build(
    request: &MapRequest<'_>,
    identity: &MapIdentity,
    system: &Arc<dyn System>,
    source: &MapSource<'_>,
    control: &BuildControl<'_>,
    note: &mut dyn FnMut(CacheNote),
) -> Result<LoadedMap, MapError> {
    let footprints = source.footprints && system.records_footprints();
    if let Some(dir) = source.cache {
        match cache::load(dir, identity) {
            Ok(map) => {
                let trace = if footprints {
                    match footprint_cache::load(dir, identity, &map) {
                        Ok(cells) => Some(Arc::new(MapTrace {
                            system: Arc::clone(system),
                            cells,
                        })),
                        Err(TraceMiss::Absent) => None,
                        Err(miss) => {
                            note(CacheNote::FootprintsNotUsed(miss));
                            None
                        }
                    }
                } else {
                    None
                };
                return Ok(LoadedMap {
                    map: map.with_trace(trace),
                    origin: MapOrigin::Cache,
                    counts: RebuildCounts::default(),
                });
            }
            Err(CacheMiss::Absent) => {}
            Err(miss) => note(CacheNote::NotUsed(miss)),
        }
    }
    let (map, counts) = if footprints || source.before.is_some() {
        build_traced(request, system, control, source.before)?
    } else {
        let map = build_map(request, control, None)?;
        let simulated = map.stats.cells_mapped;
        (
            map,
            RebuildCounts {
                simulated,
                reused: 0,
            },
        )
    };
    if control.cancel.is_some_and(|c| c.load(Ordering::SeqCst)) {
        return Err(MapError::Cancelled);
    }
    if let Some(dir) = source.cache {
        let saved = cache::save(dir, identity, &map).and_then(|_| match map.trace() {
            Some(trace) if footprints => footprint_cache::save(dir, identity, trace).map(|_| ()),
            _ => Ok(()),
        });
        if let Err(e) = saved {
            note(CacheNote::NotSaved(dir.to_path_buf(), e));
        }
    }
    Ok(LoadedMap {
        map,
        origin: MapOrigin::Built,
        counts,
    })
}
