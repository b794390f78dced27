//! The editable fields of a scenario as the explorer offers them: which values of the document
//! (`ccmt_engine::scenario::document`) can be edited and how (their kind, group, label and
//! unit, whether an edit keeps the map), what a user types parsed into a value, and numbers
//! stepped up and down.

use toml_edit::{DocumentMut, Item, Value};

use ccmt_engine::model::Model;
use ccmt_engine::scenario::document::value_number;
use ccmt_engine::scenario::source::{KeyPath, Segment};

/// What a field holds, which decides how it is parsed and stepped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldKind {
    /// A whole number, stepped by one.
    Integer,
    /// A real number (or an expression like "2/3"), stepped in its second significant digit.
    Real,
    /// A probability, stepped by decades.
    Probability,
    /// A list typed whole as TOML (`[0, 0.5, 4, 20]`, or a list of tables); not stepped.
    List,
    /// A span of time: a whole number of steps, or a time with its unit (`"40 s"`), stepped
    /// by about a tenth of its steps.
    Span,
    /// One of a few names (a string in the file), stepped through them in turn.
    Choice(&'static [&'static str]),
}

/// The rules `analysis.truncate_by` offers.
pub const TRUNCATION_RULES: &[&str] = &["path", "weight"];

/// One editable value of the document.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub key: KeyPath,
    /// The section it is shown under ("Variables", "System").
    pub group: String,
    pub label: String,
    pub kind: FieldKind,
    /// Whether a change leaves the map valid (failure probabilities, depth, truncation).
    pub live: bool,
    /// A fixed step instead of the kind's: the end of a refined sub-range moves by one cell of
    /// the variable's equal grid, where any other value would be refused.
    pub step: Option<f64>,
}

