//! P(TE within T) decomposed exactly by the last component change (semantics §11): the part
//! that starts in the Top Event, the part that enters with no change at all, and the fault
//! terms, each a change (its label: which components go from which state to which), a step
//! and the state it happens in, summed into caller-given scenario classes with their
//! exposure, conditional fatality and delay from the change to the entry; and the fatality
//! map `R_m(·, c)` of a configuration.
//!
//! `T` backward steps with the configuration frozen give the first-passage probabilities
//! `f_j` and, for every live state and every configuration pair `(c, c')` leaving its
//! configuration, the cumulative `Σ_{j ≤ m} E_{j,L}` (kept for `m < T`, one row of entries per
//! `m`). One forward sweep then adds the terms up; a class's delays are summed over runs of
//! consecutive steps in the same class (see `Sweep`), so the work is `T` times the entries, times
//! one plus the number of times an entry's class changes along the steps (not `T²`).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::components::ConfigTransitions;
use crate::map::RegionIndex;
use crate::markov::Chain;
use crate::resources::{human_bytes, memory_limit};
use crate::space::{Cell, CellSpace, ConfigId};

/// One component's change of state within a change label (indices 0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ComponentChange {
    pub component: usize,
    pub from: u32,
    pub to: u32,
}

/// Which components change, from which state to which: the components that keep their state
/// are not part of it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChangeLabel {
    /// By component, at least one.
    pub changes: Vec<ComponentChange>,
    /// `Brake State: Normal → Major Brake Fault`, changes joined by ", ".
    pub name: String,
}

/// A configuration pair `(c, to)` that `h` allows, with its label and `h(to | c)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leaving {
    pub to: ConfigId,
    pub label: usize,
    pub probability: f64,
}

/// The change labels of a chain's component transitions, and per configuration the pairs that
/// leave it (at most one per label).
#[derive(Debug, Clone, PartialEq)]
pub struct ChangeLabels {
    pub labels: Vec<ChangeLabel>,
    leaving: Vec<Vec<Leaving>>,
}

impl ChangeLabels {
    /// The labels of `chain`'s `h`, ordered by their changes (component, from, to).
    pub fn of(chain: &Chain<'_>) -> Self {
        Self::new(chain.map.space(), chain.transitions)
    }

