//! Vehicle parameter files: `{ value, unit, source }` per parameter, units checked against what
//! the model expects, and the 2009 Lincoln MKS set built into the binary as the default.
//!
//! A file names the parameters of `VehicleParams` in SI units. Problems are placed at their
//! line and column in the vehicle file and reported under the scenario key that named it.

use std::path::Path;

use serde::Deserialize;

use crate::scenario::de::Real;
use crate::scenario::source::{KeyPath, Problem, SourceMap};

/// Standard gravity, m/s² (3rd CGPM, 1901). Decelerations given in g use it too.
pub const GRAVITY: f64 = 9.806_65;

/// The paper's car, built into the binary so that the paper's scenarios load with no file. The
/// file lives in the engine package (`engine/assets/vehicles/`), so that the engine is a crate
/// of its own; the repository's `assets/vehicles/` links to it, beside the scenarios that name
/// it by that path.
pub const LINCOLN_MKS_2009: &str = include_str!("../../../assets/vehicles/lincoln-mks-2009.toml");

/// Origin the built-in parameter set is reported under.
pub const LINCOLN_MKS_2009_ORIGIN: &str = "<built-in assets/vehicles/lincoln-mks-2009.toml>";

/// Largest vehicle file read, in bytes.
const MAX_VEHICLE_BYTES: u64 = 1024 * 1024;

/// A planar vehicle, SI units throughout.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleParams {
    pub name: String,
    /// kg
    pub mass: f64,
    /// m
    pub wheelbase: f64,
    /// m, for display
    pub length: f64,
    /// m, for display
    pub width: f64,
    /// Static fraction of the weight on the front axle.
    pub front_weight_fraction: f64,
    /// m
    pub track_front: f64,
    /// m
    pub track_rear: f64,
    /// m
    pub cg_height: f64,
    /// kg m²
    pub yaw_inertia: f64,
    /// Tire-road friction coefficient.
    pub mu: f64,
    /// Cornering stiffness per unit normal load, 1/rad (N/rad per N).
    pub cornering_stiffness_front: f64,
    pub cornering_stiffness_rear: f64,
    /// Drag coefficient times frontal area, m².
    pub drag_area: f64,
    /// kg/m³
    pub air_density: f64,
    /// Rolling resistance coefficient.
    pub rolling_resistance: f64,
    /// W
    pub engine_power: f64,
    pub driveline_efficiency: f64,
    /// N, total at the front wheels.
    pub max_traction_force: f64,
    /// Fraction of the brake force on the front axle.
    pub brake_front_share: f64,
    /// Road-wheel steer limit, rad.
    pub max_steer: f64,
    /// m/s: below it the model is kinematic.
    pub low_speed_blend_start: f64,
    /// m/s: above it the model is fully dynamic.
    pub low_speed_blend_end: f64,
    /// s
    pub kinematic_relaxation_time: f64,
}

impl VehicleParams {
    /// Distance from the centre of gravity to the front axle, m.
    pub fn cg_to_front(&self) -> f64 {
        self.wheelbase * (1.0 - self.front_weight_fraction)
    }

    /// Distance from the centre of gravity to the rear axle, m.
    pub fn cg_to_rear(&self) -> f64 {
        self.wheelbase * self.front_weight_fraction
    }

    /// Front and rear axle cornering stiffness at static load, N/rad.
    pub fn axle_cornering_stiffness(&self) -> (f64, f64) {
        let w = self.mass * GRAVITY;
        (
            self.cornering_stiffness_front * w * self.front_weight_fraction,
            self.cornering_stiffness_rear * w * (1.0 - self.front_weight_fraction),
        )
    }

    /// The built-in 2009 Lincoln MKS.
    pub fn lincoln_mks_2009() -> Result<Self, String> {
        Self::from_toml(LINCOLN_MKS_2009_ORIGIN, LINCOLN_MKS_2009)
    }

    /// Parses a vehicle file; the error names the file, line, column and key.
    pub fn from_toml(origin: &str, text: &str) -> Result<Self, String> {
        let root = toml::de::DeTable::parse(text).map_err(|e| {
            let source = SourceMap::without_spans(origin, text);
            source
                .at_span(
                    e.span(),
                    String::new(),
                    format!(
                        "TOML syntax error: {}",
                        e.message().lines().next().unwrap_or("")
                    ),
                )
                .to_string()
        })?;
        let source = SourceMap::new(origin, text, root.get_ref());
        let deserializer = toml::Deserializer::from(root);
        let doc: VehicleFile = serde_path_to_error::deserialize(deserializer).map_err(|e| {
            let key = KeyPath::from_serde(e.path());
            let message = crate::scenario::source::humanize_serde_message(e.inner().message());
            match e.inner().span() {
                Some(span) => source
                    .at_span(Some(span), key.to_string(), message)
                    .to_string(),
                None => source.locate(Problem::new(key, message)).to_string(),
            }
        })?;
        doc.check().map_err(|p| source.locate(p).to_string())
    }

