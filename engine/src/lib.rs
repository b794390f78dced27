//! ccmt-engine: Markov/Cell-to-Cell Mapping (Markov/CCMT) and the Backtracking Process
//! Algorithm, with no terminal and no command line.
//!
//! A continuous state space cut into cells, component failure matrices, a simulator that
//! builds the cell-to-cell map by sampling, forward evolution of the Markov chain, the backward
//! search for the risk-significant sequences into a Top Event, Monte Carlo of the continuous
//! system, and the reports and model exports. The `ccmt` package puts the command line and
//! the terminal explorer on top of these calls. "semantics §N" in comments refers to section N
//! of `docs/semantics.md`, which states what is computed, term by term.
//!
//! Layers, each importing only those above it (and its own, without a circle), as
//! ARCHITECTURE.md lists them and `tests/project/layering.rs` checks: `format`, `random`,
//! `fsutil`, `bounded`, `resources`, `truncation`; `space`; `scenario` (the file format and the
//! editable document); `components`, `topevent`, `system`; `map`; `model` (a checked scenario);
//! `markov`; `bpa`, `montecarlo`; `weight`, `importance`, `uncertainty`, `decompose`,
//! `classes`, `confirm`; `analysis` (the pipeline); `refine`; `report`, `export`, `synthetic`; `jobs`.

pub mod analysis;
pub mod bounded;
pub mod bpa;
pub mod classes;
pub mod components;
pub mod confirm;
pub mod decompose;
pub mod export;
pub mod format;
pub mod fsutil;
pub mod importance;
pub mod jobs;
pub mod map;
pub mod markov;
pub mod model;
pub mod montecarlo;
pub mod random;
pub mod refine;
pub mod report;
pub mod resources;
pub mod scenario;
pub mod space;
pub mod synthetic;
pub mod system;
pub mod topevent;
pub mod truncation;
pub mod uncertainty;
pub mod weight;
