//! The holdup tank's simulator against hand-worked trajectories: the net flow of all 27
//! configurations under the three commands against the truth table, the hysteresis switch
//! at +1 m and -1 m at the exact time inside a step (an instant before it nothing has switched), a
//! long step through several switches, stuck units ignoring the commands, steps that compose
//! exactly (no integrator error), the annotation, and the scenario's bad parameters refused at
//! their key, line and column.

use ccmt_engine::model::Model;
use ccmt_engine::scenario;
use ccmt_engine::system::System;
use ccmt_engine::system::tank::{HIGH, LOW, START};

const TANK: &str = "scenarios/holdup-tank.toml";
const HOUR: f64 = 3600.0;
const WORKING: u32 = 0;
const STUCK_ON: u32 = 1;
const STUCK_OFF: u32 = 2;

fn model() -> Model {
    ccmt_engine::model::load(&ccmt_testkit::repo(TANK)).unwrap()
}

/// Steps the tank of the shipped scenario by `hours` from `(x, mode)`.
fn step(system: &dyn System, x: f64, mode: u32, components: [u32; 3], hours: f64) -> (f64, u32) {
    let mut state = [x];
    let mut modes = [mode];
    system.step(hours * HOUR, &mut state, &mut modes, &components);
    (state[0], modes[0])
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12
}

/// The truth table of the issue, written out independently of the simulator: which units
/// deliver under each command, for each hardware state.
fn delivering(mode: u32, components: [u32; 3]) -> [bool; 3] {
    // P1, P2, V commanded on: start (on, off, on), high (off, off, on), low (on, on, off).
    let commanded = match mode {
        START => [true, false, true],
        HIGH => [false, false, true],
        LOW => [true, true, false],
        _ => unreachable!(),
    };
    let mut out = [false; 3];
    for i in 0..3 {
        out[i] = match components[i] {
            WORKING => commanded[i],
            STUCK_ON => true,
            STUCK_OFF => false,
            _ => unreachable!(),
        };
    }
    out
}

#[test]
fn every_configuration_flows_as_the_truth_table_says() {
    let model = model();
    let system = model.system.as_ref();
    let mut seen = std::collections::BTreeSet::new();
    for mode in [START, HIGH, LOW] {
        for p1 in 0..3 {
            for p2 in 0..3 {
                for v in 0..3 {
                    let components = [p1, p2, v];
                    let d = delivering(mode, components);
                    let rate = 0.6
                        * (f64::from(u8::from(d[0])) + f64::from(u8::from(d[1]))
                            - f64::from(u8::from(d[2])));
                    // 0.2 h from the middle of the band: at most 0.36 m, no switching level.
                    let (x, m) = step(system, 0.1, mode, components, 0.2);
                    assert!(
                        close(x, 0.1 + rate * 0.2),
                        "mode {mode}, states {components:?}: level {x}, expected {}",
                        0.1 + rate * 0.2
                    );
                    assert_eq!(m, mode, "no crossing, no switch");
                    seen.insert((rate * 10.0).round() as i64);
                }
            }
        }
    }
    // Two pumps and one valve: every net flow from -0.6 to +1.2 m/h occurs.
    assert_eq!(seen.into_iter().collect::<Vec<_>>(), vec![-6, 0, 6, 12]);
}

#[test]
fn the_start_command_keeps_the_level_until_a_failure() {
    let model = model();
    let (x, m) = step(model.system.as_ref(), 0.0, START, [WORKING; 3], 1000.0);
    assert_eq!((x, m), (0.0, START));
}

#[test]
fn the_high_switch_happens_at_the_exact_crossing_time() {
    let model = model();
    let system = model.system.as_ref();
    // Low command, all working: +1.2 m/h from 0.4 m reaches +1 m after exactly 0.5 h; the high
    // command then drains at 0.6 m/h for the remaining 0.5 h.
    let (x, m) = step(system, 0.4, LOW, [WORKING; 3], 1.0);
    assert!(close(x, 1.0 - 0.6 * 0.5), "{x}");
    assert_eq!(m, HIGH);
    // Just before the crossing nothing has switched; just after, it has.
    let (x, m) = step(system, 0.4, LOW, [WORKING; 3], 0.5 - 1e-6);
    assert!(x < 1.0 && m == LOW, "{x} {m}");
    let (x, m) = step(system, 0.4, LOW, [WORKING; 3], 0.5 + 1e-6);
    assert!(close(x, 1.0 - 0.6e-6) && m == HIGH, "{x} {m}");
}

