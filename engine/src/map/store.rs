//! The one way a front end gets a model's map: from the cache when it holds a sound map of the
//! same identity, else built (extending an earlier map when one is given) and then cached. The
//! command line and the explorer both call it; what they say about the cache is theirs.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use super::cache::{self, CacheMiss};
use super::{BuildControl, Map, MapError, MapIdentity, MapRequest, build_map};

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
    /// The built map could not be written to the cache.
    NotSaved(PathBuf, std::io::Error),
}

impl std::fmt::Display for CacheNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CacheNote::NotUsed(miss) => write!(f, "{miss}"),
            CacheNote::NotSaved(dir, e) => {
                write!(f, "the map was not cached in {}: {e}", dir.display())
            }
        }
    }
}

/// The map of `request`: cached, or built and then saved to `cache` (unless the build was
/// cancelled by then: an interrupted run leaves no entry). `previous`, when given, is an
/// earlier map of the same cells that the build extends instead of starting over.
pub fn load_or_build(
    request: &MapRequest<'_>,
    identity: &MapIdentity,
    cache: Option<&Path>,
    previous: Option<Map>,
    control: &BuildControl<'_>,
    note: &mut dyn FnMut(CacheNote),
) -> Result<(Map, MapOrigin), MapError> {
    if let Some(dir) = cache {
        match cache::load(dir, identity) {
            Ok(map) => return Ok((map, MapOrigin::Cache)),
            Err(CacheMiss::Absent) => {}
            Err(miss) => note(CacheNote::NotUsed(miss)),
        }
    }
    let map = build_map(request, control, previous)?;
    let cancelled = control.cancel.is_some_and(|c| c.load(Ordering::SeqCst));
    if cancelled {
        return Err(MapError::Cancelled);
    }
    if let Some(dir) = cache
        && let Err(e) = cache::save(dir, identity, &map)
    {
        note(CacheNote::NotSaved(dir.to_path_buf(), e));
    }
    Ok((map, MapOrigin::Built))
}