    /// The labels of `transitions` over `space`'s components (a model's `h`).
    pub fn new(space: &CellSpace, transitions: &ConfigTransitions) -> Self {
        let configs = transitions.configs();
        let components = space.components.len();
        let mut from_states = vec![0u32; components];
        let mut to_states = vec![0u32; components];
        let mut keys: BTreeMap<Vec<ComponentChange>, usize> = BTreeMap::new();
        let mut pairs: Vec<Vec<(ConfigId, Vec<ComponentChange>, f64)>> =
            Vec::with_capacity(configs);
        for c in 0..configs {
            let config = ConfigId(c as u32);
            space.decode_config(config, &mut from_states);
            let mut out = Vec::new();
            for step in transitions.successors(config) {
                if step.config == config || step.probability <= 0.0 {
                    continue;
                }
                space.decode_config(step.config, &mut to_states);
                let changes: Vec<ComponentChange> = (0..components)
                    .filter(|&m| from_states[m] != to_states[m])
                    .map(|m| ComponentChange {
                        component: m,
                        from: from_states[m],
                        to: to_states[m],
                    })
                    .collect();
                keys.entry(changes.clone()).or_insert(0);
                out.push((step.config, changes, step.probability));
            }
            pairs.push(out);
        }
        // Number the labels in their sorted order.
        for (i, slot) in keys.values_mut().enumerate() {
            *slot = i;
        }
        let labels = keys
            .keys()
            .map(|changes| ChangeLabel {
                changes: changes.clone(),
                name: changes
                    .iter()
                    .map(|ch| {
                        let d = &space.components[ch.component];
                        let who = if d.label.is_empty() {
                            &d.name
                        } else {
                            &d.label
                        };
                        format!(
                            "{who}: {} → {}",
                            d.values[ch.from as usize], d.values[ch.to as usize]
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(", "),
            })
            .collect();
        let leaving = pairs
            .into_iter()
            .map(|out| {
                out.into_iter()
                    .map(|(to, changes, probability)| Leaving {
                        to,
                        label: keys[&changes],
                        probability,
                    })
                    .collect()
            })
            .collect();
        Self { labels, leaving }
    }

    pub fn len(&self) -> usize {
        self.labels.len()
    }

    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// The pairs that leave `config`, in the order of `h`'s successors.
    pub fn leaving(&self, config: ConfigId) -> &[Leaving] {
        &self.leaving[config.0 as usize]
    }

    /// The label of the change `from → to`, if `h` allows it and it changes something.
    pub fn label_of(&self, from: ConfigId, to: ConfigId) -> Option<usize> {
        self.leaving(from)
            .iter()
            .find(|l| l.to == to)
            .map(|l| l.label)
    }

    /// The label with this name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.labels.iter().position(|l| l.name == name)
    }

    /// Configurations this set was built for.
    pub fn configs(&self) -> usize {
        self.leaving.len()
    }

    /// Whether these are the pairs of `transitions`: the same changes with the same `h`.
    pub fn describes(&self, transitions: &ConfigTransitions) -> bool {
        self.configs() == transitions.configs()
            && (0..self.configs()).all(|c| {
                let config = ConfigId(c as u32);
                let mut changes = transitions
                    .successors(config)
                    .iter()
                    .filter(|s| s.config != config && s.probability > 0.0);
                self.leaving(config).iter().all(|l| {
                    changes
                        .next()
                        .is_some_and(|s| s.config == l.to && s.probability == l.probability)
                }) && changes.next().is_none()
            })
    }
}

/// One fault term as the classifier sees it: the change by `label` during step `k → k+1`
/// (`step = k`) out of chain state `state` (live, with `π̃_k > 0`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaultTerm {
    pub state: usize,
    pub step: usize,
    pub label: usize,
}

/// What to decompose.
#[derive(Debug, Clone, Copy)]
pub struct DecomposeRequest<'a> {
    pub initial: &'a [(Cell, f64)],
    /// The Top Event, by index.
    pub event: usize,
    /// `T`, in steps.
    pub mission_steps: usize,
}

/// The figures of one scenario class (or of the unclassified terms).
#[derive(Debug, Clone, PartialEq)]
pub struct ClassFigures {
    /// The class's part of P(TE within T).
    pub probability: f64,
    /// The probability that the class's change happens in it (Σ π̃_k(x) h).
    pub exposure: f64,
    /// `delay[d]`: the part entering `d` steps after the start of the changing step
    /// (`d = 1 ..= T`; `delay[0]` is 0). Sums to `probability` up to rounding.
    pub delay: Vec<f64>,
}

impl ClassFigures {
    /// Probability over exposure: how likely the change, once it happened in the class, leads
    /// to the Top Event within the mission (`None` without exposure).
    pub fn fatality(&self) -> Option<f64> {
        (self.exposure > 0.0).then(|| self.probability / self.exposure)
    }

    /// The mean delay in steps (`None` without probability).
    pub fn mean_delay(&self) -> Option<f64> {
        let total: f64 = self.delay.iter().sum();
        (total > 0.0).then(|| {
            self.delay
                .iter()
                .enumerate()
                .map(|(d, p)| d as f64 * p)
                .sum::<f64>()
                / total
        })
    }

    /// The least delay (steps) whose cumulative share of the class reaches `q` (in `(0, 1]`).
    pub fn delay_quantile(&self, q: f64) -> Option<usize> {
        let total: f64 = self.delay.iter().sum();
        if total <= 0.0 {
            return None;
        }
        let mut cumulative = 0.0;
        for (d, p) in self.delay.iter().enumerate() {
            cumulative += p;
            if cumulative >= q * total {
                return Some(d);
            }
        }
        self.delay.iter().rposition(|&p| p > 0.0)
    }

