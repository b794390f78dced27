//! The scenario file as written: one serde type per TOML table, every table closed to unknown
//! keys. Validation (`validate.rs`) turns this into a `Scenario`; the README documents each key.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::de::{BinsText, MatrixEntry, OneOrMany, PerVariable, Real, SpanText};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioDoc {
    pub name: Option<String>,
    pub description: Option<String>,
    /// `kind` plus the system's own keys; the system parses them.
    pub system: toml::Table,
    pub time: TimeDoc,
    pub variables: Vec<VariableDoc>,
    #[serde(default)]
    pub components: Vec<ComponentDoc>,
    pub quadrature: QuadratureDoc,
    #[serde(default)]
    pub map: MapDoc,
    pub initial: OneOrMany<InitialDoc>,
    pub top_event: OneOrMany<TopEventDoc>,
    pub analysis: AnalysisDoc,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeDoc {
    pub dt: Real,
    pub unit: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariableDoc {
    pub name: String,
    pub label: Option<String>,
    pub unit: Option<String>,
    /// Equal cells: `lower`, `upper` and `cells`, optionally refined in sub-ranges; or else
    /// `boundaries` alone.
    pub lower: Option<Real>,
    pub upper: Option<Real>,
    pub cells: Option<i64>,
    /// Sub-ranges of the equal cells cut into cells of their own width.
    pub refine: Option<Vec<RefineDoc>>,
    /// Every cell boundary, `lower` first and `upper` last.
    pub boundaries: Option<Vec<Real>>,
}

/// A sub-range `[lower, upper)` of a variable's equal cells, cut into cells of `width` (or into
/// `cells` equal cells).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RefineDoc {
    pub lower: Real,
    pub upper: Real,
    pub width: Option<Real>,
    pub cells: Option<i64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentDoc {
    pub name: String,
    pub label: Option<String>,
    pub states: Vec<String>,
    pub per_step: Option<Vec<Vec<MatrixEntry>>>,
    pub rates: Option<Vec<Vec<MatrixEntry>>>,
    pub rate_unit: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadratureDoc {
    pub points: Option<PerVariable>,
    pub random: Option<i64>,
    pub seed: Option<i64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapDoc {
    pub extent: Option<ExtentDoc>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExtentDoc {
    Reachable,
    Full,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialDoc {
    /// A point, by variable name: the cell that holds it.
    pub state: Option<BTreeMap<String, Real>>,
    /// Or a 1-based cell vector of the partitions only.
    pub cell: Option<Vec<i64>>,
    #[serde(default)]
    pub modes: BTreeMap<String, String>,
    #[serde(default)]
    pub components: BTreeMap<String, String>,
    pub probability: Option<Real>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopEventDoc {
    pub name: Option<String>,
    /// `[lower, upper]` by variable name; variables left out span their whole range.
    pub bounds: Option<BTreeMap<String, Vec<Real>>>,
    /// Allowed states by component name; components left out allow every state.
    #[serde(default)]
    pub components: BTreeMap<String, Vec<String>>,
    /// Allowed values by mode name; modes left out allow every value.
    #[serde(default)]
    pub modes: BTreeMap<String, Vec<String>>,
    /// Sinks that belong to the event (`x.above`, `level.below`).
    #[serde(default)]
    pub sinks: Vec<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisDoc {
    pub depth: i64,
    pub truncation: Real,
    /// What the truncation's threshold applies to: `"path"` (the default) or `"weight"`.
    pub truncate_by: Option<String>,
    pub node_cap: Option<i64>,
    /// Steps of forward evolution the explorer's chart shows.
    pub horizon: Option<i64>,
    /// The mission time of the weights: whole steps or a time with its unit (default: the
    /// horizon).
    pub mission_time: Option<SpanText>,
    /// How the fault terms are gathered into scenario classes.
    pub classes: Option<ClassesDoc>,
}

/// `[analysis.classes]`: the scenario classes' window of the change's time and region of the
/// state at the change.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassesDoc {
    /// The width of a window of the change's time: whole steps or a time with its unit.
    pub window: Option<SpanText>,
    /// Per variable name, its bins: a count of equal bins or their edges. Variables left out
    /// are not binned; no table: the default bins.
    pub bins: Option<BTreeMap<String, BinsText>>,
    /// Whether the controller's regime at the cell's centre is part of the region.
    pub regimes: Option<bool>,
}
