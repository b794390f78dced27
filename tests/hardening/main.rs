//! The hardening catalogue: one module per class of hostile or unlucky conditions, each a
//! table of cases run against the real binary.
//!
//! - `signals`: a signal in every phase of a command ends it with 130, promptly, with the
//!   previous output intact and no cache entry of the interrupted run.
//! - `sizes`: counts that cannot be met are refused with exit 2 and the estimate.
//! - `special_files`: devices, FIFOs and directories as inputs are refused without blocking;
//!   devices and symbolic links as outputs are written through.
//! - `cache`: a cache file that passes its checksum but not its meaning is not used.
//! - `terminal`: the explorer ends when its terminal goes away or a signal arrives.
//! - `output`: broken pipes, control characters in names, keymap files.

mod cache;
mod output;
mod signals;
mod sizes;
mod special_files;
mod terminal;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn ccmt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ccmt"))
}

/// Runs ccmt and returns its output.
pub fn run(args: &[&str]) -> Output {
    ccmt().args(args).output().unwrap()
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The shipped drift scenario with `from` replaced by `to` in its text, written into `dir`.
pub fn drift_with(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string("scenarios/drift-analytic.toml").unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "the drift scenario holds {from:?}");
        text = text.replace(from, to);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}
