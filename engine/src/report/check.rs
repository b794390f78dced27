//! The report of `ccmt check`: a checked scenario in figures, for a person to read before
//! anything is simulated.

use super::{fmt_number, fmt_probability};
use crate::map::{Extent, Quadrature};
use crate::model::{MatrixSource, Model};
use crate::resources::human_bytes;
use crate::space::Variable;

/// Runs of cells of one width a non-uniform partition is described by, at most.
const WIDTH_RUNS_SHOWN: usize = 6;

/// What `ccmt check` prints: the scenario's variables, modes, components and their matrices,
/// cell counts, the time step, the quadrature, the extent, the memory estimate, the Top Event
/// cells and the analysis settings.
pub fn text(model: &Model) -> String {
    use std::fmt::Write as _;
    let s = &model.space;
    let mut out = String::new();
    let _ = writeln!(out, "Scenario     {}  ({})", model.name, model.origin);
    if !model.description.is_empty() {
        let _ = writeln!(out, "             {}", model.description);
    }
    let _ = writeln!(out, "System       {}", model.system_kind);
    let _ = writeln!(out, "Variables    {}", s.variables.len());
    for v in &s.variables {
        let unit = if v.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", v.unit)
        };
        let _ = writeln!(
            out,
            "  {:<10} {:<16} [{}, {}){unit} in {} cells of {}",
            v.name,
            v.label,
            fmt_number(v.lower),
            fmt_number(v.upper),
            v.cells,
            cell_widths(v)
        );
    }
    for m in &s.modes {
        let _ = writeln!(out, "Mode         {}: {}", m.name, m.values.join(", "));
    }
    for (c, comp) in s.components.iter().zip(&model.components) {
        let how = match &comp.source {
            MatrixSource::PerStep { .. } => "per-step probabilities".to_string(),
            MatrixSource::Rates { unit, .. } => {
                format!("rates per {} converted over dt", unit.symbol())
            }
        };
        let _ = writeln!(
            out,
            "Component    {} ({}): {}",
            c.name,
            how,
            c.values.join(", ")
        );
        for (i, from) in c.values.iter().enumerate() {
            let row: Vec<String> = comp
                .matrix
                .row(i)
                .iter()
                .map(|&p| fmt_probability(p))
                .collect();
            let _ = writeln!(out, "  {from:<20} {}", row.join("  "));
        }
    }
    let _ = writeln!(
        out,
        "Cells        {} regular cells ({} regions × {} configurations), {} sinks per configuration",
        s.regular_cells(),
        s.regular_regions(),
        s.configs(),
        s.sink_count()
    );
    let _ = writeln!(
        out,
        "Time step    {} {} ({} s)",
        fmt_number(model.dt_in_unit()),
        model.time_unit.symbol(),
        fmt_number(model.dt)
    );
    let q = match &model.quadrature {
        Quadrature::Grid { points } => {
            let p: Vec<String> = points.iter().map(ToString::to_string).collect();
            format!("grid {}", p.join("×"))
        }
        Quadrature::Random { count, seed } => format!("{count} random (seed {seed})"),
    };
    let _ = writeln!(
        out,
        "Quadrature   {q}: {} points per cell",
        model.quadrature.samples_per_cell()
    );
    let extent = match model.extent {
        Extent::Reachable => format!(
            "reachable from {} initial cell{}",
            model.initial.len(),
            if model.initial.len() == 1 { "" } else { "s" }
        ),
        Extent::Full => "every regular cell".to_string(),
    };
    let _ = writeln!(out, "Map extent   {extent}");
    for &(cell, p) in &model.initial {
        let _ = writeln!(
            out,
            "  initial    {}  probability {}",
            s.vector(cell),
            fmt_probability(p)
        );
    }
    let m = model.memory_estimate();
    let _ = writeln!(
        out,
        "Memory       {} for a map of every cell ({} cells, about {} transitions each){}",
        human_bytes(m.bytes),
        m.cells,
        m.transitions_per_cell,
        if model.extent == Extent::Reachable {
            "; the reachable map is at most this"
        } else {
            ""
        }
    );
    for e in &model.top_events {
        let _ = writeln!(
            out,
            "Top Event    {}: {} regular cells, {} sink cells",
            e.name,
            e.regular_cell_count(),
            e.sink_cell_count()
        );
        if let Some(ranges) = &e.partitions {
            for (v, &(a, b)) in s.variables.iter().zip(ranges) {
                if a != 0 || b + 1 != v.cells {
                    let (lo, _) = v.range(a);
                    let (_, hi) = v.range(b);
                    let _ = writeln!(
                        out,
                        "  {:<10} cells {}..{} ([{}, {}))",
                        v.name,
                        a + 1,
                        b + 1,
                        fmt_number(lo),
                        fmt_number(hi)
                    );
                }
            }
        }
        for &sink in &e.sinks {
            let name = crate::space::sink_name(s, s.region_kind(sink)).unwrap_or_default();
            let _ = writeln!(out, "  sink       {name}");
        }
    }
    let a = model.analysis;
    let _ = writeln!(
        out,
        "Analysis     depth {}, truncation {} by {}, node cap {}, chart horizon {} steps",
        a.depth,
        fmt_probability(a.truncation.threshold()),
        a.truncation.rule().figure(),
        a.node_cap,
        a.horizon
    );
    out.push_str("OK\n");
    out
}

/// The width of a variable's cells: one number for equal cells; for listed boundaries, each run
/// of cells of one width (`1 to 4: [0, 440) by 4, [440, 500) by 1`).
fn cell_widths(v: &Variable) -> String {
    let Some(edges) = v.listed_boundaries() else {
        let (w, _) = v.width_range();
        return fmt_number(w);
    };
    // Runs of equal widths, as (start boundary, end boundary, width); widths that agree to a
    // relative 1e-9 are one width (a sub-range's cells differ in their last bits).
    let mut runs: Vec<(f64, f64, f64)> = Vec::new();
    for pair in edges.windows(2) {
        let w = pair[1] - pair[0];
        match runs.last_mut() {
            Some(run) if (w - run.2).abs() <= 1e-9 * run.2 => run.1 = pair[1],
            _ => runs.push((pair[0], pair[1], w)),
        }
    }
    let (narrow, wide) = v.width_range();
    let mut shown: Vec<String> = runs
        .iter()
        .take(WIDTH_RUNS_SHOWN)
        .map(|&(a, b, w)| {
            format!(
                "[{}, {}) by {}",
                fmt_number(a),
                fmt_number(b),
                fmt_number(w)
            )
        })
        .collect();
    if runs.len() > WIDTH_RUNS_SHOWN {
        shown.push(format!("… {} runs in all", runs.len()));
    }
    format!(
        "{} to {}: {}",
        fmt_number(narrow),
        fmt_number(wide),
        shown.join(", ")
    )
}
