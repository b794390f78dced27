//! The explorer without a terminal, one binary: the app driven key by key (`driver`), its jobs
//! run for real, its screens rendered to ratatui's `TestBackend` and read as text (snapshots
//! under `snapshots/` where the whole screen is the point).
//!
//! - `tui`: start-up, editing, jobs, help, the tree and Detail;
//! - `tui_views`: the risk views (weights, importance, band, confirmation, teaching);
//! - `tui_compare`: the pinned design and the reading aids;
//! - `tui_stale`: results always read through the map they were computed on;
//! - `tui_incremental`, `tui_partitions`: rebuilds after an edit, partition fields.

mod driver;
mod tui;
mod tui_compare;
mod tui_incremental;
mod tui_partitions;
mod tui_stale;
mod tui_views;