    /// The 5 % and 95 % points of the delay, in steps.
    pub fn delay_range(&self) -> Option<(usize, usize)> {
        Some((self.delay_quantile(0.05)?, self.delay_quantile(0.95)?))
    }
}

/// P(TE within T) by its parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Decomposition {
    pub mission_steps: usize,
    /// P(X_0 in the Top Event).
    pub initial: f64,
    /// Entered with no component change before the entry.
    pub no_change: f64,
    /// `no_change_by_step[t]`: the no-change part entering at step `t` (`t = 0 ..= T`, 0 at 0).
    pub no_change_by_step: Vec<f64>,
    /// Σ of the classes and the unclassified part.
    pub fault: f64,
    /// P(TE within T) by forward evolution, apart from the decomposition.
    pub total: f64,
    pub classes: Vec<ClassFigures>,
    /// The terms the classifier placed in no class.
    pub unclassified: ClassFigures,
    /// `by_label_step[L][k]`: the fault terms of label `L` at step `k`.
    pub by_label_step: Vec<Vec<f64>>,
    /// `exposure_by_label_step[L][k]`: the probability of a change by `L` during step `k`
    /// before the entry.
    pub exposure_by_label_step: Vec<Vec<f64>>,
}

impl Decomposition {
    /// `initial + no_change + fault − total`: 0 up to rounding.
    pub fn residual(&self) -> f64 {
        self.initial + self.no_change + self.fault - self.total
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecomposeError {
    #[error("the decomposition was cancelled")]
    Cancelled,
    #[error("the scenario has {count} Top Events; there is no event {event}")]
    NoSuchEvent { event: usize, count: usize },
    #[error(
        "the change labels were built for other component transitions ({labels} configurations; the chain has {chain}): build them from this chain"
    )]
    LabelsMismatch { labels: usize, chain: usize },
    #[error("the classifier returned class {class}; there are {count} classes")]
    NoSuchClass { class: usize, count: usize },
    #[error(
        "the decomposition over {steps} steps needs about {} ({entries} figures per step, one per live state and component change out of its configuration, and the delays of {classes} classes); {limit}, and the decomposition may take at most half of it: use a shorter mission time, fewer cells or fewer classes",
        human_bytes(*bytes)
    )]
    TooLarge {
        steps: usize,
        entries: usize,
        classes: usize,
        bytes: u64,
        limit: String,
    },
}

/// Where each live state's figures sit: per configuration, its live regions, the pairs
/// leaving it, and the offsets of its entries (live index × pair) in a row.
struct Layout {
    /// Per configuration, its live regions.
    live: Vec<Vec<RegionIndex>>,
    /// Per configuration, the offset of its first live state in the compact vectors.
    live_offset: Vec<usize>,
    /// Per configuration, the offset of its first entry in a row of cumulative figures.
    entry_offset: Vec<usize>,
    live_count: usize,
    entries: usize,
}

impl Layout {
    fn new(chain: &Chain<'_>, labels: &ChangeLabels) -> Self {
        let configs = labels.configs();
        let regions = chain.regions();
        let mut live = Vec::with_capacity(configs);
        let mut live_offset = Vec::with_capacity(configs);
        let mut entry_offset = Vec::with_capacity(configs);
        let (mut live_count, mut entries) = (0, 0);
        for c in 0..configs {
            let config = ConfigId(c as u32);
            let list: Vec<RegionIndex> = (0..regions as RegionIndex)
                .filter(|&r| chain.is_live(chain.state(r, config)))
                .collect();
            live_offset.push(live_count);
            entry_offset.push(entries);
            live_count += list.len();
            entries += list.len() * labels.leaving(config).len();
            live.push(list);
        }
        Self {
            live,
            live_offset,
            entry_offset,
            live_count,
            entries,
        }
    }
}

