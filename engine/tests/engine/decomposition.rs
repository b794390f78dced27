//! P(TE within T) decomposed by the last component change (semantics §11), against oracles that
//! share none of its code: forward evolution (initial + no change + fault = P(TE by T)), every
//! path of a tiny chain enumerated from its table and attributed to its last change (term by
//! term, with exposures and delays), and the drift cart's closed form (its governor's histories
//! enumerated by hand); the identity on every shipped scenario.

use std::collections::HashMap;

use ccmt_engine::decompose::{
    ChangeLabels, ComponentChange, DecomposeError, DecomposeRequest, Decomposition, FaultTerm,
    decompose, entry_without_change, fatality,
};
use ccmt_engine::map::Extent;
use ccmt_engine::markov::Chain;
use ccmt_engine::space::{Cell, CellSpace, ConfigId, RegionKind};
use ccmt_testkit::random::*;
use ccmt_testkit::*;
use proptest::prelude::*;

/// The identity to rounding: 1e-12 absolute, and 1e-9 of the total where that is tiny.
fn assert_identity(d: &Decomposition, what: &str) {
    let r = d.residual();
    assert!(
        r.abs() <= 1e-12 && r.abs() <= 1e-9 * d.total + 1e-300,
        "{what}: initial {} + no change {} + fault {} − total {} = {r}",
        d.initial,
        d.no_change,
        d.fault,
        d.total
    );
}

/// The classes, the unclassified part and the (label, step) table each add up to the fault
/// part, and each class's delays to its probability.
fn assert_parts_add_up(d: &Decomposition, what: &str) {
    let tol = |x: f64| 1e-12 * x.abs() + 1e-300;
    let classes: f64 =
        d.classes.iter().map(|c| c.probability).sum::<f64>() + d.unclassified.probability;
    assert!(
        (classes - d.fault).abs() <= tol(d.fault),
        "{what}: {classes} vs {}",
        d.fault
    );
    let table: f64 = d.by_label_step.iter().flatten().sum();
    assert!(
        (table - d.fault).abs() <= tol(d.fault),
        "{what}: table {table} vs {}",
        d.fault
    );
    let exposure: f64 = d.classes.iter().map(|c| c.exposure).sum::<f64>() + d.unclassified.exposure;
    let exposure_table: f64 = d.exposure_by_label_step.iter().flatten().sum();
    assert!(
        (exposure - exposure_table).abs() <= tol(exposure),
        "{what}: {exposure} vs {exposure_table}"
    );
    for c in d.classes.iter().chain([&d.unclassified]) {
        let delays: f64 = c.delay.iter().sum();
        assert!(
            (delays - c.probability).abs() <= 1e-12 * c.probability + 1e-300,
            "{what}: delays {delays} vs {}",
            c.probability
        );
        assert!(
            c.delay.iter().all(|&p| p >= 0.0) && c.delay[0] == 0.0,
            "{what}: {:?}",
            c.delay
        );
        assert!(
            c.probability <= c.exposure * (1.0 + 1e-12) + 1e-300,
            "{what}: a fatality above 1"
        );
    }
    let no_change: f64 = d.no_change_by_step.iter().sum();
    assert!((no_change - d.no_change).abs() <= tol(d.no_change));
}

/// A random chain whose initial distribution may put part of its mass in the Top Event.
fn chain_setup(spec: &RandomChain, start_in_event: bool) -> (Built, Vec<(Cell, f64)>) {
    let mut b = build(spec, Extent::Reachable);
    let space = &b.setup.space;
    let event = &b.setup.top_events[0];
    let inside = (0..spec.cells)
        .map(|j| {
            cell(
                space,
                &[j],
                &vec![0; space.modes.len()],
                &vec![0; space.components.len()],
            )
        })
        .find(|&c| event.contains(space, c));
    let mut initial = vec![(b.setup.initial[0], 1.0)];
    if start_in_event && let Some(c) = inside {
        b.setup.initial.push(c);
        initial = vec![(b.setup.initial[0], 0.625), (c, 0.375)];
    }
    (b, initial)
}

