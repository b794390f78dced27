//! The analytic test system: each variable drifts at a constant velocity, optionally relaxed by
//! a linear decay, `dx/dt = f(n) · (v - k x)`, solved in closed form. Components scale the speed
//! by a factor per state, so faults change the dynamics as brakes do. Because the step is exact,
//! the true `g` of every cell is known and the quadrature can be checked against it.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::{System, SystemContext, parse_params};
use crate::scenario::de::Real;
use crate::scenario::source::{KeyPath, Problem};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DriftParams {
    /// Velocity per variable name, in variable units per second; variables left out stay put.
    #[serde(default)]
    velocity: BTreeMap<String, Real>,
    /// Decay rate per variable name, per second; 0 when left out.
    #[serde(default)]
    decay: BTreeMap<String, Real>,
    /// Speed factor per component state, by component name (negative reverses the drift).
    #[serde(default)]
    speed_factor: BTreeMap<String, Vec<Real>>,
}

/// `dx_d/dt = f(n) (v_d - k_d x_d)` with `f(n)` the product of the components' factors.
#[derive(Debug, Clone)]
pub struct Drift {
    velocity: Vec<f64>,
    decay: Vec<f64>,
    /// `factors[m][state]`; all ones for components without factors.
    factors: Vec<Vec<f64>>,
}

impl Drift {
    pub fn new(velocity: Vec<f64>, decay: Vec<f64>, factors: Vec<Vec<f64>>) -> Self {
        Self {
            velocity,
            decay,
            factors,
        }
    }

    pub(super) fn build(table: toml::Table, ctx: &SystemContext<'_>) -> Result<Self, Problem> {
        let params: DriftParams = parse_params(table)?;
        let base = KeyPath::root().key("system");
        let per_variable =
            |key: &str, given: &BTreeMap<String, Real>| -> Result<Vec<f64>, Problem> {
                let mut out = vec![0.0; ctx.variables.len()];
                for (name, value) in given {
                    let Some(i) = ctx.variables.iter().position(|v| &v.name == name) else {
                        return Err(Problem::new(
                            base.key(key).key(name),
                            format!("no variable is named `{name}` (variables: {})", names(ctx)),
                        ));
                    };
                    if !value.value.is_finite() {
                        return Err(Problem::new(
                            base.key(key).key(name),
                            "must be a finite number",
                        ));
                    }
                    out[i] = value.value;
                }
                Ok(out)
            };
        let velocity = per_variable("velocity", &params.velocity)?;
        let decay = per_variable("decay", &params.decay)?;
        for (name, &k) in ctx.variables.iter().zip(&decay) {
            if k < 0.0 {
                return Err(Problem::new(
                    base.key("decay").key(&name.name),
                    format!("decay {k} is negative; a decay rate is >= 0"),
                ));
            }
        }
        let mut factors: Vec<Vec<f64>> = ctx
            .components
            .iter()
            .map(|c| vec![1.0; c.values.len()])
            .collect();
        for (name, values) in &params.speed_factor {
            let key = base.key("speed_factor").key(name);
            let Some(m) = ctx.components.iter().position(|c| &c.name == name) else {
                let valid: Vec<_> = ctx
                    .components
                    .iter()
                    .map(|c| format!("`{}`", c.name))
                    .collect();
                return Err(Problem::new(
                    key,
                    format!(
                        "no component is named `{name}` (components: {})",
                        valid.join(", ")
                    ),
                ));
            };
            let states = ctx.components[m].values.len();
            if values.len() != states {
                return Err(Problem::new(
                    key,
                    format!(
                        "gives {} factors; component `{name}` has {states} states",
                        values.len()
                    ),
                ));
            }
            for (i, v) in values.iter().enumerate() {
                if !v.value.is_finite() {
                    return Err(Problem::new(
                        key.index(i),
                        format!("factor {} is not a finite number", v.value),
                    ));
                }
            }
            factors[m] = values.iter().map(|v| v.value).collect();
        }
        Ok(Self {
            velocity,
            decay,
            factors,
        })
    }

    fn speed(&self, components: &[u32]) -> f64 {
        self.factors
            .iter()
            .zip(components)
            .map(|(f, &s)| f[s as usize])
            .product()
    }
}

fn names(ctx: &SystemContext<'_>) -> String {
    ctx.variables
        .iter()
        .map(|v| format!("`{}`", v.name))
        .collect::<Vec<_>>()
        .join(", ")
}

impl System for Drift {
    fn kind(&self) -> &'static str {
        "drift"
    }

    fn fingerprint(&self) -> String {
        format!("{self:?}")
    }

    fn step(&self, dt: f64, state: &mut [f64], _modes: &mut [u32], components: &[u32]) {
        let t = dt * self.speed(components);
        for ((x, &v), &k) in state.iter_mut().zip(&self.velocity).zip(&self.decay) {
            if k == 0.0 {
                *x += v * t;
            } else {
                // x(t) = v/k + (x0 - v/k) e^{-k t}
                let e = (-k * t).exp();
                *x = *x * e + v * (-(-k * t).exp_m1()) / k;
            }
        }
    }
}
