//! The map cache: a built map saved under a cache directory, keyed by everything that
//! determines `g`, and reused when the key matches, so that reopening a scenario or changing
//! `ε`, `K` or a failure rate never waits for the simulator.
//!
//! A file is framed as `sealed` frames it (magic, format version, the full key text, compared
//! and not just hashed, the payload and its SHA-256). A file that is stale, truncated or
//! corrupted is reported and rebuilt, never trusted. Writes are atomic. The key includes the
//! identity of the running executable (its size and modification time), so a rebuilt ccmt,
//! whose simulators may step differently, never reads a map an older build wrote.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::csr::{Csr, Reader};
use super::sealed::{Format, Unsealed, seal, unseal};
use super::{Map, MapIdentity, MapStats};
use crate::bounded::BoundedReadError;
use crate::space::RegionId;

/// Bumped whenever the layout of a cache file changes.
pub const FORMAT_VERSION: u32 = 1;
const FORMAT: Format = Format {
    magic: b"CCMTMAP\0",
    version: FORMAT_VERSION,
};

/// Why a cache file was not used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CacheMiss {
    #[error("no cached map")]
    Absent,
    #[error("the cached map {0} cannot be read: {1}")]
    Unreadable(PathBuf, String),
    #[error("the cached map {0} was written by another format version ({1}); rebuilding")]
    OtherVersion(PathBuf, u32),
    #[error("the cached map {0} is for other inputs; rebuilding")]
    Stale(PathBuf),
    #[error("the cached map {0} is truncated or corrupted ({1}); rebuilding")]
    Corrupt(PathBuf, &'static str),
}

/// Where cached maps live: `--cache-dir`, else `$XDG_CACHE_HOME/ccmt`, else `~/.cache/ccmt`.
pub fn default_dir() -> Option<PathBuf> {
    std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .map(|base| base.join("ccmt"))
}

/// The identity of the running executable.
fn build_identity() -> String {
    let exe = std::env::current_exe().ok();
    let meta = exe.as_ref().and_then(|p| std::fs::metadata(p).ok());
    let modified = meta
        .as_ref()
        .and_then(|m| m.modified().ok())
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    format!(
        "ccmt {} exe-size={} exe-mtime={modified}",
        env!("CARGO_PKG_VERSION"),
        meta.map_or(0, |m| m.len())
    )
}

/// The key text of a map: the executable's identity and the map's.
pub fn key(identity: &MapIdentity) -> String {
    format!(
        "{}\nsamples={}\n{}",
        build_identity(),
        identity.quadrature.samples_per_cell(),
        identity.canonical_text()
    )
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The file a key is cached in.
pub fn path(dir: &Path, key: &str) -> PathBuf {
    dir.join(format!(
        "{}.map",
        &hex(&Sha256::digest(key.as_bytes()))[..32]
    ))
}

fn payload(map: &Map) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend(map.samples_per_cell.to_le_bytes());
    out.extend((map.regions.len() as u64).to_le_bytes());
    out.extend(map.regions.iter().flat_map(|r| r.0.to_le_bytes()));
    out.extend((map.rows.len() as u64).to_le_bytes());
    for rows in &map.rows {
        rows.write_to(&mut out);
    }
    let s = &map.stats;
    for v in [
        s.cells_mapped,
        s.transitions,
        s.samples,
        s.numerical_failures,
        s.sink_arrivals,
        u64::from(s.levels),
        s.threads as u64,
    ] {
        out.extend(v.to_le_bytes());
    }
    out.extend(s.seconds.to_le_bytes());
    out.extend(s.step_seconds.to_le_bytes());
    out
}

/// Saves a map atomically.
pub fn save(dir: &Path, identity: &MapIdentity, map: &Map) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let key = key(identity);
    let file = seal(FORMAT, &key, &payload(map));
    let target = path(dir, &key);
    crate::fsutil::replace_atomic(&target, &file)?;
    Ok(target)
}