    /// Reads the vehicle file a scenario names (relative to the scenario's directory), or the
    /// built-in set when it names none. Problems are reported under `system.vehicle`.
    pub fn for_scenario(named: Option<&str>, base_dir: &Path) -> Result<Self, Problem> {
        let key = KeyPath::root().key("system").key("vehicle");
        let Some(name) = named else {
            return Self::lincoln_mks_2009().map_err(|m| Problem::new(key, m));
        };
        let path = base_dir.join(name);
        let origin = path.display().to_string();
        let text = crate::bounded::read_text(&path, MAX_VEHICLE_BYTES).map_err(|e| {
            let why = match e {
                crate::bounded::BoundedReadError::TooLarge { .. } => format!(
                    "vehicle file {origin} is {} bytes; at most {MAX_VEHICLE_BYTES}",
                    std::fs::metadata(&path).map_or(0, |m| m.len())
                ),
                crate::bounded::BoundedReadError::Io(e)
                    if e.kind() == std::io::ErrorKind::NotFound =>
                {
                    format!(
                        "cannot read vehicle file {origin}: {e}; the path is relative to the \
                         scenario's folder (leave `vehicle` out for the built-in 2009 Lincoln MKS)"
                    )
                }
                e => format!("vehicle file {origin}: {e}"),
            };
            Problem::new(key.clone(), why)
        })?;
        Self::from_toml(&origin, &text)
            .map_err(|m| Problem::new(key, format!("in the vehicle file: {m}")))
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleFile {
    name: String,
    parameters: ParameterDocs,
}

/// One parameter as written: its value, the unit it is in, and where it comes from.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Quantity {
    value: Real,
    unit: String,
    source: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterDocs {
    mass: Quantity,
    wheelbase: Quantity,
    length: Quantity,
    width: Quantity,
    front_weight_fraction: Quantity,
    track_front: Quantity,
    track_rear: Quantity,
    cg_height: Quantity,
    yaw_inertia: Quantity,
    mu: Quantity,
    cornering_stiffness_front: Quantity,
    cornering_stiffness_rear: Quantity,
    drag_area: Quantity,
    air_density: Quantity,
    rolling_resistance: Quantity,
    engine_power: Quantity,
    driveline_efficiency: Quantity,
    max_traction_force: Quantity,
    brake_front_share: Quantity,
    max_steer: Quantity,
    low_speed_blend_start: Quantity,
    low_speed_blend_end: Quantity,
    kinematic_relaxation_time: Quantity,
}

/// What a parameter's value may be.
#[derive(Clone, Copy)]
enum Allowed {
    /// > 0
    Positive,
    /// >= 0
    NonNegative,
    /// in (0, 1)
    Fraction,
    /// in (0, 1]
    Efficiency,
}

impl VehicleFile {
    fn check(self) -> Result<VehicleParams, Problem> {
        let p = &self.parameters;
        let base = KeyPath::root().key("parameters");
        let get = |q: &Quantity, name: &str, unit: &str, range: Allowed| -> Result<f64, Problem> {
            let key = base.key(name);
            if q.unit.trim() != unit {
                return Err(Problem::new(
                    key.key("unit"),
                    format!("`{name}` is expected in `{unit}`, not `{}`", q.unit),
                ));
            }
            if q.source.trim().is_empty() {
                return Err(Problem::new(
                    key.key("source"),
                    format!("`{name}` needs a source (a reference, or \"estimate\")"),
                ));
            }
            let x = q.value.value;
            let ok = x.is_finite()
                && match range {
                    Allowed::Positive => x > 0.0,
                    Allowed::NonNegative => x >= 0.0,
                    Allowed::Fraction => x > 0.0 && x < 1.0,
                    Allowed::Efficiency => x > 0.0 && x <= 1.0,
                };
            if !ok {
                let want = match range {
                    Allowed::Positive => "a number > 0",
                    Allowed::NonNegative => "a number >= 0",
                    Allowed::Fraction => "a fraction strictly between 0 and 1",
                    Allowed::Efficiency => "a number in (0, 1]",
                };
                return Err(Problem::new(
                    key.key("value"),
                    format!("`{name}` is {x}; it must be {want}"),
                ));
            }
            Ok(x)
        };
        use Allowed::*;
        let out = VehicleParams {
            name: self.name.clone(),
            mass: get(&p.mass, "mass", "kg", Positive)?,
            wheelbase: get(&p.wheelbase, "wheelbase", "m", Positive)?,
            length: get(&p.length, "length", "m", Positive)?,
            width: get(&p.width, "width", "m", Positive)?,
            front_weight_fraction: get(
                &p.front_weight_fraction,
                "front_weight_fraction",
                "1",
                Fraction,
            )?,
            track_front: get(&p.track_front, "track_front", "m", Positive)?,
            track_rear: get(&p.track_rear, "track_rear", "m", Positive)?,
            cg_height: get(&p.cg_height, "cg_height", "m", NonNegative)?,
            yaw_inertia: get(&p.yaw_inertia, "yaw_inertia", "kg m^2", Positive)?,
            mu: get(&p.mu, "mu", "1", Positive)?,
            cornering_stiffness_front: get(
                &p.cornering_stiffness_front,
                "cornering_stiffness_front",
                "1/rad",
                Positive,
            )?,
            cornering_stiffness_rear: get(
                &p.cornering_stiffness_rear,
                "cornering_stiffness_rear",
                "1/rad",
                Positive,
            )?,
            drag_area: get(&p.drag_area, "drag_area", "m^2", NonNegative)?,
            air_density: get(&p.air_density, "air_density", "kg/m^3", NonNegative)?,
            rolling_resistance: get(
                &p.rolling_resistance,
                "rolling_resistance",
                "1",
                NonNegative,
            )?,
            engine_power: get(&p.engine_power, "engine_power", "W", Positive)?,
            driveline_efficiency: get(
                &p.driveline_efficiency,
                "driveline_efficiency",
                "1",
                Efficiency,
            )?,
            max_traction_force: get(
                &p.max_traction_force,
                "max_traction_force",
                "N",
                NonNegative,
            )?,
            brake_front_share: get(&p.brake_front_share, "brake_front_share", "1", Efficiency)?,
            max_steer: get(&p.max_steer, "max_steer", "rad", Positive)?,
            low_speed_blend_start: get(
                &p.low_speed_blend_start,
                "low_speed_blend_start",
                "m/s",
                Positive,
            )?,
            low_speed_blend_end: get(
                &p.low_speed_blend_end,
                "low_speed_blend_end",
                "m/s",
                Positive,
            )?,
            kinematic_relaxation_time: get(
                &p.kinematic_relaxation_time,
                "kinematic_relaxation_time",
                "s",
                Positive,
            )?,
        };
        if out.max_steer > 1.0 {
            return Err(Problem::new(
                base.key("max_steer").key("value"),
                format!(
                    "`max_steer` is {} rad; the model takes road-wheel angles up to 1 rad",
                    out.max_steer
                ),
            ));
        }
        if out.low_speed_blend_end <= out.low_speed_blend_start {
            return Err(Problem::new(
                base.key("low_speed_blend_end").key("value"),
                format!(
                    "`low_speed_blend_end` ({}) must exceed `low_speed_blend_start` ({})",
                    out.low_speed_blend_end, out.low_speed_blend_start
                ),
            ));
        }
        if out.mu > 3.0 {
            return Err(Problem::new(
                base.key("mu").key("value"),
                format!(
                    "`mu` is {}; a tire-road friction coefficient above 3 is not physical",
                    out.mu
                ),
            ));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_car_loads() {
        let p = VehicleParams::lincoln_mks_2009().unwrap();
        assert_eq!(p.wheelbase, 2.868);
        assert_eq!(p.mass, 1872.0);
        assert!((p.cg_to_front() + p.cg_to_rear() - p.wheelbase).abs() < 1e-15);
    }

    #[test]
    fn a_wrong_unit_is_placed_in_the_file() {
        let text = LINCOLN_MKS_2009.replace(
            "mass = { value = 1872.0, unit = \"kg\"",
            "mass = { value = 1872.0, unit = \"lb\"",
        );
        let e = VehicleParams::from_toml("car.toml", &text).unwrap_err();
        assert!(e.starts_with("car.toml:"), "{e}");
        assert!(e.contains("`parameters.mass.unit`"), "{e}");
        assert!(e.contains("expected in `kg`"), "{e}");
    }

    #[test]
    fn a_missing_source_is_refused() {
        let text = LINCOLN_MKS_2009.replace("source = \"ISA sea level, 15 °C\"", "source = \" \"");
        let e = VehicleParams::from_toml("car.toml", &text).unwrap_err();
        assert!(
            e.contains("air_density") && e.contains("needs a source"),
            "{e}"
        );
    }
}
