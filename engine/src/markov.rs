//! The Markov chain over mapped cells (semantics §2, §5, §6): `q = h · g` evaluated on the fly,
//! forward evolution `P(k+1) = Q P(k)` with Top Event and sinks absorbing, first-passage
//! probabilities by backward products, and the predecessor lists the BPA walks.
//!
//! A chain state is a region of the map's table under a configuration:
//! `state = config · regions + region_index`.

use std::sync::{Arc, OnceLock};

use crate::components::ConfigTransitions;
use rayon::prelude::*;

use crate::map::sell::{self, Sell};
use crate::map::{Map, RegionIndex};
use crate::space::{Cell, ConfigId, RegionKind, sink_name};
use crate::topevent::TopEvent;

mod ranked;
pub use ranked::RankedPredecessors;

/// What a chain state is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateClass {
    /// Simulated: it moves by `q`.
    Live,
    /// In a Top Event: absorbing.
    TopEvent,
    /// A sink: absorbing.
    Sink,
    /// A regular cell that was never simulated (a target that is never reached under `h`).
    Unmapped,
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ChainError {
    #[error(
        "the map is incomplete for these component transitions: cell {cell} is reached but was never simulated; rebuild the map"
    )]
    Incomplete { cell: String },
    #[error("at most 32 Top Events are supported; the scenario has {0}")]
    TooManyTopEvents(usize),
}

/// The chain of a map, a set of component transitions and the Top Events.
pub struct Chain<'a> {
    pub map: &'a Map,
    pub transitions: &'a ConfigTransitions,
    pub top_events: &'a [TopEvent],
    regions: usize,
    class: Vec<StateClass>,
    /// Bit `t` set: the state is in Top Event `t`.
    events: Vec<u32>,
    inv_samples: f64,
    /// Shared with the chains `with_transitions` derives: it depends on the map and the Top
    /// Events, not on `h`.
    reverse: Arc<OnceLock<Vec<Sell>>>,
    /// The predecessor lists ranked by `q` for the BPA; they depend on `h`, so they are not
    /// shared with derived chains.
    ranked: OnceLock<RankedPredecessors>,
}

/// Probabilities after one step of forward evolution.
#[derive(Debug, Clone, PartialEq)]
pub struct ForwardStep {
    pub k: usize,
    /// Probability in each Top Event (absorbing, so: entered by step `k`).
    pub top_events: Vec<f64>,
    /// Probability in each sink, in the space's sink order, summed over configurations.
    pub sinks: Vec<f64>,
    /// Total probability (1 up to rounding): a check that nothing leaked.
    pub total: f64,
}

/// States handled per parallel task by the kernels.
const CHUNK: usize = 4096;

impl<'a> Chain<'a> {
    pub fn new(
        map: &'a Map,
        transitions: &'a ConfigTransitions,
        top_events: &'a [TopEvent],
    ) -> Result<Self, ChainError> {
        let space = map.space();
        Self::with_membership(map, transitions, top_events, |cell| {
            top_events
                .iter()
                .enumerate()
                .filter(|(_, e)| e.contains(space, cell))
                .fold(0, |mask, (t, _)| mask | 1 << t)
        })
    }

    /// A chain whose Top Event membership is given cell by cell (bit `t` of the mask: in event
    /// `t`), for chains whose events are not boxes, such as the synthetic benchmark chain.
    pub fn with_membership(
        map: &'a Map,
        transitions: &'a ConfigTransitions,
        top_events: &'a [TopEvent],
        membership: impl Fn(Cell) -> u32,
    ) -> Result<Self, ChainError> {
        if top_events.len() > 32 {
            return Err(ChainError::TooManyTopEvents(top_events.len()));
        }
        let space = map.space();
        let regions = map.region_count();
        let configs = map.configs();
        let mut class = vec![StateClass::Unmapped; regions * configs];
        let mut events = vec![0u32; regions * configs];
        for n in 0..configs {
            for i in 0..regions {
                let cell = Cell {
                    region: map.region(i as RegionIndex),
                    config: ConfigId(n as u32),
                };
                let s = n * regions + i;
                events[s] = membership(cell);
                class[s] = if events[s] != 0 {
                    StateClass::TopEvent
                } else if space.region_kind(cell.region) != RegionKind::Regular {
                    StateClass::Sink
                } else if map.is_simulated(i as RegionIndex, cell.config) {
                    StateClass::Live
                } else {
                    StateClass::Unmapped
                };
            }
        }
        let chain = Self {
            map,
            transitions,
            top_events,
            regions,
            class,
            events,
            inv_samples: 1.0 / f64::from(map.samples_per_cell()),
            reverse: Arc::new(OnceLock::new()),
            ranked: OnceLock::new(),
        };
        chain.check_closed()?;
        Ok(chain)
    }

