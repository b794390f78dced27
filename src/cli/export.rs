//! `ccmt export`: the mapped chain as UMB, DRN or PRISM's explicit files, for other model
//! checkers.

use std::io::Write;
use std::path::Path;

use ccmt_engine::export::{ExportedChain, drn, prism, umb};
use ccmt_engine::fsutil;
use ccmt_engine::model;

use super::{ExportFormat, Globals, chain_of, maps, top_event_index};
use crate::exit::ExitError;
use crate::interrupt::interrupted;

pub fn execute(
    scenario: &Path,
    format: ExportFormat,
    output: &Path,
    top_event: Option<&str>,
    globals: &Globals,
) -> Result<(), ExitError> {
    let model = model::load(scenario)?;
    let event = match top_event {
        None => 0,
        Some(name) => top_event_index(&model, name)?,
    };
    let (map, _) = maps::map_for(&model, globals)?;
    let chain = chain_of(&model, &map)?;
    let exported = ExportedChain::new(&chain, &model.initial_cells, event);
    if interrupted() {
        return Err(ExitError::Interrupted);
    }
    write(&exported, &model.name, format, output)
}

/// Writes an exported chain in a format, atomically (each file of PRISM's three too).
fn write(
    chain: &ExportedChain,
    title: &str,
    format: ExportFormat,
    output: &Path,
) -> Result<(), ExitError> {
    let fail = |path: &Path, e: std::io::Error| {
        ExitError::Failure(format!("cannot write {}: {e}", path.display()))
    };
    match format {
        ExportFormat::Umb => fsutil::write_atomic_with(output, |w| umb::write(chain, title, w))
            .map_err(|e| fail(output, e)),
        ExportFormat::Drn => fsutil::write_atomic_with(output, |w| drn::write(chain, title, w))
            .map_err(|e| fail(output, e)),
        ExportFormat::Prism => {
            let stem = match output.extension().and_then(|e| e.to_str()) {
                Some("tra" | "lab" | "sta") => output.with_extension(""),
                _ => output.to_path_buf(),
            };
            type Writer = fn(&ExportedChain, &mut dyn Write) -> std::io::Result<()>;
            let writers: [(&str, Writer); 3] = [
                ("tra", prism::write_tra),
                ("lab", prism::write_lab),
                ("sta", prism::write_sta),
            ];
            for (extension, write) in writers {
                let path = stem.with_extension(extension);
                fsutil::write_atomic_with(&path, |w| write(chain, w))
                    .map_err(|e| fail(&path, e))?;
            }
            Ok(())
        }
    }
}
