//! Value types that scenario files write in more than one way: numbers as TOML numbers or as
//! short expressions (`"2/3"`, `"-pi/3"`), matrix entries with `"rest"`, and tables that may be
//! given once (`[initial]`) or many times (`[[initial]]`).

use std::collections::BTreeMap;
use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};

/// A real number: a TOML integer or float, or a string expression of the form
/// `[-]a[*b...][/c...]` whose factors are numbers or `pi` (`"2/3"`, `"-pi/3"`, `"1/180"`).
/// The text is kept so that a file written back says what its author wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Real {
    pub value: f64,
    pub text: Option<String>,
}

impl Real {
    pub fn new(value: f64) -> Self {
        Self { value, text: None }
    }
}

/// Evaluates the small expressions `Real` accepts.
pub fn parse_expression(text: &str) -> Result<f64, String> {
    let bad = || {
        format!(
            "`{text}` is not a number; write a number, a fraction like \"2/3\", or a multiple of pi like \"-pi/3\""
        )
    };
    let t = text.trim();
    let (negative, body) = match t.strip_prefix('-') {
        Some(rest) => (true, rest.trim_start()),
        None => (false, t.strip_prefix('+').unwrap_or(t)),
    };
    if body.is_empty() {
        return Err(bad());
    }
    let factor = |s: &str| -> Result<f64, String> {
        let s = s.trim();
        if s.eq_ignore_ascii_case("pi") {
            Ok(std::f64::consts::PI)
        } else if s.is_empty() || s.starts_with(['+', '-']) {
            Err(bad())
        } else {
            s.replace('_', "").parse::<f64>().map_err(|_| bad())
        }
    };
    let mut value;
    let mut rest = body;
    // First factor, then alternating operators.
    let next_op = |s: &str| s.find(['*', '/']);
    match next_op(rest) {
        Some(i) => {
            value = factor(&rest[..i])?;
            rest = &rest[i..];
        }
        None => {
            value = factor(rest)?;
            rest = "";
        }
    }
    while let Some(op) = rest.chars().next() {
        let tail = &rest[1..];
        let (operand, remaining) = match next_op(tail) {
            Some(i) => (&tail[..i], &tail[i..]),
            None => (tail, ""),
        };
        let x = factor(operand)?;
        if op == '*' {
            value *= x;
        } else {
            value /= x;
        }
        rest = remaining;
    }
    if !value.is_finite() {
        return Err(format!("`{text}` is not a finite number"));
    }
    Ok(if negative { -value } else { value })
}

