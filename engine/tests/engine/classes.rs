//! Scenario classes (semantics §11) against oracles that share none of their code: the
//! heaviest member sequences of a class against every member enumerated path by path from the
//! chain's dense transition probabilities and ranked (proptest on random chains); the classes
//! of every shipped scenario adding up to the fault part of the decomposition, and each class's
//! listed members weighing no more than it; the windows and default bins of the paper's car
//! worked out by hand.

use ccmt_engine::analysis::Pipeline;
use ccmt_engine::classes::{ClassTarget, MemberSettings, Occupancy, heaviest};
use ccmt_engine::decompose::ChangeLabels;
use ccmt_engine::map::Extent;
use ccmt_engine::markov::Chain;
use ccmt_testkit::random::*;
use proptest::prelude::*;

/// Every member of the class (label, window `first ..= last`, states where `in_region`), with
/// its weight, by enumeration: a change by the label out of `x`, then steps that keep the
/// configuration into the event (the entry itself lumped, as the search's root is).
#[allow(clippy::too_many_arguments)]
fn every_member(
    chain: &Chain<'_>,
    labels: &ChangeLabels,
    pi: &[Vec<f64>],
    mission: usize,
    label: usize,
    first: usize,
    last: usize,
    in_region: &dyn Fn(usize) -> bool,
) -> Vec<(Vec<u32>, f64)> {
    let n = chain.state_count();
    let config = |s: usize| chain.cell(s).config;
    let in_te = |s: usize| chain.in_top_event(s, 0);
    // The entry into the event from `s` by steps into configuration `into`.
    let entry = |s: usize, same: bool| -> f64 {
        (0..n)
            .filter(|&t| in_te(t))
            .filter(|&t| {
                if same {
                    config(t) == config(s)
                } else {
                    config(t) != config(s) && labels.label_of(config(s), config(t)) == Some(label)
                }
            })
            .map(|t| chain.transition(s, t))
            .sum()
    };
    let window = |x: usize, d: usize| -> f64 {
        if d > mission {
            return 0.0;
        }
        let top = (mission - d).min(last);
        (first..=top).map(|k| pi[k][x]).sum()
    };
    let mut out = Vec::new();
    // Chains forward in time: `path` holds the states after the change, `product` the steps.
    fn extend(
        chain: &Chain<'_>,
        s: usize,
        path: &mut Vec<u32>,
        product: f64,
        depth: usize,
        mission: usize,
        found: &mut Vec<(Vec<u32>, f64)>,
        entry_same: &dyn Fn(usize) -> f64,
    ) {
        let e = entry_same(s);
        if e > 0.0 {
            found.push((path.clone(), product * e));
        }
        if depth >= mission {
            return;
        }
        let c = chain.cell(s).config;
        for t in 0..chain.state_count() {
            if chain.is_live(t) && chain.cell(t).config == c {
                let q = chain.transition(s, t);
                if q > 0.0 {
                    path.push(t as u32);
                    extend(
                        chain,
                        t,
                        path,
                        product * q,
                        depth + 1,
                        mission,
                        found,
                        entry_same,
                    );
                    path.pop();
                }
            }
        }
    }
    let entry_same = |s: usize| entry(s, true);
    for x in 0..n {
        if !chain.is_live(x) || !in_region(x) {
            continue;
        }
        let e = entry(x, false);
        if e > 0.0 {
            let w = e * window(x, 1);
            if w > 0.0 {
                out.push((vec![x as u32], w));
            }
        }
        for t in 0..n {
            if !chain.is_live(t) || config(t) == config(x) {
                continue;
            }
            if labels.label_of(config(x), config(t)) != Some(label) {
                continue;
            }
            let q = chain.transition(x, t);
            if q == 0.0 {
                continue;
            }
            let mut tails = Vec::new();
            let mut path = vec![t as u32];
            extend(chain, t, &mut path, q, 2, mission, &mut tails, &entry_same);
            for (tail, product) in tails {
                let d = tail.len() + 1;
                let w = product * window(x, d);
                if w > 0.0 {
                    let mut states = vec![x as u32];
                    states.extend(tail);
                    out.push((states, w));
                }
            }
        }
    }
    out.sort_by(|a, b| b.1.total_cmp(&a.1));
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn the_heaviest_members_are_the_heaviest_of_every_member(
        spec in random_chain(),
        mission in 1usize..6,
        window in (0usize..6, 0usize..6),
        parity in any::<bool>(),
        k in 1usize..6,
    ) {
        let b = build(&spec, Extent::Reachable);
        let map = b.setup.build();
        let chain = Chain::new(&map, &b.setup.transitions, &b.setup.top_events).unwrap();
        let labels = ChangeLabels::of(&chain);
        prop_assume!(!labels.is_empty());
        let start = vec![(b.setup.initial[0], 1.0)];
        let mut pi = vec![chain.distribution(&start)];
        let mut next = vec![0.0; chain.state_count()];
        for _ in 1..mission {
            chain.forward_step(pi.last().unwrap(), &mut next);
            pi.push(next.clone());
        }
        let (first, last) = (window.0.min(window.1).min(mission - 1), window.0.max(window.1).min(mission - 1));
        let occupancy = Occupancy::new(&chain, &start, &labels, mission);
        for label in 0..labels.len() {
            let in_region = |s: usize| !parity || s.is_multiple_of(2);
            let target = ClassTarget { label, first_step: first, last_step: last, in_region: &in_region };
            let found = heaviest(&chain, &labels, &occupancy, 0, mission, &target, k, u64::MAX);
            prop_assert!(!found.stopped);
            let all = every_member(&chain, &labels, &pi, mission, label, first, last, &in_region);
            prop_assert_eq!(found.members.len(), all.len().min(k), "label {}", label);
            for (i, (m, (states, w))) in found.members.iter().zip(&all).enumerate() {
                prop_assert!((m.weight - w).abs() <= 1e-12 * w, "#{i}: {} vs {w}", m.weight);
                // Where the weight is not tied, the sequence is the same one.
                let tied = all.iter().filter(|(_, v)| (v - w).abs() <= 1e-12 * w).count() > 1;
                if !tied {
                    prop_assert_eq!(&m.states, states, "#{}", i);
                }
            }
        }
    }
}

