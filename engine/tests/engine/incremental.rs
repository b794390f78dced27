//! The incremental rebuild after an edit against the full rebuild it replaces: for random
//! edits of every parameter kind of the car (thresholds as clearances and as time gaps, the
//! sensor range, the speed and following laws, the decelerations, each brake fraction, every
//! tuning key, the RK4 step), on small scenarios with and without lateral sampling, of reachable
//! and full extent, the map rebuilt from the earlier map's footprints is the map a full build of
//! the edited scenario gives, bit for bit, and so are its footprints. Edits of the Top Event, the
//! start and the failure data lend every row both maps share; the tank and the drift system
//! rebuild everything and agree; the shipped baselines (at 4 × 4 points) are checked after
//! time-gap and threshold edits. Targeted edits re-simulate only what they reach (a time gap
//! fewer cells than followed, an LQR weight on the lane centre nothing, a brake fraction at most
//! its state), and edits that cannot reach a cell leave it unsimulated. The footprint cache reads
//! back what it wrote and refuses a flipped byte, a truncation and a foreign map.

use std::path::Path;
use std::sync::Arc;

use ccmt_engine::map::footprint_cache;
use ccmt_engine::map::incremental::{Before, RebuildCounts, build_traced};
use ccmt_engine::map::{BuildControl, Map, MapIdentity, MapOrigin, build_map};
use ccmt_engine::map::{LoadedMap, MapSource, load_or_build};
use ccmt_engine::model::Model;
use ccmt_engine::scenario;
use proptest::prelude::*;

