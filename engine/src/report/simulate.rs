//! The report of `ccmt simulate`: the Monte Carlo probability of each Top Event (and sink) by
//! time with its 95 % interval, as text for people or JSON for scripts.

use std::fmt::Write;

use serde_json::{Map as JsonMap, Value, json};

use crate::montecarlo::{Curve, Estimate, Simulation};

/// What the report needs besides the simulation.
pub struct SimulateContext<'a> {
    pub scenario: &'a str,
    pub system: &'a str,
    /// `None`: the scenario's initial state; otherwise the start cell as written.
    pub start_cell: Option<String>,
    /// Length of a step in the scenario's time unit, and the unit.
    pub dt: f64,
    pub unit: &'a str,
    /// Report every `every`-th step (and the last).
    pub every: usize,
    pub simulation: &'a Simulation,
}

impl SimulateContext<'_> {
    /// The steps reported: `0, every, 2 every, …` and the last.
    fn rows(&self) -> Vec<usize> {
        let steps = self.simulation.steps;
        let every = self.every.max(1);
        let mut rows: Vec<usize> = (0..=steps).step_by(every).collect();
        if rows.last() != Some(&steps) {
            rows.push(steps);
        }
        rows
    }
}

/// A probability with four significant digits.
pub fn fmt_p(p: f64) -> String {
    if p == 0.0 {
        "0".to_string()
    } else if p.abs() >= 0.01 {
        format!("{p:.4}")
    } else {
        format!("{p:.3e}")
    }
}

fn interval(e: &Estimate) -> String {
    format!(
        "{} [{}, {}]",
        fmt_p(e.estimate),
        fmt_p(e.low),
        fmt_p(e.high)
    )
}

pub fn text(ctx: &SimulateContext<'_>) -> String {
    let s = ctx.simulation;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Monte Carlo of {} (system `{}`)",
        ctx.scenario, ctx.system
    );
    let sampling = if s.weighted() {
        format!(
            "failure bias ×{} (likelihood-ratio weights; largest weight of an absorbed run {:.3e})",
            s.bias, s.max_weight
        )
    } else {
        "plain sampling".to_string()
    };
    let _ = writeln!(out, "Runs       {}, seed {}, {sampling}", s.runs, s.seed);
    let start = match &ctx.start_cell {
        None => "the scenario's initial state".to_string(),
        Some(cell) => format!("uniformly in cell {cell}"),
    };
    let _ = writeln!(out, "Start      {start}");
    let checks = if s.checks_per_step == 1 {
        "at every step boundary and component change".to_string()
    } else {
        format!(
            "{} times per step and at every component change",
            s.checks_per_step
        )
    };
    let _ = writeln!(
        out,
        "Horizon    {} {} = {} steps of {} {}; state checked {checks}",
        fmt_time(s.steps as f64 * ctx.dt),
        ctx.unit,
        s.steps,
        fmt_time(ctx.dt),
        ctx.unit
    );
    let _ = writeln!(
        out,
        "Intervals  95 % {}",
        if s.weighted() {
            "Wilson on the effective number of runs"
        } else {
            "Wilson"
        }
    );
    if s.numerical_failures > 0 {
        let _ = writeln!(
            out,
            "Warning    {} runs ended in numerical failure (NaN or infinite state)",
            s.numerical_failures
        );
    }
    // Sinks that belong to no Top Event and ever hold probability get columns too.
    let extra: Vec<&Curve> = s
        .sinks
        .iter()
        .zip(&s.sink_in_event)
        .filter(|&(c, &named)| !named && c.by_step.iter().any(|e| e.hits > 0))
        .map(|(c, _)| c)
        .collect();
    let columns: Vec<&Curve> = s.top_events.iter().chain(extra).collect();
    let mut header = vec![format!("t [{}]", ctx.unit)];
    header.extend(columns.iter().map(|c| format!("P({}) [95 %]", c.name)));
    let rows: Vec<Vec<String>> = ctx
        .rows()
        .into_iter()
        .map(|k| {
            let mut row = vec![fmt_time(k as f64 * ctx.dt)];
            row.extend(columns.iter().map(|c| interval(&c.by_step[k])));
            row
        })
        .collect();
    let widths: Vec<usize> = (0..header.len())
        .map(|i| {
            rows.iter()
                .map(|r| r[i].chars().count())
                .chain([header[i].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[String]| -> String {
        cells
            .iter()
            .zip(&widths)
            .map(|(c, &w)| format!("{c:>w$}"))
            .collect::<Vec<_>>()
            .join("  ")
    };
    out.push('\n');
    let _ = writeln!(out, "{}", line(&header));
    for row in &rows {
        let _ = writeln!(out, "{}", line(row));
    }
    out
}

fn fmt_time(t: f64) -> String {
    let rounded = (t * 1e6).round() / 1e6;
    super::fmt_number(rounded)
}

fn estimates(curves: &[Curve], k: usize) -> Value {
    let mut map = JsonMap::new();
    for c in curves {
        let e = &c.by_step[k];
        map.insert(
            c.name.clone(),
            json!({
                "estimate": e.estimate,
                "low": e.low,
                "high": e.high,
                "hits": e.hits,
                "effective_runs": e.effective_runs,
            }),
        );
    }
    Value::Object(map)
}

pub fn json(ctx: &SimulateContext<'_>) -> Value {
    let s = ctx.simulation;
    let times: Vec<Value> = ctx
        .rows()
        .into_iter()
        .map(|k| {
            json!({
                "k": k,
                "time": k as f64 * ctx.dt,
                "top_events": estimates(&s.top_events, k),
                "sinks": estimates(&s.sinks, k),
            })
        })
        .collect();
    json!({
        "scenario": ctx.scenario,
        "system": ctx.system,
        "runs": s.runs,
        "seed": s.seed,
        "bias": if s.weighted() { json!(s.bias) } else { Value::Null },
        "start": ctx.start_cell.clone().map_or(json!("initial"), Value::String),
        "time_unit": ctx.unit,
        "dt": ctx.dt,
        "steps": s.steps,
        "horizon": s.steps as f64 * ctx.dt,
        "checks_per_step": s.checks_per_step,
        "confidence": 0.95,
        "interval": if s.weighted() { "wilson-effective" } else { "wilson" },
        "numerical_failures": s.numerical_failures,
        "max_weight": s.max_weight,
        "top_events": s.top_events.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
        "times": times,
    })
}