/// A classifier that spreads the terms over three classes and leaves some out.
fn scatter(term: FaultTerm) -> Option<usize> {
    match (term.state * 7 + term.step * 3 + term.label) % 4 {
        3 => None,
        c => Some(c),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn the_parts_add_up_to_forward_evolution(
        spec in random_chain(),
        mission in 0usize..12,
        start_in_event in any::<bool>(),
    ) {
        let (b, initial) = chain_setup(&spec, start_in_event);
        let map = b.setup.build();
        let chain = Chain::new(&map, &b.setup.transitions, &b.setup.top_events).unwrap();
        let labels = ChangeLabels::of(&chain);
        let request = DecomposeRequest { initial: &initial, event: 0, mission_steps: mission };
        let d = decompose(&chain, &request, &labels, 3, scatter, None).unwrap();
        let forward = chain.forward(&initial, mission);
        prop_assert!((d.total - forward[mission].top_events[0]).abs() <= 1e-15);
        prop_assert!((d.initial - forward[0].top_events[0]).abs() <= 1e-15);
        assert_identity(&d, "random chain");
        assert_parts_add_up(&d, "random chain");
        // The no-change part is the initial distribution against R_T.
        let r = entry_without_change(&chain, 0, mission);
        let p0 = chain.distribution(&initial);
        let no_change: f64 = (0..chain.state_count())
            .filter(|&s| !chain.in_top_event(s, 0))
            .map(|s| p0[s] * r[s])
            .sum();
        prop_assert!((no_change - d.no_change).abs() <= 1e-12 * no_change + 1e-300, "{no_change} vs {}", d.no_change);
    }

    /// Term by term on tiny chains: every path of at most T steps from the initial cell,
    /// followed through the table's own targets and the matrices' own `h`, is attributed to its
    /// last change (the state it happens in, the step, the label) with its delay; each
    /// prefix that has not entered adds its `h` of each change to the exposure.
    #[test]
    fn each_fault_term_is_the_sum_of_its_paths(
        spec in small_chain(),
        mission in 1usize..6,
        start_in_event in any::<bool>(),
    ) {
        let (b, initial) = chain_setup(&spec, start_in_event);
        let map = b.setup.build();
        let chain = Chain::new(&map, &b.setup.transitions, &b.setup.top_events).unwrap();
        let labels = ChangeLabels::of(&chain);
        let brute = Brute::enumerate(&b, &initial, mission);
        // The labels are the changes h allows.
        let mut named: Vec<Vec<ComponentChange>> = labels.labels.iter().map(|l| l.changes.clone()).collect();
        let mut seen: Vec<Vec<ComponentChange>> = brute.label_keys.clone();
        named.sort();
        seen.sort();
        seen.dedup();
        prop_assert_eq!(&seen, &named);
        let label_index = |changes: &[ComponentChange]| labels.labels.iter().position(|l| l.changes == changes).unwrap();
        let n_labels = labels.len().max(1);
        let states = chain.state_count();
        let class_of = |state: usize, step: usize, label: usize| (state * mission + step) * n_labels + label;
        let request = DecomposeRequest { initial: &initial, event: 0, mission_steps: mission };
        let d = decompose(&chain, &request, &labels, states * mission * n_labels, |t| Some(class_of(t.state, t.step, t.label)), None).unwrap();
        assert_identity(&d, "tiny chain");
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()) + 1e-300;
        prop_assert!(close(d.initial, brute.initial), "{} vs {}", d.initial, brute.initial);
        for t in 0..=mission {
            prop_assert!(close(d.no_change_by_step[t], brute.no_change[t]), "step {t}: {} vs {}", d.no_change_by_step[t], brute.no_change[t]);
        }
        let mut expected = vec![(0.0, 0.0, vec![0.0; mission + 1]); d.classes.len()];
        for ((cell, k, changes), term) in &brute.terms {
            let state = chain.state_of(*cell).expect("a cell the paths reach is mapped");
            let e = &mut expected[class_of(state, *k, label_index(changes))];
            e.0 += term.probability;
            e.1 += term.exposure;
            for (slot, p) in e.2.iter_mut().zip(&term.delay) {
                *slot += p;
            }
        }
        for (i, (c, e)) in d.classes.iter().zip(&expected).enumerate() {
            prop_assert!(close(c.probability, e.0), "class {i}: {} vs paths {}", c.probability, e.0);
            prop_assert!(close(c.exposure, e.1), "class {i}: exposure {} vs paths {}", c.exposure, e.1);
            for (dd, (a, b)) in c.delay.iter().zip(&e.2).enumerate() {
                prop_assert!(close(*a, *b), "class {i}, delay {dd}: {a} vs paths {b}");
            }
        }
        prop_assert_eq!(d.unclassified.probability, 0.0);
    }
}