#[test]
fn the_low_switch_happens_at_the_exact_crossing_time() {
    let model = model();
    let system = model.system.as_ref();
    // Start command with P1 stuck off: only V delivers, -0.6 m/h from 0 reaches -1 m after
    // 5/3 h; the low command then fills with P2 alone (+0.6 m/h) for the rest.
    let (x, m) = step(system, 0.0, START, [STUCK_OFF, WORKING, WORKING], 2.0);
    assert!(close(x, -1.0 + 0.6 * (2.0 - 5.0 / 3.0)), "{x}");
    assert_eq!(m, LOW);
    // High command, all working: -0.6 m/h from -0.4 m reaches -1 m after 1 h; then +1.2 m/h.
    let (x, m) = step(system, -0.4, HIGH, [WORKING; 3], 1.5);
    assert!(close(x, -1.0 + 1.2 * 0.5), "{x}");
    assert_eq!(m, LOW);
}

#[test]
fn a_long_step_cycles_through_both_switches() {
    let model = model();
    let system = model.system.as_ref();
    // All working from 0 under the high command: down to -1 in 5/3 h, up to +1 in 5/3 h, down
    // to -1 in 10/3 h, up to +1 in 5/3 h, then 5/3 h down: back at 0 after 10 h. The cycle
    // takes 5 h, so 1000 h end at 0 too.
    for hours in [10.0, 1000.0] {
        let (x, m) = step(system, 0.0, HIGH, [WORKING; 3], hours);
        assert!((x - 0.0).abs() < 1e-9, "{hours} h: {x}");
        assert_eq!(m, HIGH);
    }
    // The same 1000 h in 1 h steps.
    let (mut x, mut m) = (0.0, HIGH);
    for _ in 0..1000 {
        (x, m) = step(system, x, m, [WORKING; 3], 1.0);
    }
    assert!(x.abs() < 1e-9 && m == HIGH, "{x} {m}");
}

#[test]
fn stuck_units_ignore_the_commands() {
    let model = model();
    let system = model.system.as_ref();
    // P1 stuck on under the high command still fills: with V draining, no net flow.
    let (x, _) = step(system, 0.5, HIGH, [STUCK_ON, WORKING, WORKING], 1.0);
    assert!(close(x, 0.5));
    // Both pumps stuck on overflow through +1 m under the high command: +0.6 m/h, no switch
    // changes it, the level leaves the top of the tank.
    let (x, m) = step(system, 0.5, HIGH, [STUCK_ON, STUCK_ON, WORKING], 5.0);
    assert!(close(x, 0.5 + 3.0), "{x}");
    assert_eq!(m, HIGH);
    // V stuck off under the high command does not drain: the level stays.
    let (x, _) = step(system, 0.5, HIGH, [WORKING, WORKING, STUCK_OFF], 1.0);
    assert!(close(x, 0.5));
    // Both pumps stuck off and V stuck on: dry-out whatever the command.
    for mode in [START, HIGH, LOW] {
        let (x, m) = step(system, 0.0, mode, [STUCK_OFF, STUCK_OFF, STUCK_ON], 10.0);
        assert!(close(x, -6.0), "mode {mode}: {x}");
        assert_eq!(m, LOW);
    }
}

#[test]
fn a_level_beyond_a_switching_level_takes_its_command_at_once() {
    let model = model();
    let system = model.system.as_ref();
    // At +1.5 m under the start command the high command holds (P1 off, V on): -0.6 m/h.
    let (x, m) = step(system, 1.5, START, [WORKING; 3], 0.5);
    assert!(close(x, 1.2), "{x}");
    assert_eq!(m, HIGH);
    let (x, m) = step(system, -1.5, HIGH, [WORKING; 3], 0.25);
    assert!(close(x, -1.2), "{x}");
    assert_eq!(m, LOW);
}

