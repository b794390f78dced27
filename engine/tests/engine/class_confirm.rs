//! Scenario classes confirmed by the continuous system (semantics §10, §11): each run that
//! enters the Top Event is credited to the class of its last component change, and each class's
//! estimate is judged against the chain's exact decomposition.
//!
//! Oracles: the drift at 1 m/s, whose chain is the continuous system's own probability (every
//! sample point of a cell moves by whole cells), so its classes are confirmed and the chain
//! lies within their intervals (widened to 99.9 % for the many looked at); the drift mapped by
//! one midpoint per cell at 0.6 cells a step, where the chain is wrong by construction and the
//! class it overstates (and the no-change part) come out artifacts, worked out by hand below;
//! plain Monte Carlo (bias 1), against which the steered runs must agree class by class on the
//! drift and the tank (the difference of two estimates within `3.29/1.96 · sqrt(h1² + h2²)`,
//! `h` their 95 % half-widths), and must not when the likelihood ratio is dropped (the hits
//! over the runs). Seeded: the same results on one thread and on two; a cancel stops.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use ccmt_engine::confirm::classes::{
    ClassConfirmError, ClassConfirmRequest, ClassConfirmResult, PartCheck, Sampling, Steering,
    confirm_classes, steering,
};
use ccmt_engine::confirm::{Check, Verdict, default_bias};
use ccmt_engine::decompose::{ChangeLabels, DecomposeRequest, Decomposition, FaultTerm, decompose};
use ccmt_engine::map::{BuildControl, Map, build_map};
use ccmt_engine::markov::Chain;
use ccmt_engine::model::Model;
use ccmt_engine::montecarlo::Start;

/// A scenario's model, map and start, from its text.
fn setup(path: &str, edits: &[(&str, &str)]) -> (Model, Map, Start) {
    let mut text = ccmt_testkit::repo_text(path);
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    let parsed = ccmt_engine::scenario::parse(path, &text, &ccmt_testkit::repo("scenarios"))
        .unwrap_or_else(|e| panic!("{e}"));
    let model = Model::from_parsed(&parsed).unwrap();
    let start = Start::from_scenario(&parsed, &model);
    let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    (model, map, start)
}

/// The car's classes for the measurement: label × 5 s window of the change's step × 4 bins of
/// the speed of its cell (by the cell's lower bound: below 5, 10, 15 m/s, and above).
struct CarClasses {
    labels: usize,
    windows: usize,
    u: usize,
    dt: f64,
}

impl CarClasses {
    fn new(model: &Model, labels: &ChangeLabels, mission: usize) -> Self {
        let dt = model.dt;
        Self {
            labels: labels.len(),
            windows: ((mission as f64 * dt) / 5.0).ceil() as usize,
            u: model
                .space
                .variables
                .iter()
                .position(|v| v.name == "u")
                .unwrap(),
            dt,
        }
    }

    fn count(&self) -> usize {
        self.labels * self.windows * 4
    }

    fn classify(&self, chain: &Chain<'_>, term: FaultTerm) -> Option<usize> {
        let space = chain.map.space();
        let cell = chain.cell(term.state);
        let mut partitions = vec![0; space.variables.len()];
        let mut modes = vec![0; space.modes.len()];
        space.decode_region(cell.region, &mut partitions, &mut modes);
        let (lo, _) = space.variables[self.u].range(partitions[self.u]);
        let bin = ((lo / 5.0).floor().max(0.0) as usize).min(3);
        let window =
            ((term.step as f64 * self.dt / 5.0 + 1e-9).floor() as usize).min(self.windows - 1);
        Some((term.label * self.windows + window) * 4 + bin)
    }

    fn name(&self, labels: &ChangeLabels, class: usize) -> String {
        let bin = class % 4;
        let window = class / 4 % self.windows;
        let label = class / 4 / self.windows;
        let speed = ["u < 5", "5 ≤ u < 10", "10 ≤ u < 15", "u ≥ 15"][bin];
        format!(
            "{}, {}–{} s, {speed}",
            labels.labels[label].name,
            window * 5,
            window * 5 + 5
        )
    }
}

