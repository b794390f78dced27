//! Importance of each component event (semantics §9), as PRA defines it, for every possible
//! change of a component's state `a → b`: with `R` = P(TE by T) of the design as given,
//!
//! - Fussell-Vesely `FV = (R − R₀) / R`, the share of the risk that needs the event;
//! - risk achievement worth `RAW = R₁ / R`;
//! - risk reduction worth `RRW = R / R₀`;
//! - Birnbaum `B = R₁ − R₀`,
//!
//! where `R₀` is the risk with the event impossible (its probability 0, the row renormalised
//! onto staying in `a`) and `R₁` with it certain (whenever the component is in `a`, it is in `b`
//! one step later). Each `R` is a forward evolution on the same map: no simulation. A ratio
//! whose denominator is 0 is undefined (`None`).

use std::sync::atomic::{AtomicBool, Ordering};

use crate::components::{ConfigTransitions, StepMatrix};
use crate::markov::{Chain, ChainError};
use crate::space::{Cell, CellSpace};

/// One possible change of a component's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ComponentEvent {
    pub component: usize,
    pub from: u32,
    pub to: u32,
}

/// The importance measures of one component event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Importance {
    pub event: ComponentEvent,
    /// `R₀`: P(TE by T) with the event impossible.
    pub impossible: f64,
    /// `R₁`: P(TE by T) with the event certain.
    pub certain: f64,
    pub fussell_vesely: Option<f64>,
    pub raw: Option<f64>,
    pub rrw: Option<f64>,
    pub birnbaum: f64,
}

/// The importance of every component event, and `R` itself.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportanceTable {
    pub risk: f64,
    pub mission_steps: usize,
    pub events: Vec<Importance>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportanceError {
    #[error("the importance measures were cancelled")]
    Cancelled,
    #[error("{0}")]
    Chain(#[from] ChainError),
}

/// P(TE `event` by `steps`) from `initial` on `chain`, less the initial mass in the event.
pub fn risk(
    chain: &Chain<'_>,
    initial: &[(Cell, f64)],
    event: usize,
    steps: usize,
    cancel: Option<&AtomicBool>,
) -> Option<f64> {
    let mut p = chain.distribution(initial);
    let in_event = |p: &[f64]| -> f64 {
        p.iter()
            .enumerate()
            .filter(|&(s, _)| chain.in_top_event(s, event))
            .map(|(_, x)| x)
            .sum()
    };
    let start = in_event(&p);
    let mut next = vec![0.0; p.len()];
    for _ in 0..steps {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return None;
        }
        chain.forward_step(&p, &mut next);
        std::mem::swap(&mut p, &mut next);
    }
    Some(in_event(&p) - start)
}

/// Every component event with a probability above 0, component by component, in row order.
pub fn component_events(matrices: &[StepMatrix]) -> Vec<ComponentEvent> {
    matrices
        .iter()
        .enumerate()
        .flat_map(|(m, matrix)| {
            matrix
                .changes()
                .into_iter()
                .map(move |(a, b)| ComponentEvent {
                    component: m,
                    from: a as u32,
                    to: b as u32,
                })
        })
        .collect()
}

/// The importance table of Top Event `event` over `steps` steps from `initial`, for the
/// chain's map under `matrices` (the model's component matrices).
pub fn importance(
    chain: &Chain<'_>,
    space: &CellSpace,
    matrices: &[StepMatrix],
    initial: &[(Cell, f64)],
    event: usize,
    steps: usize,
    cancel: Option<&AtomicBool>,
) -> Result<ImportanceTable, ImportanceError> {
    let r = risk(chain, initial, event, steps, cancel).ok_or(ImportanceError::Cancelled)?;
    let under = |changed: StepMatrix, m: usize| -> Result<f64, ImportanceError> {
        let mut all = matrices.to_vec();
        all[m] = changed;
        let transitions = ConfigTransitions::new(space, &all);
        let other = chain.with_transitions(&transitions)?;
        risk(&other, initial, event, steps, cancel).ok_or(ImportanceError::Cancelled)
    };
    let ratio = |a: f64, b: f64| (b > 0.0).then(|| a / b);
    let mut events = Vec::new();
    for e in component_events(matrices) {
        let matrix = &matrices[e.component];
        let (a, b) = (e.from as usize, e.to as usize);
        let impossible = under(matrix.without(a, b), e.component)?;
        let certain = under(matrix.certain(a, b), e.component)?;
        events.push(Importance {
            event: e,
            impossible,
            certain,
            fussell_vesely: ratio(r - impossible, r),
            raw: ratio(certain, r),
            rrw: ratio(r, impossible),
            birnbaum: certain - impossible,
        });
    }
    Ok(ImportanceTable {
        risk: r,
        mission_steps: steps,
        events,
    })
}
