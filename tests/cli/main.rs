//! The command line end to end, one binary: the real `ccmt` run as a script runs it, on the
//! shipped scenarios and on scenarios written for a test, its reports checked against
//! independent answers (closed forms, the engine called directly, the paper's figures).
//!
//! - the commands: `cli` (every command), `cache`, `scenario_errors` (the catalogue of bad
//!   scenarios), `fuzz_scenarios`, `partitions`, `shard_cli`;
//! - the analyses: `agv_scenarios`, `agv_diffusion` (the paper's car), `tank_validation`,
//!   `importance_uncertainty`, `confirm`, `refine`, `montecarlo_cli`, `scenarios` (the
//!   scenario classes).

mod agv_diffusion;
mod agv_scenarios;
mod cache;
mod cli;
mod confirm;
mod fuzz_scenarios;
mod importance_uncertainty;
mod montecarlo_cli;
mod partitions;
mod refine;
mod scenario_errors;
mod scenarios;
mod shard_cli;
mod tank_validation;
