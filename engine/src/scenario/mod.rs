//! Scenario files: reading the TOML, placing every problem at its file, line, column and key.
//! The document it gives is checked and turned into engine objects by `model`.

pub mod de;
pub mod doc;
pub mod document;
pub mod source;

use std::path::{Path, PathBuf};

pub use doc::ScenarioDoc;
pub use document::ScenarioDocument;
pub use source::{KeyPath, Problem, ScenarioError, SourceMap};

/// Scenario files larger than this are refused before they are parsed.
pub const MAX_SCENARIO_BYTES: u64 = 16 * 1024 * 1024;

/// A scenario document with the map of where its keys are.
#[derive(Debug, Clone)]
pub struct ParsedScenario {
    pub doc: ScenarioDoc,
    pub source: SourceMap,
    /// Directory that relative paths in the scenario are resolved against.
    pub base_dir: PathBuf,
}

/// Parses scenario text. `origin` names it in messages (usually the file path).
pub fn parse(origin: &str, text: &str, base_dir: &Path) -> Result<ParsedScenario, ScenarioError> {
    let root = match toml::de::DeTable::parse(text) {
        Ok(root) => root,
        Err(e) => {
            let source = SourceMap::without_spans(origin, text);
            return Err(source.at_span(
                e.span(),
                String::new(),
                format!("TOML syntax error: {}", first_line(e.message())),
            ));
        }
    };
    let source = SourceMap::new(origin, text, root.get_ref());
    let deserializer = toml::Deserializer::from(root);
    let doc: ScenarioDoc = serde_path_to_error::deserialize(deserializer).map_err(|e| {
        let key = KeyPath::from_serde(e.path());
        let message = source::humanize_serde_message(e.inner().message());
        // The parser knows the span of a bad value or unknown key; prefer it to the key's.
        match e.inner().span() {
            Some(span) => source.at_span(Some(span), key.to_string(), message),
            None => source.locate(Problem::new(key, message)),
        }
    })?;
    Ok(ParsedScenario {
        doc,
        source,
        base_dir: base_dir.to_path_buf(),
    })
}

fn first_line(message: &str) -> String {
    message.lines().next().unwrap_or("").trim().to_string()
}

/// Reads a scenario file's text, refusing files that are too large or not UTF-8.
pub fn read_text(path: &Path) -> Result<String, ScenarioError> {
    let origin = path.display().to_string();
    let fail = |message: String| ScenarioError {
        origin: origin.clone(),
        line_col: None,
        key: String::new(),
        message,
    };
    let meta = std::fs::metadata(path).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    if meta.is_dir() {
        return Err(fail("is a directory; give a scenario file (.toml)".into()));
    }
    let bytes = crate::bounded::read_bytes(path, MAX_SCENARIO_BYTES).map_err(|e| match e {
        crate::bounded::BoundedReadError::TooLarge { .. } => fail(format!(
            "the file is {} bytes; a scenario is at most {} bytes",
            meta.len(),
            MAX_SCENARIO_BYTES
        )),
        crate::bounded::BoundedReadError::NotRegular(kind) => fail(format!(
            "is {kind}, not a regular file; give a scenario file (.toml)"
        )),
        e => fail(e.to_string()),
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let col = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
        ScenarioError {
            origin: origin.clone(),
            line_col: Some((line, col)),
            key: String::new(),
            message: "the file is not UTF-8 text; save it as UTF-8".into(),
        }
    })?;
    if text.trim().is_empty() {
        return Err(fail(
            "the file is empty; a scenario needs at least [system], [time], [[variables]], [quadrature], [initial], [top_event] and [analysis]"
                .into(),
        ));
    }
    Ok(text)
}
