//! Results for people and scripts: BPA sequences decoded into value ranges, component states,
//! times and events in words, with their weights from the initial state and `q = h × g` step by
//! step, rendered as text, JSON, CSV or Graphviz DOT; forward evolution as text, JSON or CSV.
//! The TUI shows the same decoded views.

pub mod check;
pub mod classes;
pub mod csv;
pub mod dot;
pub mod fatality;
pub mod forward;
pub mod json;
pub mod map;
pub mod simulate;
pub mod text;

pub use crate::format::{fmt_number, fmt_probability, fmt_time};

use crate::bpa::{ROOT, Tree};
use crate::confirm::ConfirmResult;
use crate::importance::ImportanceTable;
use crate::markov::Chain;
use crate::space::{Cell, CellSpace, RegionKind};
use crate::uncertainty::Uncertainty;
use crate::weight::Weights;

/// A variable's range in a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeView {
    pub name: String,
    pub label: String,
    pub unit: String,
    pub lo: f64,
    pub hi: f64,
}

/// One cell of a sequence, decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct StepView {
    pub cell: Cell,
    /// The paper's 1-based vector.
    pub vector: Vec<u64>,
    pub vector_text: String,
    /// Probability of the next step (into the Top Event for the last one).
    pub step_probability: f64,
    pub ranges: Vec<RangeView>,
    /// `(component name, state name)`.
    pub components: Vec<(String, String)>,
    /// `(mode name, value name)`.
    pub modes: Vec<(String, String)>,
    /// The step's `q = h × g` (left empty by `step_view`; `sequence` fills it in).
    pub split: Vec<StepSplit>,
}

/// One term of a step's `q = Σ h × g`: the next cell (or, for the step into the lumped Top
/// Event, each cell of the event it can enter), the sample points of this cell that land in
/// its region, and the component transition into its configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct StepSplit {
    pub to: Vec<u64>,
    /// Sample points that land in the target's region, of `of`: `g = points / of`.
    pub points: u32,
    pub of: u32,
    pub h: f64,
}

/// A component's change of state between two cells of a sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct EventView {
    /// "Minor Brake Fault", or "P1 stuck on" when another component has a state of that name.
    pub phrase: String,
    pub component: String,
    pub from: String,
    pub to: String,
    /// The cell (`k`) that is the first in the new state: the change happens at `t = k·dt`
    /// after the sequence's start, between steps `k` and `k + 1`.
    pub k: usize,
    /// `k·dt` in the scenario's unit of time.
    pub time: f64,
}

impl EventView {
    /// "Minor Brake Fault at t = 0.6667 s (between steps 1 and 2); step 2 is simulated with it".
    pub fn words(&self, unit: &str) -> String {
        format!(
            "{} at t = {} {unit} (between steps {} and {}); step {} is simulated with it",
            self.phrase,
            fmt_time(self.time),
            self.k,
            self.k + 1,
            self.k + 1
        )
    }
}

/// How sequences are ranked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rank {
    /// By weight: the probability of entering the Top Event through the sequence within the
    /// mission time, from the initial state.
    Weight,
    /// By path probability: the probability of following the sequence given a start in its
    /// first cell.
    Path,
}

impl Rank {
    pub fn name(self) -> &'static str {
        match self {
            Rank::Weight => "weight",
            Rank::Path => "path",
        }
    }
}

/// Which sequences a report lists (every one by default).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SequenceFilter {
    /// Only sequences with a component change between their cells.
    pub with_events: bool,
    /// Only sequences whose first cell has these component states: `(component, state)`,
    /// 0-based.
    pub start_config: Vec<(usize, u32)>,
}

impl SequenceFilter {
    pub fn is_empty(&self) -> bool {
        !self.with_events && self.start_config.is_empty()
    }

