//! The scenario classes as reports (semantics §11): a text table ranked by probability, JSON
//! and CSV, each class with its change, window, region, probability, share of P(TE within T),
//! conditional fatality, delay from the change to the entry, its heaviest member sequences and
//! the share of the class they hold, and, when confirmed, the verdict of the continuous system.

use std::fmt::Write as _;
use std::io::Write;

use serde_json::{Value, json};

use crate::classes::{ClassReport, Count, FoundMember, ScenarioClass};
use crate::format::{fmt_number, fmt_probability, fmt_time};
use crate::markov::Chain;
use crate::model::Model;

/// A class's confirmation by the continuous system, as the report shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassVerdict {
    pub estimate: f64,
    pub low: f64,
    pub high: f64,
    pub hits: u64,
    /// `confirmed`, `artifact` or `inconclusive`.
    pub verdict: String,
}

/// What every rendering of the classes reads.
pub struct ClassContext<'a> {
    pub model: &'a Model,
    pub chain: &'a Chain<'a>,
    pub report: &'a ClassReport,
    /// Per class (in the report's order), its confirmation, when it was asked for.
    pub verdicts: Option<&'a [ClassVerdict]>,
    /// Classes to list (0: all).
    pub top: usize,
    /// Member sequences to list per class.
    pub sequences: usize,
}

impl ClassContext<'_> {
    fn listed(&self) -> impl Iterator<Item = (usize, &ScenarioClass)> {
        let n = if self.top == 0 {
            self.report.classes.len()
        } else {
            self.top
        };
        self.report.classes.iter().enumerate().take(n)
    }

    fn unit(&self) -> &'static str {
        self.model.time_unit.symbol()
    }

    fn seconds_in_unit(&self, s: f64) -> f64 {
        s / self.model.time_unit.seconds()
    }

    /// `[35, 40) s`.
    pub fn window_text(&self, c: &ScenarioClass) -> String {
        let (a, b) = c.window_range;
        format!(
            "[{}, {}) {}",
            fmt_time(self.seconds_in_unit(a)),
            fmt_time(self.seconds_in_unit(b)),
            self.unit()
        )
    }

    /// `x in [470, 500) m, u in [5, 10) m/s; Light brake`.
    pub fn region_text(&self, c: &ScenarioClass) -> String {
        region_words(self.model, self.report, c)
    }

    fn change_text(&self, c: &ScenarioClass) -> &str {
        &self.report.labels.labels[c.label].name
    }

    fn steps_time(&self, steps: f64) -> String {
        format!(
            "{} {}",
            fmt_time(self.seconds_in_unit(steps * self.model.dt)),
            self.unit()
        )
    }

    /// A member's cells from the change on, as cell vectors.
    fn member_cells(&self, member: &FoundMember) -> Vec<String> {
        let space = self.chain.map.space();
        member
            .states
            .iter()
            .map(|&s| space.vector(self.chain.cell(s as usize)).to_string())
            .collect()
    }
}

/// A long sequence as its first three cells and its last two (the JSON report lists them all).
fn abbreviated(cells: &[String]) -> String {
    if cells.len() <= 6 {
        return cells.join(" → ");
    }
    format!(
        "{} → … {} more … → {}",
        cells[..3].join(" → "),
        cells.len() - 5,
        cells[cells.len() - 2..].join(" → ")
    )
}

/// A share as a person reads it: `12.3 %`, or `3.1e-5 %` when tiny.
fn share_text(share: f64) -> String {
    let pct = 100.0 * share;
    if pct >= 0.1 || pct == 0.0 {
        format!("{pct:.1} %")
    } else {
        format!("{} %", fmt_probability(pct))
    }
}

