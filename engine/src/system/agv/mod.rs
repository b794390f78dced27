//! The autonomous ground vehicle of the paper's case study (semantics §7): a two-track vehicle
//! with Fiala tires under a hybrid-state controller, braking through a brake that may be faulty.
//!
//! `[system] kind = "agv"` reads the controller design and the brake model from the scenario
//! and the vehicle from a parameter file (`vehicle = "…"`, relative to the scenario; the
//! built-in 2009 Lincoln MKS when left out). One chain step is a whole number of RK4 steps.

pub mod controller;
pub mod footprint;
pub mod lanes;
pub mod lanewise;
pub mod lqr;
pub mod observer;
pub mod params;
pub mod rk4;
pub mod threshold;
pub mod tire;
pub mod vehicle;

use serde::Deserialize;

use self::controller::{Controller, ControllerParams, Tuning};
use self::lqr::LqrWeights;
use self::params::{GRAVITY, VehicleParams};
use self::rk4::{Substeps, rk4_step};
use self::threshold::{Brake, GapText, SpeedRange, Threshold};
use self::vehicle::{Input, R, State, U, V, Vehicle};
use super::{SampleBatch, System, SystemContext, parse_params};
use crate::format::fmt_time;
use crate::scenario::de::Real;
use crate::scenario::source::{KeyPath, Problem};
use crate::system::footprint::{EditReach, Footprint};

/// The RK4 step when a scenario gives none, s.
pub const DEFAULT_STEP: f64 = 1.0 / 180.0;

/// Largest `h × rate` allowed for the fastest tire dynamics; classical RK4 is stable on the
/// negative real axis up to 2.785.
const STABILITY_LIMIT: f64 = 2.5;