    /// Whether the sequence that starts at `node` is listed.
    pub fn accepts(&self, chain: &Chain<'_>, tree: &Tree, node: u32) -> bool {
        let space = chain.map.space();
        let path = tree.path(node);
        let config = |i: u32| chain.cell(tree.nodes[i as usize].state as usize).config;
        if self.with_events && !path.windows(2).any(|w| config(w[0]) != config(w[1])) {
            return false;
        }
        let states = space.config_states(config(node));
        self.start_config
            .iter()
            .all(|&(m, state)| states[m] == state)
    }
}

/// A ranked sequence: start in the first cell, follow the steps, enter the Top Event.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceView {
    pub rank: usize,
    pub node: u32,
    pub path_probability: f64,
    /// The probability of entering the Top Event through this sequence within the mission
    /// time, from the initial state (semantics §8).
    pub weight: f64,
    pub steps: Vec<StepView>,
    /// Component changes between consecutive cells.
    pub events: Vec<EventView>,
}

/// Decodes a cell into a step view.
pub fn step_view(space: &CellSpace, cell: Cell, step_probability: f64) -> StepView {
    let d = space.describe(cell);
    let ranges = if d.kind == RegionKind::Regular {
        space
            .variables
            .iter()
            .zip(&d.partitions)
            .map(|(v, &j)| {
                let (lo, hi) = v.range(j);
                RangeView {
                    name: v.name.clone(),
                    label: v.label.clone(),
                    unit: v.unit.clone(),
                    lo,
                    hi,
                }
            })
            .collect()
    } else {
        Vec::new()
    };
    StepView {
        cell,
        vector: d.one_based(),
        vector_text: space.vector(cell).to_string(),
        step_probability,
        ranges,
        components: space
            .components
            .iter()
            .zip(&d.components)
            .map(|(c, &s)| (c.name.clone(), c.values[s as usize].clone()))
            .collect(),
        modes: space
            .modes
            .iter()
            .zip(&d.modes)
            .map(|(m, &v)| (m.name.clone(), m.values[v as usize].clone()))
            .collect(),
        split: Vec::new(),
    }
}

/// The terms of `q(to | from)`; `to = None` for the step into Top Event `event`, whose every
/// cell is a term.
pub fn step_split(
    chain: &Chain<'_>,
    from: usize,
    to: Option<usize>,
    event: usize,
) -> Vec<StepSplit> {
    let space = chain.map.space();
    let (region, config) = chain.split(from);
    let row = chain.map.row(region, config);
    let of = chain.map.samples_per_cell();
    let mut out = Vec::new();
    for step in chain.transitions.successors(config) {
        for (target, points) in row.entries() {
            let s = chain.state(target, step.config);
            let wanted = match to {
                Some(t) => s == t,
                None => chain.in_top_event(s, event),
            };
            if wanted {
                out.push(StepSplit {
                    to: space.describe(chain.cell(s)).one_based(),
                    points,
                    of,
                    h: step.probability,
                });
            }
        }
    }
    out
}

/// The sequence that starts at a node of the tree, with its weight, its steps' `q = h × g`
/// and its events timed in steps of `dt` (in the scenario's unit).
pub fn sequence(
    chain: &Chain<'_>,
    tree: &Tree,
    weights: &Weights,
    dt: f64,
    node: u32,
    rank: usize,
) -> SequenceView {
    let space = chain.map.space();
    let path = tree.path(node);
    let mut steps: Vec<StepView> = path
        .iter()
        .map(|&i| {
            let n = &tree.nodes[i as usize];
            step_view(space, chain.cell(n.state as usize), n.step_probability)
        })
        .collect();
    for (k, &i) in path.iter().enumerate() {
        let n = &tree.nodes[i as usize];
        let next = path
            .get(k + 1)
            .map(|&j| tree.nodes[j as usize].state as usize);
        steps[k].split = step_split(chain, n.state as usize, next, tree.params.event);
    }
    let events = component_events(space, &steps, dt);
    SequenceView {
        rank,
        node,
        path_probability: tree.nodes[node as usize].path_probability,
        weight: weights.node[node as usize],
        steps,
        events,
    }
}