/// A class's region in words: `x in [470, 500) m, u in [5, 10) m/s; Light brake`.
pub fn region_words(model: &Model, report: &ClassReport, c: &ScenarioClass) -> String {
    let key = &report.regions[c.region];
    let space = &model.space;
    let mut parts: Vec<String> = Vec::new();
    for (b, &bin) in report.spec.bins.iter().zip(&key.bins) {
        let v = &space.variables[b.variable];
        let e = &b.edges;
        let unit = if v.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", v.unit)
        };
        let bin = bin as usize;
        let range = if bin == 0 {
            format!("{} < {}{unit}", v.name, fmt_number(e[0]))
        } else if bin >= e.len() {
            format!("{} ≥ {}{unit}", v.name, fmt_number(e[e.len() - 1]))
        } else {
            format!(
                "{} in [{}, {}){unit}",
                v.name,
                fmt_number(e[bin - 1]),
                fmt_number(e[bin])
            )
        };
        parts.push(range);
    }
    let mut text = parts.join(", ");
    if let Some(regime) = &key.regime {
        if !text.is_empty() {
            text.push_str("; ");
        }
        text.push_str(regime);
    }
    if text.is_empty() {
        "anywhere".to_string()
    } else {
        text
    }
}

fn count_text(c: Count) -> String {
    match c {
        Count::Exact(n) => n.to_string(),
        Count::AtLeast(n) => format!("≥ {n}"),
    }
}

/// The run report's lines on the classes: the split of P(TE within T) and the `n` most probable
/// classes, one line each.
pub fn summary(model: &Model, report: &ClassReport, n: usize) -> Vec<String> {
    let d = &report.decomposition;
    let unit = model.time_unit.symbol();
    let seconds = |s: f64| s / model.time_unit.seconds();
    let mut out = vec![format!(
        "Scenarios  {} of it starts in the event, {} enters with no component change, {} after one: {} classes by the change, its time and where it happens (ccmt scenarios lists them)",
        fmt_probability(d.initial),
        fmt_probability(d.no_change),
        fmt_probability(d.fault),
        report.classes.len(),
    )];
    for (i, c) in report.classes.iter().take(n).enumerate() {
        let ctx_region = region_words(model, report, c);
        out.push(format!(
            "  #{}       {} ({:.1}%): {} at t in [{}, {}) {unit}, {}; fatality {}",
            i + 1,
            fmt_probability(c.probability()),
            100.0 * c.share,
            report.labels.labels[c.label].name,
            fmt_time(seconds(c.window_range.0)),
            fmt_time(seconds(c.window_range.1)),
            ctx_region,
            c.figures
                .fatality()
                .map_or("-".to_string(), fmt_probability),
        ));
    }
    out
}

