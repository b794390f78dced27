//! The paper's braking rule read as time gaps (`light_brake_gap`, `strong_brake_gap`): the
//! state machine switches at `gap × u` exactly, braking runs switch, stop and collide where
//! the closed forms of constant deceleration and of the constant-time-gap law say, the
//! thresholds follow `time_gap` when the scenario says so, and the map's identity sees them.

use ccmt_engine::model::Model;
use ccmt_engine::scenario;
use ccmt_engine::system::agv::params::GRAVITY;

const BASELINE: &str = "paper-baseline-timegap.toml";
const MODIFIED: &str = "paper-modified-timegap.toml";

/// One RK4 step of the scenarios, s.
const H: f64 = 1.0 / 180.0;

fn scenario_text(name: &str) -> String {
    std::fs::read_to_string(ccmt_testkit::repo(".").join("scenarios").join(name))
        .expect("read the scenario")
}

/// The scenario `name` with each `from` replaced by its `to` (each must occur once).
fn edited(name: &str, edits: &[(&str, &str)]) -> Model {
    let mut text = scenario_text(name);
    for (from, to) in edits {
        assert_eq!(text.matches(from).count(), 1, "`{from}` in {name}");
        text = text.replacen(from, to, 1);
    }
    let dir = ccmt_testkit::repo(".").join("scenarios");
    let parsed = scenario::parse(name, &text, &dir).unwrap_or_else(|e| panic!("{e}"));
    Model::from_parsed(&parsed).unwrap_or_else(|e| panic!("{e}"))
}

fn load(name: &str) -> Model {
    edited(name, &[])
}

fn annotation(model: &Model, state: &[f64; 6], what: &str) -> String {
    annotation_with(model, state, 0, what)
}

fn mode(model: &Model, state: &[f64; 6]) -> String {
    annotation(model, state, "Controller mode")
}

/// The state at speed `u` whose clearance `500 − x` is exactly `c` (checked: the test means
/// nothing if the subtraction rounds).
fn at(u: f64, c: f64) -> [f64; 6] {
    let x = 500.0 - c;
    assert_eq!(500.0 - x, c, "clearance {c} m is not exact at x = {x}");
    [u, 0.0, 0.0, x, 0.0, 0.0]
}

/// The state a hair closer to the target than `at(u, c)`: the next position up.
fn just_inside(u: f64, c: f64) -> [f64; 6] {
    let mut s = at(u, c);
    s[3] = s[3].next_up();
    assert!(500.0 - s[3] < c);
    s
}

/// A state at speed `u` a nanometre inside clearance `c`, for runs (where the closed forms
/// start from the clearance the state has, not from `c`).
fn inside(u: f64, c: f64) -> [f64; 6] {
    [u, 0.0, 0.0, 500.0 - c + 1e-9, 0.0, 0.0]
}

#[test]
fn the_brakes_start_at_gap_times_speed_exactly() {
    // Light brake below time_gap × u, strong brake below half of it; exactly at a threshold
    // the rule has not switched yet. Speeds chosen so that gap × u is exact in binary.
    for (file, light_gap, strong_gap) in [(BASELINE, 1.3, 0.65), (MODIFIED, 2.0, 1.0)] {
        let model = load(file);
        for u in [2.5, 5.0, 10.0, 15.0] {
            let light = light_gap * u;
            let strong = strong_gap * u;
            let cases = [
                (at(u, light), "Vehicle following"),
                (just_inside(u, light), "Light brake"),
                (at(u, strong), "Light brake"),
                (just_inside(u, strong), "Strong brake"),
            ];
            for (state, expected) in cases {
                assert_eq!(
                    mode(&model, &state),
                    expected,
                    "{file}: clearance {} m at {u} m/s",
                    500.0 - state[3]
                );
            }
            assert_eq!(
                annotation(&model, &at(u, light), "Light-brake clearance"),
                format!("{light:.2} m ({light_gap} s × {u:.2} m/s)")
            );
        }
    }
}

#[test]
fn at_rest_the_time_gap_rule_never_brakes() {
    // At u = 0 both thresholds are 0 m: a standing car is in vehicle following however close
    // it is (the following law holds it with its standstill gap), where the fixed-distance
    // rule has it in the strong brake.
    let timegap = load(BASELINE);
    let fixed = edited(
        BASELINE,
        &[
            (
                "light_brake_gap = \"time_gap\"",
                "light_brake_clearance = 20.0",
            ),
            (
                "strong_brake_gap = \"time_gap/2\"",
                "strong_brake_clearance = 10.0",
            ),
        ],
    );
    for c in [0.25, 1.0, 5.0, 15.0] {
        assert_eq!(mode(&timegap, &at(0.0, c)), "Vehicle following", "{c} m");
        assert_eq!(mode(&fixed, &at(0.0, c)), mode_fixed(c), "{c} m");
    }
}