/// A small car scenario: the last 120 m before the target in 5 m cells, speeds in 2.5 m/s
/// cells, 2 × 2 points (and 2 points across the lane when `lateral`), all three brake states.
/// `set` replaces `key = value` lines of the `[system]` table (or adds them).
fn car_text(set: &[(&str, String)], lateral: bool, extent: &str) -> String {
    let mut system: Vec<(String, String)> = [
        ("kind", "\"agv\""),
        ("step", "\"1/60\""),
        ("brake_component", "\"brake\""),
        ("brake_delivery", "[1.0, 0.5, 0.25]"),
        ("speed_limit", "15.0"),
        ("sensor_range", "60.0"),
        ("target_x", "500.0"),
        ("time_gap", "1.3"),
        ("light_brake_clearance", "20.0"),
        ("strong_brake_clearance", "10.0"),
        ("light_brake_g", "0.3"),
        ("strong_brake_g", "0.8"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let mut tuning: Vec<(String, String)> = Vec::new();
    for (key, value) in set {
        let (table, name) = match key.strip_prefix("tuning.") {
            Some(name) => (&mut tuning, name),
            None => (&mut system, *key),
        };
        // A gap replaces the clearance of the same brake, and the other way round.
        let other = if let Some(b) = name.strip_suffix("_gap") {
            Some(format!("{b}_clearance"))
        } else {
            name.strip_suffix("_clearance").map(|b| format!("{b}_gap"))
        };
        table.retain(|(k, _)| k != name && Some(k) != other.as_ref());
        table.push((name.to_string(), value.clone()));
    }
    let lines = |t: &[(String, String)]| {
        t.iter()
            .map(|(k, v)| format!("{k} = {v}\n"))
            .collect::<String>()
    };
    let (y_cells, y_points) = if lateral { (2, ", y = 2") } else { (1, "") };
    format!(
        r#"
[system]
{system}
[system.tuning]
{tuning}
[time]
dt = "2/3"
[[variables]]
name = "u"
lower = 0
upper = 20
cells = 8
[[variables]]
name = "v"
lower = -5
upper = 5
cells = 1
[[variables]]
name = "r"
lower = -0.5
upper = 0.5
cells = 1
[[variables]]
name = "x"
lower = 400
upper = 520
cells = 24
[[variables]]
name = "y"
lower = -1
upper = 1
cells = {y_cells}
[[variables]]
name = "psi"
lower = "-pi/3"
upper = "pi/3"
cells = 1
[[components]]
name = "brake"
states = ["Normal", "Minor", "Major"]
per_step = [["rest", 2e-7, 2e-7], [0, "rest", 0], [0, 0, "rest"]]
[quadrature]
points = {{ u = 2, x = 2{y_points} }}
[map]
extent = "{extent}"
[initial]
state = {{ u = 15, v = 0, r = 0, x = 401, y = 0, psi = 0 }}
components = {{ brake = "Normal" }}
[top_event]
bounds = {{ u = [0, 20], v = [-5, 5], r = [-0.5, 0.5], x = [500, 520], y = [-1, 1], psi = ["-pi/3", "pi/3"] }}
[analysis]
depth = 2
truncation = 1e-8
"#,
        system = lines(&system),
        tuning = lines(&tuning),
    )
}

fn model(text: &str) -> Model {
    let parsed = scenario::parse("edit.toml", text, Path::new(".")).expect("parses");
    Model::from_parsed(&parsed).expect("valid")
}

fn traced(model: &Model, before: Option<(&Map, &MapIdentity)>) -> (Map, RebuildCounts) {
    build_traced(
        &model.map_request(),
        &model.system,
        &BuildControl::default(),
        before.map(|(map, identity)| Before { map, identity }),
    )
    .expect("builds")
}

/// Rebuilds `after` from a traced map of `before` and checks it against full builds of
/// `after` (plain and traced): the same map and the same footprints. Returns the counts.
fn check_edit(before: &Model, after: &Model) -> RebuildCounts {
    let (base, _) = traced(before, None);
    let identity = before.map_identity();
    let (rebuilt, counts) = traced(after, Some((&base, &identity)));
    let full = build_map(&after.map_request(), &BuildControl::default(), None).expect("builds");
    assert!(
        rebuilt.same_as(&full),
        "the incremental map differs from the full rebuild"
    );
    let (full_traced, all) = traced(after, None);
    assert!(full_traced.same_as(&full), "tracing changed the map");
    assert_eq!(
        rebuilt.trace().unwrap().sorted(),
        full_traced.trace().unwrap().sorted(),
        "the footprints differ from a full rebuild's"
    );
    assert_eq!(counts.simulated + counts.reused, all.simulated);
    assert_eq!(
        rebuilt.stats.samples,
        counts.simulated * u64::from(rebuilt.samples_per_cell())
    );
    counts
}

/// One edit of the car: a parameter and a value, with thresholds near those of the base.
fn car_edit() -> impl Strategy<Value = (&'static str, String)> {
    let real =
        |key: &'static str, lo: f64, hi: f64| (lo..hi).prop_map(move |v| (key, format!("{v:.3}")));
    prop_oneof![
        real("time_gap", 0.6, 3.0),
        real("speed_limit", 8.0, 19.0),
        real("sensor_range", 30.0, 110.0),
        real("target_x", 495.0, 505.0),
        real("light_brake_clearance", 12.0, 40.0),
        real("strong_brake_clearance", 2.0, 11.5),
        real("light_brake_gap", 1.0, 2.5),
        real("strong_brake_gap", 0.2, 0.9),
        real("light_brake_g", 0.1, 0.5),
        real("strong_brake_g", 0.55, 1.0),
        (0usize..3, 0.0f64..1.0).prop_map(|(i, v)| {
            let mut d = [1.0, 0.5, 0.25];
            d[i] = (v * 1000.0).round() / 1000.0;
            ("brake_delivery", format!("[{}, {}, {}]", d[0], d[1], d[2]))
        }),
        real("tuning.speed_gain", 0.2, 1.0),
        real("tuning.accel_max", 1.0, 3.0),
        real("tuning.follow_gap_gain", 0.1, 0.4),
        real("tuning.standstill_gap", 0.5, 4.0),
        real("tuning.comfort_decel_g", 0.15, 0.28),
        real("tuning.lqr_offset", 0.2, 1.0),
        real("tuning.lqr_yaw", 0.05, 0.2),
        real("tuning.lqr_steer", 0.02, 0.1),
        Just(("light_brake_gap", "\"time_gap\"".to_string())),
        Just(("step", "\"1/90\"".to_string())),
    ]
}

/// The base design: fixed clearances, or the time-gap reading of the thresholds (so that an
/// edit of a gap compares gaps with gaps).
fn car_base() -> impl Strategy<Value = Vec<(&'static str, String)>> {
    prop_oneof![
        Just(vec![]),
        Just(vec![
            ("light_brake_gap", "\"time_gap\"".to_string()),
            ("strong_brake_gap", "\"time_gap/2\"".to_string()),
        ]),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn a_car_edit_rebuilds_to_the_full_map(
        base in car_base(),
        edit in car_edit(),
        lateral in any::<bool>(),
        full in any::<bool>(),
    ) {
        let extent = if full { "full" } else { "reachable" };
        let before = model(&car_text(&base, lateral, extent));
        let mut edited = base.clone();
        edited.push((edit.0, edit.1.clone()));
        // The explorer refuses an edit that makes the scenario invalid; so does the test.
        let parsed = scenario::parse("edit.toml", &car_text(&edited, lateral, extent), Path::new("."))
            .expect("parses");
        let after = Model::from_parsed(&parsed);
        prop_assume!(after.is_ok());
        check_edit(&before, &after.unwrap());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    /// The time gap's reach is the subtlest (saturation intervals): edits of it alone, from
    /// several designs.
    #[test]
    fn a_time_gap_edit_rebuilds_to_the_full_map(
        base in car_base(),
        from in 0.8f64..2.5,
        to in 0.8f64..2.5,
        speed_limit in 10.0f64..19.0,
        lateral in any::<bool>(),
    ) {
        let mut design = base.clone();
        design.push(("time_gap", format!("{from:.3}")));
        design.push(("speed_limit", format!("{speed_limit:.2}")));
        let mut edited = design.clone();
        edited.push(("time_gap", format!("{to:.3}")));
        let make = |set: &[(&str, String)]| {
            let parsed = scenario::parse("edit.toml", &car_text(set, lateral, "full"), Path::new("."))
                .expect("parses");
            Model::from_parsed(&parsed)
        };
        let (before, after) = (make(&design), make(&edited));
        prop_assume!(before.is_ok() && after.is_ok());
        check_edit(&before.unwrap(), &after.unwrap());
    }
}

#[test]
fn a_time_gap_edit_resimulates_only_cells_that_followed_unsaturated() {
    let before = model(&car_text(&[], false, "full"));
    let after = model(&car_text(&[("time_gap", "2.0".into())], false, "full"));
    let counts = check_edit(&before, &after);
    // With a 60 m sensor range, cells 80 m or more from the target never follow.
    assert!(counts.reused > 0 && counts.simulated > 0, "{counts:?}");
    let (base, _) = traced(&before, None);
    let followed = base
        .trace()
        .unwrap()
        .cells
        .values()
        .filter(|f| {
            f.marks
                & ccmt_engine::system::agv::footprint::mode_mark(
                    ccmt_engine::system::agv::controller::Mode::Following,
                )
                != 0
        })
        .count() as u64;
    // Where the following law was saturated (holding the speed, at the largest acceleration
    // or at the comfort deceleration) at both time gaps, the cell is lent too.
    assert!(counts.simulated < followed, "{counts:?} of {followed}");
}

#[test]
fn threshold_edits_resimulate_only_cells_near_the_threshold() {
    let gaps = [
        ("light_brake_gap", "\"time_gap\"".to_string()),
        ("strong_brake_gap", "\"time_gap/2\"".to_string()),
    ];
    for (base, edit) in [
        (vec![], ("light_brake_clearance", "24.0".to_string())),
        (vec![], ("strong_brake_clearance", "8.0".to_string())),
        (vec![], ("sensor_range", "50.0".to_string())),
        (gaps.to_vec(), ("light_brake_gap", "1.5".to_string())),
        (gaps.to_vec(), ("strong_brake_gap", "0.5".to_string())),
    ] {
        let before = model(&car_text(&base, false, "full"));
        let mut edited = base.clone();
        edited.push((edit.0, edit.1.clone()));
        let after = model(&car_text(&edited, false, "full"));
        let counts = check_edit(&before, &after);
        assert!(
            counts.reused > 0 && counts.simulated > 0,
            "{edit:?}: {counts:?}"
        );
    }
}

#[test]
fn an_lqr_edit_on_the_lane_centre_resimulates_nothing() {
    let before = model(&car_text(&[], false, "full"));
    let after = model(&car_text(
        &[("tuning.lqr_yaw", "0.2".into())],
        false,
        "full",
    ));
    let counts = check_edit(&before, &after);
    assert_eq!(counts.simulated, 0, "{counts:?}");
}

#[test]
fn a_delivery_edit_resimulates_only_its_brake_state() {
    let before = model(&car_text(&[], false, "full"));
    let after = model(&car_text(
        &[("brake_delivery", "[1.0, 0.5, 0.3]".into())],
        false,
        "full",
    ));
    let counts = check_edit(&before, &after);
    let cells_per_config = counts.simulated + counts.reused;
    assert!(
        counts.simulated > 0 && counts.simulated <= cells_per_config / 3,
        "{counts:?}"
    );
}

#[test]
fn edits_outside_the_system_lend_every_row() {
    let base = car_text(&[], false, "reachable");
    let before = model(&base);
    for (from, to) in [
        ("x = [500, 520]", "x = [490, 520]"),
        ("u = 15, v = 0", "u = 12, v = 0"),
        ("2e-7, 2e-7", "2e-6, 0"),
    ] {
        assert!(base.contains(from));
        let after = model(&base.replace(from, to));
        let counts = check_edit(&before, &after);
        let (full, _) = traced(&after, None);
        let (base_map, _) = traced(&before, None);
        // Cells that both maps simulate are lent, never simulated again.
        let shared = full
            .simulated_cells()
            .filter(|&(i, c)| {
                base_map
                    .index_of(full.region(i))
                    .is_some_and(|j| base_map.is_simulated(j, c))
            })
            .count() as u64;
        assert_eq!(counts.reused, shared, "{to}");
    }
}

#[test]
fn tank_and_drift_edits_rebuild_everything_and_agree() {
    let root = ccmt_testkit::repo(".").join("scenarios");
    for (file, from, to) in [
        (
            "drift-analytic.toml",
            "velocity = { x = 0.5 }",
            "velocity = { x = 0.6 }",
        ),
        ("holdup-tank.toml", "flow = 0.6 ", "flow = 0.7 "),
    ] {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        let before = model(&text);
        let after = model(&replace_once(&text, from, to));
        assert_ne!(before.map_identity().system, after.map_identity().system);
        let counts = check_edit(&before, &after);
        assert_eq!(counts.reused, 0, "{file}: the system declares no reach");
    }
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "the scenario has `{from}`");
    text.replacen(from, to, 1)
}

/// The shipped baselines, fixed clearances and time-gap thresholds, with 4 × 4 points per
/// cell instead of 16 × 16 (the same cells and dynamics; four builds of the full quadrature
/// take minutes in a debug build). `ccmt bench map --after-edit` checks the full scenarios.
#[test]
fn a_shipped_scenario_edit_matches_the_full_rebuild() {
    let root = ccmt_testkit::repo(".").join("scenarios");
    for (file, from, to) in [
        ("paper-baseline.toml", "time_gap = 1.3", "time_gap = 1.8"),
        (
            "paper-baseline.toml",
            "light_brake_clearance = 20.0",
            "light_brake_clearance = 24.0",
        ),
        (
            "paper-baseline-timegap.toml",
            "time_gap = 1.3",
            "time_gap = 1.6",
        ),
    ] {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        let text = replace_once(
            &text,
            "points = { u = 16, x = 16 }",
            "points = { u = 4, x = 4 }",
        );
        let before = model(&text);
        let after = model(&replace_once(&text, from, to));
        let counts = check_edit(&before, &after);
        assert!(
            counts.reused > 0 && counts.simulated > 0,
            "{file} {to}: {counts:?}"
        );
    }
}

#[test]
fn footprints_are_cached_beside_the_map_and_checked() {
    let dir = tempfile::tempdir().unwrap();
    let before = model(&car_text(&[], false, "full"));
    let identity = before.map_identity();
    let request = before.map_request();
    let control = BuildControl::default();
    let load = || {
        let LoadedMap {
            map,
            origin,
            counts,
        } = load_or_build(
            &request,
            &identity,
            &before.system,
            &MapSource {
                cache: Some(dir.path()),
                before: None,
                footprints: true,
            },
            &control,
            &mut |_| {},
        )
        .unwrap();
        (map, origin, counts)
    };
    let (built, origin, _) = load();
    assert_eq!(origin, MapOrigin::Built);
    let (cached, origin, _) = load();
    assert_eq!(origin, MapOrigin::Cache);
    assert!(cached.same_as(&built));
    assert_eq!(
        cached.trace().expect("footprints read back").sorted(),
        built.trace().unwrap().sorted()
    );
    // The edit from the cached map is as incremental as from the built one.
    let after = model(&car_text(&[("time_gap", "2.0".into())], false, "full"));
    let (from_cache, _) = traced(&after, Some((&cached, &identity)));
    let (from_built, counts) = traced(&after, Some((&built, &identity)));
    assert!(from_cache.same_as(&from_built) && counts.reused > 0);

    // A flipped byte, a truncation, a foreign map: refused, and the map is used without them.
    let key = ccmt_engine::map::cache::key(&identity);
    let file = footprint_cache::path(dir.path(), &key);
    let good = std::fs::read(&file).unwrap();
    let mut flipped = good.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 1;
    for bad in [flipped, good[..good.len() - 5].to_vec()] {
        std::fs::write(&file, &bad).unwrap();
        assert!(footprint_cache::load(dir.path(), &identity, &cached).is_err());
        let (map, origin, _) = load();
        assert_eq!(origin, MapOrigin::Cache);
        assert!(map.trace().is_none());
    }
    std::fs::write(&file, &good).unwrap();
    let other = model(&car_text(&[("time_gap", "2.0".into())], false, "reachable"));
    let (small, _) = traced(&other, None);
    assert!(footprint_cache::load(dir.path(), &identity, &small).is_err());
    assert!(footprint_cache::load(dir.path(), &identity, &cached).is_ok());
}

#[test]
fn the_reuse_is_sound_under_an_unchanged_system() {
    // Equal systems lend every row even without footprints.
    let before = model(&car_text(&[], false, "full"));
    let plain = build_map(&before.map_request(), &BuildControl::default(), None).unwrap();
    let identity = before.map_identity();
    let (again, counts) = traced(&before, Some((&plain, &identity)));
    assert!(again.same_as(&plain));
    assert_eq!(counts.simulated, 0);
    let _ = Arc::clone(&before.system);
}