/// The bytes a decomposition over `mission_steps` steps into `classes` classes keeps, apart
/// from a few vectors of the chain's size: one row of entries per step, and each class's
/// delays.
pub fn decomposition_bytes(
    chain: &Chain<'_>,
    labels: &ChangeLabels,
    mission_steps: usize,
    classes: usize,
) -> u64 {
    let layout = Layout::new(chain, labels);
    kept_bytes(layout.entries, mission_steps, classes)
}

fn kept_bytes(entries: usize, steps: usize, classes: usize) -> u64 {
    let rows = (entries as u64).saturating_mul(steps as u64);
    let delays = (classes as u64 + 1).saturating_mul(steps as u64 + 1);
    rows.saturating_add(delays).saturating_mul(8)
}

/// Decomposes P(TE within T) of `request.event` from `request.initial` by the last component
/// change. `classify` places each fault term in one of `class_count` classes, or in none
/// (`None`: the unclassified part); it is called once per term with `π̃_k > 0`, steps in
/// increasing order. `cancel` is checked every step.
pub fn decompose<F>(
    chain: &Chain<'_>,
    request: &DecomposeRequest<'_>,
    labels: &ChangeLabels,
    class_count: usize,
    classify: F,
    cancel: Option<&AtomicBool>,
) -> Result<Decomposition, DecomposeError>
where
    F: Fn(FaultTerm) -> Option<usize> + Sync,
{
    let event = request.event;
    let t_steps = request.mission_steps;
    if event >= chain.top_events.len() {
        return Err(DecomposeError::NoSuchEvent {
            event,
            count: chain.top_events.len(),
        });
    }
    if !labels.describes(chain.transitions) {
        return Err(DecomposeError::LabelsMismatch {
            labels: labels.configs(),
            chain: chain.transitions.configs(),
        });
    }
    let cancelled = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let layout = Layout::new(chain, labels);
    let rows = cumulative_entries(chain, labels, &layout, request, class_count, cancel)?;
    let mut sweep = Sweep::new(labels.len(), class_count, t_steps, layout.entries);
    let mut p = chain.distribution(request.initial);
    let initial = in_event(chain, &p, event);
    let mut next = vec![0.0; p.len()];
    let entries = layout.entries;
    for k in 0..t_steps {
        if cancelled() {
            return Err(DecomposeError::Cancelled);
        }
        // Row `T − k − 1`: the figures of a change at step k (remaining horizon T − k − 1).
        let m = t_steps - k - 1;
        let row = &rows.cumulative[m * entries..(m + 1) * entries];
        let before = (m > 0).then(|| &rows.cumulative[(m - 1) * entries..m * entries]);
        for (c, live) in layout.live.iter().enumerate() {
            let config = ConfigId(c as u32);
            let leaving = labels.leaving(config);
            if leaving.is_empty() {
                continue;
            }
            let base = layout.entry_offset[c];
            for (i, &r) in live.iter().enumerate() {
                let state = chain.state(r, config);
                let mass = p[state];
                for (q, pair) in leaving.iter().enumerate() {
                    let e = base + i * leaving.len() + q;
                    if mass > 0.0 {
                        let class = match classify(FaultTerm {
                            state,
                            step: k,
                            label: pair.label,
                        }) {
                            Some(class) if class >= class_count => {
                                return Err(DecomposeError::NoSuchClass {
                                    class,
                                    count: class_count,
                                });
                            }
                            Some(class) => class,
                            None => class_count,
                        };
                        sweep.add(e, k, class, pair, mass, row[e], &rows.cumulative);
                    }
                    let delay_bin = row[e] - before.map_or(0.0, |b| b[e]);
                    sweep.partial(e, k, delay_bin);
                }
            }
        }
        chain.forward_step(&p, &mut next);
        std::mem::swap(&mut p, &mut next);
    }
    let total = in_event(chain, &p, event);
    let Sweep {
        classes,
        by_label_step,
        exposure_by_label_step,
        ..
    } = sweep;
    let mut classes = classes;
    let unclassified = classes.pop().expect("the unclassified bin");
    let fault = classes.iter().map(|c| c.probability).sum::<f64>() + unclassified.probability;
    let no_change = rows.no_change_by_step.iter().sum();
    Ok(Decomposition {
        mission_steps: t_steps,
        initial,
        no_change,
        no_change_by_step: rows.no_change_by_step,
        fault,
        total,
        classes,
        unclassified,
        by_label_step,
        exposure_by_label_step,
    })
}