fn mode_fixed(c: f64) -> &'static str {
    if c < 10.0 {
        "Strong brake"
    } else {
        "Light brake"
    }
}

/// The run from `state` with a healthy brake in RK4 steps: the modes at each step boundary
/// (time, state, mode), until the car stands or reaches the target.
fn run(model: &Model, mut state: [f64; 6]) -> Vec<(f64, [f64; 6], String)> {
    let mut out = vec![(0.0, state, mode(model, &state))];
    for k in 1..=180 * 60 {
        model.system.step(H, &mut state, &mut [], &[0]);
        out.push((f64::from(k) * H, state, mode(model, &state)));
        if state[0] == 0.0 || state[3] >= 500.0 {
            return out;
        }
    }
    panic!("the run neither stopped nor collided in 60 s");
}

/// The first boundary at which the mode is no longer the first one.
fn first_switch(trace: &[(f64, [f64; 6], String)]) -> &(f64, [f64; 6], String) {
    trace
        .iter()
        .find(|(_, _, m)| *m != trace[0].2)
        .expect("the mode changes")
}

/// The first positive root of `p + q t + r t² = 0` (r > 0).
fn first_root(p: f64, q: f64, r: f64) -> f64 {
    let d = (q * q - 4.0 * r * p).sqrt();
    [(-q - d) / (2.0 * r), (-q + d) / (2.0 * r)]
        .into_iter()
        .filter(|t| *t > 0.0)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn from_15_m_s_at_the_desired_clearance_light_then_strong_then_collision() {
    // At 15 m/s just inside 1.3 s × 15 m/s = 19.5 m, with a healthy brake: the light brake
    // (a_l = 0.3 g) holds until c = 0.65 u, the first root of
    // (c0 − 0.65 u0) − (u0 − 0.65 a_l) t + a_l t²/2 = 0; then the strong brake (a_s = 0.8 g)
    // cannot stop in the clearance left: the car reaches the target at √(u1² − 2 a_s c1).
    // The fixed rule from 20 m under the same law collides at √(u0² − 2 a_l·10 − 2 a_s·10).
    let (u0, light_gap, strong_gap) = (15.0, 1.3, 0.65);
    let (a_l, a_s) = (0.3 * GRAVITY, 0.8 * GRAVITY);
    let model = load(BASELINE);
    let start = inside(u0, light_gap * u0);
    let c0 = 500.0 - start[3];
    let trace = run(&model, start);
    assert_eq!(trace[0].2, "Light brake");
    let t1 = first_root(c0 - strong_gap * u0, -(u0 - strong_gap * a_l), a_l / 2.0);
    let u1 = u0 - a_l * t1;
    let c1 = c0 - u0 * t1 + a_l * t1 * t1 / 2.0;
    let (t, s, m) = first_switch(&trace);
    println!(
        "switch to {m} at t = {t:.4} s, u = {:.4} m/s, c = {:.4} m; closed form {t1:.4} s, {u1:.4} m/s, {c1:.4} m",
        s[0],
        500.0 - s[3]
    );
    assert_eq!(m, "Strong brake");
    assert!(
        *t >= t1 && *t < t1 + H,
        "switch at {t} s, closed form {t1} s"
    );
    let impact = (u1 * u1 - 2.0 * a_s * c1).sqrt();
    let (_, last, m) = trace.last().unwrap();
    // Speed at the target: interpolated to x = 500 within the last step at a_s.
    let over = last[3] - 500.0;
    let speed = (last[0] * last[0] + 2.0 * a_s * over).sqrt();
    println!("reaches the target at {speed:.4} m/s in {m}; closed form {impact:.4} m/s");
    assert_eq!(m, "Strong brake");
    assert!(last[3] >= 500.0, "the car stopped at {}", last[3]);
    assert!(
        (speed - impact).abs() < (a_s - a_l) * H,
        "impact at {speed} m/s, closed form {impact} m/s"
    );
    // The same approach under the fixed 20 m / 10 m rule.
    let fixed = (u0 * u0 - 2.0 * a_l * 10.0 - 2.0 * a_s * 10.0).sqrt();
    println!("the fixed rule from 20 m: impact at {fixed:.4} m/s");
    assert!(fixed < impact);
}

#[test]
fn from_6_m_s_the_light_brake_hands_over_to_the_following_law_which_stops_the_car() {
    // At u0 = 6 m/s just inside 1.3 s × 6 m/s = 7.8 m, healthy brake. The light brake
    // (a = 0.3 g) holds while c < T u (T = time_gap = 1.3 s): c − T u returns to 0 at
    // t1 = 2 (u0 − T a)/a, where u1 = 2 T a − u0 = 1.65 m/s: a slowing car leaves the light
    // brake. The following law then keeps δ = c − s0 − T u decaying as δ1 e^{−λt}
    // (λ = 0.2 /s, s0 = 2 m), so e = c − s0 obeys de/dt = −(e − δ)/T:
    // e(t) = A e^{−t/T} + B e^{−λt}, B = δ1/(1 − λT), A = e1 − B; the car stops when
    // u = A/T e^{−t/T} + λB e^{−λt} = 0 and stands at c = s0 + e there.
    let (u0, tg, lambda, s0) = (6.0, 1.3, 0.2, 2.0);
    let a = 0.3 * GRAVITY;
    let model = load(BASELINE);
    let start = inside(u0, tg * u0);
    let c0 = 500.0 - start[3];
    let trace = run(&model, start);
    assert_eq!(trace[0].2, "Light brake");

    let t1 = first_root(c0 - tg * u0, -(u0 - tg * a), a / 2.0);
    let u1 = u0 - a * t1;
    let c1 = c0 - u0 * t1 + a * t1 * t1 / 2.0;
    let (t, s, m) = first_switch(&trace);
    println!(
        "switch to {m} at t = {t:.4} s, u = {:.4} m/s, c = {:.4} m; closed form {t1:.4} s, {u1:.4} m/s, {c1:.4} m",
        s[0],
        500.0 - s[3]
    );
    assert_eq!(m, "Vehicle following");
    assert!((t - t1).abs() <= H, "switch at {t} s, closed form {t1} s");
    assert!((u1 - (2.0 * tg * a - u0)).abs() < 1e-6);

    let e1 = c1 - s0;
    let d1 = e1 - tg * u1;
    let b = d1 / (1.0 - lambda * tg);
    let a_coef = e1 - b;
    // u(τ) = 0: e^{−τ(1/T − λ)} = −λ B T / A.
    let tau = -(-lambda * b * tg / a_coef).ln() / (1.0 / tg - lambda);
    let e_stop = a_coef * (-tau / tg).exp() + b * (-lambda * tau).exp();
    let stop_clearance = s0 + e_stop;
    let stop_time = t1 + tau;
    let (t_end, last, m_end) = trace.last().unwrap();
    println!(
        "stops at c = {:.4} m at t = {t_end:.4} s in {m_end}; closed form c = {stop_clearance:.4} m at {stop_time:.4} s",
        500.0 - last[3]
    );
    assert_eq!(last[0], 0.0, "the car did not stop");
    // Every mode after the hand-over is vehicle following: no return to braking.
    let after: Vec<&String> = trace
        .iter()
        .skip_while(|(_, _, m)| m == "Light brake")
        .map(|(_, _, m)| m)
        .collect();
    assert!(after.iter().all(|m| *m == "Vehicle following"), "{after:?}");
    // One RK4 step straddles the hand-over and mixes the two laws: about (a − a_f) h in speed.
    assert!(
        ((500.0 - last[3]) - stop_clearance).abs() < 0.01,
        "stopped at {} m, closed form {stop_clearance} m",
        500.0 - last[3]
    );
    assert!((t_end - stop_time).abs() < 2.0 * H);
}

#[test]
fn the_thresholds_follow_time_gap() {
    // `light_brake_gap = "time_gap"`, `strong_brake_gap = "time_gap/2"`: editing time_gap
    // (as the explorer's editor does) moves both switching points; a gap given in seconds
    // stays where it is.
    let u = 10.0;
    for time_gap in [1.0, 1.5, 2.5] {
        let model = edited(
            BASELINE,
            &[("time_gap = 1.3 ", &format!("time_gap = {time_gap} "))],
        );
        assert_eq!(mode(&model, &at(u, time_gap * u)), "Vehicle following");
        assert_eq!(mode(&model, &just_inside(u, time_gap * u)), "Light brake");
        assert_eq!(mode(&model, &at(u, time_gap * u / 2.0)), "Light brake");
        assert_eq!(
            mode(&model, &just_inside(u, time_gap * u / 2.0)),
            "Strong brake"
        );
    }
    let literal = edited(
        BASELINE,
        &[
            ("light_brake_gap = \"time_gap\"", "light_brake_gap = 1.3"),
            ("time_gap = 1.3 ", "time_gap = 2.5 "),
        ],
    );
    assert_eq!(mode(&literal, &just_inside(u, 13.0)), "Light brake");
    assert_eq!(mode(&literal, &at(u, 13.0)), "Vehicle following");
    // The strong brake still follows: 2.5 s / 2 × 10 m/s = 12.5 m.
    assert_eq!(mode(&literal, &just_inside(u, 12.5)), "Strong brake");
}

#[test]
fn the_map_identity_sees_the_thresholds() {
    let fingerprint = |m: &Model| m.system.fingerprint();
    let timegap = load(BASELINE);
    // The same resolved parameters, written two ways: one map.
    let seconds = edited(
        BASELINE,
        &[(
            "strong_brake_gap = \"time_gap/2\"",
            "strong_brake_gap = 0.65",
        )],
    );
    assert_eq!(fingerprint(&timegap), fingerprint(&seconds));
    // A different time gap moves the thresholds and the following law: another map.
    let retimed = edited(BASELINE, &[("time_gap = 1.3 ", "time_gap = 1.4 ")]);
    assert_ne!(fingerprint(&timegap), fingerprint(&retimed));
    // A different strong-brake gap alone: another map.
    let strong = edited(
        BASELINE,
        &[(
            "strong_brake_gap = \"time_gap/2\"",
            "strong_brake_gap = 0.6",
        )],
    );
    assert_ne!(fingerprint(&timegap), fingerprint(&strong));
    // The fixed reading with the same numbers at 15 m/s is another map too.
    let fixed =
        ccmt_engine::model::load(&ccmt_testkit::repo(".").join("scenarios/paper-baseline.toml"))
            .unwrap();
    assert_ne!(fingerprint(&timegap), fingerprint(&fixed));
}

#[test]
fn a_decision_depends_on_the_state_alone() {
    // No hidden state: stepping a state gives the same result whatever was stepped before,
    // in any order, on a copy of the system or the original.
    let model = load(BASELINE);
    let states = [
        inside(15.0, 19.5),
        inside(6.0, 7.8),
        at(0.0, 3.0),
        at(12.0, 60.0),
    ];
    let once: Vec<[f64; 6]> = states
        .iter()
        .map(|s| {
            let mut x = *s;
            model.system.step(2.0 / 3.0, &mut x, &mut [], &[0]);
            x
        })
        .collect();
    for _ in 0..2 {
        for (s, expected) in states.iter().zip(&once).rev() {
            let mut x = *s;
            model.system.step(2.0 / 3.0, &mut x, &mut [], &[0]);
            assert_eq!(x, *expected);
        }
    }
}

/// Where a run from the paper's initial state (x = 0, 15 m/s) is after `seconds`, in RK4
/// steps, with brake state `brake` effective from chain step boundary `fault_at` (every 2/3 s;
/// Normal before): `Err(speed)` if it reached the target, `Ok((x, u))` otherwise; with
/// `modes`, the modes met, in order.
fn approach(
    model: &Model,
    brake: u32,
    fault_at: u32,
    seconds: f64,
    mut modes: Option<&mut Vec<(String, f64, f64)>>,
) -> Result<(f64, f64), f64> {
    let mut x = [15.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for k in 0..(seconds / H).round() as u32 {
        let state = if k >= fault_at * 120 { brake } else { 0 };
        if let Some(seen) = modes.as_deref_mut() {
            let m = annotation_with(model, &x, state, "Controller mode");
            if seen.last().is_none_or(|(last, _, _)| *last != m) {
                seen.push((m, 500.0 - x[3], x[0]));
            }
        }
        model.system.step(H, &mut x, &mut [], &[state]);
        if x[3] >= 500.0 {
            return Err(x[0]);
        }
    }
    Ok((x[3], x[0]))
}

fn annotation_with(model: &Model, state: &[f64; 6], brake: u32, what: &str) -> String {
    model
        .system
        .annotate(state, &[], &[brake])
        .into_iter()
        .find(|(k, _)| k == what)
        .map(|(_, v)| v)
        .expect("the agv annotates its mode")
}

#[test]
fn the_time_gap_designs_against_faults() {
    // Measured with this model from the paper's initial state (120 s runs):
    //
    //   design   Normal                        Minor from t = 0     Major from t = 0
    //   1.3 s    never brakes; creeps to 2 m   creeps to 2 m        collides at 7.9 m/s
    //   2 s      never brakes; creeps to 2 m   stops 0.48 m short   collides at 6.9 m/s
    //
    // A healthy car never reaches a braking mode: the following law keeps its spacing error
    // δ = c − s0 − t_gap u decaying from a positive value, so c > s0 + t_gap u > t_gap u, the
    // light-brake threshold; its speed and δ decay to 0 together (c → s0 = 2 m). A Major fault
    // is fatal while it strikes by boundary 46 (1.3 s) or 45 (2 s), two boundaries later than
    // with the fixed 20/10 m and 30/15 m clearances (44 and 43, engine/tests/engine/agv_controller.rs): the
    // time-gap thresholds are smaller at the speeds the following law has left. A Minor fault
    // is never fatal.
    let s0 = 2.0;
    let names = |modes: &[(String, f64, f64)]| -> Vec<String> {
        modes.iter().map(|(m, _, _)| m.clone()).collect()
    };
    let show = |modes: &[(String, f64, f64)]| -> String {
        modes
            .iter()
            .map(|(m, c, u)| format!("{m} from {c:.2} m at {u:.2} m/s"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // The fixed reading of the same designs, for comparison: it brakes lightly even when
    // healthy.
    for file in ["paper-baseline.toml", "paper-modified.toml"] {
        let model = load(file);
        for brake in 0..3 {
            let mut modes = Vec::new();
            let end = approach(&model, brake, 0, 120.0, Some(&mut modes));
            println!(
                "{file}: brake state {brake} from t = 0: {end:?}; {}",
                show(&modes)
            );
            if brake == 0 {
                assert!(names(&modes).contains(&"Light brake".to_string()));
            }
        }
    }
    // Golden values, read from this test's own trajectories (the simulator's, not the chain's)
    // and checked against the closed forms above where one exists: the last fatal boundary of
    // a Major fault (46, 45) and where a Minor fault stops the 2 s design (499.5 m). The test
    // prints them; regenerate with
    // `cargo test -p ccmt-engine --test engine agv_time_gap -- --nocapture`.
    for (file, minor_stop, last_fatal) in [(BASELINE, None, 46), (MODIFIED, Some(499.5), 45)] {
        let model = load(file);
        let mut modes = Vec::new();
        let healthy = approach(&model, 0, 0, 120.0, Some(&mut modes));
        println!("{file}: Normal brake: {healthy:?}; {}", show(&modes));
        let (x, u) = healthy.expect("a healthy car does not collide");
        assert_eq!(
            names(&modes),
            ["Lane tracking", "Vehicle following"],
            "{file}"
        );
        assert!(
            (500.0 - x - s0).abs() < 1e-3 && u < 1e-3,
            "{file}: {x} m, {u} m/s"
        );

        let mut modes = Vec::new();
        let minor = approach(&model, 1, 0, 120.0, Some(&mut modes));
        println!(
            "{file}: Minor fault from t = 0: {minor:?}; {}",
            show(&modes)
        );
        let (x, u) = minor.expect("a Minor fault from the start is survived");
        match minor_stop {
            None => assert!((500.0 - x - s0).abs() < 1e-3, "{file}: {x} m, {u} m/s"),
            Some(at) => assert!(u == 0.0 && (x - at).abs() < 0.1, "{file}: {x} m, {u} m/s"),
        }

        let mut modes = Vec::new();
        let major = approach(&model, 2, 0, 120.0, Some(&mut modes));
        println!(
            "{file}: Major fault from t = 0: {major:?}; {}",
            show(&modes)
        );
        let speed = major.expect_err("a Major fault from the start collides");
        assert!(speed > 3.0, "{file}: collision at {speed} m/s");
        assert_eq!(
            names(&modes),
            [
                "Lane tracking",
                "Vehicle following",
                "Light brake",
                "Strong brake"
            ]
        );
        // Each brake starts where its threshold is: gap × the speed the car has then.
        let gap = if file == BASELINE { 1.3 } else { 2.0 };
        for (m, c, u) in &modes[2..] {
            let threshold = if m == "Light brake" { gap } else { gap / 2.0 } * u;
            assert!(
                *c < threshold && c + u * H > threshold,
                "{file}: {m} from {c} m at {u} m/s"
            );
        }

        let fatal: Vec<u32> = (0..70)
            .filter(|&k| approach(&model, 2, k, 120.0, None).is_err())
            .collect();
        println!(
            "{file}: a Major fault effective at boundaries {fatal:?} collides; exact P(collision) = {:.2e}",
            f64::from(last_fatal) * 2e-7
        );
        assert_eq!(fatal, (0..=last_fatal).collect::<Vec<_>>(), "{file}");
        assert!(
            (0..70).all(|k| approach(&model, 1, k, 120.0, None).is_ok()),
            "{file}: a Minor fault collides"
        );
    }
}
