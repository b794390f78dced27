//! A seeded synthetic chain for benchmarks and for comparing with other tools: `n` states, each
//! with `per_row` transitions to distinct neighbours within `±band` indices, and a Top Event on
//! every `event_every`-th state (absorbing). Probabilities are exact rationals `count / 65535`,
//! as the map stores them, so Storm, scipy and ccmt all see the same doubles.

use crate::components::{ConfigTransitions, StepMatrix};
use crate::map::{Map, MapError, MapStats, RegionIndex};
use crate::markov::{Chain, ChainError};
use crate::random::splitmix64;
use crate::space::{CellSpace, RegionId, Variable};
use crate::topevent::TopEvent;

/// The denominator of every probability (the largest that 16-bit counts hold).
pub const SAMPLES: u32 = u16::MAX as u32;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SyntheticSpec {
    pub states: usize,
    pub per_row: usize,
    pub band: usize,
    pub event_every: usize,
    pub seed: u64,
    /// Number the states in a random order, so that neighbours are far apart in memory.
    pub shuffle: bool,
}

impl Default for SyntheticSpec {
    /// The chain of the speed issue: 10^6 states, 10 transitions each within ±2000, a Top
    /// Event on every 997th state.
    fn default() -> Self {
        Self {
            states: 1_000_000,
            per_row: 10,
            band: 2000,
            event_every: 997,
            seed: 1,
            shuffle: false,
        }
    }
}

pub struct SyntheticChain {
    pub spec: SyntheticSpec,
    pub map: Map,
    pub transitions: ConfigTransitions,
    pub top_events: Vec<TopEvent>,
}

/// A counter-based stream: the `k`-th number of stream `stream`.
fn random(seed: u64, stream: u64, k: u64) -> u64 {
    splitmix64(splitmix64(seed ^ splitmix64(stream)) ^ k)
}

impl SyntheticChain {
    pub fn generate(spec: SyntheticSpec) -> Result<Self, MapError> {
        let n = spec.states.max(2);
        let variable = Variable::uniform("i", 0.0, n as f64, n as u32).labelled("state", "");
        let space = CellSpace::new(vec![variable], vec![], vec![]).expect("one variable fits");
        // Table position of each state: the identity, or a seeded shuffle.
        let mut order: Vec<u64> = (0..n as u64).collect();
        if spec.shuffle {
            for i in (1..n).rev() {
                let j = (random(spec.seed, u64::MAX, i as u64) % (i as u64 + 1)) as usize;
                order.swap(i, j);
            }
        }
        let mut position = vec![0 as RegionIndex; n];
        for (i, &s) in order.iter().enumerate() {
            position[s as usize] = i as RegionIndex;
        }
        let per_row = spec.per_row.clamp(1, 2 * spec.band + 1).min(n);
        let mut rows: Vec<Option<Vec<(RegionIndex, u32)>>> = vec![None; n];
        for (i, slot) in rows.iter_mut().enumerate() {
            let s = order[i] as usize;
            if s.is_multiple_of(spec.event_every.max(1)) {
                continue; // in the Top Event: absorbing, no row
            }
            let lo = s.saturating_sub(spec.band);
            let hi = (s + spec.band).min(n - 1);
            let width = (hi - lo + 1) as u64;
            let mut targets: Vec<usize> = Vec::with_capacity(per_row);
            let mut k = 0u64;
            while targets.len() < per_row.min(width as usize) {
                let t = lo + (random(spec.seed, s as u64, k) % width) as usize;
                k += 1;
                if !targets.contains(&t) {
                    targets.push(t);
                }
            }
            // Counts: per_row positive parts of SAMPLES, from distinct cut points.
            let mut cuts: Vec<u32> = Vec::with_capacity(targets.len() + 1);
            while cuts.len() + 1 < targets.len() {
                let c = 1 + (random(spec.seed, s as u64, k) % u64::from(SAMPLES - 1)) as u32;
                k += 1;
                if !cuts.contains(&c) {
                    cuts.push(c);
                }
            }
            cuts.push(0);
            cuts.push(SAMPLES);
            cuts.sort_unstable();
            let mut row: Vec<(RegionIndex, u32)> = targets
                .iter()
                .zip(cuts.windows(2))
                .map(|(&t, w)| (position[t], w[1] - w[0]))
                .collect();
            row.sort_unstable();
            *slot = Some(row);
        }
        let regions: Vec<RegionId> = order.iter().map(|&s| RegionId(s)).collect();
        let map = Map::from_parts(
            space.clone(),
            SAMPLES,
            regions,
            vec![rows],
            MapStats::default(),
        )?;
        let transitions = ConfigTransitions::new(&space, &[] as &[StepMatrix]);
        let top_events = vec![TopEvent {
            name: format!("every {}th state", spec.event_every),
            partitions: None,
            bounds: None,
            modes: Vec::new(),
            components: Vec::new(),
            sinks: Vec::new(),
        }];
        Ok(Self {
            spec,
            map,
            transitions,
            top_events,
        })
    }

    pub fn chain(&self) -> Result<Chain<'_>, ChainError> {
        let every = self.spec.event_every.max(1) as u64;
        Chain::with_membership(&self.map, &self.transitions, &self.top_events, |cell| {
            u32::from(cell.region.0.is_multiple_of(every))
        })
    }

    /// The uniform distribution over all states.
    pub fn uniform(&self) -> Vec<f64> {
        let n = self.map.state_count();
        vec![1.0 / n as f64; n]
    }
}