/// Chains small enough to enumerate every path: up to 3 cells, 3 points, 2 modes, and one
/// component of 2 or 3 states or two of 2.
fn small_chain() -> impl Strategy<Value = RandomChain> {
    (
        random_chain(),
        2u32..4,
        1u32..4,
        1u32..3,
        prop::bool::ANY,
        any::<u64>(),
    )
        .prop_map(|(mut spec, cells, samples, modes, two, seed)| {
            spec.cells = cells;
            spec.samples = samples;
            spec.mode_values = modes;
            spec.component_states = if two {
                vec![2, 2]
            } else {
                vec![2 + (seed % 2) as u32]
            };
            spec.te = (
                spec.te.0 % cells,
                (spec.te.1 % cells).max(spec.te.0 % cells),
            );
            spec.te_configs = spec
                .component_states
                .iter()
                .enumerate()
                .map(|(i, &n)| {
                    let mut allowed: Vec<bool> = (0..n)
                        .map(|s| (seed >> (4 * i + s as usize)) & 1 == 1)
                        .collect();
                    if !allowed.iter().any(|&a| a) {
                        allowed[0] = true;
                    }
                    allowed
                })
                .collect();
            spec.te_modes = (0..modes)
                .map(|m| m == 0 || (seed >> (20 + m)) & 1 == 1)
                .collect();
            spec.seed = seed;
            spec
        })
}

/// One fault term's figures from the paths.
#[derive(Debug, Clone, Default)]
struct PathTerm {
    probability: f64,
    exposure: f64,
    delay: Vec<f64>,
}

/// Every path of a table chain, attributed to its last change.
struct Brute {
    initial: f64,
    no_change: Vec<f64>,
    /// By (cell where the change happens, step, changes).
    terms: HashMap<(Cell, usize, Vec<ComponentChange>), PathTerm>,
    label_keys: Vec<Vec<ComponentChange>>,
}

impl Brute {
    fn enumerate(b: &Built, initial: &[(Cell, f64)], mission: usize) -> Self {
        let mut brute = Brute {
            initial: 0.0,
            no_change: vec![0.0; mission + 1],
            terms: HashMap::new(),
            label_keys: Vec::new(),
        };
        let space = &b.setup.space;
        let configs = b.h.len();
        for from in 0..configs {
            for to in 0..configs {
                if from != to && b.h[from][to] > 0.0 {
                    brute.label_keys.push(changes(space, from, to));
                }
            }
        }
        for &(cell, p) in initial {
            brute.walk(b, mission, cell, 0, p, None);
        }
        brute
    }

