//! What the car's step shows of every controller decision along the way: the `Observer` a
//! traced build records footprints with (`footprint`), and `Unobserved`, the plain step's.

use super::Agv;
use super::controller::Decision;
use super::controller::lanes::DecisionLanes;
use super::lanewise::{F, M};
use super::vehicle::State;

/// Something shown every decision of the controller along a step.
pub trait Observer {
    /// False where `saw` does nothing, so that the lanes skip building its arguments.
    const SEES: bool = true;
    fn saw(&self, agv: &Agv, state: &State, decision: &Decision);

    /// `saw` of each lane of `shown`, the same footprint as lane by lane.
    fn saw_lanes(&self, agv: &Agv, x: &[F; 6], d: &DecisionLanes, shown: M);
}

/// Shown nothing: the plain step.
pub struct Unobserved;

impl Observer for Unobserved {
    const SEES: bool = false;
    #[inline(always)]
    fn saw(&self, _: &Agv, _: &State, _: &Decision) {}
    #[inline(always)]
    fn saw_lanes(&self, _: &Agv, _: &[F; 6], _: &DecisionLanes, _: M) {}
}
