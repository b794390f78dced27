//! Results for people and scripts: BPA sequences decoded into value ranges, component states
//! and events in words, rendered as text, JSON, CSV or Graphviz DOT; forward evolution as text,
//! JSON or CSV. The TUI shows the same decoded views.

pub mod check;
pub mod csv;
pub mod dot;
pub mod forward;
pub mod json;
pub mod map;
pub mod simulate;
pub mod text;

use crate::bpa::{ROOT, Tree};
use crate::markov::Chain;
use crate::space::{Cell, CellSpace, RegionKind};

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
}

/// A ranked sequence: start in the first cell, follow the steps, enter the Top Event.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceView {
    pub rank: usize,
    pub node: u32,
    pub path_probability: f64,
    pub steps: Vec<StepView>,
    /// Component changes in words: "Minor Brake Fault at step 1".
    pub events: Vec<String>,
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
    }
}

/// The sequence that starts at a node of the tree.
pub fn sequence(chain: &Chain<'_>, tree: &Tree, node: u32, rank: usize) -> SequenceView {
    let space = chain.map.space();
    let steps: Vec<StepView> = tree
        .path(node)
        .into_iter()
        .map(|i| {
            let n = &tree.nodes[i as usize];
            step_view(space, chain.cell(n.state as usize), n.step_probability)
        })
        .collect();
    let events = component_events(space, &steps);
    SequenceView {
        rank,
        node,
        path_probability: tree.nodes[node as usize].path_probability,
        steps,
        events,
    }
}

/// Component state changes between consecutive cells, in words. A state name is used alone
/// when no other component has a state of that name ("Minor Brake Fault at step 1"); otherwise
/// the component is named too ("P1 stuck on at step 3").
pub fn component_events(space: &CellSpace, steps: &[StepView]) -> Vec<String> {
    let mut out = Vec::new();
    for (i, pair) in steps.windows(2).enumerate() {
        let before = space.config_states(pair[0].cell.config);
        let after = space.config_states(pair[1].cell.config);
        for (m, (&a, &b)) in before.iter().zip(&after).enumerate() {
            if a != b {
                out.push(format!("{} at step {}", state_phrase(space, m, b), i + 1));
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

/// The ranked sequences, at most `limit` of them (0: all).
pub fn ranked_sequences(chain: &Chain<'_>, tree: &Tree, limit: usize) -> Vec<SequenceView> {
    let mut out = Vec::new();
    let _ = for_each_ranked(chain, tree, limit, |s| {
        out.push(s);
        Ok(())
    });
    out
}

/// Hands the ranked sequences to `f` one at a time, at most `limit` of them (0: all): a tree of
/// millions of nodes is decoded one sequence at a time, never all at once.
pub fn for_each_ranked(
    chain: &Chain<'_>,
    tree: &Tree,
    limit: usize,
    mut f: impl FnMut(SequenceView) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let order = tree.ranked();
    let take = if limit == 0 {
        order.len()
    } else {
        limit.min(order.len())
    };
    for (rank, &node) in order[..take].iter().enumerate() {
        f(sequence(chain, tree, node, rank + 1))?;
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

/// Formats a probability compactly: 4 significant digits, scientific below 1e-3.
pub fn fmt_probability(p: f64) -> String {
    if p == 0.0 {
        return "0".to_string();
    }
    if p.abs() >= 1e-3 && p.abs() < 1e4 {
        // Four significant digits below 1, as the exponent form below gives (0.004816, not
        // 0.0048); four decimals from 1 up (sums of probabilities such as the coverage).
        let decimals = (3 - p.abs().log10().floor() as i32).max(4) as usize;
        let s = format!("{p:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.')
        } else {
            &s
        };
        return s.to_string();
    }
    let s = format!("{p:.3e}");
    match s.split_once('e') {
        Some((mantissa, exp)) => {
            let m = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{exp}")
        }
        None => s,
    }
}

/// Formats a bound: integers without a fraction, others with up to 6 significant digits.
pub fn fmt_number(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        return format!("{}", x as i64);
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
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

/// What every rendering of a BPA run needs.
pub struct RunContext<'a> {
    pub model: &'a crate::model::Model,
    pub chain: &'a Chain<'a>,
    pub tree: &'a Tree,
    /// Ranked sequences to list (0: all).
    pub top: usize,
    /// Tree nodes to print in the text tree (0: all).
    pub tree_nodes: usize,
}

impl RunContext<'_> {
    pub fn event_name(&self) -> &str {
        &self.model.top_events[self.tree.params.event].name
    }

    pub fn event_cells(&self) -> u64 {
        let e = &self.model.top_events[self.tree.params.event];
        e.regular_cell_count() + e.sink_cell_count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probabilities_print_compactly() {
        assert_eq!(fmt_probability(0.5), "0.5");
        assert_eq!(fmt_probability(2e-7), "2e-7");
        assert_eq!(fmt_probability(1.0 / 3.0 * 1e-7), "3.333e-8");
        assert_eq!(fmt_probability(1.0), "1");
        // Four significant digits across the fixed-point range too.
        assert_eq!(fmt_probability(0.004816), "0.004816");
        assert_eq!(fmt_probability(0.485381), "0.4854");
        assert_eq!(fmt_probability(0.0012346), "0.001235");
        assert_eq!(fmt_probability(0.99996), "1");
        assert_eq!(fmt_probability(12.5), "12.5");
        assert_eq!(fmt_probability(22.02384), "22.0238");
        assert_eq!(fmt_probability(0.0), "0");
        assert_eq!(fmt_number(-5.0), "-5");
        assert_eq!(fmt_number(std::f64::consts::PI / 3.0), "1.047198");
    }
}