    /// From `cell` at step `k` with path probability `p`; `last` is the last change so far.
    fn walk(
        &mut self,
        b: &Built,
        mission: usize,
        cell: Cell,
        k: usize,
        p: f64,
        last: Option<(Cell, usize, Vec<ComponentChange>)>,
    ) {
        let space = &b.setup.space;
        if b.setup.top_events[0].contains(space, cell) {
            match last {
                _ if k == 0 => self.initial += p,
                None => self.no_change[k] += p,
                Some(key) => {
                    let delay = k - key.1;
                    let term = self.terms.entry(key).or_insert_with(|| PathTerm {
                        delay: vec![0.0; mission + 1],
                        ..PathTerm::default()
                    });
                    term.probability += p;
                    term.delay[delay] += p;
                }
            }
            return;
        }
        if space.region_kind(cell.region) != RegionKind::Regular || k == mission {
            return;
        }
        // Where the table sends each sample point of this cell under its configuration.
        let mut partitions = [0u32];
        let mut modes = vec![0u32; space.modes.len()];
        space.decode_region(cell.region, &mut partitions, &mut modes);
        let n = cell.config.0 as usize;
        let table = &b.table;
        let row = table.config_of(&space.config_states(cell.config));
        let m = modes.first().copied().unwrap_or(0) as usize;
        let mut arrivals: Vec<(ccmt_engine::space::RegionId, f64)> = Vec::new();
        for target in &table.targets[row][m][partitions[0] as usize] {
            let region = match *target {
                Target::Cell(c, mode) => {
                    let mode: Vec<u32> = if space.modes.is_empty() {
                        vec![]
                    } else {
                        vec![mode]
                    };
                    space.region_of(&[c], &mode)
                }
                Target::Below => space.sink_region(RegionKind::Sink {
                    variable: 0,
                    above: false,
                }),
                Target::Above => space.sink_region(RegionKind::Sink {
                    variable: 0,
                    above: true,
                }),
                Target::NotANumber => space.sink_region(RegionKind::NumericalFailure),
            };
            match arrivals.iter_mut().find(|(r, _)| *r == region) {
                Some((_, w)) => *w += 1.0 / f64::from(table.samples),
                None => arrivals.push((region, 1.0 / f64::from(table.samples))),
            }
        }
        for to in 0..b.h.len() {
            let h = b.h[n][to];
            if h == 0.0 {
                continue;
            }
            let next_last = if to == n {
                last.clone()
            } else {
                let key = (cell, k, changes(space, n, to));
                self.terms
                    .entry(key.clone())
                    .or_insert_with(|| PathTerm {
                        delay: vec![0.0; mission + 1],
                        ..PathTerm::default()
                    })
                    .exposure += p * h;
                Some(key)
            };
            for &(region, g) in &arrivals {
                let next = Cell {
                    region,
                    config: ConfigId(to as u32),
                };
                self.walk(b, mission, next, k + 1, p * g * h, next_last.clone());
            }
        }
    }
}

/// The components whose states differ between two configurations.
fn changes(space: &CellSpace, from: usize, to: usize) -> Vec<ComponentChange> {
    let a = space.config_states(ConfigId(from as u32));
    let b = space.config_states(ConfigId(to as u32));
    (0..a.len())
        .filter(|&m| a[m] != b[m])
        .map(|m| ComponentChange {
            component: m,
            from: a[m],
            to: b[m],
        })
        .collect()
}

fn binomial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// The drift cart of `scenarios/drift-analytic.toml` by hand. Its cells are 1 m; with four
/// points per cell at the nominal 0.5 m a step half of them stay and half move one cell on;
/// Degraded moves every point one cell, Failed two. It starts in cell 0 (x = 0.2) Nominal, and
/// the Top Event is cells 8 and 9 (none of the live cells 0..7 can jump past 9). The governor
/// goes Nominal → Degraded (1e-3), Nominal → Failed (1e-4), Degraded → Failed (1e-3) per step
/// and Failed is kept. During a step the cart moves under the configuration it starts in.
struct Cart {
    t: usize,
}

const NN: f64 = 1.0 - 1.1e-3;
const ND: f64 = 1e-3;
const NF: f64 = 1e-4;
const DD: f64 = 1.0 - 1e-3;
const DF: f64 = 1e-3;

impl Cart {
    /// P(Nominal for k steps, in cell s): the nominal walk's position is Binomial(k, 1/2), and
    /// it never went back, so a cell below 8 means it never entered.
    fn nominal(&self, k: usize, s: usize) -> f64 {
        if s > 7 {
            return 0.0;
        }
        binomial(k, s) / 2f64.powi(k as i32) * NN.powi(k as i32)
    }

    /// P(Degraded at step k in cell s, not entered): Nominal until a change at step a < k
    /// (moving a + 1 nominal steps), then one cell a step.
    fn degraded(&self, k: usize, s: usize) -> f64 {
        if s > 7 {
            return 0.0;
        }
        (0..k)
            .filter_map(|a| {
                let after = k - 1 - a;
                let s0 = s.checked_sub(after)?;
                Some(
                    binomial(a + 1, s0) / 2f64.powi(a as i32 + 1)
                        * NN.powi(a as i32)
                        * ND
                        * DD.powi(after as i32),
                )
            })
            .sum()
    }

    /// Entering within m steps from cell s, Degraded for good: 8 − s steps, each kept.
    fn r_degraded(&self, s: usize, m: usize) -> f64 {
        if s >= 8 {
            1.0
        } else if 8 - s <= m {
            DD.powi((8 - s) as i32)
        } else {
            0.0
        }
    }

    /// Entering within m steps from cell s, Failed: two cells a step, kept for sure.
    fn r_failed(&self, s: usize, m: usize) -> f64 {
        if s >= 8 || (8 - s).div_ceil(2) <= m {
            1.0
        } else {
            0.0
        }
    }

