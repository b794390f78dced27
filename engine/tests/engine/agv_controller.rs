//! The hybrid-state controller as the paper's scenarios configure it: the state machine
//! switches at the documented clearances, the fault-free car stops before the target, and what
//! a brake fault from the start does (measured, and compared with what the paper implies).

use ccmt_engine::model::Model;
use ccmt_engine::scenario;

fn load(name: &str) -> Model {
    let path = ccmt_testkit::repo(".").join("scenarios").join(name);
    ccmt_engine::model::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn mode(model: &Model, state: &[f64; 6], brake: u32) -> String {
    model
        .system
        .annotate(state, &[], &[brake])
        .into_iter()
        .find(|(k, _)| k == "Controller mode")
        .map(|(_, v)| v)
        .expect("the agv annotates its mode")
}

fn at_clearance(c: f64, u: f64) -> [f64; 6] {
    [u, 0.0, 0.0, 500.0 - c, 0.0, 0.0]
}

#[test]
fn the_state_machine_switches_at_the_documented_clearances() {
    for (file, light, strong) in [
        ("paper-baseline.toml", 20.0, 10.0),
        ("paper-modified.toml", 30.0, 15.0),
    ] {
        let model = load(file);
        let cases = [
            (150.0, "Lane tracking"),
            (100.0 + 1e-9, "Lane tracking"),
            (100.0, "Vehicle following"),
            (light, "Vehicle following"),
            (light - 1e-9, "Light brake"),
            (strong, "Light brake"),
            (strong - 1e-9, "Strong brake"),
            (0.5, "Strong brake"),
        ];
        for (c, expected) in cases {
            for u in [3.0, 15.0] {
                for brake in 0..3 {
                    assert_eq!(
                        mode(&model, &at_clearance(c, u), brake),
                        expected,
                        "{file}: clearance {c} m at {u} m/s"
                    );
                }
            }
        }
    }
}

/// What a run from the paper's initial state (x = 0, 15 m/s) does.
#[derive(Debug)]
struct Outcome {
    collided: bool,
    /// Where the car stood, or where it reached x = 500.
    x: f64,
    /// Speed at the collision (0 when it stopped).
    speed: f64,
    /// Modes in the order they were first met.
    modes: Vec<String>,
}

/// RK4 steps per chain step (2/3 s of 1/180 s).
const SUBSTEPS: u32 = 120;

/// Runs in RK4-step increments (1/180 s) with brake state `brake` from RK4 step `fault_at` on
/// (Normal before).
fn run(model: &Model, brake: u32, fault_at: u32) -> Outcome {
    let h = 1.0 / 180.0;
    let mut x = [15.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut modes: Vec<String> = Vec::new();
    for k in 0..180 * 120 {
        let state = if k >= fault_at { brake } else { 0 };
        let m = mode(model, &x, state);
        if modes.last() != Some(&m) {
            modes.push(m);
        }
        model.system.step(h, &mut x, &mut [], &[state]);
        if x[3] >= 500.0 {
            return Outcome {
                collided: true,
                x: x[3],
                speed: x[0],
                modes,
            };
        }
        if x[0] == 0.0 {
            return Outcome {
                collided: false,
                x: x[3],
                speed: 0.0,
                modes,
            };
        }
    }
    panic!("the run neither stopped nor collided in 120 s");
}

#[test]
fn the_fault_free_car_stops_before_the_target_in_both_designs() {
    for file in ["paper-baseline.toml", "paper-modified.toml"] {
        let model = load(file);
        let o = run(&model, 0, 0);
        println!("{file}, Normal brake: {o:?}");
        assert!(!o.collided, "{file}: fault-free collision {o:?}");
        assert!(o.x < 500.0 && o.x > 450.0, "{file}: stopped at {} m", o.x);
        assert_eq!(
            o.modes,
            ["Lane tracking", "Vehicle following", "Light brake"],
            "{file}: the car should track, follow, then brake lightly to rest"
        );
        // It stays lane-centred: nothing lateral is excited on the straight.
        let mut x = [15.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        model.system.step(2.0 / 3.0, &mut x, &mut [], &[0]);
        assert_eq!((x[1], x[2], x[4], x[5]), (0.0, 0.0, 0.0, 0.0));
    }
}

#[test]
fn a_brake_fault_from_the_start() {
    // The paper: "the safety goal is violated once a brake failure occurs" (1.3 s design), and
    // no path above 1e-8 remains with the 2 s design. Measured with this model, from the
    // initial state with the fault present from t = 0:
    //
    //   design    Normal              Minor (50 %)         Major (25 %)
    //   1.3 s     stops 17.8 m short  stops 10.4 m short   collides at 7.2 m/s
    //   2 s       stops 24.9 m short  stops 13.4 m short   collides at 5.8 m/s
    //
    // So a Minor Brake Fault from the start does not cause a collision in either design here
    // (the following law already brakes from about 95 m out), and a Major Brake Fault does in
    // both: 25 % of 0.8 g cannot stop a car that reaches the light-brake clearance at speed.
    // docs/reproduction.md discusses the difference from the paper.
    let cases = [
        ("paper-baseline.toml", 1, false),
        ("paper-baseline.toml", 2, true),
        ("paper-modified.toml", 1, false),
        ("paper-modified.toml", 2, true),
    ];
    for (file, brake, collides) in cases {
        let model = load(file);
        let o = run(&model, brake, 0);
        println!("{file}, brake state {brake} from t = 0: {o:?}");
        assert_eq!(o.collided, collides, "{file}, brake state {brake}: {o:?}");
        if collides {
            assert!(o.speed > 3.0, "{file}: collision at {} m/s", o.speed);
        } else {
            assert!(o.x < 499.0, "{file}: stopped at {} m", o.x);
        }
    }
}

#[test]
fn the_worst_moment_for_a_minor_fault() {
    // A Minor Brake Fault that strikes later, when the following law has already slowed the car
    // less than it would have to: sweep the fault time and report the latest stop position.
    // The fault never turns a stop into a collision here (a later fault leaves more of the
    // approach braked at full force), which the assertion pins down.
    for file in ["paper-baseline.toml", "paper-modified.toml"] {
        let model = load(file);
        let mut worst = f64::NEG_INFINITY;
        for k in 0..90 {
            let o = run(&model, 1, k * 90);
            assert!(
                !o.collided,
                "{file}: minor fault at {} s collides: {o:?}",
                f64::from(k) * 0.5
            );
            worst = worst.max(o.x);
        }
        println!("{file}: latest stop with a minor fault at any time: {worst:.2} m");
        assert!(worst < 500.0);
    }
}

#[test]
fn the_window_of_fatal_major_faults() {
    // A fault in chain step m takes effect at the step boundary m + 1 (the paper's assumption
    // 1). Sweep the boundary: a Major fault is fatal on a contiguous window of boundaries from
    // the start, so the exact probability of a collision is 2e-7 per boundary in the window.
    // Measured: boundaries 1..=44 (1.3 s design) and 1..=43 (2 s design), 8.8e-6 and 8.6e-6.
    for (file, expected_last) in [("paper-baseline.toml", 44), ("paper-modified.toml", 43)] {
        let model = load(file);
        let fatal: Vec<u32> = (0..70)
            .filter(|&k| run(&model, 2, k * SUBSTEPS).collided)
            .collect();
        let last = *fatal.last().expect("a Major fault from the start collides");
        assert_eq!(
            fatal,
            (0..=last).collect::<Vec<_>>(),
            "{file}: the window is not contiguous"
        );
        let lead = {
            let o = run(&model, 2, last * SUBSTEPS);
            (o.x, o.speed)
        };
        println!(
            "{file}: a Major fault effective at boundaries 0..={last} (t <= {:.2} s) collides ({lead:?} for the last); exact P(collision) = {:.2e}",
            f64::from(last) * 2.0 / 3.0,
            f64::from(last) * 2e-7
        );
        assert_eq!(last, expected_last, "{file}");
        assert!(
            (0..70).all(|k| !run(&model, 1, k * SUBSTEPS).collided),
            "{file}: a Minor fault collides"
        );
    }
}

/// The scenario with the following law's gap gain λ replaced.
fn with_gap_gain(file: &str, gain: f64) -> Model {
    let path = ccmt_testkit::repo(".").join("scenarios").join(file);
    let text = std::fs::read_to_string(&path).expect("read the scenario");
    assert!(text.contains("follow_gap_gain = 0.2 "));
    let text = text.replacen(
        "follow_gap_gain = 0.2 ",
        &format!("follow_gap_gain = {gain} "),
        1,
    );
    let dir = path.parent().expect("scenario directory");
    let parsed = scenario::parse(file, &text, dir).unwrap_or_else(|e| panic!("{e}"));
    Model::from_parsed(&parsed).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn how_the_following_gain_changes_the_outcome_of_a_fault() {
    // The following law is the one the paper leaves open. With a late-braking follower
    // (λ >= 0.4 /s) a Minor fault from the start collides in the 1.3 s design but not in the
    // 2 s design, the paper's pattern; a Major fault collides in both designs at every gain.
    for gain in [0.1, 0.2, 0.4, 0.6, 1.0] {
        for file in ["paper-baseline.toml", "paper-modified.toml"] {
            let model = with_gap_gain(file, gain);
            let outcomes: Vec<Outcome> = (0..3).map(|b| run(&model, b, 0)).collect();
            println!(
                "λ = {gain}: {file}: {}",
                outcomes
                    .iter()
                    .map(|o| if o.collided {
                        format!("collides at {:.2} m/s", o.speed)
                    } else {
                        format!("stops at {:.2} m", o.x)
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            assert!(
                !outcomes[0].collided,
                "λ = {gain}, {file}: fault-free collision"
            );
            assert!(
                outcomes[2].collided,
                "λ = {gain}, {file}: a Major fault is survived"
            );
        }
    }
    for gain in [0.4, 0.6] {
        assert!(run(&with_gap_gain("paper-baseline.toml", gain), 1, 0).collided);
        assert!(!run(&with_gap_gain("paper-modified.toml", gain), 1, 0).collided);
    }
    for gain in [0.1, 0.2] {
        assert!(!run(&with_gap_gain("paper-baseline.toml", gain), 1, 0).collided);
    }
}