/// Component state changes between consecutive cells, timed: the change into cell `k` happens
/// at `t = k·dt` after the sequence's start. A state name is used alone when no other
/// component has a state of that name ("Minor Brake Fault"); otherwise the component is named
/// too ("P1 stuck on").
pub fn component_events(space: &CellSpace, steps: &[StepView], dt: f64) -> Vec<EventView> {
    let mut out = Vec::new();
    for (i, pair) in steps.windows(2).enumerate() {
        let before = space.config_states(pair[0].cell.config);
        let after = space.config_states(pair[1].cell.config);
        for (m, (&a, &b)) in before.iter().zip(&after).enumerate() {
            if a != b {
                let c = &space.components[m];
                out.push(EventView {
                    phrase: state_phrase(space, m, b),
                    component: c.name.clone(),
                    from: c.values[a as usize].clone(),
                    to: c.values[b as usize].clone(),
                    k: i + 1,
                    time: (i + 1) as f64 * dt,
                });
            }
        }
    }
    out
}

fn state_phrase(space: &CellSpace, component: usize, state: u32) -> String {
    let c = &space.components[component];
    let name = &c.values[state as usize];
    let shared = space
        .components
        .iter()
        .enumerate()
        .any(|(m, other)| m != component && other.values.iter().any(|v| v == name));
    if shared {
        format!("{} {name}", c.label)
    } else {
        name.clone()
    }
}

/// The ranked sequences of a report, at most `ctx.top` of them (0: all).
pub fn ranked_sequences(ctx: &RunContext<'_>) -> Vec<SequenceView> {
    let mut out = Vec::new();
    let _ = for_each_ranked(ctx, |s| {
        out.push(s);
        Ok(())
    });
    out
}

/// The nodes of the tree in the order of `rank`: by weight or by path probability, then as
/// `Tree::ranked` breaks ties.
pub fn ranked_nodes(tree: &Tree, weights: &Weights, rank: Rank) -> Vec<u32> {
    match rank {
        Rank::Path => tree.ranked(),
        Rank::Weight => tree.ranked_by(&weights.node),
    }
}

/// Hands the listed sequences to `f` one at a time, in the report's order and filter, at most
/// `ctx.top` of them (0: all): a tree of millions of nodes is decoded one sequence at a time,
/// never all at once.
pub fn for_each_ranked(
    ctx: &RunContext<'_>,
    mut f: impl FnMut(SequenceView) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let limit = if ctx.top == 0 { usize::MAX } else { ctx.top };
    let mut rank = 0;
    for node in ctx.listed() {
        if rank == limit {
            break;
        }
        rank += 1;
        f(sequence(
            ctx.chain,
            ctx.tree,
            ctx.weights,
            ctx.model.dt_in_unit(),
            node,
            rank,
        ))?;
    }
    Ok(())
}

/// The formats of a BPA report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunFormat {
    Text,
    Json,
    Csv,
    Dot,
}

impl RunFormat {
    /// The format a file name's ending asks for.
    pub fn from_extension(path: &std::path::Path) -> Option<Self> {
        match path.extension()?.to_str()? {
            "json" => Some(Self::Json),
            "csv" => Some(Self::Csv),
            "dot" | "gv" => Some(Self::Dot),
            "txt" => Some(Self::Text),
            _ => None,
        }
    }
}

/// Writes a BPA report in a format.
pub fn write_run(
    ctx: &RunContext<'_>,
    format: RunFormat,
    out: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    match format {
        RunFormat::Text => out.write_all(text::run(ctx).as_bytes()),
        RunFormat::Json => json::write(ctx, out),
        RunFormat::Csv => csv::write(ctx, out),
        RunFormat::Dot => dot::write(ctx, out),
    }
}

/// `[lo, hi) unit` for a range.
pub fn fmt_range(r: &RangeView) -> String {
    let unit = if r.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", r.unit)
    };
    format!("[{}, {}){unit}", fmt_number(r.lo), fmt_number(r.hi))
}