    /// (probability, exposure) of the last change by `label` at step k, and its delays.
    fn term(&self, label: &str, k: usize) -> (f64, f64, Vec<f64>) {
        let remaining = self.t - k - 1;
        let mut delay = vec![0.0; self.t + 1];
        let (mut p, mut exposure) = (0.0, 0.0);
        for s in 0..8 {
            match label {
                "Nominal → Degraded" | "Nominal → Failed" => {
                    let (h, failed) = if label == "Nominal → Degraded" {
                        (ND, false)
                    } else {
                        (NF, true)
                    };
                    let at = self.nominal(k, s) * h;
                    exposure += at;
                    // The changing step moves nominally: half stay, half move on.
                    for s1 in [s, s + 1] {
                        let r = if failed {
                            self.r_failed(s1, remaining)
                        } else {
                            self.r_degraded(s1, remaining)
                        };
                        p += 0.5 * at * r;
                        if r > 0.0 {
                            let more = if s1 >= 8 {
                                0
                            } else if failed {
                                (8 - s1).div_ceil(2)
                            } else {
                                8 - s1
                            };
                            delay[1 + more] += 0.5 * at * r;
                        }
                    }
                }
                _ => {
                    let at = self.degraded(k, s) * DF;
                    exposure += at;
                    let s1 = s + 1;
                    let r = self.r_failed(s1, remaining);
                    p += at * r;
                    if r > 0.0 {
                        let more = if s1 >= 8 { 0 } else { (8 - s1).div_ceil(2) };
                        delay[1 + more] += at * r;
                    }
                }
            }
        }
        (p, exposure, delay)
    }

    /// Entering at step t with no change: the eighth move of the nominal walk at step t.
    fn no_change(&self, t: usize) -> f64 {
        if t < 8 {
            return 0.0;
        }
        binomial(t - 1, 7) / 2f64.powi(t as i32) * NN.powi(t as i32)
    }
}

#[test]
fn the_drift_cart_decomposes_as_its_governor_histories_say() {
    use ccmt_engine::map::{BuildControl, build_map};
    let model =
        ccmt_engine::model::load(&ccmt_testkit::repo("scenarios/drift-analytic.toml")).unwrap();
    let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
    let labels = ChangeLabels::of(&chain);
    let names: Vec<&str> = labels.labels.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "Governor: Nominal → Degraded",
            "Governor: Nominal → Failed",
            "Governor: Degraded → Failed"
        ]
    );
    let t = model.analysis.mission_steps;
    assert!(
        t > 20,
        "a mission long enough for every kind of history: {t}"
    );
    let request = DecomposeRequest {
        initial: &model.initial,
        event: 0,
        mission_steps: t,
    };
    let d = decompose(
        &chain,
        &request,
        &labels,
        labels.len(),
        |term| Some(term.label),
        None,
    )
    .unwrap();
    assert_identity(&d, "drift");
    assert_parts_add_up(&d, "drift");
    let cart = Cart { t };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-11 * a.abs().max(b.abs()) + 1e-300;
    assert_eq!(d.initial, 0.0);
    for step in 0..=t {
        assert!(
            close(d.no_change_by_step[step], cart.no_change(step)),
            "no change at {step}: {} vs {}",
            d.no_change_by_step[step],
            cart.no_change(step)
        );
    }
    for (l, name) in names.iter().enumerate() {
        let short = name.trim_start_matches("Governor: ");
        let mut delay = vec![0.0; t + 1];
        let (mut p, mut exposure) = (0.0, 0.0);
        for k in 0..t {
            let (pk, xk, dk) = cart.term(short, k);
            assert!(
                close(d.by_label_step[l][k], pk),
                "{name} at {k}: {} vs {pk}",
                d.by_label_step[l][k]
            );
            assert!(
                close(d.exposure_by_label_step[l][k], xk),
                "{name} at {k}: exposure {} vs {xk}",
                d.exposure_by_label_step[l][k]
            );
            p += pk;
            exposure += xk;
            for (a, b) in delay.iter_mut().zip(dk) {
                *a += b;
            }
        }
        let c = &d.classes[l];
        assert!(
            close(c.probability, p) && close(c.exposure, exposure),
            "{name}: {c:?} vs {p}, {exposure}"
        );
        for (k, (a, b)) in c.delay.iter().zip(&delay).enumerate() {
            assert!(close(*a, *b), "{name}, delay {k}: {a} vs {b}");
        }
        assert!(p > 0.0, "{name} contributes");
    }
    // Degraded, the cart enters from cell s in 8 − s steps if the governor holds.
    let space = chain.map.space();
    let degraded = space.config_of(&[1]);
    for m in [0, 3, t] {
        let r = fatality(&chain, 0, degraded, m);
        for s in 0..10u32 {
            if let Some(i) = chain.map.index_of(space.region_of(&[s], &[])) {
                assert!(
                    close(r[i as usize], cart.r_degraded(s as usize, m)),
                    "R_{m}(cell {s}, Degraded) = {}",
                    r[i as usize]
                );
            }
        }
    }
}

