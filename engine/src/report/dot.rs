//! Graphviz DOT of the BPA tree: the Top Event at the top, each node a cell with its step and
//! path probabilities and its weight, arrows in the direction of time (from a cell towards the
//! event).

use std::io::Write;

use super::{RunContext, fmt_probability};
use crate::bpa::ROOT;

pub fn write(ctx: &RunContext<'_>, out: &mut dyn Write) -> std::io::Result<()> {
    let t = ctx.tree;
    let space = ctx.chain.map.space();
    writeln!(out, "digraph bpa {{")?;
    writeln!(out, "  rankdir=TB;")?;
    writeln!(
        out,
        "  node [shape=box, fontname=\"monospace\", fontsize=10];"
    )?;
    writeln!(out, "  edge [dir=back];")?;
    writeln!(
        out,
        "  top [label=\"{}\\n(Top Event)\", shape=doubleoctagon];",
        escape(ctx.event_name())
    )?;
    for (i, n) in t.nodes.iter().enumerate() {
        let cell = ctx.chain.cell(n.state as usize);
        writeln!(
            out,
            "  n{i} [label=\"{}\\nP={}\\npath={}\\nweight={}\"];",
            escape(&space.vector(cell).to_string()),
            fmt_probability(n.step_probability),
            fmt_probability(n.path_probability),
            fmt_probability(ctx.weights.node[i])
        )?;
        let parent = if n.parent == ROOT {
            "top".to_string()
        } else {
            format!("n{}", n.parent)
        };
        writeln!(out, "  {parent} -> n{i};")?;
    }
    writeln!(out, "}}")
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}
