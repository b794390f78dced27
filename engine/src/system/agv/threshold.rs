//! The clearances at which the controller starts to brake: a fixed distance, or a time gap
//! times the car's forward speed (the paper's desired clearance `t_gap × v`); how a scenario
//! gives them (`*_brake_clearance` in m or `*_brake_gap` in s, a gap written as seconds or as a
//! multiple of the following law's `time_gap`, which it then follows); and which pairs of light
//! and strong thresholds are valid.

use std::fmt;

use serde::de::{self, Deserialize, Deserializer, Visitor};

use crate::format::fmt_time;
use crate::scenario::de::{Real, parse_expression};
use crate::scenario::source::{KeyPath, Problem};

/// A braking threshold on the clearance to the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Threshold {
    /// Brake below this clearance, m, at any speed.
    Distance(f64),
    /// Brake below this time gap times the forward speed, s: the clearance `gap × u`, which
    /// shrinks to 0 as the car stops.
    TimeGap(f64),
}

impl Threshold {
    /// The clearance below which the threshold brakes at forward speed `u`, m.
    #[inline]
    pub fn at(self, u: f64) -> f64 {
        match self {
            Threshold::Distance(d) => d,
            Threshold::TimeGap(gap) => gap * u,
        }
    }

    /// How the threshold reads in messages: `20 m` or `1.3 s × u`.
    pub fn describe(self) -> String {
        match self {
            Threshold::Distance(d) => format!("{d} m"),
            Threshold::TimeGap(gap) => format!("{} s × u", fmt_time(gap)),
        }
    }
}

/// A time gap as a scenario writes it: a number of seconds, or text (an expression in
/// seconds such as `"13/10"`, or a multiple of `time_gap`).
#[derive(Debug, Clone, PartialEq)]
pub enum GapText {
    Seconds(f64),
    Text(String),
}