/// On every shipped scenario and each of its Top Events, the parts add up to forward
/// evolution. The figures and the times are printed (`--nocapture`).
#[test]
fn every_shipped_scenario_decomposes_exactly() {
    use ccmt_engine::map::{BuildControl, build_map};
    let mut seen = 0;
    let mut paths: Vec<_> = std::fs::read_dir(ccmt_testkit::repo("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    for path in paths {
        let model = ccmt_engine::model::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let started = std::time::Instant::now();
        let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
        let built = started.elapsed().as_secs_f64();
        let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
        let labels = ChangeLabels::of(&chain);
        for event in 0..model.top_events.len() {
            let t = model.analysis.mission_steps;
            let request = DecomposeRequest {
                initial: &model.initial,
                event,
                mission_steps: t,
            };
            let started = std::time::Instant::now();
            let d = decompose(
                &chain,
                &request,
                &labels,
                labels.len(),
                |term| Some(term.label),
                None,
            )
            .unwrap();
            let name = format!("{} / {}", path.display(), model.top_events[event].name);
            eprintln!(
                "{name}: T = {t}, P = {:.6e} = {:.3e} + {:.6e} + {:.6e}, residual {:.2e}; map {built:.1} s, decomposition {:.2} s",
                d.total,
                d.initial,
                d.no_change,
                d.fault,
                d.residual(),
                started.elapsed().as_secs_f64()
            );
            assert_identity(&d, &name);
            assert_parts_add_up(&d, &name);
            let forward = chain.forward(&model.initial, t);
            assert!(
                (d.total - forward[t].top_events[event]).abs() <= 1e-15,
                "{name}"
            );
        }
        seen += 1;
    }
    assert!(seen >= 7, "the shipped scenarios were found");
}

/// A decomposition that would not fit is refused before anything is allocated, saying how
/// much it needs and what to change; a cancel stops it.
#[test]
fn too_long_a_mission_is_refused_and_a_cancel_stops() {
    use ccmt_engine::map::{BuildControl, build_map};
    let model =
        ccmt_engine::model::load(&ccmt_testkit::repo("scenarios/drift-analytic.toml")).unwrap();
    let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    let chain = Chain::new(&map, &model.transitions, &model.top_events).unwrap();
    let labels = ChangeLabels::of(&chain);
    let request = DecomposeRequest {
        initial: &model.initial,
        event: 0,
        mission_steps: 1 << 50,
    };
    let e = decompose(&chain, &request, &labels, 0, |_| None, None).unwrap_err();
    assert!(matches!(e, DecomposeError::TooLarge { .. }), "{e}");
    let message = e.to_string();
    assert!(
        message.contains("use a shorter mission time, fewer cells or fewer classes"),
        "{message}"
    );
    assert!(
        message.contains("PiB") || message.contains("TiB") || message.contains("EiB"),
        "{message}"
    );
    let cancel = std::sync::atomic::AtomicBool::new(true);
    let request = DecomposeRequest {
        initial: &model.initial,
        event: 0,
        mission_steps: 10,
    };
    let e = decompose(&chain, &request, &labels, 0, |_| None, Some(&cancel)).unwrap_err();
    assert_eq!(e, DecomposeError::Cancelled);
    let e = decompose(&chain, &request, &labels, 1, |_| Some(1), None).unwrap_err();
    assert_eq!(e, DecomposeError::NoSuchClass { class: 1, count: 1 });
}
