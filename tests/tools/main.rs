//! The tests that need tools from outside Rust, one binary: Storm (stormpy, in the project's
//! virtual environment) checks the exported chains (`model_checkers`), a private Slurm cluster
//! builds a map in shards (`slurm`), tmux drives the real explorer (`tui_e2e`). Locally a
//! missing tool skips its test with one line; under `CCMT_REQUIRE_TOOLS=1` (CI, which installs
//! them in `.ci/run`) it fails.

mod model_checkers;
mod slurm;
mod tui_e2e;