/// Finds the editable fields of a scenario: the system's numbers, `dt`, each variable's bounds
/// and cells, the components' probabilities or rates, the quadrature, the Top Event bounds and
/// the analysis settings.
pub fn fields(doc: &DocumentMut, model: &Model) -> Vec<Field> {
    let mut out = Vec::new();
    let root = KeyPath::root();
    let item = doc.as_item();
    if let Some(system) = item.get("system") {
        let group = format!("System ({})", model.system_kind);
        numeric_leaves(system, &root.key("system"), "", &group, &mut out);
        out.retain(|f| f.key != root.key("system").key("kind"));
    }
    if item.get("time").and_then(|t| t.get("dt")).is_some() {
        out.push(field(
            root.key("time").key("dt"),
            "Time",
            "dt",
            FieldKind::Real,
            false,
        ));
    }
    if let Some(vars) = item.get("variables").and_then(Item::as_array_of_tables) {
        for (i, table) in vars.iter().enumerate() {
            let name = table.get("name").and_then(Item::as_str).unwrap_or("?");
            let group = format!("Variable {name}");
            let k = root.key("variables").index(i);
            for (key, kind) in [
                ("lower", FieldKind::Real),
                ("upper", FieldKind::Real),
                ("cells", FieldKind::Integer),
            ] {
                if table.get(key).is_some() {
                    out.push(field(k.key(key), &group, key, kind, false));
                }
            }
            partition_fields(doc, table, &k, &group, &mut out);
        }
    }
    if let Some(comps) = item.get("components").and_then(Item::as_array_of_tables) {
        for (i, table) in comps.iter().enumerate() {
            let name = table.get("name").and_then(Item::as_str).unwrap_or("?");
            let states: Vec<String> = model
                .space
                .components
                .get(i)
                .map(|c| c.values.clone())
                .unwrap_or_default();
            let group = format!("Component {name}");
            let k = root.key("components").index(i);
            for (matrix, kind) in [
                ("per_step", FieldKind::Probability),
                ("rates", FieldKind::Real),
            ] {
                let Some(rows) = table.get(matrix).and_then(Item::as_array) else {
                    continue;
                };
                for (r, row) in rows.iter().enumerate() {
                    let Some(row) = row.as_array() else { continue };
                    for (c, entry) in row.iter().enumerate() {
                        let from = states.get(r).map_or("?", String::as_str);
                        let to = states.get(c).map_or("?", String::as_str);
                        let what = if matrix == "rates" { "rate" } else { "P" };
                        let at = k.key(matrix).index(r).index(c);
                        // An uncertain entry, { value = 2e-7, error_factor = 3 }: its value and
                        // its error factor are both live fields.
                        if let Some(table) = entry.as_inline_table() {
                            if table.get("value").is_some_and(is_number) {
                                out.push(field(
                                    at.key("value"),
                                    &group,
                                    &format!("{what} {from} → {to}"),
                                    kind,
                                    true,
                                ));
                            }
                            if table.get("error_factor").is_some_and(is_number) {
                                out.push(field(
                                    at.key("error_factor"),
                                    &group,
                                    &format!("EF {from} → {to}"),
                                    FieldKind::Real,
                                    true,
                                ));
                            }
                            continue;
                        }
                        // "rest" follows from the row; rates on the diagonal are zero.
                        if !is_number(entry) || (matrix == "rates" && r == c) {
                            continue;
                        }
                        out.push(field(
                            at,
                            &group,
                            &format!("{what} {from} → {to}"),
                            kind,
                            true,
                        ));
                    }
                }
            }
        }
    }
    if let Some(q) = item.get("quadrature") {
        if let Some(points) = q.get("points") {
            let k = root.key("quadrature").key("points");
            if let Some(table) = points.as_table_like() {
                for (name, _) in table.iter() {
                    out.push(field(
                        k.key(name),
                        "Quadrature",
                        &format!("points {name}"),
                        FieldKind::Integer,
                        false,
                    ));
                }
            } else if let Some(list) = points.as_array() {
                for (i, _) in list.iter().enumerate() {
                    let name = model
                        .space
                        .variables
                        .get(i)
                        .map_or("?", |v| v.name.as_str());
                    out.push(field(
                        k.index(i),
                        "Quadrature",
                        &format!("points {name}"),
                        FieldKind::Integer,
                        false,
                    ));
                }
            }
        }
        if q.get("random").is_some() {
            out.push(field(
                root.key("quadrature").key("random"),
                "Quadrature",
                "random points",
                FieldKind::Integer,
                false,
            ));
        }
    }
    if let Some(events) = item.get("top_event") {
        let one = |table: &dyn toml_edit::TableLike, k: KeyPath, out: &mut Vec<Field>| {
            let name = table
                .get("name")
                .and_then(Item::as_str)
                .unwrap_or("Top Event");
            if let Some(bounds) = table.get("bounds").and_then(Item::as_table_like) {
                for (var, _) in bounds.iter() {
                    for (i, side) in ["lower", "upper"].into_iter().enumerate() {
                        out.push(field(
                            k.key("bounds").key(var).index(i),
                            &format!("Top Event {name}"),
                            &format!("{var} {side}"),
                            FieldKind::Real,
                            false,
                        ));
                    }
                }
            }
        };
        if let Some(t) = events.as_table_like() {
            one(t, root.key("top_event"), &mut out);
        } else if let Some(list) = events.as_array_of_tables() {
            for (i, t) in list.iter().enumerate() {
                one(t, root.key("top_event").index(i), &mut out);
            }
        }
    }
    if let Some(a) = item.get("analysis") {
        let k = root.key("analysis");
        // Always offered: absent, it is the chart's horizon, and typing a value adds the key.
        out.push(field(
            k.key("mission_time"),
            "Analysis",
            "mission_time",
            FieldKind::Span,
            true,
        ));
        // Always offered too: absent, it is "path".
        out.push(field(
            k.key("truncate_by"),
            "Analysis",
            "truncate_by",
            FieldKind::Choice(TRUNCATION_RULES),
            true,
        ));
        for (key, kind) in [
            ("depth", FieldKind::Integer),
            ("truncation", FieldKind::Probability),
            ("horizon", FieldKind::Integer),
            ("node_cap", FieldKind::Integer),
        ] {
            if a.get(key).is_some() {
                out.push(field(k.key(key), "Analysis", key, kind, true));
            }
        }
    }
    out
}

fn field(key: KeyPath, group: &str, label: &str, kind: FieldKind, live: bool) -> Field {
    Field {
        key,
        group: group.to_string(),
        label: label.to_string(),
        kind,
        live,
        step: None,
    }
}

/// A variable's listed or refined partition: `boundaries` as one list; `refine` as one list
/// where it is written inline, and each sub-range's ends (stepped by one cell of the equal grid)
/// and width or cells.
fn partition_fields(
    doc: &DocumentMut,
    table: &toml_edit::Table,
    k: &KeyPath,
    group: &str,
    out: &mut Vec<Field>,
) {
    if table.get("boundaries").is_some_and(Item::is_value) {
        out.push(field(
            k.key("boundaries"),
            group,
            "boundaries",
            FieldKind::List,
            false,
        ));
    }
    let Some(refine) = table.get("refine") else {
        return;
    };
    if refine.is_value() {
        out.push(field(
            k.key("refine"),
            group,
            "refine",
            FieldKind::List,
            false,
        ));
    }
    let number = |key: &str| value_number(doc, &k.key(key));
    let grid = match (number("lower"), number("upper"), number("cells")) {
        (Some(lo), Some(hi), Some(n)) if n >= 1.0 && hi > lo => Some((hi - lo) / n),
        _ => None,
    };
    let mut j = 0;
    while let Some(entry) = refine.get(j).and_then(Item::as_table_like) {
        let at = k.key("refine").index(j);
        for (key, kind) in [
            ("lower", FieldKind::Real),
            ("upper", FieldKind::Real),
            ("width", FieldKind::Real),
            ("cells", FieldKind::Integer),
        ] {
            if entry.get(key).is_some() {
                let mut f = field(
                    at.key(key),
                    group,
                    &format!("refine[{}] {key}", j + 1),
                    kind,
                    false,
                );
                if matches!(key, "lower" | "upper") {
                    f.step = grid;
                }
                out.push(f);
            }
        }
        j += 1;
    }
}

