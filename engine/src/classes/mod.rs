//! Scenario classes (semantics §11): P(TE within T) split exactly by the last component change
//! (`decompose`), its fault terms gathered into classes a safety engineer reads — the change
//! (`Brake State: Normal → Major Brake Fault`), a window of the change's time, and the region
//! of the state at the change (a bin of each binned variable, and the controller's regime at
//! the cell's centre) — each with its probability, share, conditional fatality and delay from
//! the change to the entry, and its heaviest member sequences (`bpa::members`).
//!
//! Classes partition the fault part exactly; the member sequences are the class's examples: on
//! fine cells a class's probability spreads over more sequences than anyone can list, and the
//! report says how much of it the listed ones hold.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};

mod members;
pub use members::{ClassSearch, ClassTarget, FoundMember, Occupancy, heaviest};

use crate::decompose::{
    ChangeLabels, ClassFigures, DecomposeError, DecomposeRequest, Decomposition, FaultTerm,
    decompose, fatality,
};
use crate::markov::Chain;
use crate::model::{Bins, ClassSettings, Model};
use crate::space::{ConfigId, RegionKind};

/// A binned variable: its index and the bins' edges (a centre below the first edge, or at or
/// above the last, falls in a bin of its own beyond them).
#[derive(Debug, Clone, PartialEq)]
pub struct VariableBins {
    pub variable: usize,
    pub edges: Vec<f64>,
}

impl VariableBins {
    /// The bin of a value: 0 below the first edge, `i` in `[edges[i−1], edges[i])`, and
    /// `edges.len()` at or above the last.
    pub fn bin(&self, x: f64) -> usize {
        self.edges.partition_point(|&e| e <= x)
    }
}

/// How fault terms are gathered, resolved for one chain: the window of the change's time, the
/// bins of the state at the change, and whether the regime counts.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassSpec {
    /// The width of a window, in seconds.
    pub window_seconds: f64,
    /// The time step, in seconds.
    pub dt: f64,
    pub bins: Vec<VariableBins>,
    pub regimes: bool,
}

impl ClassSpec {
    /// The window of step `k`: windows of `window_seconds` from the mission's start, a step
    /// belonging to the one its start time `k·dt` lies in.
    pub fn window_of(&self, k: usize) -> usize {
        (k as f64 * self.dt / self.window_seconds + 1e-9).floor() as usize
    }

    /// The settings of a scenario resolved on its chain. What the scenario leaves out: windows
    /// of a round width near a twelfth of the mission (1, 2 or 5 times a power of ten in the
    /// scenario's time unit); bins of every variable with more than one cell, four equal bins
    /// of round width over the cells from which a change can still lead into the Top Event
    /// within the mission (where some configuration's fatality `R_T` is above 0); the regimes
    /// on.
    pub fn resolve(
        model: &Model,
        chain: &Chain<'_>,
        event: usize,
        mission_steps: usize,
        settings: &ClassSettings,
    ) -> Self {
        let dt = model.dt;
        let unit = model.time_unit.seconds();
        let window_seconds = match settings.window_steps {
            Some(n) => n as f64 * dt,
            None => round_width(mission_steps as f64 * dt / 12.0 / unit).max(dt / unit) * unit,
        };
        let space = &model.space;
        let bins = match &settings.bins {
            Some(given) => given
                .iter()
                .map(|(l, b)| {
                    let v = &space.variables[*l];
                    let edges = match b {
                        Bins::Edges(e) => e.clone(),
                        Bins::Count(n) => equal_edges(v.lower, v.upper, *n),
                    };
                    VariableBins {
                        variable: *l,
                        edges,
                    }
                })
                .collect(),
            None => default_bins(model, chain, event, mission_steps),
        };
        ClassSpec {
            window_seconds,
            dt,
            bins,
            regimes: settings.regimes,
        }
    }
}

/// `n` equal bins over `[lo, hi)`: the `n − 1` inner edges and the two ends.
fn equal_edges(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect()
}

/// The round width (1, 2 or 5 times a power of ten) nearest to `x` on a log scale.
fn round_width(x: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return 1.0;
    }
    let decade = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .min_by(|a, b| (a.ln() - x.ln()).abs().total_cmp(&(b.ln() - x.ln()).abs()))
        .unwrap_or(decade)
}

