//! What an export records of the design besides the report itself: the scenario's name, its
//! edits and its text. JSON gets an `explorer` object with all three; the DOT and text reports
//! a first comment line naming the edits; every format but JSON a copy of the edited scenario
//! beside the file (`tree.csv.scenario.toml`), since CSV has no place for it.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::Design;
use ccmt_engine::report::{RunContext, RunFormat, write_run};

/// The report with the design recorded in it.
pub fn report_bytes(
    ctx: &RunContext<'_>,
    format: RunFormat,
    design: &Design,
) -> std::io::Result<Vec<u8>> {
    let mut body = Vec::new();
    write_run(ctx, format, &mut body)?;
    match format {
        RunFormat::Json => {
            let mut value: serde_json::Value = serde_json::from_slice(&body)?;
            if let Some(object) = value.as_object_mut() {
                object.insert("explorer".into(), explorer_json(design));
            }
            let mut out = serde_json::to_vec_pretty(&value)?;
            out.push(b'\n');
            Ok(out)
        }
        RunFormat::Dot | RunFormat::Text => {
            let lead = if format == RunFormat::Dot { "// " } else { "" };
            let mut out = Vec::with_capacity(body.len() + 120);
            writeln!(out, "{lead}Design: {}", design.label)?;
            out.extend_from_slice(&body);
            Ok(out)
        }
        RunFormat::Csv => Ok(body),
    }
}

fn explorer_json(design: &Design) -> serde_json::Value {
    serde_json::json!({
        "design": design.label,
        "edits": design
            .edits
            .iter()
            .map(|e| serde_json::json!({ "field": e.name, "value": e.value }))
            .collect::<Vec<_>>(),
        "scenario_text": design.text,
    })
}

/// Where the copy of the scenario goes beside an export, or `None` for JSON (which holds it).
pub fn scenario_copy_path(path: &Path, format: RunFormat) -> Option<PathBuf> {
    (format != RunFormat::Json).then(|| {
        let mut name = path.as_os_str().to_owned();
        name.push(".scenario.toml");
        PathBuf::from(name)
    })
}
