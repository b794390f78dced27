//! The checked model of a scenario document (`scenario::document`): the model of its text as
//! it stands, and the model it would have with one value replaced, checked by the same code
//! that reads scenario files, so that an editor shows exactly the messages `ccmt check` prints.

use std::path::Path;

use toml_edit::{DocumentMut, Value};

use super::Model;
use crate::scenario::document::ScenarioDocument;
use crate::scenario::source::KeyPath;
use crate::scenario::{self, ScenarioError};

impl ScenarioDocument {
    /// Reads a scenario file and checks it.
    pub fn open(path: &Path) -> Result<(Self, Model), ScenarioError> {
        let document = Self::read(path)?;
        let model = document.model()?;
        Ok((document, model))
    }

    /// The model of the current text.
    pub fn model(&self) -> Result<Model, ScenarioError> {
        model_of(&self.origin, &self.base_dir, &self.text())
    }

    /// The document and its model with one value replaced, without changing this one; or why
    /// the value is refused, by the key it concerns.
    pub fn try_value(&self, key: &KeyPath, value: Value) -> Result<(DocumentMut, Model), String> {
        let doc = self.with_value(key, value)?;
        let model = model_of(&self.origin, &self.base_dir, &doc.to_string()).map_err(|e| {
            // The line and column refer to the edited text; the key is what matters here.
            if e.key.is_empty() {
                e.message
            } else {
                format!("`{}`: {}", e.key, e.message)
            }
        })?;
        Ok((doc, model))
    }
}

fn model_of(origin: &str, base_dir: &Path, text: &str) -> Result<Model, ScenarioError> {
    let parsed = scenario::parse(origin, text, base_dir)?;
    Model::from_parsed(&parsed)
}