/// The text report.
pub fn text(ctx: &ClassContext<'_>) -> String {
    let r = ctx.report;
    let d = &r.decomposition;
    let m = ctx.model;
    let event = &m.top_events[r.event].name;
    let mission = ctx.steps_time(r.mission_steps as f64);
    let mut out = String::new();
    let _ = writeln!(out, "Scenario   {}", m.name);
    let _ = writeln!(
        out,
        "P({event} within {mission}) = {} = {} starting in it + {} with no component change + {} after a component change (the classes below); residual {:.1e}",
        fmt_probability(d.total),
        fmt_probability(d.initial),
        fmt_probability(d.no_change),
        fmt_probability(d.fault),
        d.residual()
    );
    let bins: Vec<String> = r
        .spec
        .bins
        .iter()
        .map(|b| {
            let v = &m.space.variables[b.variable];
            let edges: Vec<String> = b.edges.iter().map(|&e| fmt_number(e)).collect();
            format!("{} at [{}]", v.name, edges.join(", "))
        })
        .collect();
    let _ = writeln!(
        out,
        "Classes    {} with a probability above 0: by the change, a window of {} of its time, and the region of the state at the change ({}{})",
        r.classes.len(),
        ctx.steps_time(r.spec.window_seconds / m.dt),
        if bins.is_empty() {
            "no variable binned".to_string()
        } else {
            bins.join("; ")
        },
        if r.spec.regimes {
            "; the controller's regime at the cell's centre"
        } else {
            ""
        }
    );
    if r.members_searched > 0 {
        let _ = writeln!(
            out,
            "Sequences  the heaviest member sequences of the {} most probable classes: the change, then no further change into {event}; their weight is within the class (its window and region)",
            r.members_searched,
        );
    }
    let _ = writeln!(out);
    let verdicts = ctx.verdicts;
    let _ = writeln!(
        out,
        "{:>4}  {:>10}  {:>6}  {:>9}  {:<22}  change · window · region",
        "#", "P", "share", "fatality", "delay mean [5-95 %]"
    );
    for (i, c) in ctx.listed() {
        let f = &c.figures;
        let delay = match (f.mean_delay(), f.delay_range()) {
            (Some(mean), Some((a, b))) => format!(
                "{} [{}, {}]",
                ctx.steps_time(mean),
                fmt_time(ctx.seconds_in_unit(a as f64 * m.dt)),
                ctx.steps_time(b as f64)
            ),
            _ => "-".to_string(),
        };
        let _ = writeln!(
            out,
            "{:>4}  {:>10}  {:>5.1}%  {:>9}  {:<22}  {} · {} · {}",
            i + 1,
            fmt_probability(c.probability()),
            100.0 * c.share,
            f.fatality().map_or("-".to_string(), fmt_probability),
            delay,
            ctx.change_text(c),
            ctx.window_text(c),
            ctx.region_text(c)
        );
        if let Some(v) = verdicts.and_then(|v| v.get(i)) {
            let _ = writeln!(
                out,
                "      confirmed by the continuous system: {} [{}, {}], {} hits: {}",
                fmt_probability(v.estimate),
                fmt_probability(v.low),
                fmt_probability(v.high),
                v.hits,
                v.verdict
            );
        }
        let mm = &c.members;
        if i < r.members_searched && ctx.sequences > 0 {
            let n = mm.listed.len().min(ctx.sequences);
            let listed = if n == 1 {
                "the heaviest sequence holds".to_string()
            } else {
                format!("the {n} heaviest sequences hold")
            };
            let takes = match mm.for_99 {
                Count::Exact(1) => "1 sequence".to_string(),
                c => format!("{} sequences", count_text(c)),
            };
            let _ = writeln!(
                out,
                "      {listed} {} of it ({}); 99 % of it takes {takes}{}",
                fmt_probability(mm.listed_share * c.probability()),
                share_text(mm.listed_share),
                if mm.incomplete {
                    " (the search stopped at its budget)"
                } else {
                    ""
                }
            );
            for member in mm.listed.iter().take(ctx.sequences) {
                let cells = ctx.member_cells(member);
                let _ = writeln!(
                    out,
                    "        {}  {} steps  {} → {event}",
                    fmt_probability(member.weight),
                    cells.len(),
                    abbreviated(&cells)
                );
            }
        }
    }
    out
}