fn verdicts(r: &ClassConfirmResult, over: &[usize]) -> (usize, usize, usize) {
    let mut n = (0, 0, 0);
    for &c in over {
        match r.classes[c].verdict {
            Verdict::Confirmed => n.0 += 1,
            Verdict::Artifact => n.1 += 1,
            Verdict::Inconclusive => n.2 += 1,
        }
    }
    n
}

fn line(name: &str, p: &PartCheck, total: f64) -> String {
    format!(
        "{name:<58} {:>9.3e} {:>5.1}% {:>6} {:>9.3e} [{:>9.3e}, {:>9.3e}] {}",
        p.chain,
        100.0 * p.chain / total,
        p.check.hits,
        p.check.estimate,
        p.check.low,
        p.check.high,
        p.verdict.name()
    )
}

/// The measurement of docs/validation.md: 20 000 runs on the refined 1.3 s design, classes
/// label × 5 s window × speed bin, with the default bias, other biases and steered; prints the
/// classes holding at least 1 % of P(Collision within 60 s) with their hits and verdicts.
/// `cargo test --release -p ccmt-engine --test engine class_confirm::refined_design -- --ignored --nocapture`
#[test]
#[ignore = "a measurement (minutes): run it by name with --ignored --nocapture"]
fn refined_design() {
    let started = std::time::Instant::now();
    let (model, map, start) = setup("scenarios/paper-baseline-refined.toml", &[]);
    let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
    let labels = ChangeLabels::of(&chain);
    let t = model.analysis.mission_steps;
    let classes = CarClasses::new(&model, &labels, t);
    let classify = |term: FaultTerm| classes.classify(&chain, term);
    let d = decompose(
        &chain,
        &DecomposeRequest {
            initial: &model.initial,
            event: 0,
            mission_steps: t,
        },
        &labels,
        classes.count(),
        classify,
        None,
    )
    .unwrap();
    eprintln!(
        "map and decomposition: {:.1} s; {} regions, T = {t}, P = {:.4e} (no change {:.3e}, fault {:.4e})",
        started.elapsed().as_secs_f64(),
        chain.regions(),
        d.total,
        d.no_change,
        d.fault
    );
    for (l, label) in labels.labels.iter().enumerate() {
        eprintln!(
            "{}: {:.3e} by the chain",
            label.name,
            d.by_label_step[l].iter().sum::<f64>()
        );
    }
    let over: Vec<usize> = (0..classes.count())
        .filter(|&c| d.classes[c].probability >= 0.01 * d.total)
        .collect();
    let runs: u64 = std::env::var("CLASS_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    let bias = default_bias(&model, t);
    let schedule = steering(&model, &labels, &d, Steering { follow: 0.9, bias }).unwrap();
    let mut samplings: Vec<(String, Sampling<'_>)> = vec![
        (format!("default bias {bias:.4e}"), Sampling::Biased(bias)),
        (
            format!("bias {:.4e}", 0.3 * bias),
            Sampling::Biased(0.3 * bias),
        ),
        (
            format!("bias {:.4e}", 3.0 * bias),
            Sampling::Biased(3.0 * bias),
        ),
    ];
    samplings.push((
        "steered (follow 0.9)".to_string(),
        Sampling::Steered(&schedule),
    ));
    for (what, sampling) in samplings {
        let started = std::time::Instant::now();
        let r = confirm_classes(
            &model,
            &chain,
            &labels,
            classify,
            &ClassConfirmRequest {
                runs,
                seed: 1,
                sampling,
                factor: 3.0,
                min_hits: 10,
                event: 0,
                decomposition: &d,
                start: &start,
                groups: None,
            },
            None,
            None,
        )
        .unwrap();
        let seconds = started.elapsed().as_secs_f64();
        let (c, a, i) = verdicts(&r, &over);
        eprintln!(
            "\n{what}: {runs} runs, {seconds:.1} s; {} classes over 1 %: {c} confirmed, {a} artifacts, {i} inconclusive",
            over.len()
        );
        for &k in &over {
            eprintln!(
                "{}",
                line(&classes.name(&labels, k), &r.classes[k], d.total)
            );
        }
        let small: Vec<usize> = (0..classes.count())
            .filter(|&c| (0.001 * d.total..0.01 * d.total).contains(&d.classes[c].probability))
            .collect();
        let (c, a, i) = verdicts(&r, &small);
        eprintln!(
            "{} classes from 0.1 % to 1 %: {c} confirmed, {a} artifacts, {i} inconclusive",
            small.len()
        );
        for &k in &small {
            eprintln!(
                "{}",
                line(&classes.name(&labels, k), &r.classes[k], d.total)
            );
        }
        for (l, label) in labels.labels.iter().enumerate() {
            let per = classes.count() / labels.len();
            let hits: u64 = r.classes[l * per..(l + 1) * per]
                .iter()
                .map(|p| p.check.hits)
                .sum();
            eprintln!("{}: {hits} hits", label.name);
        }
        eprintln!("{}", line("P(TE within T)", &r.total, d.total));
        eprintln!("{}", line("no change", &r.no_change, d.total));
        eprintln!(
            "unmapped: {} hits, {:.3e}; largest weight {:.3e}",
            r.unmapped.hits, r.unmapped.estimate, r.largest_weight
        );
    }
}

/// A scenario set up for class confirmation: model, map, start, and classes of a label and a
/// window of `window` steps of the change (the last window open-ended).
struct Setup {
    model: Model,
    map: Map,
    start: Start,
    window: usize,
    windows: usize,
    event: usize,
}

impl Setup {
    fn new(path: &str, edits: &[(&str, &str)], window: usize, event: usize) -> Self {
        let (model, map, start) = setup(path, edits);
        let windows = model.analysis.mission_steps.div_ceil(window);
        Self {
            model,
            map,
            start,
            window,
            windows,
            event,
        }
    }

    fn chain(&self) -> Chain<'_> {
        Chain::new(&self.map, &self.model.transitions, &self.model.top_events).unwrap()
    }

    fn classify(&self, term: FaultTerm) -> Option<usize> {
        Some(term.label * self.windows + (term.step / self.window).min(self.windows - 1))
    }

    fn decompose(&self, chain: &Chain<'_>, labels: &ChangeLabels) -> Decomposition {
        decompose(
            chain,
            &DecomposeRequest {
                initial: &self.model.initial,
                event: self.event,
                mission_steps: self.model.analysis.mission_steps,
            },
            labels,
            labels.len() * self.windows,
            |t| self.classify(t),
            None,
        )
        .unwrap()
    }

    fn confirm(
        &self,
        chain: &Chain<'_>,
        labels: &ChangeLabels,
        d: &Decomposition,
        runs: u64,
        seed: u64,
        sampling: Sampling<'_>,
    ) -> Result<ClassConfirmResult, ClassConfirmError> {
        confirm_classes(
            &self.model,
            chain,
            labels,
            |t| self.classify(t),
            &self.request(d, runs, seed, sampling),
            None,
            None,
        )
    }

    fn request<'a>(
        &'a self,
        d: &'a Decomposition,
        runs: u64,
        seed: u64,
        sampling: Sampling<'a>,
    ) -> ClassConfirmRequest<'a> {
        ClassConfirmRequest {
            runs,
            seed,
            sampling,
            factor: 3.0,
            min_hits: 10,
            event: self.event,
            decomposition: d,
            start: &self.start,
            groups: None,
        }
    }

    fn bias(&self) -> f64 {
        default_bias(&self.model, self.model.analysis.mission_steps)
    }

    fn steering(
        &self,
        labels: &ChangeLabels,
        d: &Decomposition,
    ) -> ccmt_engine::montecarlo::steered::Schedule {
        let steer = Steering::new(&self.model, self.model.analysis.mission_steps);
        assert_eq!((steer.follow, steer.bias), (0.9, self.bias()));
        steering(&self.model, labels, d, steer).unwrap()
    }

    fn class_name(&self, labels: &ChangeLabels, class: usize) -> String {
        let w = class % self.windows;
        format!(
            "{}, steps {}–{}",
            labels.labels[class / self.windows].name,
            w * self.window,
            (w + 1) * self.window - 1
        )
    }
}