/// Four bins of round width over the centres of the cells from which some change can still
/// lead into the event, per variable with more than one cell.
fn default_bins(
    model: &Model,
    chain: &Chain<'_>,
    event: usize,
    mission_steps: usize,
) -> Vec<VariableBins> {
    let space = &model.space;
    let n_vars = space.variables.len();
    let mut lo = vec![f64::INFINITY; n_vars];
    let mut hi = vec![f64::NEG_INFINITY; n_vars];
    let mut partitions = vec![0u32; n_vars];
    let mut modes = vec![0u32; space.modes.len()];
    for c in 0..chain.map.configs() {
        let r = fatality(chain, event, ConfigId(c as u32), mission_steps);
        for (s, &value) in r.iter().enumerate() {
            if value <= 0.0 || !chain.is_live(s) {
                continue;
            }
            let cell = chain.cell(s);
            if space.region_kind(cell.region) != RegionKind::Regular {
                continue;
            }
            space.decode_region(cell.region, &mut partitions, &mut modes);
            for (l, v) in space.variables.iter().enumerate() {
                let (a, b) = v.range(partitions[l]);
                lo[l] = lo[l].min(a);
                hi[l] = hi[l].max(b);
            }
        }
    }
    space
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.cells > 1)
        .map(|(l, v)| {
            let (a, b) = if lo[l] < hi[l] {
                (lo[l], hi[l])
            } else {
                (v.lower, v.upper)
            };
            let width = round_up_width((b - a) / 4.0);
            let start = (a / width).floor() * width;
            let mut edges = vec![start];
            while *edges.last().unwrap() < b - 1e-9 * width && edges.len() <= 8 {
                let next = start + width * edges.len() as f64;
                edges.push(next);
            }
            VariableBins { variable: l, edges }
        })
        .collect()
}

/// The round width (1, 2, 2.5 or 5 times a power of ten) at or above `x`.
fn round_up_width(x: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return 1.0;
    }
    let decade = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|&w| w >= x * (1.0 - 1e-12))
        .unwrap_or(10.0 * decade)
}

/// Where a class's changes happen: a bin of each binned variable and the regime.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RegionKey {
    pub bins: Vec<u32>,
    pub regime: Option<String>,
}

/// One scenario class.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioClass {
    /// The change label (into `ClassReport::labels`).
    pub label: usize,
    /// The window, by index, and its time range in seconds.
    pub window: usize,
    pub window_range: (f64, f64),
    /// The region, by index into `ClassReport::regions`.
    pub region: usize,
    pub figures: ClassFigures,
    /// `probability / P(TE within T)`.
    pub share: f64,
    pub members: ClassMembers,
}

impl ScenarioClass {
    pub fn probability(&self) -> f64 {
        self.figures.probability
    }
}

/// A class's heaviest member sequences.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ClassMembers {
    /// In decreasing weight within the class.
    pub listed: Vec<FoundMember>,
    /// The share of the class's probability they hold.
    pub listed_share: f64,
    /// How many of the heaviest sequences hold 99 % of the class: exact when the listed ones
    /// reach it, else a lower bound (every other member weighs at most the last listed one).
    pub for_99: Count,
    /// The search stopped at its budget before it had them all.
    pub incomplete: bool,
}

/// A count that is exact or a lower bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Count {
    Exact(u64),
    AtLeast(u64),
}

impl Default for Count {
    fn default() -> Self {
        Count::Exact(0)
    }
}

/// What the member search looks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemberSettings {
    /// Sequences listed per class.
    pub per_class: usize,
    /// Classes searched, the most probable first.
    pub classes: usize,
    /// Partial paths a class's search may take off its queue.
    pub budget: u64,
}

impl Default for MemberSettings {
    fn default() -> Self {
        Self {
            per_class: 10,
            classes: 20,
            budget: 10_000_000,
        }
    }
}

/// The classes of one analysis.
#[derive(Debug, Clone)]
pub struct ClassReport {
    pub spec: ClassSpec,
    pub labels: ChangeLabels,
    pub regions: Vec<RegionKey>,
    pub event: usize,
    pub mission_steps: usize,
    pub decomposition: Decomposition,
    /// Every class with a positive probability, in decreasing probability.
    pub classes: Vec<ScenarioClass>,
    /// Whether the member sequences were looked for (for the first `MemberSettings::classes`).
    pub members_searched: usize,
    /// The region of every chain state (by index into `regions`).
    region_of_state: Vec<Option<usize>>,
    /// The windows over the mission.
    windows: usize,
    /// `listed[i]`: the position in `classes` of the decomposition's class `i`, or `usize::MAX`
    /// for a class of probability 0.
    listed: Vec<usize>,
}