/// The largest cache file an identity's map can have: every regular and sink region in the
/// table, under every configuration, with at most one entry per sample point (at most 10 bytes
/// an entry: index and count), plus the key and the fixed fields; and never more than half the
/// memory this process may use, since the file is read whole and then decoded beside itself.
fn largest_file(identity: &MapIdentity) -> u64 {
    let space = &identity.space;
    let regions = space.total_regions();
    let configs = u64::from(space.configs());
    let samples = u64::from(identity.quadrature.samples_per_cell());
    let rows = regions.saturating_mul(configs);
    let by_shape = rows
        .saturating_mul(samples.saturating_mul(10).saturating_add(4))
        .saturating_add(regions.saturating_mul(8))
        .saturating_add(1 << 20);
    let by_memory = crate::resources::memory_limit().map_or(u64::MAX, |l| l.bytes / 2);
    by_shape.min(by_memory)
}

/// Loads the cached map of an identity, checking everything before trusting it.
pub fn load(dir: &Path, identity: &MapIdentity) -> Result<Map, CacheMiss> {
    let key = key(identity);
    let file = path(dir, &key);
    let bytes = match crate::bounded::read_bytes(&file, largest_file(identity)) {
        Ok(b) => b,
        Err(BoundedReadError::Io(e)) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(CacheMiss::Absent);
        }
        Err(e) => return Err(CacheMiss::Unreadable(file, e.to_string())),
    };
    let corrupt = |why: &'static str| CacheMiss::Corrupt(file.clone(), why);
    let body = unseal(FORMAT, &key, &bytes).map_err(|why| match why {
        Unsealed::NotOurs => corrupt("not a ccmt map file"),
        Unsealed::OtherVersion(version) => CacheMiss::OtherVersion(file.clone(), version),
        Unsealed::OtherKey => CacheMiss::Stale(file.clone()),
        Unsealed::TruncatedHeader => corrupt("truncated header"),
        Unsealed::TruncatedKey => corrupt("truncated key"),
        Unsealed::TruncatedPayload => corrupt("truncated payload"),
        Unsealed::TruncatedChecksum => corrupt("truncated checksum"),
        Unsealed::TrailingBytes => corrupt("bytes after the checksum"),
        Unsealed::ChecksumMismatch => corrupt("checksum mismatch"),
    })?;
    decode(body, identity).ok_or_else(|| corrupt("inconsistent payload"))
}

fn decode(body: &[u8], identity: &MapIdentity) -> Option<Map> {
    let mut r = Reader::new(body);
    let samples = r.u32()?;
    if samples != identity.quadrature.samples_per_cell() {
        return None;
    }
    let n = usize::try_from(r.u64()?).ok()?;
    let mut regions = Vec::with_capacity(n.min(body.len() / 8));
    for _ in 0..n {
        let id = r.u64()?;
        if id >= identity.space.total_regions() {
            return None;
        }
        regions.push(RegionId(id));
    }
    let configs = usize::try_from(r.u64()?).ok()?;
    if configs != identity.space.configs() as usize {
        return None;
    }
    let mut rows = Vec::with_capacity(configs);
    for _ in 0..configs {
        let m = Csr::read_from(&mut r, n, samples)?;
        if m.rows() != n {
            return None;
        }
        // Every sample point of a simulated cell lands in exactly one region: a row that does
        // not account for all of them would turn into probabilities that do not sum to one.
        let whole = (0..n).all(|i| {
            let row = m.row(i);
            let sum: u64 = (0..row.targets.len())
                .map(|k| u64::from(row.count(k)))
                .sum();
            sum == 0 || sum == u64::from(samples)
        });
        if !whole {
            return None;
        }
        rows.push(m);
    }
    let mut next = || r.u64();
    let stats = MapStats {
        cells_mapped: next()?,
        transitions: next()?,
        samples: next()?,
        numerical_failures: next()?,
        sink_arrivals: next()?,
        levels: u32::try_from(next()?).ok()?,
        threads: usize::try_from(next()?).ok()?,
        seconds: f64::from_bits(next()?),
        step_seconds: f64::from_bits(next()?),
    };
    if !r.is_empty() {
        return None;
    }
    let lookup = regions
        .iter()
        .enumerate()
        .map(|(i, &id)| (id, i as u32))
        .collect::<std::collections::HashMap<_, _>>();
    if lookup.len() != regions.len() {
        return None;
    }
    Some(Map {
        space: identity.space.clone(),
        samples_per_cell: samples,
        regions,
        lookup,
        rows,
        stats,
        trace: Default::default(),
    })
}