/// The numbers under a table, depth first: plain numbers, expression strings, and array
/// elements.
/// A number, or an expression that is one ("1/438").
fn is_number(value: &Value) -> bool {
    value.as_float().is_some()
        || value.as_integer().is_some()
        || value
            .as_str()
            .is_some_and(|t| ccmt_engine::scenario::de::parse_expression(t).is_ok())
}

fn numeric_leaves(item: &Item, key: &KeyPath, label: &str, group: &str, out: &mut Vec<Field>) {
    let join = |name: &str| {
        if label.is_empty() {
            name.to_string()
        } else {
            format!("{label}.{name}")
        }
    };
    if let Some(table) = item.as_table_like() {
        for (name, child) in table.iter() {
            numeric_leaves(child, &key.key(name), &join(name), group, out);
        }
        return;
    }
    let Some(value) = item.as_value() else { return };
    match value {
        Value::Integer(_) => out.push(field(key.clone(), group, label, FieldKind::Integer, false)),
        Value::Float(_) => out.push(field(key.clone(), group, label, FieldKind::Real, false)),
        Value::String(s) if ccmt_engine::scenario::de::parse_expression(s.value()).is_ok() => {
            out.push(field(key.clone(), group, label, FieldKind::Real, false));
        }
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                let k = key.index(i);
                let l = format!("{label}[{}]", i + 1);
                match v {
                    Value::Integer(_) => out.push(field(k, group, &l, FieldKind::Integer, false)),
                    Value::Float(_) => out.push(field(k, group, &l, FieldKind::Real, false)),
                    _ => {}
                }
            }
        }
        _ => {}
    }
}

/// Parses what the user typed into a TOML value for a field, or says why it cannot be one.
pub fn parse_input(kind: FieldKind, text: &str) -> Result<Value, String> {
    let t = text.trim();
    if t.is_empty() {
        return Err("type a value".into());
    }
    match kind {
        FieldKind::Choice(names) => names
            .iter()
            .find(|n| **n == t.trim_matches('"'))
            .map(|n| Value::from(n.to_string()))
            .ok_or_else(|| format!("`{t}`: give one of {}", names.join(", "))),
        FieldKind::Span => {
            let cleaned = t.replace('_', "");
            if let Ok(n) = cleaned.parse::<i64>() {
                return Ok(Value::from(n));
            }
            ccmt_engine::model::Span::parse(t)
                .map(|_| Value::from(t.to_string()))
                .map_err(|e| format!("`{t}`: {e}; give a number of steps (300) or a time with its unit (\"60 s\")"))
        }
        FieldKind::Integer => {
            let cleaned = t.replace('_', "");
            cleaned
                .parse::<i64>()
                .map(Value::from)
                .map_err(|_| format!("`{t}` is not a whole number"))
        }
        FieldKind::List => {
            // A list as TOML; the brackets may be left out.
            let as_list = |text: &str| text.parse::<Value>().ok().filter(Value::is_array);
            as_list(t).or_else(|| as_list(&format!("[{t}]"))).ok_or_else(|| {
                format!(
                    "`{t}` is not a list; write numbers as [0, 0.5, 4, 20] or sub-ranges as [{{ lower = 440, upper = 500, width = 1 }}]"
                )
            })
        }
        FieldKind::Real | FieldKind::Probability => {
            // A TOML number keeps its spelling; other forms go in as expressions.
            if let Ok(v) = t.parse::<Value>()
                && (v.as_float().is_some() || v.as_integer().is_some())
            {
                return Ok(v);
            }
            match ccmt_engine::scenario::de::parse_expression(t) {
                Ok(x) => {
                    if t.parse::<f64>().is_ok() {
                        Ok(float_value(x))
                    } else {
                        Ok(Value::from(t.to_string()))
                    }
                }
                Err(e) => Err(e),
            }
        }
    }
}

/// The value one step of `by` up (`up`) or down from `x`, without the noise of the sum.
pub fn step_by(x: f64, by: f64, up: bool) -> Value {
    let next = if up { x + by } else { x - by };
    float_value(round_significant(next, 12))
}

