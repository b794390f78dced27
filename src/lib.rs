//! ccmt: Markov/Cell-to-Cell Mapping (Markov/CCMT) and the Backtracking Process Algorithm.
//!
//! The engine: a continuous state space cut into cells, component failure matrices, a
//! simulator that builds the cell-to-cell map by sampling, forward evolution of the Markov
//! chain, and the backward search for the risk-significant sequences into a Top Event. It is
//! usable with no terminal at all; `cli` and `tui` are front ends over the same calls.

pub mod bpa;
pub mod cli;
pub mod components;
pub mod export;
pub mod fsutil;
pub mod jobs;
pub mod map;
pub mod markov;
pub mod model;
pub mod montecarlo;
pub mod report;
pub mod scenario;
pub mod space;
pub mod synthetic;
pub mod system;
pub mod topevent;
pub mod tui;