/// The variable names the system needs, in the state order it uses.
pub const VARIABLES: [&str; 6] = ["u", "v", "r", "x", "y", "psi"];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AgvDoc {
    /// Vehicle parameter file, relative to the scenario's directory.
    vehicle: Option<String>,
    /// RK4 step, s.
    step: Option<Real>,
    /// The component that is the brake (default: `brake`, when there is one).
    brake_component: Option<String>,
    /// Fraction of the commanded brake force each brake state delivers.
    brake_delivery: Option<Vec<Real>>,
    /// m/s
    speed_limit: Real,
    /// m
    sensor_range: Real,
    /// m
    target_x: Real,
    /// s
    time_gap: Real,
    /// m; or `light_brake_gap`
    light_brake_clearance: Option<Real>,
    /// s (threshold = gap × forward speed); or `light_brake_clearance`
    light_brake_gap: Option<GapText>,
    /// m; or `strong_brake_gap`
    strong_brake_clearance: Option<Real>,
    /// s; or `strong_brake_clearance`
    strong_brake_gap: Option<GapText>,
    /// g
    light_brake_g: Real,
    /// g
    strong_brake_g: Real,
    #[serde(default)]
    tuning: TuningDoc,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct TuningDoc {
    /// 1/s
    speed_gain: Option<Real>,
    /// m/s²
    accel_max: Option<Real>,
    /// 1/s
    follow_gap_gain: Option<Real>,
    /// m
    standstill_gap: Option<Real>,
    /// g
    comfort_decel_g: Option<Real>,
    /// m
    lqr_offset: Option<Real>,
    /// rad
    lqr_yaw: Option<Real>,
    /// rad
    lqr_steer: Option<Real>,
}

/// How the brake component maps to delivered brake force.
#[derive(Debug, Clone, PartialEq)]
pub struct BrakeModel {
    /// Index of the brake among the scenario's components; `None`: the brake never fails.
    pub component: Option<usize>,
    /// Fraction delivered per brake state.
    pub delivery: Vec<f64>,
}

impl BrakeModel {
    /// A brake that always delivers everything.
    pub fn perfect() -> Self {
        Self {
            component: None,
            delivery: vec![1.0],
        }
    }

    #[inline]
    pub fn delivery(&self, components: &[u32]) -> f64 {
        match self.component {
            Some(m) => components
                .get(m)
                .and_then(|&s| self.delivery.get(s as usize))
                .copied()
                .unwrap_or(f64::NAN),
            None => 1.0,
        }
    }
}

/// The vehicle, its controller and its brake: one deterministic step of the chain.
#[derive(Debug, Clone)]
pub struct Agv {
    pub vehicle: Vehicle,
    pub controller: Controller,
    pub brake: BrakeModel,
    /// Requested RK4 step, s.
    pub step: f64,
    /// Position of each of `VARIABLES` in the scenario's variable order.
    order: [usize; 6],
}

impl Agv {
    /// The system on the scenario's variable order `u, v, r, x, y, psi`.
    pub fn new(
        vehicle: VehicleParams,
        controller: ControllerParams,
        brake: BrakeModel,
        step: f64,
    ) -> Result<Self, String> {
        let vehicle = Vehicle::new(vehicle);
        let controller = Controller::new(controller, &vehicle)?;
        Ok(Self {
            vehicle,
            controller,
            brake,
            step,
            order: [0, 1, 2, 3, 4, 5],
        })
    }

    pub(super) fn build(table: toml::Table, ctx: &SystemContext<'_>) -> Result<Self, Problem> {
        let doc: AgvDoc = parse_params(table)?;
        let base = KeyPath::root().key("system");
        let order = variable_order(ctx)?;
        let step_value = doc.step.as_ref().map_or(DEFAULT_STEP, |s| s.value);
        let step_key = if doc.step.is_some() {
            base.key("step")
        } else {
            KeyPath::root().key("time").key("dt")
        };
        let substeps = Substeps::dividing(ctx.dt, step_value).map_err(|m| {
            let hint = if doc.step.is_some() {
                String::new()
            } else {
                " (the default RK4 step is 1/180 s; set `system.step` to one that divides dt)"
                    .to_string()
            };
            Problem::new(step_key.clone(), format!("{m}{hint}"))
        })?;
        let vehicle = VehicleParams::for_scenario(doc.vehicle.as_deref(), ctx.base_dir)?;
        let brake = brake_model(&doc, ctx, &base)?;
        let speed = &ctx.variables[order[0]];
        let speed_range = SpeedRange {
            upper: speed.upper,
            key: KeyPath::root()
                .key("variables")
                .index(order[0])
                .key("upper"),
        };
        let controller = controller_params(&doc, &base, &speed_range)?;
        let agv = Self::new(vehicle, controller, brake, step_value).map_err(|m| {
            Problem::new(
                base.key("tuning"),
                format!("lane-keeping design failed: {m}"),
            )
        })?;
        let stiff = agv.vehicle.stiffest_rate() * substeps.h;
        if stiff > STABILITY_LIMIT {
            return Err(Problem::new(
                step_key,
                format!(
                    "the RK4 step {:.6} s is too long for the tire dynamics (fastest rate {:.1} /s at the end of the low-speed blend; h × rate = {stiff:.2} > {STABILITY_LIMIT}); use a shorter step",
                    substeps.h,
                    agv.vehicle.stiffest_rate()
                ),
            ));
        }
        Ok(Self { order, ..agv })
    }

    /// Advances `x` (in the order `u, v, r, x, y, psi`) by `duration` seconds in RK4 steps of
    /// about `self.step` (exactly `duration / n`) with the brake delivering `delivery`.
    #[inline]
    pub fn advance(&self, x: &mut State, duration: f64, delivery: f64) {
        self.advance_observed(x, duration, delivery, &observer::Unobserved);
    }

    /// `advance`, showing `observer` every decision the controller takes on the way (the
    /// same arithmetic: observing changes no bit of the result).
    #[inline]
    pub(crate) fn advance_observed<O: observer::Observer>(
        &self,
        x: &mut State,
        duration: f64,
        delivery: f64,
        observer: &O,
    ) {
        let count = (duration / self.step).round().max(1.0);
        let h = duration / count;
        let f = |_t: f64, s: &State| {
            let d = self.controller.decide(&self.vehicle, s, delivery);
            observer.saw(self, s, &d);
            self.vehicle.derivative(s, &d.input)
        };
        for i in 0..count as u32 {
            rk4_step(&f, f64::from(i) * h, x, h);
            Vehicle::stop_rule(x);
            if x[U] == 0.0 && x[V] == 0.0 && x[R] == 0.0 && f(0.0, x) == [0.0; 6] {
                // At rest and held: the state is a fixed point of the flow, so the remaining
                // steps would leave it exactly as it is.
                break;
            }
        }
    }
}

/// Integrates `x` open-loop under `control(t, x)` from `t0` for `steps` RK4 steps of `h`,
/// with the stop rule after each step: for tests and reference runs.
pub fn integrate<F>(vehicle: &Vehicle, x: &mut State, t0: f64, h: f64, steps: u32, control: F)
where
    F: Fn(f64, &State) -> Input,
{
    let f = |t: f64, s: &State| vehicle.derivative(s, &control(t, s));
    for i in 0..steps {
        rk4_step(&f, t0 + f64::from(i) * h, x, h);
        Vehicle::stop_rule(x);
    }
}

fn variable_order(ctx: &SystemContext<'_>) -> Result<[usize; 6], Problem> {
    let key = KeyPath::root().key("variables");
    if ctx.variables.len() != VARIABLES.len() {
        return Err(Problem::new(
            key,
            format!(
                "the agv system has the six states {}; the scenario defines {} variables",
                VARIABLES.map(|v| format!("`{v}`")).join(", "),
                ctx.variables.len()
            ),
        ));
    }
    let mut order = [0; 6];
    for (slot, name) in order.iter_mut().zip(VARIABLES) {
        *slot = ctx
            .variables
            .iter()
            .position(|v| v.name == name)
            .ok_or_else(|| {
                Problem::new(
                    key.clone(),
                    format!(
                        "the agv system needs a variable named `{name}` (its states are {})",
                        VARIABLES.map(|v| format!("`{v}`")).join(", ")
                    ),
                )
            })?;
    }
    Ok(order)
}

fn brake_model(
    doc: &AgvDoc,
    ctx: &SystemContext<'_>,
    base: &KeyPath,
) -> Result<BrakeModel, Problem> {
    let valid = || ctx.component_names();
    let component = match &doc.brake_component {
        Some(name) => Some(
            ctx.components
                .iter()
                .position(|c| &c.name == name)
                .ok_or_else(|| {
                    Problem::new(
                        base.key("brake_component"),
                        format!("no component is named `{name}` (components: {})", valid()),
                    )
                })?,
        ),
        None => ctx.components.iter().position(|c| c.name == "brake"),
    };
    let Some(m) = component else {
        if doc.brake_delivery.is_some() {
            return Err(Problem::new(
                base.key("brake_delivery"),
                format!(
                    "there is no brake component to apply it to: name one with `brake_component` (components: {})",
                    valid()
                ),
            ));
        }
        return Ok(BrakeModel::perfect());
    };
    let states = &ctx.components[m];
    let Some(given) = &doc.brake_delivery else {
        return Err(Problem::new(
            base.key("brake_delivery"),
            format!(
                "missing key `brake_delivery`: the fraction of the commanded brake force each state of `{}` delivers ({} numbers, e.g. [1.0, 0.5, 0.25])",
                states.name,
                states.values.len()
            ),
        ));
    };
    if given.len() != states.values.len() {
        return Err(Problem::new(
            base.key("brake_delivery"),
            format!(
                "gives {} fractions; component `{}` has {} states ({})",
                given.len(),
                states.name,
                states.values.len(),
                states.values.join(", ")
            ),
        ));
    }
    let mut delivery = Vec::with_capacity(given.len());
    for (i, d) in given.iter().enumerate() {
        if !(d.value.is_finite() && (0.0..=1.0).contains(&d.value)) {
            return Err(Problem::new(
                base.key("brake_delivery").index(i),
                format!("delivered fraction {} must lie in [0, 1]", d.value),
            ));
        }
        delivery.push(d.value);
    }
    Ok(BrakeModel {
        component: Some(m),
        delivery,
    })
}

fn controller_params(
    doc: &AgvDoc,
    base: &KeyPath,
    speeds: &SpeedRange,
) -> Result<ControllerParams, Problem> {
    let positive = |r: &Real, key: KeyPath, what: &str| -> Result<f64, Problem> {
        if r.value.is_finite() && r.value > 0.0 {
            Ok(r.value)
        } else {
            Err(Problem::new(
                key,
                format!("{what} is {}; it must be a number > 0", r.value),
            ))
        }
    };
    let tuning_key = base.key("tuning");
    let t = &doc.tuning;
    let d = Tuning::DEFAULT;
    let opt = |r: &Option<Real>,
               name: &str,
               what: &str,
               default: f64,
               scale: f64|
     -> Result<f64, Problem> {
        match r {
            Some(r) => Ok(positive(r, tuning_key.key(name), what)? * scale),
            None => Ok(default),
        }
    };
    let tuning = Tuning {
        speed_gain: opt(
            &t.speed_gain,
            "speed_gain",
            "the speed gain",
            d.speed_gain,
            1.0,
        )?,
        accel_max: opt(
            &t.accel_max,
            "accel_max",
            "the largest acceleration",
            d.accel_max,
            1.0,
        )?,
        follow_gap_gain: opt(
            &t.follow_gap_gain,
            "follow_gap_gain",
            "the gap gain",
            d.follow_gap_gain,
            1.0,
        )?,
        standstill_gap: match &t.standstill_gap {
            Some(r) if r.value.is_finite() && r.value >= 0.0 => r.value,
            Some(r) => {
                return Err(Problem::new(
                    tuning_key.key("standstill_gap"),
                    format!(
                        "the standstill gap is {}; it must be a number >= 0",
                        r.value
                    ),
                ));
            }
            None => d.standstill_gap,
        },
        comfort_decel: opt(
            &t.comfort_decel_g,
            "comfort_decel_g",
            "the comfort deceleration",
            d.comfort_decel,
            GRAVITY,
        )?,
        lqr: LqrWeights {
            offset: opt(
                &t.lqr_offset,
                "lqr_offset",
                "the LQR offset weight",
                d.lqr.offset,
                1.0,
            )?,
            yaw: opt(&t.lqr_yaw, "lqr_yaw", "the LQR yaw weight", d.lqr.yaw, 1.0)?,
            steer: opt(
                &t.lqr_steer,
                "lqr_steer",
                "the LQR steer weight",
                d.lqr.steer,
                1.0,
            )?,
        },
    };
    let speed_limit = positive(&doc.speed_limit, base.key("speed_limit"), "the speed limit")?;
    let sensor_range = positive(
        &doc.sensor_range,
        base.key("sensor_range"),
        "the sensor range",
    )?;
    if !doc.target_x.value.is_finite() {
        return Err(Problem::new(
            base.key("target_x"),
            "must be a finite number",
        ));
    }
    let time_gap = positive(&doc.time_gap, base.key("time_gap"), "the time gap")?;
    let light = threshold::read(
        Brake::Light,
        doc.light_brake_clearance.as_ref(),
        doc.light_brake_gap.as_ref(),
        time_gap,
    )?;
    let strong = threshold::read(
        Brake::Strong,
        doc.strong_brake_clearance.as_ref(),
        doc.strong_brake_gap.as_ref(),
        time_gap,
    )?;
    threshold::check(&light, &strong, sensor_range, speeds)?;
    let p = ControllerParams {
        speed_limit,
        sensor_range,
        target_x: doc.target_x.value,
        time_gap,
        light_brake: light.0,
        strong_brake: strong.0,
        light_brake_decel: positive(
            &doc.light_brake_g,
            base.key("light_brake_g"),
            "the light-brake deceleration",
        )? * GRAVITY,
        strong_brake_decel: positive(
            &doc.strong_brake_g,
            base.key("strong_brake_g"),
            "the strong-brake deceleration",
        )? * GRAVITY,
        tuning,
    };
    if p.strong_brake_decel < p.light_brake_decel {
        return Err(Problem::new(
            base.key("strong_brake_g"),
            format!(
                "the strong-brake deceleration ({} g) is below the light one ({} g)",
                p.strong_brake_decel / GRAVITY,
                p.light_brake_decel / GRAVITY
            ),
        ));
    }
    Ok(p)
}

impl System for Agv {
    fn kind(&self) -> &'static str {
        "agv"
    }

    /// The inputs the step depends on (the LQR gains follow from them).
    fn fingerprint(&self) -> String {
        format!(
            "vehicle={:?} controller={:?} brake={:?} step={:e} order={:?}",
            self.vehicle.params, self.controller.params, self.brake, self.step, self.order
        )
    }

    fn steps_per_sample(&self, dt: f64) -> Option<u64> {
        Some((dt / self.step).round().max(1.0) as u64)
    }

    /// The points `lanewise::LANES` at a time (`lanes.rs`), the same end states as `step`.
    fn step_batch(&self, dt: f64, batch: &mut super::SampleBatch, components: &[u32]) {
        self.step_batch_lanes(dt, batch, components);
    }

    fn step_batch_traced(
        &self,
        dt: f64,
        batch: &mut SampleBatch,
        components: &[u32],
        footprint: &mut Footprint,
        stepping: super::Stepping,
    ) -> bool {
        footprint::step_batch_traced(self, dt, batch, components, footprint, stepping);
        true
    }

    fn records_footprints(&self) -> bool {
        true
    }

    fn edit_reach(&self, before: &dyn System) -> Option<EditReach> {
        let before: &dyn std::any::Any = before;
        footprint::edit_reach(before.downcast_ref::<Agv>()?, self)
    }

    fn step(&self, dt: f64, state: &mut [f64], _modes: &mut [u32], components: &[u32]) {
        let mut x: State = [0.0; 6];
        for (slot, &i) in x.iter_mut().zip(&self.order) {
            *slot = state[i];
        }
        self.advance(&mut x, dt, self.brake.delivery(components));
        for (&value, &i) in x.iter().zip(&self.order) {
            state[i] = value;
        }
    }

    /// The controller's mode (lane tracking, vehicle following, light or strong brake).
    fn regime(&self, state: &[f64], _modes: &[u32], components: &[u32]) -> Option<String> {
        let mut x: State = [0.0; 6];
        for (slot, &i) in x.iter_mut().zip(&self.order) {
            *slot = state.get(i).copied().unwrap_or(f64::NAN);
        }
        let delivery = self.brake.delivery(components);
        let d = self.controller.decide(&self.vehicle, &x, delivery);
        Some(d.mode.name().to_string())
    }

    fn annotate(&self, state: &[f64], _modes: &[u32], components: &[u32]) -> Vec<(String, String)> {
        let mut x: State = [0.0; 6];
        for (slot, &i) in x.iter_mut().zip(&self.order) {
            *slot = state.get(i).copied().unwrap_or(f64::NAN);
        }
        let delivery = self.brake.delivery(components);
        let d = self.controller.decide(&self.vehicle, &x, delivery);
        let mut out = vec![
            ("Controller mode".to_string(), d.mode.name().to_string()),
            ("Clearance".to_string(), format!("{:.2} m", d.clearance)),
        ];
        // A time-gap threshold depends on the speed: show where it lies in this state.
        let p = &self.controller.params;
        for (what, threshold) in [("Light", p.light_brake), ("Strong", p.strong_brake)] {
            if let Threshold::TimeGap(gap) = threshold {
                out.push((
                    format!("{what}-brake clearance"),
                    format!(
                        "{:.2} m ({} s × {:.2} m/s)",
                        threshold.at(x[U]),
                        fmt_time(gap),
                        x[U]
                    ),
                ));
            }
        }
        out.push((
            "Acceleration asked".to_string(),
            format!("{:.3} m/s² ({:.3} g)", d.accel, d.accel / GRAVITY),
        ));
        if d.input.brake > 0.0 || d.accel < 0.0 {
            out.push((
                "Brake force delivered".to_string(),
                format!(
                    "{:.0} N ({:.0}% of the command)",
                    d.input.brake,
                    delivery * 100.0
                ),
            ));
        }
        if d.input.traction > 0.0 {
            out.push((
                "Traction force".to_string(),
                format!("{:.0} N", d.input.traction),
            ));
        }
        out.push((
            "Steer angle".to_string(),
            format!("{:.4} rad", d.input.steer),
        ));
        out
    }
}