const DRIFT: &str = "scenarios/drift-analytic.toml";

/// The drift at 1 m/s over 12 steps: the nominal cart enters at step 8.
fn exact_drift() -> Setup {
    Setup::new(
        DRIFT,
        &[
            ("velocity = { x = 0.5 }", "velocity = { x = 1.0 }"),
            ("depth = 6", "depth = 6\nmission_time = 12"),
        ],
        3,
        0,
    )
}

/// The 95 % half-width of a check.
fn half(c: &Check) -> f64 {
    (c.high - c.low) / 2.0
}

/// Two independent estimates agree: their difference within the 99.9 % interval of a
/// difference.
fn agree(a: &Check, b: &Check) -> bool {
    (a.estimate - b.estimate).abs() <= 3.29 / 1.96 * (half(a).powi(2) + half(b).powi(2)).sqrt()
}

/// An exact figure lies within the 99.9 % interval of an estimate.
fn covers(c: &Check, exact: f64) -> bool {
    (c.estimate - exact).abs() <= 3.29 / 1.96 * half(c) + 1e-15
}

/// Where the chain is exact, every class holding 1 % of the fault part is confirmed, none is
/// an artifact, and the chain lies within each class's interval, the no-change part's and
/// P(TE within T)'s; nothing starts in the event and every change is out of a mapped cell.
#[test]
fn where_the_chain_is_exact_the_classes_are_confirmed() {
    let s = exact_drift();
    let chain = s.chain();
    let labels = ChangeLabels::of(&chain);
    let d = s.decompose(&chain, &labels);
    let bias = s.bias();
    let r = s
        .confirm(&chain, &labels, &d, 4000, 3, Sampling::Biased(bias))
        .unwrap();
    assert_eq!(r.bias, Some(bias));
    let mut confirmed = 0;
    for (c, p) in r.classes.iter().enumerate() {
        let name = s.class_name(&labels, c);
        assert_ne!(p.verdict, Verdict::Artifact, "{name}: {p:?}");
        assert!(covers(&p.check, p.chain), "{name}: {p:?}");
        if p.chain >= 0.01 * d.fault {
            assert_eq!(p.verdict, Verdict::Confirmed, "{name}: {p:?}");
            confirmed += 1;
        }
    }
    assert!(confirmed >= 4, "{confirmed} classes over 1 %");
    for (what, p) in [("no change", &r.no_change), ("total", &r.total)] {
        assert_eq!(p.verdict, Verdict::Confirmed, "{what}: {p:?}");
        assert!(covers(&p.check, p.chain), "{what}: {p:?}");
    }
    assert_eq!((r.initial.chain, r.initial.check.hits), (0.0, 0));
    assert_eq!((r.unmapped.hits, r.unmapped_runs), (0, 0));
    assert_eq!(r.unclassified.check.hits, 0);
    // The parts add up, run for run: every entry is credited once.
    let hits: u64 = r.classes.iter().map(|p| p.check.hits).sum::<u64>()
        + r.no_change.check.hits
        + r.unclassified.check.hits
        + r.initial.check.hits
        + r.unmapped.hits;
    assert_eq!(hits, r.total.check.hits);
    let sum: f64 =
        r.classes.iter().map(|p| p.check.estimate).sum::<f64>() + r.no_change.check.estimate;
    assert!((sum - r.total.check.estimate).abs() <= 1e-12 * r.total.check.estimate);
}

