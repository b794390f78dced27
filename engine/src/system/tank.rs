//! The unheated holdup tank of Aldemir (1987): pumps fill, valves drain, each delivering unit
//! moving the level at a fixed rate, under a hysteresis controller kept as a controller mode.
//!
//! Between two crossings of the switching levels the net flow is constant, so a step is solved
//! exactly: the step finds each crossing time inside it, switches the command there, and goes
//! on with the new flow. No integrator, no step-size error. Flows are per hour; `step` gets
//! seconds and converts.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::{System, SystemContext, parse_params};
use crate::scenario::de::Real;
use crate::scenario::source::{KeyPath, Problem};
use crate::space::Discrete;

/// Seconds per hour: flows are given per hour.
const HOUR: f64 = 3600.0;

/// Mode values of the controller's command, in the order of `MODE_NAMES`.
pub const START: u32 = 0;
pub const HIGH: u32 = 1;
pub const LOW: u32 = 2;

/// The controller mode's name and values as scenarios and cell vectors use them.
pub const MODE: &str = "command";
pub const MODE_NAMES: [&str; 3] = ["start", "high", "low"];

/// What a unit does in one hardware state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Hardware {
    /// Working: delivers exactly when commanded on.
    Follows,
    /// Stuck on: always delivers.
    On,
    /// Stuck off: never delivers.
    Off,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TankDoc {
    /// Level units per hour that one delivering unit moves the level by.
    flow: Real,
    /// Level at which the controller turns every fill unit off and every drain unit on.
    high: Real,
    /// Level at which it turns every fill unit on and every drain unit off.
    low: Real,
    /// Components that raise the level when they deliver (pumps).
    fill: Vec<String>,
    /// Components that lower it (valves).
    drain: Vec<String>,
    /// Units commanded on before the level first reaches `high` or `low`.
    start_on: Vec<String>,
    /// What each component state does, by state name.
    hardware: BTreeMap<String, Hardware>,
}

/// One pump or valve.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    /// Index among the scenario's components.
    pub component: usize,
    /// The component's name, for annotations.
    pub name: String,
    /// +1 for a fill unit, -1 for a drain unit.
    pub sign: f64,
    /// Commanded on in the start mode.
    pub start_on: bool,
    /// Behaviour per component state.
    pub hardware: Vec<Hardware>,
}

/// The tank: `dx/dt = flow · (Σ delivering fill units − Σ delivering drain units)`, per hour.
#[derive(Debug, Clone, PartialEq)]
pub struct Tank {
    /// Level units per hour per delivering unit.
    pub flow: f64,
    pub high: f64,
    pub low: f64,
    pub units: Vec<Unit>,
    modes: Vec<Discrete>,
}

impl Tank {
    /// A tank from already checked parts (for tests and other front ends).
    pub fn new(flow: f64, high: f64, low: f64, units: Vec<Unit>) -> Self {
        Self {
            flow,
            high,
            low,
            units,
            modes: vec![Discrete {
                name: MODE.to_string(),
                label: "Controller command".to_string(),
                values: MODE_NAMES.iter().map(|s| s.to_string()).collect(),
            }],
        }
    }

    pub(super) fn build(table: toml::Table, ctx: &SystemContext<'_>) -> Result<Self, Problem> {
        let doc: TankDoc = parse_params(table)?;
        let base = KeyPath::root().key("system");
        if ctx.variables.len() != 1 {
            return Err(Problem::new(
                KeyPath::root().key("variables"),
                format!(
                    "the tank system has one continuous variable, the level; the scenario defines {}",
                    ctx.variables.len()
                ),
            ));
        }
        let flow = doc.flow.value;
        if !(flow.is_finite() && flow > 0.0) {
            return Err(Problem::new(
                base.key("flow"),
                format!(
                    "the flow per unit is {flow}; it must be a number > 0 (level units per hour)"
                ),
            ));
        }
        for (key, value) in [("high", doc.high.value), ("low", doc.low.value)] {
            if !value.is_finite() {
                return Err(Problem::new(base.key(key), "must be a finite number"));
            }
        }
        let (high, low) = (doc.high.value, doc.low.value);
        if low >= high {
            return Err(Problem::new(
                base.key("low"),
                format!("the low switching level ({low}) must be below the high one ({high})"),
            ));
        }
        let mut units: Vec<Unit> = Vec::new();
        for (role, names, sign) in [("fill", &doc.fill, 1.0), ("drain", &doc.drain, -1.0)] {
            for (i, name) in names.iter().enumerate() {
                let key = base.key(role).index(i);
                let Some(component) = ctx.components.iter().position(|c| &c.name == name) else {
                    return Err(Problem::new(
                        key,
                        format!(
                            "no component is named `{name}` (components: {})",
                            ctx.component_names()
                        ),
                    ));
                };
                if units.iter().any(|u| u.component == component) {
                    return Err(Problem::new(
                        key,
                        format!("component `{name}` is listed twice; a unit fills or drains, once"),
                    ));
                }
                units.push(Unit {
                    component,
                    name: name.clone(),
                    sign,
                    start_on: false,
                    hardware: Vec::new(),
                });
            }
        }
        if units.is_empty() {
            return Err(Problem::new(
                base.key("fill"),
                "the tank has no unit: name the components that fill (`fill`) and drain (`drain`)",
            ));
        }
        for (i, name) in doc.start_on.iter().enumerate() {
            let Some(unit) = units.iter_mut().find(|u| &u.name == name) else {
                return Err(Problem::new(
                    base.key("start_on").index(i),
                    format!(
                        "`{name}` is not a unit of the tank (units: {})",
                        unit_names(&units)
                    ),
                ));
            };
            unit.start_on = true;
        }
        for unit in &mut units {
            let component = &ctx.components[unit.component];
            for state in &component.values {
                let Some(&h) = doc.hardware.get(state) else {
                    return Err(Problem::new(
                        base.key("hardware"),
                        format!(
                            "says nothing of state `{state}` of component `{}`: give what it does (\"follows\" the command, always \"on\", always \"off\")",
                            component.name
                        ),
                    ));
                };
                unit.hardware.push(h);
            }
        }
        for state in doc.hardware.keys() {
            let used = units
                .iter()
                .any(|u| ctx.components[u.component].values.contains(state));
            if !used {
                return Err(Problem::new(
                    base.key("hardware").key(state),
                    format!(
                        "no unit has a state named `{state}` (units: {})",
                        unit_names(&units)
                    ),
                ));
            }
        }
        Ok(Self::new(flow, high, low, units))
    }