/// What the backward pass keeps: `cumulative[m · entries + e]` = `Σ_{j ≤ m} E_{j,L}(x)` of entry
/// `e` (state `x`, pair with label `L`), and the no-change part by entry step.
struct Rows {
    cumulative: Vec<f64>,
    no_change_by_step: Vec<f64>,
}

/// States per parallel task of the backward pass.
const CHUNK: usize = 1024;

/// The backward pass, after checking the memory of the whole decomposition.
fn cumulative_entries(
    chain: &Chain<'_>,
    labels: &ChangeLabels,
    layout: &Layout,
    request: &DecomposeRequest<'_>,
    class_count: usize,
    cancel: Option<&AtomicBool>,
) -> Result<Rows, DecomposeError> {
    let (event, t_steps) = (request.event, request.mission_steps);
    let entries = layout.entries;
    let bytes = kept_bytes(entries, t_steps, class_count);
    let too_large = |limit: String| DecomposeError::TooLarge {
        steps: t_steps,
        entries,
        classes: class_count,
        bytes,
        limit,
    };
    if let Some(limit) = memory_limit()
        && bytes > limit.bytes / 2
    {
        return Err(too_large(limit.describe()));
    }
    let length = entries
        .checked_mul(t_steps)
        .filter(|_| (class_count + 1).checked_mul(t_steps + 1).is_some())
        .ok_or_else(|| too_large("it cannot be indexed".into()))?;
    let mut cumulative: Vec<f64> = Vec::new();
    cumulative
        .try_reserve_exact(length)
        .map_err(|_| too_large("the allocation failed".into()))?;
    cumulative.resize(length, 0.0);
    let p0 = chain.distribution(request.initial);
    let mut no_change_by_step = vec![0.0; t_steps + 1];
    let mut f = chain.indicator(event);
    let mut f_next = vec![0.0; layout.live_count];
    for j in 0..t_steps {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(DecomposeError::Cancelled);
        }
        let (done, rest) = cumulative.split_at_mut(j * entries);
        let before = (j > 0).then(|| &done[(j - 1) * entries..]);
        let row = &mut rest[..entries];
        // One task per chunk of a configuration's live states: the same-configuration
        // product into f_next, and each leaving pair's product added to the row before.
        let mut tasks = Vec::new();
        let (mut row_rest, mut f_rest) = (row, &mut f_next[..]);
        for (c, live) in layout.live.iter().enumerate() {
            let pairs = labels.leaving(ConfigId(c as u32)).len();
            let mut start = 0;
            while start < live.len() {
                let n = CHUNK.min(live.len() - start);
                let (rc, rr) = std::mem::take(&mut row_rest).split_at_mut(n * pairs);
                let (fc, fr) = std::mem::take(&mut f_rest).split_at_mut(n);
                tasks.push((c, start, rc, fc));
                row_rest = rr;
                f_rest = fr;
                start += n;
            }
        }
        let f_ref = &f;
        tasks.into_par_iter().for_each(|(c, start, row_c, f_c)| {
            let config = ConfigId(c as u32);
            let leaving = labels.leaving(config);
            let pairs = leaving.len();
            let stay = chain.transitions.probability(config, config);
            let base = layout.entry_offset[c] + start * pairs;
            for (i, slot) in f_c.iter_mut().enumerate() {
                let r = layout.live[c][start + i];
                let row = chain.map.row(r, config);
                // Σ_t q(t | x) f_j(t) over the targets under configuration `to`.
                let gather = |to: ConfigId, h: f64| -> f64 {
                    let v = &f_ref[to.0 as usize * chain.regions()..];
                    row.entries()
                        .map(|(t, count)| chain.q(count, h) * v[t as usize])
                        .sum()
                };
                *slot = if stay > 0.0 {
                    gather(config, stay)
                } else {
                    0.0
                };
                for (q, pair) in leaving.iter().enumerate() {
                    let k = i * pairs + q;
                    let earlier = before.map_or(0.0, |b| b[base + k]);
                    row_c[k] = earlier + gather(pair.to, pair.probability);
                }
            }
        });
        // f_{j+1} over every state: 0 outside live states.
        f.iter_mut().for_each(|x| *x = 0.0);
        let mut entered = 0.0;
        for (c, live) in layout.live.iter().enumerate() {
            let config = ConfigId(c as u32);
            let offset = layout.live_offset[c];
            for (i, &r) in live.iter().enumerate() {
                let s = chain.state(r, config);
                f[s] = f_next[offset + i];
                entered += p0[s] * f[s];
            }
        }
        no_change_by_step[j + 1] = entered;
    }
    Ok(Rows {
        cumulative,
        no_change_by_step,
    })
}