/// With one sample point per cell, at its midpoint, the chain moves the cart at 0.6 cells a
/// step (and, degraded, at 1.2) by one whole cell a step: from cell 0 it enters cell 8 at
/// step 8, whatever the governor's change to Degraded before then. The continuous cart, from
/// 0.2 m, stands at `0.2 + 0.6 (k + 1)` after a change during step `k` and then moves 1.2 m a
/// step, so within 10 steps it enters only if `11.6 − 0.6 k ≥ 8`, `k ≤ 6`; without a change it
/// never does (6.2 m at step 10). So the chain's change to Degraded during steps 7–9 (its
/// step 7: about 1e-3) and its no-change part (about 0.99) are artifacts, while the changes
/// during steps 0–6 are confirmed.
#[test]
fn where_the_chain_diffuses_the_class_it_overstates_is_an_artifact() {
    let s = Setup::new(
        DRIFT,
        &[
            ("velocity = { x = 0.5 }", "velocity = { x = 0.6 }"),
            ("points = { x = 4 }", "points = { x = 1 }"),
            ("depth = 6", "depth = 6\nmission_time = 10"),
        ],
        7,
        0,
    );
    let chain = s.chain();
    let labels = ChangeLabels::of(&chain);
    let d = s.decompose(&chain, &labels);
    let r = s
        .confirm(&chain, &labels, &d, 4000, 5, Sampling::Biased(s.bias()))
        .unwrap();
    let degraded = labels.find("Governor: Nominal → Degraded").unwrap();
    let early = &r.classes[degraded * s.windows];
    let late = &r.classes[degraded * s.windows + 1];
    assert!(
        late.chain > 5e-4 && late.check.hits == 0,
        "steps 7–9: {late:?}"
    );
    assert_eq!(late.verdict, Verdict::Artifact, "{late:?}");
    // No run entered through it, so its upper end is a zero count's, scaled by the weight of
    // the runs that made its change: under one bias F about 1/F (the change's p / (F p), the
    // stays' (1 − p) / (1 − F p) per step).
    let bias = s.bias();
    assert!(
        late.scale > 1.0 / bias && late.scale < 3.0 / bias,
        "{late:?}"
    );
    let z2 = 1.959_963_984_540_054_f64.powi(2);
    assert!((late.check.high - late.scale * z2 / (4000.0 + z2)).abs() < 1e-12 * late.check.high);
    assert_eq!(early.verdict, Verdict::Confirmed, "steps 0–6: {early:?}");
    assert!(d.no_change > 0.9, "{}", d.no_change);
    assert_eq!(r.no_change.check.hits, 0);
    assert_eq!(r.no_change.verdict, Verdict::Artifact, "{:?}", r.no_change);
    assert_eq!(r.total.verdict, Verdict::Artifact, "{:?}", r.total);
}