    /// Whether the controller commands a unit on in a mode: the high command drains, the low
    /// command fills, the start command is the scenario's `start_on`.
    pub fn commanded(unit: &Unit, mode: u32) -> bool {
        match mode {
            HIGH => unit.sign < 0.0,
            LOW => unit.sign > 0.0,
            _ => unit.start_on,
        }
    }

    /// Whether a unit delivers under a command mode and its hardware state.
    pub fn delivers(&self, unit: &Unit, mode: u32, components: &[u32]) -> bool {
        match unit.hardware[components[unit.component] as usize] {
            Hardware::Follows => Self::commanded(unit, mode),
            Hardware::On => true,
            Hardware::Off => false,
        }
    }

    /// The net rate of change of the level, in level units per hour.
    pub fn net_flow(&self, mode: u32, components: &[u32]) -> f64 {
        let delivering: f64 = self
            .units
            .iter()
            .filter(|u| self.delivers(u, mode, components))
            .map(|u| u.sign)
            .sum();
        self.flow * delivering
    }

    /// The command the controller holds at level `x`: at or above `high` the high command, at
    /// or below `low` the low one, in between the last one given.
    pub fn level_rule(&self, x: f64, mode: u32) -> u32 {
        if x >= self.high {
            HIGH
        } else if x <= self.low {
            LOW
        } else {
            mode
        }
    }

    /// Advances the level by `hours` exactly, switching the command at each crossing.
    pub fn advance(&self, x: &mut f64, mode: &mut u32, hours: f64, components: &[u32]) {
        if !x.is_finite() {
            return;
        }
        let mut left = hours;
        *mode = self.level_rule(*x, *mode);
        let mut wrapped = false;
        loop {
            let f = self.net_flow(*mode, components);
            // The switching level ahead of the level, if the command would change there.
            let ahead = if f > 0.0 && *mode != HIGH && *x < self.high {
                Some((self.high, HIGH))
            } else if f < 0.0 && *mode != LOW && *x > self.low {
                Some((self.low, LOW))
            } else {
                None
            };
            let Some((level, next)) = ahead else {
                *x += f * left;
                return;
            };
            let tau = (level - *x) / f;
            if tau > left {
                *x += f * left;
                return;
            }
            *x = level;
            *mode = next;
            left -= tau;
            // Back at a switching level: if the flows oscillate between the two levels, skip
            // the whole periods that fit in what is left (a very long step stays cheap).
            if !wrapped {
                let up = self.net_flow(LOW, components);
                let down = self.net_flow(HIGH, components);
                if up > 0.0 && down < 0.0 {
                    let span = self.high - self.low;
                    let period = span / up - span / down;
                    left %= period;
                    wrapped = true;
                }
            }
        }
    }
}

fn unit_names(units: &[Unit]) -> String {
    units
        .iter()
        .map(|u| format!("`{}`", u.name))
        .collect::<Vec<_>>()
        .join(", ")
}

impl System for Tank {
    fn kind(&self) -> &'static str {
        "tank"
    }

    fn modes(&self) -> &[Discrete] {
        &self.modes
    }

    fn default_modes(&self) -> Vec<u32> {
        vec![START]
    }

    fn fingerprint(&self) -> String {
        format!(
            "flow={:e} high={:e} low={:e} units={:?}",
            self.flow, self.high, self.low, self.units
        )
    }

    fn step(&self, dt: f64, state: &mut [f64], modes: &mut [u32], components: &[u32]) {
        self.advance(&mut state[0], &mut modes[0], dt / HOUR, components);
    }

    fn annotate(&self, state: &[f64], modes: &[u32], components: &[u32]) -> Vec<(String, String)> {
        let x = state.first().copied().unwrap_or(f64::NAN);
        let mode = self.level_rule(x, modes.first().copied().unwrap_or(START));
        let commanded: Vec<String> = self
            .units
            .iter()
            .map(|u| {
                let on = Self::commanded(u, mode);
                format!("{} {}", u.name, if on { "on" } else { "off" })
            })
            .collect();
        let delivering: Vec<&str> = self
            .units
            .iter()
            .filter(|u| self.delivers(u, mode, components))
            .map(|u| u.name.as_str())
            .collect();
        vec![
            ("Command".to_string(), commanded.join(", ")),
            (
                "Delivering".to_string(),
                if delivering.is_empty() {
                    "none".to_string()
                } else {
                    delivering.join(", ")
                },
            ),
            (
                "Net flow".to_string(),
                format!("{:+.3} per hour", self.net_flow(mode, components)),
            ),
        ]
    }
}