/// The forward sweep's sums. Per entry it keeps the class of its current *run* of steps (the
/// steps since its class last changed) and the mass `Σ π̃_k(x)` of the run so far. A class's
/// delay `d` from a run `[a, b]` is `E_{d−1}(x) Σ_{k=a}^{min(b, T−d)} π̃_k(x)`: for
/// `d > T − b` the sum stops inside the run, at `k = T − d`, and is added at step `k` with the
/// run's mass so far (`partial`); for `d ≤ T − b − 1` it is the whole run, added when the run
/// ends (`close`).
struct Sweep {
    t_steps: usize,
    /// One per class, the unclassified last.
    classes: Vec<ClassFigures>,
    by_label_step: Vec<Vec<f64>>,
    exposure_by_label_step: Vec<Vec<f64>>,
    run_class: Vec<u32>,
    run_mass: Vec<f64>,
    entries: usize,
}

const NO_RUN: u32 = u32::MAX;

impl Sweep {
    fn new(labels: usize, class_count: usize, t_steps: usize, entries: usize) -> Self {
        let empty = ClassFigures {
            probability: 0.0,
            exposure: 0.0,
            delay: vec![0.0; t_steps + 1],
        };
        Self {
            t_steps,
            classes: vec![empty; class_count + 1],
            by_label_step: vec![vec![0.0; t_steps]; labels],
            exposure_by_label_step: vec![vec![0.0; t_steps]; labels],
            run_class: vec![NO_RUN; entries],
            run_mass: vec![0.0; entries],
            entries,
        }
    }