/// The initial and no-change parts against the decomposition's, on the exact drift started
/// in the event with probability 0.25 (at 8.5 m) and at 0.2 m otherwise: plain sampling puts a
/// quarter of its runs in the initial part, and the no-change part and the classes agree with
/// the chain.
#[test]
fn the_initial_and_no_change_parts_match_the_decomposition() {
    let s = Setup::new(
        DRIFT,
        &[
            ("velocity = { x = 0.5 }", "velocity = { x = 1.0 }"),
            ("depth = 6", "depth = 6\nmission_time = 12"),
            (
                "[initial]\nstate = { x = 0.2 }\ncomponents = { governor = \"Nominal\" }",
                "[[initial]]\nstate = { x = 0.2 }\ncomponents = { governor = \"Nominal\" }\nprobability = 0.75\n\n[[initial]]\nstate = { x = 8.5 }\ncomponents = { governor = \"Nominal\" }\nprobability = 0.25",
            ),
        ],
        3,
        0,
    );
    let chain = s.chain();
    let labels = ChangeLabels::of(&chain);
    let d = s.decompose(&chain, &labels);
    assert_eq!(d.initial, 0.25);
    let r = s
        .confirm(&chain, &labels, &d, 20_000, 7, Sampling::Biased(1.0))
        .unwrap();
    assert_eq!(r.bias, Some(1.0));
    assert_eq!(r.initial.chain, d.initial);
    assert!(covers(&r.initial.check, d.initial), "{:?}", r.initial);
    assert_eq!(r.initial.verdict, Verdict::Confirmed);
    assert_eq!(r.no_change.chain, d.no_change);
    assert!(covers(&r.no_change.check, d.no_change), "{:?}", r.no_change);
    assert_eq!(r.no_change.verdict, Verdict::Confirmed);
    for (c, p) in r.classes.iter().enumerate() {
        assert!(
            covers(&p.check, p.chain),
            "{}: {p:?}",
            s.class_name(&labels, c)
        );
    }
    assert!(covers(&r.total.check, d.total), "{:?}", r.total);
}

