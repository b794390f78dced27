//! Where the sample points of simulated cells landed, kept across builds so that a map over
//! another partition can re-bin a cell whose bounds did not change instead of simulating it
//! again (refinement splits some cells and keeps the others).
//!
//! A grid quadrature places a cell's points from its bounds alone, so the same bounds, modes
//! and configuration give the same points, and a deterministic system the same end states.
//! The key is those numbers exactly (the bounds' bits), never a cell id, which changes with
//! the partition. Random points depend on the region's id, so a random quadrature keeps
//! nothing.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// A chunk of a cell's sample points: the cell's bounds and modes, its configuration, and the
/// first point of the chunk.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ChunkKey {
    pub bounds: Vec<(u64, u64)>,
    pub modes: Vec<u32>,
    pub config: u32,
    pub first: u32,
}

impl ChunkKey {
    pub fn new(lo: &[f64], hi: &[f64], modes: &[u32], config: u32, first: u32) -> Self {
        Self {
            bounds: lo
                .iter()
                .zip(hi)
                .map(|(a, b)| (a.to_bits(), b.to_bits()))
                .collect(),
            modes: modes.to_vec(),
            config,
            first,
        }
    }
}

/// The end states of a chunk: variables point by point, and the modes.
#[derive(Debug, Clone, PartialEq)]
pub struct Landing {
    pub state: Vec<f64>,
    pub modes: Vec<u32>,
}

/// End states by chunk, shared by the workers of a build.
#[derive(Debug, Default)]
pub struct Endpoints {
    chunks: Mutex<HashMap<ChunkKey, Landing>>,
    reused: AtomicU64,
    simulated: AtomicU64,
}

impl Endpoints {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn get(&self, key: &ChunkKey) -> Option<Landing> {
        let found = self.chunks.lock().ok()?.get(key).cloned();
        if found.is_some() {
            self.reused.fetch_add(1, Ordering::Relaxed);
        }
        found
    }

    pub fn insert(&self, key: ChunkKey, landing: Landing) {
        self.simulated.fetch_add(1, Ordering::Relaxed);
        if let Ok(mut chunks) = self.chunks.lock() {
            chunks.insert(key, landing);
        }
    }

    /// Chunks re-binned from a stored landing, and chunks simulated, so far.
    pub fn counts(&self) -> (u64, u64) {
        (
            self.reused.load(Ordering::Relaxed),
            self.simulated.load(Ordering::Relaxed),
        )
    }

    /// Bytes held, roughly.
    pub fn memory_bytes(&self) -> usize {
        self.chunks.lock().map_or(0, |c| {
            c.iter()
                .map(|(k, v)| {
                    k.bounds.len() * 16
                        + k.modes.len() * 4
                        + v.state.len() * 8
                        + v.modes.len() * 4
                        + 64
                })
                .sum()
        })
    }
}
