//! Forward evolution for people and scripts: per step, the probability in each Top Event and
//! in each sink, as text, JSON or CSV.

use std::fmt::Write;

use serde_json::{Map as JsonMap, Value, json};

use super::fmt_probability;
use crate::markov::ForwardStep;

/// What a forward table needs besides the steps.
pub struct ForwardContext<'a> {
    pub scenario: &'a str,
    pub top_events: Vec<String>,
    /// The Top Event reported as `top_event` (the selected one).
    pub selected: usize,
    pub sink_names: Vec<String>,
    /// Length of a step in the scenario's time unit, and the unit.
    pub dt: f64,
    pub unit: &'a str,
    pub steps: &'a [ForwardStep],
    /// The selected event's probability by the continuous system at every step `k` (from
    /// `ccmt forward --confirm`), with the verdict on the last step and its warning.
    pub continuous: Option<ContinuousCurve<'a>>,
}

/// Forward evolution checked against Monte Carlo of the continuous system.
pub struct ContinuousCurve<'a> {
    pub runs: u64,
    pub bias: f64,
    pub factor: f64,
    /// Per step `k` of the simulation (indexed by `k`).
    pub by_step: &'a [crate::montecarlo::Estimate],
    pub warning: Option<String>,
}

impl ForwardContext<'_> {
    /// Sinks that ever hold probability; the others are left out of text and CSV.
    fn used_sinks(&self) -> Vec<usize> {
        (0..self.sink_names.len())
            .filter(|&i| self.steps.iter().any(|s| s.sinks[i] > 0.0))
            .collect()
    }
}

pub fn text(ctx: &ForwardContext<'_>) -> String {
    let sinks = ctx.used_sinks();
    let mut out = String::new();
    let _ = writeln!(out, "Forward evolution of {}", ctx.scenario);
    if let Some(c) = &ctx.continuous {
        let _ = writeln!(
            out,
            "Checked against {} runs of the continuous system (failure bias {}): the selected event's probability and its 95% interval",
            c.runs,
            super::fmt_number(c.bias)
        );
        if let Some(w) = &c.warning {
            let _ = writeln!(out, "WARNING  {w}");
        }
    }
    let mut header = vec!["k".to_string(), format!("t [{}]", ctx.unit)];
    header.extend(ctx.top_events.iter().map(|n| format!("P({n})")));
    header.extend(sinks.iter().map(|&i| format!("P({})", ctx.sink_names[i])));
    if ctx.continuous.is_some() {
        header.push("continuous".to_string());
        header.push("95% interval".to_string());
    }
    let widths: Vec<usize> = header.iter().map(|h| h.len().max(10)).collect();
    let line = |cells: &[String]| -> String {
        cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect::<Vec<_>>()
            .join("  ")
    };
    let _ = writeln!(out, "{}", line(&header));
    for s in ctx.steps {
        let mut row = vec![s.k.to_string(), super::fmt_number(s.k as f64 * ctx.dt)];
        row.extend(s.top_events.iter().map(|&p| fmt_probability(p)));
        row.extend(sinks.iter().map(|&i| fmt_probability(s.sinks[i])));
        if let Some(e) = ctx.continuous.as_ref().and_then(|c| c.by_step.get(s.k)) {
            row.push(fmt_probability(e.estimate));
            row.push(format!(
                "[{}, {}]",
                fmt_probability(e.low),
                fmt_probability(e.high)
            ));
        }
        let _ = writeln!(out, "{}", line(&row));
    }
    out
}

pub fn json(ctx: &ForwardContext<'_>) -> Value {
    let steps: Vec<Value> = ctx
        .steps
        .iter()
        .map(|s| {
            let mut events = JsonMap::new();
            for (name, &p) in ctx.top_events.iter().zip(&s.top_events) {
                events.insert(name.clone(), json!(p));
            }
            let mut sinks = JsonMap::new();
            for (name, &p) in ctx.sink_names.iter().zip(&s.sinks) {
                sinks.insert(name.clone(), json!(p));
            }
            let mut step = json!({
                "k": s.k,
                "time": s.k as f64 * ctx.dt,
                "top_event": s.top_events[ctx.selected],
                "top_events": events,
                "sinks": sinks,
                "total": s.total,
            });
            if let (Some(e), Value::Object(m)) = (
                ctx.continuous.as_ref().and_then(|c| c.by_step.get(s.k)),
                &mut step,
            ) {
                m.insert(
                    "continuous".into(),
                    json!({ "estimate": e.estimate, "low": e.low, "high": e.high, "hits": e.hits }),
                );
            }
            step
        })
        .collect();
    let mut value = json!({
        "scenario": ctx.scenario,
        "top_event": ctx.top_events[ctx.selected],
        "time_unit": ctx.unit,
        "dt": ctx.dt,
        "steps": steps,
    });
    if let (Some(c), Value::Object(m)) = (&ctx.continuous, &mut value) {
        m.insert(
            "confirmation".into(),
            json!({ "runs": c.runs, "bias": c.bias, "factor": c.factor, "warning": c.warning }),
        );
    }
    value
}

pub fn csv(ctx: &ForwardContext<'_>) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["k".to_string(), "time".to_string()];
    header.extend(ctx.top_events.iter().cloned());
    header.extend(ctx.sink_names.iter().cloned());
    w.write_record(&header)?;
    for s in ctx.steps {
        let mut row = vec![s.k.to_string(), format!("{}", s.k as f64 * ctx.dt)];
        row.extend(s.top_events.iter().map(|p| format!("{p:e}")));
        row.extend(s.sinks.iter().map(|p| format!("{p:e}")));
        w.write_record(&row)?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8"))
}