impl ClassReport {
    /// The decomposition's class of a fault term: the classifier the classes were made with,
    /// for a confirmation by the continuous system (`confirm::classes`), which must credit its
    /// runs with the same one.
    pub fn classify(&self, t: FaultTerm) -> Option<usize> {
        let region = (*self.region_of_state.get(t.state)?)?;
        let window = self.spec.window_of(t.step).min(self.windows - 1);
        Some((t.label * self.windows + window) * self.regions.len() + region)
    }

    /// The group of the decomposition's class `i`: the classes of the same label in the same
    /// window (their changes carry alike weights in a confirmation's runs).
    pub fn group_of(&self, i: usize) -> usize {
        i / self.regions.len().max(1)
    }

    /// The position in `classes` of the decomposition's class `i` (`None`: probability 0).
    pub fn position(&self, i: usize) -> Option<usize> {
        self.listed.get(i).copied().filter(|&p| p != usize::MAX)
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClassError {
    #[error("{0}")]
    Decompose(#[from] DecomposeError),
    #[error("the scenario classes were cancelled")]
    Cancelled,
    #[error(
        "the member sequences need the occupancy of every state at every step, about {0} here, more than this process may use; list fewer steps (a shorter mission) or no sequences"
    )]
    TooLarge(String),
}

/// The scenario classes of `model` on `chain` for Top Event `event` within `mission_steps`,
/// with up to `members.per_class` member sequences each when `members` is given.
pub fn classes(
    model: &Model,
    chain: &Chain<'_>,
    event: usize,
    mission_steps: usize,
    spec: &ClassSpec,
    member_settings: Option<MemberSettings>,
    cancel: Option<&AtomicBool>,
) -> Result<ClassReport, ClassError> {
    let labels = ChangeLabels::of(chain);
    let (region_of_state, regions) = regions(model, chain, spec);
    let windows = spec.window_of(mission_steps.max(1)) + 1;
    let class_count = labels.len() * windows * regions.len().max(1);
    let index = |label: usize, window: usize, region: usize| {
        (label * windows + window) * regions.len() + region
    };
    let classify = |t: FaultTerm| -> Option<usize> {
        let region = region_of_state[t.state]?;
        Some(index(
            t.label,
            spec.window_of(t.step).min(windows - 1),
            region,
        ))
    };
    let request = DecomposeRequest {
        initial: &model.initial,
        event,
        mission_steps,
    };
    let d = decompose(chain, &request, &labels, class_count, classify, cancel)?;
    let total = d.total;
    let mut list: Vec<ScenarioClass> = Vec::new();
    for label in 0..labels.len() {
        for window in 0..windows {
            for region in 0..regions.len() {
                let i = index(label, window, region);
                let figures = &d.classes[i];
                if figures.probability <= 0.0 {
                    continue;
                }
                list.push(ScenarioClass {
                    label,
                    window,
                    window_range: (
                        window as f64 * spec.window_seconds,
                        ((window + 1) as f64 * spec.window_seconds)
                            .min(mission_steps as f64 * spec.dt),
                    ),
                    region,
                    figures: figures.clone(),
                    share: if total > 0.0 {
                        figures.probability / total
                    } else {
                        0.0
                    },
                    members: ClassMembers::default(),
                });
            }
        }
    }
    list.sort_by(|a, b| {
        b.probability()
            .total_cmp(&a.probability())
            .then(a.label.cmp(&b.label))
            .then(a.window.cmp(&b.window))
            .then(a.region.cmp(&b.region))
    });
    let mut positions = vec![usize::MAX; class_count];
    for (p, c) in list.iter().enumerate() {
        positions[index(c.label, c.window, c.region)] = p;
    }
    let mut members_searched = 0;
    if let Some(settings) = member_settings
        && settings.per_class > 0
        && settings.classes > 0
    {
        let bytes = Occupancy::bytes(chain, mission_steps);
        if let Some(limit) = crate::resources::memory_limit()
            && bytes > limit.bytes / 4
        {
            return Err(ClassError::TooLarge(crate::resources::human_bytes(bytes)));
        }
        let occupancy = Occupancy::new(chain, &model.initial, &labels, mission_steps);
        for class in list.iter_mut().take(settings.classes) {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return Err(ClassError::Cancelled);
            }
            let steps = steps_of_window(spec, class.window, mission_steps);
            let region = class.region;
            let in_region = |s: usize| region_of_state[s] == Some(region);
            let target = ClassTarget {
                label: class.label,
                first_step: steps.0,
                last_step: steps.1,
                in_region: &in_region,
            };
            let found = heaviest(
                chain,
                &labels,
                &occupancy,
                event,
                mission_steps,
                &target,
                settings.per_class,
                settings.budget,
            );
            class.members = class_members(class.probability(), found);
            members_searched += 1;
        }
    }
    Ok(ClassReport {
        spec: spec.clone(),
        labels,
        regions,
        event,
        mission_steps,
        decomposition: d,
        classes: list,
        members_searched,
        region_of_state,
        windows,
        listed: positions,
    })
}