impl<'de> Deserialize<'de> for GapText {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = GapText;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a time gap in seconds, or a string such as \"time_gap\" or \"time_gap/2\"",
                )
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<GapText, E> {
                Ok(GapText::Seconds(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<GapText, E> {
                Ok(GapText::Seconds(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<GapText, E> {
                Ok(GapText::Seconds(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<GapText, E> {
                Ok(GapText::Text(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}

/// The name by which a gap refers to the following law's time gap.
pub const TIME_GAP: &str = "time_gap";

impl GapText {
    /// The gap in seconds, with `time_gap` standing for the following law's time gap; the
    /// error says what may be written. The result is not checked for sign.
    pub fn seconds(&self, time_gap: f64) -> Result<f64, String> {
        match self {
            GapText::Seconds(s) => Ok(*s),
            GapText::Text(text) if text.contains(TIME_GAP) => {
                multiple_of_time_gap(text).map(|k| k * time_gap)
            }
            GapText::Text(text) => parse_expression(text).map_err(|_| not_a_gap(text)),
        }
    }

    /// Whether the gap follows `time_gap`.
    pub fn follows_time_gap(&self) -> bool {
        matches!(self, GapText::Text(t) if t.contains(TIME_GAP))
    }
}

fn not_a_gap(text: &str) -> String {
    format!(
        "`{text}` is not a time gap; write seconds (a number, or a fraction like \"13/10\"), \
         or \"{TIME_GAP}\" or a multiple of it such as \"{TIME_GAP}/2\" or \"0.5*{TIME_GAP}\" \
         to follow the time gap of vehicle following"
    )
}

/// The factor `k` of a gap written `k × time_gap`: a product and quotient of numbers (as
/// `Real` reads them) in which `time_gap` appears once, as a factor, not as a divisor
/// (`"time_gap"`, `"time_gap/2"`, `"0.5*time_gap"`, `"2/3*time_gap"`), with an optional sign.
fn multiple_of_time_gap(text: &str) -> Result<f64, String> {
    let bad = || not_a_gap(text);
    let (sign, body) = match text.trim().strip_prefix('-') {
        Some(rest) => (-1.0, rest),
        None => (1.0, text.trim().strip_prefix('+').unwrap_or(text)),
    };
    // Factors with the operator before each (the first is multiplied).
    let mut factors: Vec<(char, &str)> = Vec::new();
    let mut op = '*';
    let mut rest = body;
    loop {
        match rest.find(['*', '/']) {
            Some(i) => {
                factors.push((op, &rest[..i]));
                op = rest.as_bytes()[i] as char;
                rest = &rest[i + 1..];
            }
            None => {
                factors.push((op, rest));
                break;
            }
        }
    }
    let named: Vec<usize> = (0..factors.len())
        .filter(|&i| factors[i].1.trim() == TIME_GAP)
        .collect();
    let [at] = named[..] else {
        return Err(bad());
    };
    if factors[at].0 == '/' {
        return Err(bad());
    }
    // With `time_gap` replaced by 1 the expression is its factor: `*` and `/` read left to
    // right, so a multiplied factor of 1 changes nothing else.
    let mut unit = String::new();
    for (i, (op, factor)) in factors.iter().enumerate() {
        if i > 0 {
            unit.push(*op);
        }
        unit.push_str(if i == at { "1" } else { factor });
    }
    parse_expression(&unit).map(|k| sign * k).map_err(|_| bad())
}

/// The range of forward speeds the cells cover: the thresholds are checked against each other
/// at every speed in it.
pub struct SpeedRange {
    /// The upper bound of the `u` variable, m/s.
    pub upper: f64,
    /// Where it is written.
    pub key: KeyPath,
}

/// The two braking thresholds of the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Brake {
    Light,
    Strong,
}

impl Brake {
    fn name(self) -> &'static str {
        match self {
            Brake::Light => "light",
            Brake::Strong => "strong",
        }
    }
}

/// A threshold and the key that gave it.
pub type Given = (Threshold, KeyPath);

/// One braking threshold, from its distance key (`*_brake_clearance`, m) or its time-gap key
/// (`*_brake_gap`, s, which may follow `time_gap`): exactly one of the two.
pub fn read(
    brake: Brake,
    distance: Option<&Real>,
    gap: Option<&GapText>,
    time_gap: f64,
) -> Result<Given, Problem> {
    let base = KeyPath::root().key("system");
    let name = brake.name();
    let distance_key = base.key(&format!("{name}_brake_clearance"));
    let gap_key = base.key(&format!("{name}_brake_gap"));
    match (distance, gap) {
        (Some(_), Some(_)) => Err(Problem::new(
            gap_key,
            format!(
                "the {name} brake is given both as a clearance (`{name}_brake_clearance`, m) and as a time gap (`{name}_brake_gap`, s); give one of them"
            ),
        )),
        (None, None) => Err(Problem::new(
            base.clone(),
            format!(
                "missing key `{name}_brake_clearance` or `{name}_brake_gap`: the clearance below which the car brakes at `{name}_brake_g`, as a distance in m or as a time gap in s (the clearance gap × forward speed; \"{TIME_GAP}\" follows `{TIME_GAP}`)"
            ),
        )),
        (Some(d), None) if d.value.is_finite() && d.value > 0.0 => {
            Ok((Threshold::Distance(d.value), distance_key))
        }
        (Some(d), None) => Err(Problem::new(
            distance_key,
            format!(
                "the {name}-brake clearance is {}; it must be a number > 0",
                d.value
            ),
        )),
        (None, Some(g)) => {
            let seconds = g
                .seconds(time_gap)
                .map_err(|m| Problem::new(gap_key.clone(), m))?;
            if seconds.is_finite() && seconds > 0.0 {
                Ok((Threshold::TimeGap(seconds), gap_key))
            } else {
                let written = match g {
                    GapText::Text(t) if g.follows_time_gap() => {
                        format!(
                            "{} s (`{t}` with `{TIME_GAP}` = {} s)",
                            fmt_time(seconds),
                            fmt_time(time_gap)
                        )
                    }
                    _ => format!("{} s", fmt_time(seconds)),
                };
                Err(Problem::new(
                    gap_key,
                    format!("the {name}-brake time gap is {written}; it must be > 0"),
                ))
            }
        }
    }
}

/// The strong brake must start below the light brake, and the light brake within the sensor
/// range, at every forward speed the cells cover (`[0, upper)` of the `u` variable).
pub fn check(
    (light, light_key): &Given,
    (strong, strong_key): &Given,
    sensor_range: f64,
    speeds: &SpeedRange,
) -> Result<(), Problem> {
    use Threshold::{Distance, TimeGap};
    let (light, strong) = (*light, *strong);
    let (light_key, strong_key) = (light_key.clone(), strong_key.clone());
    let top = speeds.upper;
    let range = format!(
        "the cells' forward speeds reach {} m/s (`{}`)",
        fmt_time(top),
        speeds.key
    );
    match (light, strong) {
        (Distance(l), Distance(s)) if s >= l => Err(Problem::new(
            strong_key,
            format!(
                "the strong-brake clearance ({s} m) must be below the light-brake clearance ({l} m)"
            ),
        )),
        (TimeGap(l), TimeGap(s)) if s >= l => Err(Problem::new(
            strong_key,
            format!(
                "the strong-brake time gap ({} s) must be below the light-brake time gap ({} s)",
                fmt_time(s),
                fmt_time(l)
            ),
        )),
        (TimeGap(l), Distance(s)) => Err(Problem::new(
            strong_key,
            format!(
                "a fixed strong-brake clearance ({s} m) lies above the light-brake clearance {} at every speed below {} m/s, so the light brake would never act there; give the strong brake as a time gap too (`strong_brake_gap`, e.g. \"{TIME_GAP}/2\")",
                light.describe(),
                fmt_time(s / l)
            ),
        )),
        (Distance(l), TimeGap(s)) if s * top > l => Err(Problem::new(
            strong_key,
            format!(
                "the strong-brake clearance {} reaches the light-brake clearance ({l} m) at {} m/s, and {range}; it must stay below it at every speed: use a strong-brake gap of at most {} s",
                strong.describe(),
                fmt_time(l / s),
                fmt_time(l / top)
            ),
        )),
        (Distance(l), _) if l > sensor_range => Err(Problem::new(
            light_key,
            format!(
                "the light-brake clearance ({l} m) lies beyond the sensor range ({sensor_range} m): the car could not see the target it brakes for"
            ),
        )),
        (TimeGap(l), _) if l * top > sensor_range => Err(Problem::new(
            light_key,
            format!(
                "the light-brake clearance {} lies beyond the sensor range ({sensor_range} m) above {} m/s, and {range}: the car could not see the target it brakes for; use a light-brake gap of at most {} s",
                light.describe(),
                fmt_time(sensor_range / l),
                fmt_time(sensor_range / top)
            ),
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(s: &str) -> GapText {
        GapText::Text(s.to_string())
    }

    #[test]
    fn multiples_of_the_time_gap() {
        for (written, factor) in [
            ("time_gap", 1.0),
            ("time_gap/2", 0.5),
            (" time_gap / 2 ", 0.5),
            ("0.5*time_gap", 0.5),
            ("2/3*time_gap", 2.0 / 3.0),
            ("3*time_gap/4", 0.75),
            ("-time_gap/2", -0.5),
        ] {
            let g = text(written);
            assert!(g.follows_time_gap(), "{written}");
            assert_eq!(g.seconds(1.2).unwrap(), factor * 1.2, "{written}");
        }
    }

    #[test]
    fn seconds_do_not_follow_the_time_gap() {
        assert_eq!(GapText::Seconds(0.65).seconds(2.0).unwrap(), 0.65);
        assert_eq!(text("13/10").seconds(2.0).unwrap(), 1.3);
        assert!(!text("13/10").follows_time_gap());
    }

    #[test]
    fn what_is_not_a_time_gap() {
        for written in [
            "2/time_gap",
            "time_gap*time_gap",
            "time_gaps",
            "time_gap+1",
            "time_gap/0",
            "--time_gap",
            "half",
            "",
        ] {
            let e = text(written).seconds(1.3).unwrap_err();
            assert!(e.contains("is not a time gap"), "{written}: {e}");
            assert!(e.contains("\"time_gap/2\""), "{written}: {e}");
        }
    }

    #[test]
    fn a_threshold_at_a_speed() {
        assert_eq!(Threshold::Distance(20.0).at(7.0), 20.0);
        assert_eq!(Threshold::TimeGap(1.3).at(15.0), 1.3 * 15.0);
        assert_eq!(Threshold::TimeGap(1.3).at(0.0), 0.0);
        assert_eq!(Threshold::TimeGap(0.65).describe(), "0.65 s × u");
        assert_eq!(Threshold::Distance(20.0).describe(), "20 m");
    }
}
