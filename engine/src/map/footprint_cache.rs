//! Footprints cached beside their map: `<key hash>.trace` next to `<key hash>.map`, under the
//! same key (the executable's identity and the map's), so that reopening a scenario keeps
//! the first edit incremental.
//!
//! A file is framed as `sealed` frames it (magic, format version, key text, payload, SHA-256);
//! the payload is the cell count, then per cell its region, configuration, marks and spans.
//! It is checked before it is trusted: key, checksum, and every cell a simulated cell
//! of the map it is read with, once. A file that fails a check is ignored (the map is used
//! without footprints: the next edit re-simulates every cell), never half-used.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::cache;
use super::csr::Reader;
use super::footprint::MapTrace;
use super::sealed::{Format, Unsealed, seal, unseal};
use super::{Map, MapIdentity};
use crate::space::{Cell, ConfigId, RegionId};
use crate::system::footprint::{Footprint, SPANS, Span};

/// Bumped whenever the layout of a footprint file, or what a system records in it, changes.
pub const FORMAT_VERSION: u32 = 1;
const FORMAT: Format = Format {
    magic: b"CCMTFPT\0",
    version: FORMAT_VERSION,
};

/// Bytes one cell takes in the payload.
const CELL_BYTES: usize = 8 + 4 + 8 + SPANS * 16;

/// The footprint file of a key.
pub fn path(dir: &Path, key: &str) -> PathBuf {
    cache::path(dir, key).with_extension("trace")
}

/// Saves a map's footprints atomically.
pub fn save(dir: &Path, identity: &MapIdentity, trace: &MapTrace) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let key = cache::key(identity);
    let cells = trace.sorted();
    let mut body = Vec::with_capacity(8 + cells.len() * CELL_BYTES);
    body.extend((cells.len() as u64).to_le_bytes());
    for (cell, f) in &cells {
        body.extend(cell.region.0.to_le_bytes());
        body.extend(cell.config.0.to_le_bytes());
        body.extend(f.marks.to_le_bytes());
        for s in &f.spans {
            body.extend(s.lo.to_le_bytes());
            body.extend(s.hi.to_le_bytes());
        }
    }
    let file = seal(FORMAT, &key, &body);
    let target = path(dir, &key);
    crate::fsutil::write_atomic(&target, &file)?;
    Ok(target)
}

/// Why a footprint file was not used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TraceMiss {
    #[error("no cached footprints")]
    Absent,
    #[error("the cached footprints {0} cannot be used: {1}")]
    Unusable(PathBuf, &'static str),
}

/// Loads the footprints of `map` (the map cached under `identity`), checking every cell.
pub fn load(
    dir: &Path,
    identity: &MapIdentity,
    map: &Map,
) -> Result<HashMap<Cell, Footprint>, TraceMiss> {
    let key = cache::key(identity);
    let file = path(dir, &key);
    let bad = |why: &'static str| TraceMiss::Unusable(file.clone(), why);
    // Only a regular file no larger than the map's footprints can take is read.
    let limit = 128 + key.len() as u64 + map.stats.cells_mapped * CELL_BYTES as u64;
    match std::fs::metadata(&file) {
        Ok(m) if !m.is_file() => return Err(bad("not a regular file")),
        Ok(m) if m.len() > limit => return Err(bad("larger than its map's footprints")),
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(TraceMiss::Absent),
        Err(_) => return Err(bad("unreadable")),
    }
    let bytes = std::fs::read(&file).map_err(|_| bad("unreadable"))?;
    let body = unseal(FORMAT, &key, &bytes).map_err(|why| {
        bad(match why {
            Unsealed::NotOurs => "not a ccmt footprint file",
            Unsealed::OtherVersion(_) => "another format version",
            Unsealed::TruncatedKey | Unsealed::OtherKey => "written for other inputs",
            Unsealed::TruncatedHeader => "truncated header",
            Unsealed::TruncatedPayload => "truncated payload",
            Unsealed::TruncatedChecksum => "truncated checksum",
            Unsealed::TrailingBytes => "bytes after the checksum",
            Unsealed::ChecksumMismatch => "checksum mismatch",
        })
    })?;
    decode(body, map).ok_or_else(|| bad("inconsistent with its map"))
}

fn decode(body: &[u8], map: &Map) -> Option<HashMap<Cell, Footprint>> {
    let mut r = Reader::new(body);
    let n = usize::try_from(r.u64()?).ok()?;
    // The count is checked against the bytes before anything is allocated.
    if n.checked_mul(CELL_BYTES)? != body.len() - 8 || n as u64 > map.stats.cells_mapped {
        return None;
    }
    let mut cells = HashMap::with_capacity(n);
    for _ in 0..n {
        let cell = Cell {
            region: RegionId(r.u64()?),
            config: ConfigId(r.u32()?),
        };
        let i = map.index_of(cell.region)?;
        if cell.config.0 as usize >= map.configs() || !map.is_simulated(i, cell.config) {
            return None;
        }
        let mut f = Footprint {
            marks: r.u64()?,
            spans: [Span::EMPTY; SPANS],
        };
        for s in &mut f.spans {
            s.lo = r.f64()?;
            s.hi = r.f64()?;
            if s.lo.is_nan() || s.hi.is_nan() {
                return None;
            }
        }
        if cells.insert(cell, f).is_some() {
            return None;
        }
    }
    r.is_empty().then_some(cells)
}