/// The region of every live regular state (by index into the regions found), and the regions.
fn regions(
    model: &Model,
    chain: &Chain<'_>,
    spec: &ClassSpec,
) -> (Vec<Option<usize>>, Vec<RegionKey>) {
    let space = &model.space;
    let mut partitions = vec![0u32; space.variables.len()];
    let mut modes = vec![0u32; space.modes.len()];
    let mut components = vec![0u32; space.components.len()];
    let mut found: HashMap<RegionKey, usize> = HashMap::new();
    let mut regions: Vec<RegionKey> = Vec::new();
    let mut out = vec![None; chain.state_count()];
    for (s, slot) in out.iter_mut().enumerate() {
        if !chain.is_live(s) {
            continue;
        }
        let cell = chain.cell(s);
        if space.region_kind(cell.region) != RegionKind::Regular {
            continue;
        }
        space.decode_region(cell.region, &mut partitions, &mut modes);
        let centre = space.centre(&partitions);
        let bins = spec
            .bins
            .iter()
            .map(|b| b.bin(centre[b.variable]) as u32)
            .collect();
        let regime = if spec.regimes {
            space.decode_config(cell.config, &mut components);
            model
                .system
                .regime(&centre, &modes, &components)
                .or_else(|| {
                    (!space.modes.is_empty()).then(|| {
                        space
                            .modes
                            .iter()
                            .zip(&modes)
                            .map(|(m, &v)| m.values[v as usize].clone())
                            .collect::<Vec<_>>()
                            .join(", ")
                    })
                })
        } else {
            None
        };
        let key = RegionKey { bins, regime };
        let n = regions.len();
        let i = *found.entry(key.clone()).or_insert_with(|| {
            regions.push(key);
            n
        });
        *slot = Some(i);
    }
    (out, regions)
}

/// The steps `k` of window `w` (inclusive), within the mission.
fn steps_of_window(spec: &ClassSpec, w: usize, mission_steps: usize) -> (usize, usize) {
    let first = (0..mission_steps)
        .find(|&k| spec.window_of(k) == w)
        .unwrap_or(mission_steps);
    let last = (first..mission_steps)
        .take_while(|&k| spec.window_of(k) == w)
        .last()
        .unwrap_or(first);
    (first, last)
}

/// A class's listed members with the share they hold and how many 99 % would take.
fn class_members(probability: f64, found: ClassSearch) -> ClassMembers {
    let listed_weight: f64 = found.members.iter().map(|m| m.weight).sum();
    let mut cumulative = 0.0;
    let mut for_99 = None;
    for (n, m) in found.members.iter().enumerate() {
        cumulative += m.weight;
        if cumulative >= 0.99 * probability {
            for_99 = Some(Count::Exact(n as u64 + 1));
            break;
        }
    }
    let for_99 = for_99.unwrap_or_else(|| match found.members.last() {
        // Every member not listed weighs at most the last listed one.
        Some(last) if last.weight > 0.0 => {
            let missing = (0.99 * probability - listed_weight).max(0.0);
            Count::AtLeast(found.members.len() as u64 + (missing / last.weight).ceil() as u64)
        }
        _ => Count::AtLeast(found.members.len() as u64),
    });
    ClassMembers {
        listed_share: if probability > 0.0 {
            listed_weight / probability
        } else {
            0.0
        },
        listed: found.members,
        for_99,
        incomplete: found.stopped,
    }
}