#[test]
fn steps_compose_exactly() {
    let model = model();
    let system = model.system.as_ref();
    // Splitting a step anywhere changes nothing beyond rounding: the step is the exact flow.
    let mut k = 0u64;
    for mode in [START, HIGH, LOW] {
        for p1 in 0..3 {
            for p2 in 0..3 {
                for v in 0..3 {
                    k += 1;
                    let c = [p1, p2, v];
                    let x0 = -0.9 + 0.07 * (k % 26) as f64;
                    let (a, b) = (0.3 + 0.11 * (k % 7) as f64, 1.9 - 0.13 * (k % 5) as f64);
                    let whole = step(system, x0, mode, c, a + b);
                    let (x1, m1) = step(system, x0, mode, c, a);
                    let split = step(system, x1, m1, c, b);
                    assert!(
                        (whole.0 - split.0).abs() < 1e-12 && whole.1 == split.1,
                        "{x0} {mode} {c:?}: {whole:?} vs {split:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn the_annotation_names_command_and_flow() {
    let model = model();
    let notes = model
        .system
        .annotate(&[0.0], &[START], &[STUCK_OFF, WORKING, WORKING]);
    let text: Vec<String> = notes.iter().map(|(k, v)| format!("{k}: {v}")).collect();
    assert_eq!(
        text,
        vec![
            "Command: P1 on, P2 off, V on",
            "Delivering: V",
            "Net flow: -0.600 per hour"
        ]
    );
}

/// The scenario with one line replaced, checked: the message it is refused with.
fn refused(from: &str, to: &str) -> String {
    let text = ccmt_testkit::repo_text(TANK);
    assert!(text.contains(from), "the scenario has no `{from}`");
    let text = text.replacen(from, to, 1);
    let parsed = scenario::parse("tank.toml", &text, std::path::Path::new(".")).unwrap();
    match Model::from_parsed(&parsed) {
        Ok(_) => panic!("`{to}` was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_parameters_are_refused_where_they_are() {
    let line = |from: &str| {
        let text = ccmt_testkit::repo_text(TANK);
        text.lines().position(|l| l.starts_with(from)).unwrap() + 1
    };
    let fill = line("fill = ");
    assert_eq!(
        refused("fill = [\"P1\", \"P2\"]", "fill = [\"P1\", \"P3\"]"),
        format!(
            "tank.toml:{fill}:15: `system.fill[2]`: no component is named `P3` (components: `P1`, `P2`, `V`)"
        )
    );
    let low = line("low = ");
    assert_eq!(
        refused("low = -1.0", "low = 1.0"),
        format!(
            "tank.toml:{low}:1: `system.low`: the low switching level (1) must be below the high one (1)"
        )
    );
    let hardware = line("hardware = ");
    assert_eq!(
        refused("\"stuck off\" = \"off\" }", "\"stuck of\" = \"off\" }"),
        format!(
            "tank.toml:{hardware}:1: `system.hardware`: says nothing of state `stuck off` of component `P1`: give what it does (\"follows\" the command, always \"on\", always \"off\")"
        )
    );
    let message = refused("\"stuck on\" = \"on\"", "\"stuck on\" = \"of\"");
    assert!(
        message.contains("`system.hardware.stuck on`")
            && message.contains("unknown value `of`: did you mean `off`?"),
        "{message}"
    );
    assert!(
        refused("flow = 0.6", "flow = -0.6")
            .contains("`system.flow`: the flow per unit is -0.6; it must be a number > 0"),
    );
    assert!(
        refused("drain = [\"V\"]", "drain = [\"P1\"]")
            .contains("`system.drain[1]`: component `P1` is listed twice"),
    );
    assert!(
        refused("start_on = [\"P1\", \"V\"]", "start_on = [\"P1\", \"W\"]").contains(
            "`system.start_on[2]`: `W` is not a unit of the tank (units: `P1`, `P2`, `V`)"
        ),
    );
    assert!(refused("flow = 0.6", "flow = 0.6\nvalve = 1").contains("unknown key `valve`"),);
}

#[test]
fn the_fingerprint_follows_the_parameters() {
    let a = model();
    let text = ccmt_testkit::repo_text(TANK);
    let changed = text.replacen("high = 1.0", "high = 1.5", 1);
    let parsed = scenario::parse("t.toml", &changed, std::path::Path::new(".")).unwrap();
    let b = Model::from_parsed(&parsed).unwrap();
    assert_ne!(a.system.fingerprint(), b.system.fingerprint());
    assert_ne!(a.map_identity(), b.map_identity());
}