/// Seeded: the same results, bit for bit, on one thread and on two, biased and steered, with a
/// number of runs that is not a multiple of the runs per parallel task; another seed differs.
#[test]
fn class_confirmation_is_the_same_on_one_and_two_threads() {
    let s = exact_drift();
    let chain = s.chain();
    let labels = ChangeLabels::of(&chain);
    let d = s.decompose(&chain, &labels);
    let schedule = s.steering(&labels, &d);
    for sampling in [Sampling::Biased(s.bias()), Sampling::Steered(&schedule)] {
        let on = |threads: usize, seed: u64| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    s.confirm(&chain, &labels, &d, 1001, seed, sampling)
                        .unwrap()
                })
        };
        let one = on(1, 11);
        assert_eq!(one, on(2, 11));
        assert!(one.total.check.hits > 900, "{:?}", one.total);
        assert_ne!(one, on(2, 12));
    }
}

/// A cancel stops the runs; progress reaches the runs in all.
#[test]
fn a_cancel_stops_and_progress_reaches_the_end() {
    let s = exact_drift();
    let chain = s.chain();
    let labels = ChangeLabels::of(&chain);
    let d = s.decompose(&chain, &labels);
    let request = s.request(&d, 3000, 1, Sampling::Biased(s.bias()));
    let cancel = AtomicBool::new(true);
    let e = confirm_classes(
        &s.model,
        &chain,
        &labels,
        |t| s.classify(t),
        &request,
        Some(&cancel),
        None,
    )
    .unwrap_err();
    assert_eq!(e, ClassConfirmError::Cancelled);
    let (most, all) = (AtomicU64::new(0), AtomicU64::new(0));
    let progress = |done: u64, total: u64| {
        most.fetch_max(done, Ordering::Relaxed);
        all.store(total, Ordering::Relaxed);
    };
    let cancel = AtomicBool::new(false);
    confirm_classes(
        &s.model,
        &chain,
        &labels,
        |t| s.classify(t),
        &request,
        Some(&cancel),
        Some(&progress),
    )
    .unwrap();
    assert_eq!((most.into_inner(), all.into_inner()), (3000, 3000));
    // A classifier that names a class the decomposition lacks is refused.
    let e = confirm_classes(
        &s.model,
        &chain,
        &labels,
        |_| Some(d.classes.len()),
        &request,
        None,
        None,
    )
    .unwrap_err();
    assert!(matches!(e, ClassConfirmError::NoSuchClass { .. }), "{e}");
}

/// The steered estimate with its likelihood ratio dropped: the hits over the runs.
fn without_ratio(c: &Check, runs: u64) -> Check {
    let e = ccmt_engine::montecarlo::interval::plain(c.hits, runs);
    Check {
        estimate: e.estimate,
        low: e.low,
        high: e.high,
        hits: c.hits,
    }
}