/// On every shipped scenario the classes add up to the fault part, each class at least holds
/// the members it lists, and the heaviest of them come in decreasing weight.
#[test]
fn every_shipped_scenarios_classes_add_up_to_its_fault_part() {
    use ccmt_engine::map::{BuildControl, build_map};
    let mut seen = 0;
    let mut names: Vec<_> = std::fs::read_dir(ccmt_testkit::repo("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    for path in names {
        // The 120 000 cells of agv-refined are the map benchmark's; its classes are the
        // same computation on more states.
        if path.file_stem().is_some_and(|s| s == "agv-refined") {
            continue;
        }
        let model = ccmt_engine::model::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
        let mission = model.analysis.mission_steps.min(600);
        let pipeline = Pipeline::new(&model, &map, model.bpa_params(0), mission).unwrap();
        let settings = MemberSettings {
            per_class: 3,
            classes: 5,
            budget: 1_000_000,
        };
        let r = pipeline.classes(Some(settings), None).unwrap();
        let d = &r.decomposition;
        let sum: f64 = r.classes.iter().map(|c| c.probability()).sum();
        let name = path.display();
        assert!(
            (sum - d.fault).abs() <= 1e-12 * d.fault.max(1e-300),
            "{name}: classes {sum} vs fault {}",
            d.fault
        );
        assert!(
            d.unclassified.probability == 0.0,
            "{name}: every term has a class"
        );
        assert!(
            (d.initial + d.no_change + d.fault - d.total).abs()
                <= 1e-12 * d.total.max(1e-300) + 1e-15,
            "{name}"
        );
        for w in r.classes.windows(2) {
            assert!(w[0].probability() >= w[1].probability(), "{name}: ranked");
        }
        for c in r.classes.iter().take(5) {
            let listed: f64 = c.members.listed.iter().map(|m| m.weight).sum();
            assert!(
                listed <= c.probability() * (1.0 + 1e-9),
                "{name}: {listed} > {}",
                c.probability()
            );
            for w in c.members.listed.windows(2) {
                assert!(
                    w[0].weight >= w[1].weight * (1.0 - 1e-12),
                    "{name}: members ranked"
                );
            }
            assert!(c.share > 0.0 && c.share <= 1.0 + 1e-12);
        }
        seen += 1;
    }
    assert!(seen >= 6, "the shipped scenarios were found");
}

/// The paper's car on its refined cells: windows of 5 s (a twelfth of the 60 s mission, a
/// round width), a step in the window its start time lies in (2/3 s steps: steps 0 to 7 start
/// before 5 s, step 8 at 5.33 s), and bins of round widths over the speed and the position.
#[test]
fn the_paper_cars_classes_are_cut_in_readable_windows_and_bins() {
    use ccmt_engine::classes::ClassSpec;
    use ccmt_engine::map::{BuildControl, build_map};
    let model =
        ccmt_engine::model::load(&ccmt_testkit::repo("scenarios/paper-baseline-refined.toml"))
            .unwrap();
    let map = build_map(&model.map_request(), &BuildControl::default(), None).unwrap();
    let chain = model.chain(&map).unwrap();
    let spec = ClassSpec::resolve(&model, &chain, 0, 90, &model.classes);
    assert_eq!(spec.window_seconds, 5.0);
    assert_eq!(spec.window_of(7), 0);
    assert_eq!(spec.window_of(8), 1);
    // 15 steps are 10 s exactly in decimal, not in binary: still the third window.
    assert_eq!(spec.window_of(15), 2);
    let names: Vec<&str> = spec
        .bins
        .iter()
        .map(|b| model.space.variables[b.variable].name.as_str())
        .collect();
    assert_eq!(names, ["u", "x"]);
    for b in &spec.bins {
        let widths: Vec<f64> = b.edges.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(
            widths.iter().all(|&w| w == widths[0]),
            "equal bins: {:?}",
            b.edges
        );
        let mantissa = widths[0] / 10f64.powf(widths[0].log10().floor());
        assert!(
            [1.0, 2.0, 2.5, 5.0]
                .iter()
                .any(|m| (m - mantissa).abs() < 1e-9),
            "a round width: {}",
            widths[0]
        );
    }
}