/// The children of the Top Event (depth-1 nodes) or of a node, for walking the tree.
pub fn children(tree: &Tree, node: u32) -> std::ops::Range<usize> {
    if node == ROOT {
        tree.roots.clone()
    } else {
        tree.nodes[node as usize].children()
    }
}

/// A confirmation with what a report says about it.
pub struct Confirmed<'a> {
    pub result: &'a ConfirmResult,
    /// The share of the judged sequences' weight (every sequence with a verdict) carried by
    /// artifacts.
    pub artifact_share: f64,
    /// Above this share the report warns.
    pub warn_above: f64,
    /// The command that refines the partition, for the warning.
    pub refine_hint: String,
}

impl Confirmed<'_> {
    /// The one-line warning, when the artifacts carry more than `warn_above` of the weight.
    pub fn warning(&self) -> Option<String> {
        (self.artifact_share > self.warn_above).then(|| {
            format!(
                "sequences judged artifacts of the discretization by the continuous system carry {:.1}% of the judged sequences' weight (more than {:.0}%): the partition is too coarse where they live; refine it with `{}`",
                100.0 * self.artifact_share,
                100.0 * self.warn_above,
                self.refine_hint
            )
        })
    }
}

/// What every rendering of a BPA run needs.
pub struct RunContext<'a> {
    pub model: &'a crate::model::Model,
    pub chain: &'a Chain<'a>,
    pub tree: &'a Tree,
    pub weights: &'a Weights,
    pub rank: Rank,
    pub filter: &'a SequenceFilter,
    /// The importance of each component event, when computed.
    pub importance: Option<&'a ImportanceTable>,
    /// The sampled uncertainty of the failure data, when asked for; its sequences are the
    /// first listed ones, in the report's order.
    pub uncertainty: Option<&'a Uncertainty>,
    /// The confirmation by the continuous system, when asked for; its sequences are the first
    /// listed ones, in the report's order.
    pub confirmation: Option<&'a Confirmed<'a>>,
    /// The scenario classes of the run's Top Event within its mission time, when computed.
    pub scenarios: Option<&'a crate::classes::ClassReport>,
    /// Ranked sequences to list (0: all).
    pub top: usize,
    /// Tree nodes to print in the text tree (0: all).
    pub tree_nodes: usize,
}

impl RunContext<'_> {
    /// The nodes the report lists, in its order: ranked, then filtered.
    pub fn listed(&self) -> impl Iterator<Item = u32> + '_ {
        ranked_nodes(self.tree, self.weights, self.rank)
            .into_iter()
            .filter(|&n| self.filter.accepts(self.chain, self.tree, n))
    }

    /// How many sequences pass the filter.
    pub fn listed_count(&self) -> usize {
        if self.filter.is_empty() {
            self.tree.nodes.len()
        } else {
            (0..self.tree.nodes.len() as u32)
                .filter(|&n| self.filter.accepts(self.chain, self.tree, n))
                .count()
        }
    }

    /// The component event in words: "brake Normal → Minor Brake Fault".
    pub fn component_event(&self, e: &crate::importance::ComponentEvent) -> String {
        let c = &self.model.space.components[e.component];
        format!(
            "{} {} → {}",
            c.label, c.values[e.from as usize], c.values[e.to as usize]
        )
    }

    /// The mission time in the scenario's unit.
    pub fn mission_time(&self) -> f64 {
        self.weights.mission_steps as f64 * self.model.dt_in_unit()
    }

    pub fn time_unit(&self) -> &'static str {
        self.model.time_unit.symbol()
    }

    pub fn event_name(&self) -> &str {
        &self.model.top_events[self.tree.params.event].name
    }

    pub fn event_cells(&self) -> u64 {
        let e = &self.model.top_events[self.tree.params.event];
        e.regular_cell_count() + e.sink_cell_count()
    }
}
