//! What the scenario's edits are: each field whose value differs from the file as opened or
//! last saved, named as the editor names it ("time_gap 2.0"), for the header, the pinned
//! reference's label and exports.

use toml_edit::DocumentMut;

use crate::tui::editor::Field;
use ccmt_engine::scenario::ScenarioDocument;
use ccmt_engine::scenario::document;

/// One changed value: the field's name and its value now.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Edit {
    pub name: String,
    pub value: String,
}

impl std::fmt::Display for Edit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.name, self.value)
    }
}

/// The fields whose values differ from the saved text, in the editor's order. A label that
/// several fields share ("lower" of each variable) is qualified with its group.
pub fn edits(document: &ScenarioDocument, fields: &[Field]) -> Vec<Edit> {
    if !document.is_dirty() {
        return Vec::new();
    }
    let Ok(saved) = document.saved_text.parse::<DocumentMut>() else {
        return Vec::new();
    };
    fields
        .iter()
        .filter_map(|f| {
            let now = document::value_text(&document.doc, &f.key);
            let before = document::value_text(&saved, &f.key);
            (now != before).then(|| {
                let shared = fields.iter().filter(|g| g.label == f.label).count() > 1;
                let name = if shared {
                    format!("{} {}", f.group, f.label)
                } else {
                    f.label.clone()
                };
                Edit { name, value: now }
            })
        })
        .collect()
}

/// "modified: time_gap 2.0, dt 0.05", or `None` without edits; a change outside the editable
/// fields (none of them differs) reads "modified".
pub fn summary(edits: &[Edit], dirty: bool) -> Option<String> {
    if edits.is_empty() {
        return dirty.then(|| "modified".to_string());
    }
    let list: Vec<String> = edits.iter().map(Edit::to_string).collect();
    Some(format!("modified: {}", list.join(", ")))
}
