//! A map's identity: everything that determines `g`, as a value compared field by field. What
//! differs between two identities decides what a front end rebuilds: nothing, only the cells of
//! newly reachable configurations, or the whole map.

use crate::map::{Extent, MapRequest, Quadrature};
use crate::space::{Cell, CellSpace, ConfigId, RegionId};
use crate::topevent::TopEvent;

/// The cells a Top Event selects (its box as partition ranges, its allowed modes and
/// configurations, its sinks): what keeps them from being simulated.
#[derive(Debug, Clone, PartialEq)]
pub struct EventCells {
    pub partitions: Option<Vec<(u32, u32)>>,
    pub modes: Vec<Vec<bool>>,
    pub components: Vec<Vec<bool>>,
    pub sinks: Vec<RegionId>,
}

impl EventCells {
    pub fn of(event: &TopEvent) -> Self {
        Self {
            partitions: event.partitions.clone(),
            modes: event.modes.clone(),
            components: event.components.clone(),
            sinks: event.sinks.clone(),
        }
    }
}

/// Everything that determines the map `g`: the system and its resolved parameters, the cell
/// space, `dt`, the quadrature, the extent, the initial cells, the Top Events (never simulated)
/// and the non-zero pattern of `h` (which configurations each one reaches in a step). Two
/// models with equal identities have the same map.
#[derive(Debug, Clone, PartialEq)]
pub struct MapIdentity {
    pub system_kind: String,
    /// The system's resolved parameters (`System::fingerprint`).
    pub system: String,
    pub space: CellSpace,
    pub dt: f64,
    pub quadrature: Quadrature,
    pub extent: Extent,
    pub initial: Vec<Cell>,
    pub events: Vec<EventCells>,
    /// Per configuration, the configurations `h` can move it to in one step.
    pub support: Vec<Vec<u32>>,
}

/// How one identity differs from another, in the terms that decide a rebuild.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IdentityChange {
    /// The same map.
    None,
    /// Only which configurations are reachable: the old map extends to the new cells.
    Support,
    /// The dynamics, the cells, `dt`, the quadrature, the extent, the start or the Top Events:
    /// a new map.
    Map,
}

impl MapIdentity {
    /// The identity of the map a request builds.
    pub fn of(request: &MapRequest<'_>) -> Self {
        let space = request.space;
        let support = (0..space.configs())
            .map(|n| {
                request
                    .transitions
                    .successors(ConfigId(n))
                    .iter()
                    .map(|s| s.config.0)
                    .collect()
            })
            .collect();
        Self {
            system_kind: request.system.kind().to_string(),
            system: request.system.fingerprint(),
            space: space.clone(),
            dt: request.dt,
            quadrature: request.quadrature.clone(),
            extent: request.extent,
            initial: request.initial.to_vec(),
            events: request.top_events.iter().map(EventCells::of).collect(),
            support,
        }
    }

    /// What a map built for `self` lacks to be the map of `new`.
    pub fn change_to(&self, new: &MapIdentity) -> IdentityChange {
        if self == new {
            IdentityChange::None
        } else if self.same_but_support(new) {
            IdentityChange::Support
        } else {
            IdentityChange::Map
        }
    }

    /// Equal in everything but the support of `h`.
    pub fn same_but_support(&self, other: &MapIdentity) -> bool {
        self.system_kind == other.system_kind
            && self.system == other.system
            && self.space == other.space
            && self.dt == other.dt
            && self.quadrature == other.quadrature
            && self.extent == other.extent
            && self.initial == other.initial
            && self.events == other.events
    }

    /// The identity as canonical text, for the cache's key (hashed for the file name and stored
    /// in the file, where it is compared in full).
    pub fn canonical_text(&self) -> String {
        let events: Vec<_> = self
            .events
            .iter()
            .map(|e| (&e.partitions, &e.modes, &e.components, &e.sinks))
            .collect();
        format!(
            "system={} {}\nspace={:?}\ndt={:e}\nquadrature={:?}\nextent={:?}\ninitial={:?}\nevents={:?}\nsupport={:?}",
            self.system_kind,
            self.system,
            self.space,
            self.dt,
            self.quadrature,
            self.extent,
            self.initial,
            events,
            self.support,
        )
    }
}
