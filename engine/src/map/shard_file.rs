//! The file a shard writes: `MAGIC`, the format version, the shard's map key (the cache's key:
//! the executable's identity and the map's), the scenario file it was built from, the shard
//! `I/N`, the rows of its cells, its figures, and the SHA-256 of everything before it. A file
//! that does not check out is refused with what is wrong, never merged.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::csr::Reader;
use super::shard::{Shard, ShardRows};
use super::{MapIdentity, MapStats, cache};
use crate::space::{Cell, ConfigId, RegionId};

const MAGIC: &[u8; 8] = b"CCMTSHRD";
/// Bumped whenever the layout of a shard file changes.
pub const FORMAT_VERSION: u32 = 1;
/// How a shard file's name ends.
pub const EXTENSION: &str = "ccmtshard";

/// A shard as read back: whose map it belongs to, and its rows.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardFile {
    /// The cache key of the map (`cache::key`): the executable's identity, then the map's.
    pub key: String,
    /// The scenario file the shard was built from, as given to `ccmt map`.
    pub scenario: PathBuf,
    pub rows: ShardRows,
}

impl ShardFile {
    /// The executable part of the key (its first line).
    pub fn executable(&self) -> &str {
        self.key.split_once('\n').map_or(&self.key, |(exe, _)| exe)
    }

    /// The map part of the key (all but its first line).
    pub fn map_key(&self) -> &str {
        self.key.split_once('\n').map_or("", |(_, rest)| rest)
    }
}

/// Why a shard file was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardFileError {
    #[error("cannot read the shard {0}: {1}")]
    Unreadable(PathBuf, String),
    #[error("{0} is not a ccmt shard file")]
    NotAShard(PathBuf),
    #[error(
        "the shard {0} was written in format version {1}; this ccmt reads version {FORMAT_VERSION} (rebuild the shard)"
    )]
    OtherVersion(PathBuf, u32),
    #[error("the shard {0} is truncated or corrupted ({1}); rebuild it")]
    Corrupt(PathBuf, &'static str),
}

/// The name of shard `I/N`'s file.
pub fn file_name(shard: Shard) -> String {
    format!("shard-{}-of-{}.{EXTENSION}", shard.index, shard.count)
}

fn put_bytes(out: &mut Vec<u8>, bytes: &[u8]) {
    out.extend((bytes.len() as u64).to_le_bytes());
    out.extend(bytes);
}

/// A shard's file contents.
pub fn encode(identity: &MapIdentity, scenario: &Path, rows: &ShardRows) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend(MAGIC);
    out.extend(FORMAT_VERSION.to_le_bytes());
    put_bytes(&mut out, cache::key(identity).as_bytes());
    put_bytes(&mut out, scenario.to_string_lossy().as_bytes());
    out.extend(rows.shard.index.to_le_bytes());
    out.extend(rows.shard.count.to_le_bytes());
    out.extend((rows.rows.len() as u64).to_le_bytes());
    for (cell, arrivals) in &rows.rows {
        out.extend(cell.region.0.to_le_bytes());
        out.extend(cell.config.0.to_le_bytes());
        out.extend((arrivals.len() as u32).to_le_bytes());
        for &(region, count) in arrivals {
            out.extend(region.0.to_le_bytes());
            out.extend(count.to_le_bytes());
        }
    }
    let s = &rows.stats;
    for v in [
        s.cells_mapped,
        s.transitions,
        s.samples,
        s.numerical_failures,
        s.sink_arrivals,
        s.threads as u64,
    ] {
        out.extend(v.to_le_bytes());
    }
    out.extend(s.seconds.to_le_bytes());
    out.extend(s.step_seconds.to_le_bytes());
    let digest = Sha256::digest(&out);
    out.extend(digest);
    out
}

/// Writes a shard's file into `dir` (atomically); returns its path.
pub fn write(
    dir: &Path,
    identity: &MapIdentity,
    scenario: &Path,
    rows: &ShardRows,
) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let path = dir.join(file_name(rows.shard));
    crate::fsutil::write_atomic(&path, &encode(identity, scenario, rows))?;
    Ok(path)
}

/// Reads and checks a shard file (magic, version, checksum, layout).
pub fn read(path: &Path) -> Result<ShardFile, ShardFileError> {
    let bytes =
        std::fs::read(path).map_err(|e| ShardFileError::Unreadable(path.into(), e.to_string()))?;
    decode(path, &bytes)
}

/// Checks and decodes a shard file's contents (`path` only names it in errors).
pub fn decode(path: &Path, bytes: &[u8]) -> Result<ShardFile, ShardFileError> {
    let corrupt = |why: &'static str| ShardFileError::Corrupt(path.into(), why);
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(ShardFileError::NotAShard(path.into()));
    }
    let mut r = Reader::new(&bytes[MAGIC.len()..]);
    let version = r.u32().ok_or_else(|| corrupt("truncated header"))?;
    if version != FORMAT_VERSION {
        return Err(ShardFileError::OtherVersion(path.into(), version));
    }
    if bytes.len() < MAGIC.len() + 4 + 32 {
        return Err(corrupt("truncated"));
    }
    let (body, digest) = bytes.split_at(bytes.len() - 32);
    if Sha256::digest(body).as_slice() != digest {
        return Err(corrupt("checksum mismatch: truncated or altered"));
    }
    let mut r = Reader::new(&body[MAGIC.len() + 4..]);
    let layout = || corrupt("inconsistent contents");
    let string = |r: &mut Reader<'_>| -> Result<String, ShardFileError> {
        let n = usize::try_from(r.u64().ok_or_else(layout)?).map_err(|_| layout())?;
        let bytes = r.take(n).ok_or_else(layout)?;
        String::from_utf8(bytes.to_vec()).map_err(|_| layout())
    };
    let key = string(&mut r)?;
    let scenario = PathBuf::from(string(&mut r)?);
    let index = r.u32().ok_or_else(layout)?;
    let count = r.u32().ok_or_else(layout)?;
    if count == 0 || index >= count {
        return Err(layout());
    }
    let cells = r.u64().ok_or_else(layout)?;
    // Each cell takes at least 16 bytes: a bound on what a corrupted count may allocate.
    let mut rows = Vec::with_capacity((cells as usize).min(body.len() / 16));
    for _ in 0..cells {
        let region = RegionId(r.u64().ok_or_else(layout)?);
        let config = ConfigId(r.u32().ok_or_else(layout)?);
        let n = r.u32().ok_or_else(layout)? as usize;
        let mut arrivals = Vec::with_capacity(n.min(body.len() / 12));
        for _ in 0..n {
            let target = RegionId(r.u64().ok_or_else(layout)?);
            let count = r.u32().ok_or_else(layout)?;
            arrivals.push((target, count));
        }
        rows.push((Cell { region, config }, arrivals));
    }
    let mut next = || r.u64().ok_or_else(layout);
    let mut stats = MapStats {
        cells_mapped: next()?,
        transitions: next()?,
        samples: next()?,
        numerical_failures: next()?,
        sink_arrivals: next()?,
        threads: usize::try_from(next()?).map_err(|_| layout())?,
        levels: 1,
        ..MapStats::default()
    };
    stats.seconds = f64::from_bits(next()?);
    stats.step_seconds = f64::from_bits(next()?);
    if !r.is_empty() {
        return Err(corrupt("bytes after the contents"));
    }
    Ok(ShardFile {
        key,
        scenario,
        rows: ShardRows {
            shard: Shard { index, count },
            rows,
            stats,
        },
    })
}
