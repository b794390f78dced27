//! ccmt's front ends over the engine (`ccmt-engine`): the headless command line (`cli`) and
//! the terminal explorer (`tui`). They share how a run ends (`exit`), the interrupt flag
//! (`interrupt`) and the embedded default scenario, and call the engine for everything else;
//! neither imports the other.

pub mod cli;
pub mod exit;
pub mod interrupt;
pub mod printable;
pub mod tui;

/// The scenario `ccmt` opens with no argument (the paper baseline), embedded so that it runs
/// with no file at all.
pub const EMBEDDED_SCENARIO: &str = include_str!("../scenarios/paper-baseline.toml");
/// How the embedded scenario is named in messages and headers.
pub const EMBEDDED_SCENARIO_NAME: &str = "scenarios/paper-baseline.toml (embedded)";