impl<'de> Deserialize<'de> for Real {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Real;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number, or a string such as \"2/3\" or \"pi/3\"")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Real, E> {
                Ok(Real::new(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Real, E> {
                Ok(Real::new(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Real, E> {
                Ok(Real::new(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Real, E> {
                let value = parse_expression(v).map_err(E::custom)?;
                Ok(Real {
                    value,
                    text: Some(v.to_string()),
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// An entry of a per-step or rate matrix: a number; `"rest"`, which stands for one minus the
/// other entries of its row (per-step matrices only: the paper's "≈ 1" on the diagonal); or a
/// table with the value and its uncertainty, `{ value = 2e-7, error_factor = 3 }` (lognormal,
/// the value its median) or `{ value = 2e-7, bounds = [1e-7, 4e-7] }` (log-uniform).
#[derive(Debug, Clone, PartialEq)]
pub enum MatrixEntry {
    Value(Real),
    Rest,
    Uncertain { value: Real, spread: Spread },
}

/// How an uncertain entry's value is spread, as written.
#[derive(Debug, Clone, PartialEq)]
pub enum Spread {
    /// Lognormal with the value as its median and `error_factor = p95 / p50`.
    ErrorFactor(Real),
    /// Log-uniform between the bounds.
    Bounds(Vec<Real>),
}

impl MatrixEntry {
    /// The entry's value, `None` for `"rest"`.
    pub fn value(&self) -> Option<f64> {
        match self {
            MatrixEntry::Value(r) | MatrixEntry::Uncertain { value: r, .. } => Some(r.value),
            MatrixEntry::Rest => None,
        }
    }
}

impl<'de> Deserialize<'de> for MatrixEntry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = MatrixEntry;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a probability, \"rest\" for one minus the rest of the row, or { value = …, error_factor = … }")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<MatrixEntry, E> {
                Ok(MatrixEntry::Value(Real::new(v as f64)))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<MatrixEntry, E> {
                Ok(MatrixEntry::Value(Real::new(v as f64)))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<MatrixEntry, E> {
                Ok(MatrixEntry::Value(Real::new(v)))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<MatrixEntry, E> {
                if v.trim().eq_ignore_ascii_case("rest") {
                    return Ok(MatrixEntry::Rest);
                }
                let value = parse_expression(v).map_err(E::custom)?;
                Ok(MatrixEntry::Value(Real {
                    value,
                    text: Some(v.to_string()),
                }))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<MatrixEntry, A::Error> {
                let (mut value, mut error_factor, mut bounds) = (None, None, None);
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "value" => value = Some(map.next_value::<Real>()?),
                        "error_factor" => error_factor = Some(map.next_value::<Real>()?),
                        "bounds" => bounds = Some(map.next_value::<Vec<Real>>()?),
                        other => {
                            return Err(de::Error::custom(format!(
                                "unknown key `{other}` in an uncertain entry (valid: `value`, `error_factor`, `bounds`)"
                            )));
                        }
                    }
                }
                let Some(value) = value else {
                    return Err(de::Error::custom(
                        "an uncertain entry needs `value`, e.g. { value = 2e-7, error_factor = 3 }",
                    ));
                };
                let spread = match (error_factor, bounds) {
                    (Some(f), None) => Spread::ErrorFactor(f),
                    (None, Some(b)) => Spread::Bounds(b),
                    (Some(_), Some(_)) => {
                        return Err(de::Error::custom(
                            "give `error_factor` (lognormal) or `bounds` (log-uniform), not both",
                        ));
                    }
                    (None, None) => {
                        return Err(de::Error::custom(
                            "an uncertain entry needs `error_factor` (lognormal, e.g. 3) or `bounds` (log-uniform, e.g. [1e-7, 4e-7])",
                        ));
                    }
                };
                Ok(MatrixEntry::Uncertain { value, spread })
            }
        }
        d.deserialize_any(V)
    }
}

/// How a variable is binned for the scenario classes: a number of equal bins (a TOML integer)
/// or the bins' edges (an array of numbers).
#[derive(Debug, Clone, PartialEq)]
pub enum BinsText {
    Count(i64),
    Edges(Vec<Real>),
}

impl<'de> Deserialize<'de> for BinsText {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = BinsText;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number of equal bins (4) or the bins' edges ([0, 5, 10, 15])")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<BinsText, E> {
                Ok(BinsText::Count(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<BinsText, E> {
                Ok(BinsText::Count(i64::try_from(v).unwrap_or(i64::MAX)))
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<BinsText, A::Error> {
                let mut edges = Vec::new();
                while let Some(x) = seq.next_element::<Real>()? {
                    edges.push(x);
                }
                Ok(BinsText::Edges(edges))
            }
        }
        d.deserialize_any(V)
    }
}

/// A span of time written as whole steps (a TOML integer) or as text with a unit ("60 s").
#[derive(Debug, Clone, PartialEq)]
pub enum SpanText {
    Steps(i64),
    Text(String),
}

impl<'de> Deserialize<'de> for SpanText {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = SpanText;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("whole steps (90) or a time with its unit (\"60 s\")")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<SpanText, E> {
                Ok(SpanText::Steps(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<SpanText, E> {
                Ok(SpanText::Steps(i64::try_from(v).unwrap_or(i64::MAX)))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<SpanText, E> {
                Err(E::custom(format!(
                    "{v} is neither whole steps nor a time with its unit; write steps as a whole number (90) or a time as text (\"60 s\")"
                )))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<SpanText, E> {
                Ok(SpanText::Text(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}

/// A table given once (`[initial]`) or an array of tables (`[[initial]]`).
#[derive(Debug, Clone, PartialEq)]
pub struct OneOrMany<T>(pub Vec<T>);

impl<T> Default for OneOrMany<T> {
    fn default() -> Self {
        Self(Vec::new())
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for OneOrMany<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = OneOrMany<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table or an array of tables")
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                let one = T::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(OneOrMany(vec![one]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut all = Vec::new();
                while let Some(item) = seq.next_element()? {
                    all.push(item);
                }
                Ok(OneOrMany(all))
            }
        }
        d.deserialize_any(V(PhantomData))
    }
}

/// Per-variable integers given as an array in variable order or as a table by variable name.
#[derive(Debug, Clone, PartialEq)]
pub enum PerVariable {
    List(Vec<i64>),
    ByName(BTreeMap<String, i64>),
}

impl<'de> Deserialize<'de> for PerVariable {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PerVariable;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array in variable order, or a table by variable name")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PerVariable, A::Error> {
                let mut all = Vec::new();
                while let Some(item) = seq.next_element()? {
                    all.push(item);
                }
                Ok(PerVariable::List(all))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<PerVariable, A::Error> {
                let mut all = BTreeMap::new();
                while let Some((k, v)) = map.next_entry()? {
                    all.insert(k, v);
                }
                Ok(PerVariable::ByName(all))
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expressions() {
        let pi = std::f64::consts::PI;
        assert_eq!(parse_expression("2/3").unwrap(), 2.0 / 3.0);
        assert_eq!(parse_expression("-pi/3").unwrap(), -pi / 3.0);
        assert_eq!(parse_expression("pi / 3").unwrap(), pi / 3.0);
        assert_eq!(parse_expression("2*pi").unwrap(), 2.0 * pi);
        assert_eq!(parse_expression("1e-7").unwrap(), 1e-7);
        assert_eq!(parse_expression("1/180").unwrap(), 1.0 / 180.0);
        assert!(parse_expression("").is_err());
        assert!(parse_expression("two").is_err());
        assert!(parse_expression("1/0").is_err());
        assert!(parse_expression("1//2").is_err());
        assert!(parse_expression("--1").is_err());
    }
}
