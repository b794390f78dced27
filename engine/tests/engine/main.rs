//! The engine's tests, one binary (`cargo test -p ccmt-engine` runs them alone, the fast inner
//! loop of engine work): each module checks one part of the engine against an oracle that
//! cannot agree with it by accident (a closed form, an independent implementation, an exact
//! identity on random chains), and says in its header which and to what tolerance.
//!
//! - the car: `agv_braking`, `agv_cornering`, `agv_rk4` (closed forms and convergence),
//!   `agv_commonroad` (an independent implementation), `agv_controller`, `agv_time_gap`,
//!   `agv_standstill` (the controller and the paper's partitions);
//! - the tank: `tank_dynamics`;
//! - cells and scenarios: `space`, `scenario_model`;
//! - maps: `map_build`, `incremental`, `shard`;
//! - the chain and the BPA: `oracle`, `bpa_ranked`, `weights`, `decomposition`, `classes`
//!   (the scenario classes and their member sequences), `fatality` (the fatality map and its
//!   pictures);
//! - Monte Carlo: `montecarlo_closed_form`, `montecarlo_bias`, `montecarlo_reproducible`,
//!   `class_confirm` (the scenario classes confirmed by the continuous system).
//!
//! The shared test support (a system whose map is known exactly, random chains, the
//! repository's files) is `ccmt_testkit` (tests/testkit).

mod agv_braking;
mod agv_commonroad;
mod agv_controller;
mod agv_cornering;
mod agv_rk4;
mod agv_standstill;
mod agv_time_gap;
mod bpa_ranked;
mod class_confirm;
mod classes;
mod decomposition;
mod fatality;
mod incremental;
mod map_build;
mod montecarlo_bias;
mod montecarlo_closed_form;
mod montecarlo_reproducible;
mod oracle;
mod scenario_model;
mod shard;
mod space;
mod tank_dynamics;
mod weights;