    /// The same map and Top Events under other component transitions (a failure made
    /// impossible or certain, sampled failure data, only the steps without a component
    /// change): no simulation, and the predecessor lists are shared. Refused when the new
    /// transitions reach a cell the map never simulated.
    pub fn with_transitions<'b>(
        &'b self,
        transitions: &'b ConfigTransitions,
    ) -> Result<Chain<'b>, ChainError> {
        let chain = Chain {
            map: self.map,
            transitions,
            top_events: self.top_events,
            regions: self.regions,
            class: self.class.clone(),
            events: self.events.clone(),
            inv_samples: self.inv_samples,
            reverse: Arc::clone(&self.reverse),
            ranked: OnceLock::new(),
        };
        chain.check_closed()?;
        Ok(chain)
    }

    /// Every state a live state can reach in one step must be live or absorbing.
    fn check_closed(&self) -> Result<(), ChainError> {
        for s in 0..self.class.len() {
            if self.class[s] != StateClass::Live {
                continue;
            }
            let (region, config) = self.split(s);
            for &t in self.map.row(region, config).targets {
                for step in self.transitions.successors(config) {
                    let target = self.state(t, step.config);
                    if self.class[target] == StateClass::Unmapped {
                        return Err(ChainError::Incomplete {
                            cell: self.map.space().vector(self.cell(target)).to_string(),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    pub fn state_count(&self) -> usize {
        self.class.len()
    }

    pub fn regions(&self) -> usize {
        self.regions
    }

    #[inline]
    pub fn state(&self, region: RegionIndex, config: ConfigId) -> usize {
        config.0 as usize * self.regions + region as usize
    }

    #[inline]
    pub fn split(&self, state: usize) -> (RegionIndex, ConfigId) {
        (
            (state % self.regions) as RegionIndex,
            ConfigId((state / self.regions) as u32),
        )
    }

    pub fn state_of(&self, cell: Cell) -> Option<usize> {
        self.map.state_of(cell)
    }

    pub fn cell(&self, state: usize) -> Cell {
        self.map.state_cell(state)
    }

    pub fn class(&self, state: usize) -> StateClass {
        self.class[state]
    }

    pub fn in_top_event(&self, state: usize, event: usize) -> bool {
        self.events[state] & (1 << event) != 0
    }

    pub fn is_live(&self, state: usize) -> bool {
        self.class[state] == StateClass::Live
    }

    /// `q` from a count of arrivals and `h`: the one place this product is formed, so that
    /// forward, backward and the BPA round alike.
    #[inline]
    pub fn q(&self, count: u32, h: f64) -> f64 {
        f64::from(count) * self.inv_samples * h
    }

    /// `q(to | from)` for two states.
    pub fn transition(&self, from: usize, to: usize) -> f64 {
        if !self.is_live(from) {
            return if from == to { 1.0 } else { 0.0 };
        }
        let (r_from, n_from) = self.split(from);
        let (r_to, n_to) = self.split(to);
        let h = self.transitions.probability(n_from, n_to);
        if h == 0.0 {
            return 0.0;
        }
        let row = self.map.row(r_from, n_from);
        row.targets
            .iter()
            .position(|&t| t == r_to)
            .map_or(0.0, |k| self.q(row.count(k), h))
    }

    /// The initial distribution as a probability vector over states.
    pub fn distribution(&self, initial: &[(Cell, f64)]) -> Vec<f64> {
        let mut p = vec![0.0; self.state_count()];
        for &(cell, weight) in initial {
            let s = self
                .state_of(cell)
                .expect("the map's region table holds every initial cell");
            p[s] += weight;
        }
        p
    }

    /// One step of `P(k+1) = Q P(k)`, in parallel over target states: each state gathers
    /// from its predecessors (the transposed rows of `g` under each predecessor configuration,
    /// scaled by `h / samples`), and an absorbing state keeps its own mass.
    pub fn forward_step(&self, p: &[f64], next: &mut [f64]) {
        let reverse = self.reverse();
        let regions = self.regions;
        if regions == 0 {
            return;
        }
        // One task per block of regions of one target configuration.
        next.par_chunks_mut(regions)
            .enumerate()
            .for_each(|(n, out)| {
                out.par_chunks_mut(sell::BLOCK)
                    .enumerate()
                    .for_each(|(b, out)| {
                        let first = b * sell::BLOCK;
                        // Absorbing states keep their mass; live states pass theirs on.
                        for (k, slot) in out.iter_mut().enumerate() {
                            let s = n * regions + first + k;
                            *slot = if self.class[s] == StateClass::Live {
                                0.0
                            } else {
                                p[s]
                            };
                        }
                        for step in self.transitions.predecessors(ConfigId(n as u32)) {
                            let from = step.config.0 as usize;
                            reverse[from].gather_add(
                                &p[from * regions..(from + 1) * regions],
                                self.inv_samples * step.probability,
                                first,
                                out,
                            );
                        }
                    });
            });
    }

    /// Forward evolution for `steps` steps, with the probabilities at `k = 0 ..= steps`.
    pub fn forward(&self, initial: &[(Cell, f64)], steps: usize) -> Vec<ForwardStep> {
        self.forward_until(initial, steps, None)
    }

    /// Forward evolution that stops early (with the steps done so far) once `cancel` is set.
    pub fn forward_until(
        &self,
        initial: &[(Cell, f64)],
        steps: usize,
        cancel: Option<&std::sync::atomic::AtomicBool>,
    ) -> Vec<ForwardStep> {
        let mut p = self.distribution(initial);
        let mut next = vec![0.0; p.len()];
        let mut out = Vec::with_capacity(steps + 1);
        out.push(self.summarize(0, &p));
        for k in 1..=steps {
            if cancel.is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed)) {
                break;
            }
            self.forward_step(&p, &mut next);
            std::mem::swap(&mut p, &mut next);
            out.push(self.summarize(k, &p));
        }
        out
    }

    fn summarize(&self, k: usize, p: &[f64]) -> ForwardStep {
        let space = self.map.space();
        let sink_base = space.regular_regions();
        let mut top_events = vec![0.0; self.top_events.len()];
        let mut sinks = vec![0.0; space.sink_count() as usize];
        let mut total = 0.0;
        for (s, &mass) in p.iter().enumerate() {
            if mass == 0.0 {
                continue;
            }
            total += mass;
            for (t, slot) in top_events.iter_mut().enumerate() {
                if self.in_top_event(s, t) {
                    *slot += mass;
                }
            }
            let region = self.cell(s).region;
            if region.0 >= sink_base {
                sinks[(region.0 - sink_base) as usize] += mass;
            }
        }
        ForwardStep {
            k,
            top_events,
            sinks,
            total,
        }
    }

    /// Names of the sinks, in the order `ForwardStep::sinks` lists them.
    pub fn sink_names(&self) -> Vec<String> {
        let space = self.map.space();
        space
            .sink_regions()
            .map(|r| sink_name(space, space.region_kind(r)).unwrap_or_default())
            .collect()
    }

    /// The cumulative visits the weights of depth-`d` sequences read (semantics §8): element
    /// `d − 1` holds, for every state, `V_{T−d}(s) = Σ_{t=0}^{T−d} π_t(s)` for `d = 1 ..= depth`,
    /// with `π_t` forward evolution from `initial` (the Top Event absorbing) and `T` =
    /// `mission_steps`; all zero where `T − d < 0`. One forward sweep of `T − 1` steps; `None`
    /// when cancelled.
    pub fn cumulative_visits(
        &self,
        initial: &[(Cell, f64)],
        mission_steps: usize,
        depth: usize,
        cancel: Option<&std::sync::atomic::AtomicBool>,
    ) -> Option<Vec<Vec<f64>>> {
        let n = self.state_count();
        let mut out = vec![Vec::new(); depth];
        let mut p = self.distribution(initial);
        let mut next = vec![0.0; n];
        let mut visits = vec![0.0; n];
        // Steps t = 0 ..= T − 1 are summed; depth d reads the sum up to t = T − d.
        for t in 0..mission_steps {
            if cancel.is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed)) {
                return None;
            }
            for (v, &x) in visits.iter_mut().zip(&p) {
                *v += x;
            }
            let d = mission_steps - t;
            if d <= depth {
                out[d - 1].clone_from(&visits);
            }
            if t + 1 < mission_steps {
                self.forward_step(&p, &mut next);
                std::mem::swap(&mut p, &mut next);
            }
        }
        for level in &mut out {
            if level.is_empty() {
                *level = vec![0.0; n];
            }
        }
        Some(out)
    }

    /// First-passage probabilities into Top Event `event`: element `d - 1` holds, for every
    /// state, the probability of entering the event for the first time at exactly step `d`
    /// (`d = 1 ..= depth`). Zero outside live states.
    pub fn first_passage(&self, event: usize, depth: usize) -> Vec<Vec<f64>> {
        let mut v = self.indicator(event);
        let mut out = Vec::with_capacity(depth);
        for _ in 0..depth {
            let f = self.backward_product(&v, |_, _| true);
            v.clone_from(&f);
            out.push(f);
        }
        out
    }

    /// 1 on the states of Top Event `event`, 0 elsewhere.
    pub fn indicator(&self, event: usize) -> Vec<f64> {
        (0..self.state_count())
            .map(|s| f64::from(u8::from(self.in_top_event(s, event))))
            .collect()
    }

    /// One backward product over the steps `include(from, to)` accepts: for every live state
    /// `s`, `Σ q(t | s) v(t)` over the successors `t` reached by an accepted configuration step;
    /// 0 outside live states. With every step accepted it is `Q v` restricted to live states.
    pub fn backward_product(
        &self,
        v: &[f64],
        include: impl Fn(ConfigId, ConfigId) -> bool + Sync,
    ) -> Vec<f64> {
        let n = self.state_count();
        let mut f = vec![0.0; n];
        f.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
            // The region and configuration of each state follow on from the chunk's first.
            let (mut region, mut config) = self.split(c * CHUNK);
            for (k, slot) in out.iter_mut().enumerate() {
                let s = c * CHUNK + k;
                if self.class[s] == StateClass::Live {
                    let successors = self.transitions.successors(config);
                    let row = self.map.row(region, config);
                    let mut sum = 0.0;
                    match successors {
                        // One successor configuration (no component can change): the same sum,
                        // with the step's lookups out of the loop.
                        [step] => {
                            if include(config, step.config) {
                                let h = step.probability;
                                let to = &v[step.config.0 as usize * self.regions..];
                                for (t, count) in row.entries() {
                                    sum += self.q(count, h) * to[t as usize];
                                }
                            }
                        }
                        _ => {
                            for (t, count) in row.entries() {
                                for step in successors {
                                    if include(config, step.config) {
                                        sum += self.q(count, step.probability)
                                            * v[self.state(t, step.config)];
                                    }
                                }
                            }
                        }
                    }
                    *slot = sum;
                }
                region += 1;
                if region as usize == self.regions {
                    region = 0;
                    config = ConfigId(config.0 + 1);
                }
            }
        });
        f
    }

    /// Per source configuration, the transposed rows of its live states (the predecessors of
    /// every region) in the sliced layout. Built once, on first use.
    fn reverse(&self) -> &[Sell] {
        self.reverse.get_or_init(|| {
            (0..self.map.configs())
                .into_par_iter()
                .map(|n| {
                    let config = ConfigId(n as u32);
                    let transposed = self.map.config_rows(config).transpose(self.regions, |r| {
                        self.class[self.state(r as RegionIndex, config)] == StateClass::Live
                    });
                    Sell::from_csr(&transposed)
                })
                .collect()
        })
    }

    /// Calls `visit(predecessor, q)` for every live state that reaches `state` in one step,
    /// with `q(state | predecessor)`; returns how many it visited.
    pub fn for_each_predecessor(&self, state: usize, mut visit: impl FnMut(usize, f64)) -> u64 {
        let reverse = self.reverse();
        let (region, config) = self.split(state);
        let inv_samples = self.inv_samples;
        let mut visited = 0;
        for step in self.transitions.predecessors(config) {
            let base = step.config.0 as usize * self.regions;
            let h = step.probability;
            // The same product as `q`, from values held in registers.
            visited += reverse[step.config.0 as usize]
                .for_each_in_row(region as usize, |source, count| {
                    visit(base + source as usize, f64::from(count) * inv_samples * h)
                });
        }
        visited as u64
    }

    /// Every state's predecessors ranked by decreasing `q` (built once, on first use).
    pub fn ranked_predecessors(&self) -> &RankedPredecessors {
        self.ranked.get_or_init(|| RankedPredecessors::build(self))
    }
}