/// The value one step up (`up`) or down from `x`.
pub fn step(kind: FieldKind, x: f64, up: bool) -> Value {
    match kind {
        // Lists are typed, not stepped; the value stays; a choice steps by name (`step_choice`).
        FieldKind::List | FieldKind::Choice(_) => float_value(x),
        FieldKind::Integer => Value::from(x as i64 + if up { 1 } else { -1 }),
        FieldKind::Span => {
            let by = ((x / 10.0).round() as i64).max(1);
            Value::from((x as i64 + if up { by } else { -by }).max(1))
        }
        FieldKind::Probability => {
            let next = if x <= 0.0 {
                if up { 1e-9 } else { 0.0 }
            } else if up {
                (x * 10.0).min(1.0)
            } else {
                x / 10.0
            };
            float_value(round_significant(next, 6))
        }
        FieldKind::Real => {
            let magnitude = if x == 0.0 {
                0.1
            } else {
                10f64.powf(x.abs().log10().floor() - 1.0)
            };
            let next = if up { x + magnitude } else { x - magnitude };
            float_value(round_significant(next, 12))
        }
    }
}

/// The next (`up`) or previous name of a choice after `current`, round the list; the first for
/// a value that is none of them.
pub fn step_choice(names: &[&str], current: &str, up: bool) -> Value {
    let n = names.len();
    let next = match names.iter().position(|&c| c == current) {
        Some(i) if up => (i + 1) % n,
        Some(i) => (i + n - 1) % n,
        None => 0,
    };
    Value::from(names[next].to_string())
}

/// A float as a TOML value, written the way a person would: `1e-7`, `0.25`, `20.0`.
pub fn float_value(x: f64) -> Value {
    let text = if x != 0.0 && (x.abs() < 1e-4 || x.abs() >= 1e15) {
        format!("{x:e}")
    } else if x == x.trunc() {
        format!("{x:.1}")
    } else {
        format!("{x}")
    };
    text.parse::<Value>().unwrap_or_else(|_| Value::from(x))
}

/// Rounds away the noise that repeated steps leave (`0.30000000000000004`).
fn round_significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

/// The unit of a field's value where the scenario says it: a variable's bounds and
/// partitions and the Top Event's bounds in the variable's unit, `dt` in the time unit, a
/// rate per time unit. System parameters carry none the scenario names.
pub fn field_unit(field: &Field, model: &Model) -> Option<String> {
    let keys: Vec<&str> = field
        .key
        .0
        .iter()
        .filter_map(|s| match s {
            Segment::Key(k) => Some(k.as_str()),
            Segment::Index(_) => None,
        })
        .collect();
    let index = field.key.0.iter().find_map(|s| match s {
        Segment::Index(i) => Some(*i),
        Segment::Key(_) => None,
    });
    let unit = match keys.as_slice() {
        ["variables", rest @ ..] if rest.first() != Some(&"cells") => {
            model.space.variables.get(index?)?.unit.clone()
        }
        ["top_event", "bounds", var, ..] => model
            .space
            .variables
            .iter()
            .find(|v| v.name == *var)?
            .unit
            .clone(),
        ["time", "dt"] => model.time_unit.symbol().to_string(),
        ["components", "rates", ..] => format!("per {}", model.time_unit.symbol()),
        _ => return None,
    };
    (!unit.is_empty()).then_some(unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_parse_by_kind() {
        assert_eq!(
            parse_input(FieldKind::Integer, "12").unwrap().as_integer(),
            Some(12)
        );
        assert!(parse_input(FieldKind::Integer, "1.5").is_err());
        assert_eq!(
            parse_input(FieldKind::Real, "1e-8").unwrap().as_float(),
            Some(1e-8)
        );
        assert_eq!(
            parse_input(FieldKind::Real, "-pi/3").unwrap().as_str(),
            Some("-pi/3")
        );
        assert!(parse_input(FieldKind::Real, "abc").is_err());
        assert!(parse_input(FieldKind::Real, "").is_err());
    }

    #[test]
    fn steps_by_kind() {
        assert_eq!(step(FieldKind::Integer, 5.0, true).as_integer(), Some(6));
        assert_eq!(
            step(FieldKind::Probability, 1e-8, true).as_float(),
            Some(1e-7)
        );
        assert_eq!(
            step(FieldKind::Probability, 1e-8, false).as_float(),
            Some(1e-9)
        );
        assert_eq!(step(FieldKind::Real, 1.3, true).as_float(), Some(1.4));
        assert_eq!(step(FieldKind::Real, 20.0, false).as_float(), Some(19.0));
        assert_eq!(step(FieldKind::Real, 0.2, true).as_float(), Some(0.21));
        assert_eq!(float_value(1e-7).to_string(), "1e-7");
        assert_eq!(float_value(20.0).to_string(), "20.0");
        assert_eq!(float_value(0.25).to_string(), "0.25");
    }
}