/// The JSON report.
pub fn json(ctx: &ClassContext<'_>) -> Value {
    let r = ctx.report;
    let d = &r.decomposition;
    let m = ctx.model;
    let classes: Vec<Value> = ctx
        .listed()
        .map(|(i, c)| {
            let f = &c.figures;
            let mut v = json!({
                "rank": i + 1,
                "probability": c.probability(),
                "share": c.share,
                "change": ctx.change_text(c),
                "change_components": r.labels.labels[c.label].changes.iter().map(|ch| {
                    let comp = &m.space.components[ch.component];
                    json!({"component": comp.name, "from": comp.values[ch.from as usize], "to": comp.values[ch.to as usize]})
                }).collect::<Vec<_>>(),
                "window": {
                    "from": ctx.seconds_in_unit(c.window_range.0),
                    "to": ctx.seconds_in_unit(c.window_range.1),
                    "unit": ctx.unit(),
                },
                "region": region_json(ctx, c),
                "exposure": f.exposure,
                "fatality": f.fatality(),
                "delay": {
                    "mean_steps": f.mean_delay(),
                    "p5_steps": f.delay_range().map(|r| r.0),
                    "p95_steps": f.delay_range().map(|r| r.1),
                    "unit_steps": m.dt / m.time_unit.seconds(),
                    "by_steps": f.delay,
                },
                "sequences": c.members.listed.iter().take(ctx.sequences).map(|member| {
                    json!({"weight": member.weight, "steps": member.states.len(), "cells": ctx.member_cells(member)})
                }).collect::<Vec<_>>(),
                "sequences_listed_share": c.members.listed_share,
                "sequences_incomplete": c.members.incomplete,
                "sequences_for_99_percent": match c.members.for_99 {
                    Count::Exact(n) => json!({"exact": n}),
                    Count::AtLeast(n) => json!({"at_least": n}),
                },
            });
            if let Some(verdict) = ctx.verdicts.and_then(|v| v.get(i))
                && let Value::Object(fields) = &mut v
            {
                fields.insert(
                    "confirmation".into(),
                    json!({
                        "estimate": verdict.estimate,
                        "low": verdict.low,
                        "high": verdict.high,
                        "hits": verdict.hits,
                        "verdict": verdict.verdict,
                    }),
                );
            }
            v
        })
        .collect();
    json!({
        "scenario": m.name,
        "top_event": m.top_events[r.event].name,
        "mission_steps": r.mission_steps,
        "mission_time": ctx.seconds_in_unit(r.mission_steps as f64 * m.dt),
        "time_unit": ctx.unit(),
        "total": d.total,
        "initial": d.initial,
        "no_change": d.no_change,
        "fault": d.fault,
        "residual": d.residual(),
        "window": ctx.seconds_in_unit(r.spec.window_seconds),
        "bins": r.spec.bins.iter().map(|b| json!({
            "variable": m.space.variables[b.variable].name,
            "edges": b.edges,
        })).collect::<Vec<_>>(),
        "regimes": r.spec.regimes,
        "class_count": r.classes.len(),
        "sequences_searched_classes": r.members_searched,
        "classes": classes,
    })
}

fn region_json(ctx: &ClassContext<'_>, c: &ScenarioClass) -> Value {
    let r = ctx.report;
    let key = &r.regions[c.region];
    let space = &ctx.model.space;
    let bins: Vec<Value> = r
        .spec
        .bins
        .iter()
        .zip(&key.bins)
        .map(|(b, &bin)| {
            let v = &space.variables[b.variable];
            let bin = bin as usize;
            let lo = (bin > 0).then(|| b.edges[bin - 1]);
            let hi = b.edges.get(bin).copied();
            json!({"variable": v.name, "unit": v.unit, "from": lo, "to": hi})
        })
        .collect();
    json!({"text": ctx.region_text(c), "bins": bins, "regime": key.regime})
}

/// The CSV report: one row per class.
pub fn csv(ctx: &ClassContext<'_>, out: &mut dyn Write) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(out);
    let number = super::csv::number;
    w.write_record([
        "rank",
        "probability",
        "share",
        "change",
        "window_from",
        "window_to",
        "region",
        "exposure",
        "fatality",
        "delay_mean_steps",
        "delay_p5_steps",
        "delay_p95_steps",
        "verdict",
        "sequences_listed_share",
        "top_sequence",
    ])
    .map_err(std::io::Error::other)?;
    for (i, c) in ctx.listed() {
        let f = &c.figures;
        let verdict = ctx
            .verdicts
            .and_then(|v| v.get(i))
            .map_or(String::new(), |v| v.verdict.clone());
        let top = c
            .members
            .listed
            .first()
            .map_or(String::new(), |m| ctx.member_cells(m).join(" > "));
        w.write_record([
            (i + 1).to_string(),
            number(c.probability()),
            number(c.share),
            ctx.change_text(c).to_string(),
            number(ctx.seconds_in_unit(c.window_range.0)),
            number(ctx.seconds_in_unit(c.window_range.1)),
            ctx.region_text(c),
            number(f.exposure),
            f.fatality().map_or(String::new(), number),
            f.mean_delay().map_or(String::new(), number),
            f.delay_range().map_or(String::new(), |r| r.0.to_string()),
            f.delay_range().map_or(String::new(), |r| r.1.to_string()),
            verdict,
            number(c.members.listed_share),
            top,
        ])
        .map_err(std::io::Error::other)?;
    }
    w.flush()
}