    /// The term of entry `e` at step `k` in `class`, with mass `π̃_k(x)` and the cumulative
    /// `Σ_{j ≤ T−k−1} E_j(x)`.
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        e: usize,
        k: usize,
        class: usize,
        pair: &Leaving,
        mass: f64,
        cumulative: f64,
        rows: &[f64],
    ) {
        let run = self.run_class[e];
        if run != class as u32 {
            if run != NO_RUN {
                self.close(e, run as usize, k, rows);
            }
            self.run_class[e] = class as u32;
            self.run_mass[e] = 0.0;
        }
        self.run_mass[e] += mass;
        let figures = &mut self.classes[class];
        figures.probability += mass * cumulative;
        figures.exposure += mass * pair.probability;
        self.by_label_step[pair.label][k] += mass * cumulative;
        self.exposure_by_label_step[pair.label][k] += mass * pair.probability;
    }

    /// The delay `T − k` of entry `e`'s run at step `k`: `E_{T−k−1}(x)` is `delay_bin`.
    fn partial(&mut self, e: usize, k: usize, delay_bin: f64) {
        let run = self.run_class[e];
        if run == NO_RUN {
            return;
        }
        self.classes[run as usize].delay[self.t_steps - k] += self.run_mass[e] * delay_bin;
    }

    /// Entry `e`'s run in `class` ended at step `k − 1`: its whole mass goes to the delays
    /// `d = 1 ..= T − k`.
    fn close(&mut self, e: usize, class: usize, k: usize, rows: &[f64]) {
        let mass = self.run_mass[e];
        let entries = self.entries;
        let delay = &mut self.classes[class].delay;
        let mut earlier = 0.0;
        for d in 1..=self.t_steps - k {
            let now = rows[(d - 1) * entries + e];
            delay[d] += mass * (now - earlier);
            earlier = now;
        }
    }
}

/// Probability in Top Event `event`.
fn in_event(chain: &Chain<'_>, p: &[f64], event: usize) -> f64 {
    p.iter()
        .enumerate()
        .filter(|&(s, _)| chain.in_top_event(s, event))
        .map(|(_, x)| x)
        .sum()
}

/// `R_0 … R_m` of configuration `config` by region index: the probability of entering Top
/// Event `event` within that many steps with no component change, from each region of the
/// map's table under `config` (1 in the event, 0 on sinks, other events and unsimulated
/// regions).
pub fn fatality_horizons(
    chain: &Chain<'_>,
    event: usize,
    config: ConfigId,
    m: usize,
) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity(m + 1);
    entry_without_change_steps(chain, event, config, m, |r| out.push(r.to_vec()));
    out
}

/// The fatality map `R_m(·, config)` by region index (semantics §11).
pub fn fatality(chain: &Chain<'_>, event: usize, config: ConfigId, m: usize) -> Vec<f64> {
    let mut last = Vec::new();
    entry_without_change_steps(chain, event, config, m, |r| {
        if last.is_empty() {
            last = r.to_vec();
        } else {
            last.copy_from_slice(r);
        }
    });
    last
}

/// `R_m` over every chain state.
pub fn entry_without_change(chain: &Chain<'_>, event: usize, m: usize) -> Vec<f64> {
    let regions = chain.regions();
    let mut out = vec![0.0; chain.state_count()];
    for c in 0..chain.transitions.configs() {
        let r = fatality(chain, event, ConfigId(c as u32), m);
        out[c * regions..(c + 1) * regions].copy_from_slice(&r);
    }
    out
}

/// Calls `visit` with `R_0, R_1, …, R_m` of `config`.
fn entry_without_change_steps(
    chain: &Chain<'_>,
    event: usize,
    config: ConfigId,
    m: usize,
    mut visit: impl FnMut(&[f64]),
) {
    let regions = chain.regions();
    let base = config.0 as usize * regions;
    let mut f: Vec<f64> = (0..regions)
        .map(|r| f64::from(u8::from(chain.in_top_event(base + r, event))))
        .collect();
    let mut r_sum = f.clone();
    visit(&r_sum);
    let stay = chain.transitions.probability(config, config);
    let mut next = vec![0.0; regions];
    for _ in 0..m {
        next.par_iter_mut().enumerate().for_each(|(r, slot)| {
            *slot = if stay > 0.0 && chain.is_live(base + r) {
                chain
                    .map
                    .row(r as RegionIndex, config)
                    .entries()
                    .map(|(t, count)| chain.q(count, stay) * f[t as usize])
                    .sum()
            } else {
                0.0
            };
        });
        std::mem::swap(&mut f, &mut next);
        for (s, x) in r_sum.iter_mut().zip(&f) {
            *s += x;
        }
        visit(&r_sum);
    }
}