/// Steered runs against plain ones: every class, the no-change part and P(TE within T) agree;
/// with the ratio dropped, at least one class does not (returned: how many).
fn steered_agrees_with_plain(
    s: &Setup,
    labels: &ChangeLabels,
    plain: &ClassConfirmResult,
    steered: &ClassConfirmResult,
) -> usize {
    let mut off_without = 0;
    let parts = plain
        .classes
        .iter()
        .zip(&steered.classes)
        .enumerate()
        .map(|(c, (p, q))| (s.class_name(labels, c), p, q))
        .chain([
            (
                "no change".to_string(),
                &plain.no_change,
                &steered.no_change,
            ),
            ("total".to_string(), &plain.total, &steered.total),
        ]);
    for (name, p, q) in parts {
        assert!(
            agree(&p.check, &q.check),
            "{name}: plain {:?}, steered {:?}",
            p.check,
            q.check
        );
        let dropped = without_ratio(&q.check, steered.runs);
        let off = p.check.hits >= 10 && !agree(&p.check, &dropped);
        off_without += usize::from(off);
        eprintln!(
            "{name:<50} chain {:>9.3e}, plain {:>9.3e} ({:>5} hits), steered {:>9.3e} ({:>5} hits), without the ratio {:>9.3e}{}",
            p.chain,
            p.check.estimate,
            p.check.hits,
            q.check.estimate,
            q.check.hits,
            dropped.estimate,
            if off { " (disagrees)" } else { "" }
        );
    }
    off_without
}

/// On the exact drift the steered runs agree with plain sampling and with the chain, class by
/// class; they hit the fault classes far more often than plain runs do, and without the
/// likelihood ratio they would not agree.
#[test]
fn steered_runs_agree_with_plain_sampling_and_the_exact_chain_on_the_drift() {
    // Within 7 steps the nominal cart cannot enter (it needs 8): every entry follows a change.
    let s = Setup::new(
        DRIFT,
        &[
            ("velocity = { x = 0.5 }", "velocity = { x = 1.0 }"),
            ("depth = 6", "depth = 6\nmission_time = 7"),
        ],
        2,
        0,
    );
    let chain = s.chain();
    let labels = ChangeLabels::of(&chain);
    let d = s.decompose(&chain, &labels);
    let schedule = s.steering(&labels, &d);
    let plain = s
        .confirm(&chain, &labels, &d, 40_000, 21, Sampling::Biased(1.0))
        .unwrap();
    let steered = s
        .confirm(&chain, &labels, &d, 4000, 22, Sampling::Steered(&schedule))
        .unwrap();
    assert_eq!(steered.bias, None);
    let off = steered_agrees_with_plain(&s, &labels, &plain, &steered);
    assert!(off >= 2, "without the ratio {off} classes disagree");
    for (c, q) in steered.classes.iter().enumerate() {
        let name = s.class_name(&labels, c);
        assert!(covers(&q.check, q.chain), "{name}: {q:?}");
        if q.chain >= 0.01 * d.fault {
            assert_eq!(q.verdict, Verdict::Confirmed, "{name}: {q:?}");
        }
    }
    assert!(covers(&steered.total.check, d.total), "{:?}", steered.total);
    let fault_hits = |r: &ClassConfirmResult| r.classes.iter().map(|p| p.check.hits).sum::<u64>();
    assert!(
        fault_hits(&steered) > 2 * fault_hits(&plain) / 10,
        "steered {} of 4000, plain {} of 40 000",
        fault_hits(&steered),
        fault_hits(&plain)
    );
}

/// On the holdup tank (1 h steps, 100 h, either event), where histories need several failures
/// and the chain is only an approximation, the steered runs still agree with plain sampling
/// class by class and on P(TE within T); without the ratio they would not.
#[test]
fn steered_runs_agree_with_plain_sampling_on_the_tank() {
    let s = Setup::new(
        "scenarios/holdup-tank.toml",
        &[
            ("dt = \"1/6\"", "dt = 1"),
            ("horizon = 6000", "horizon = 100"),
        ],
        50,
        2,
    );
    let chain = s.chain();
    let labels = ChangeLabels::of(&chain);
    let d = s.decompose(&chain, &labels);
    let schedule = s.steering(&labels, &d);
    let plain = s
        .confirm(&chain, &labels, &d, 20_000, 31, Sampling::Biased(1.0))
        .unwrap();
    let steered = s
        .confirm(
            &chain,
            &labels,
            &d,
            10_000,
            32,
            Sampling::Steered(&schedule),
        )
        .unwrap();
    let off = steered_agrees_with_plain(&s, &labels, &plain, &steered);
    assert!(off >= 1, "without the ratio {off} classes disagree");
    assert!(plain.total.check.hits > 500, "{:?}", plain.total);
}
