//! A scenario file as an editable TOML document (toml_edit: comments and layout kept): reading
//! it, getting and setting a value at a key path, the partition edits refinement writes, and
//! saving atomically without overwriting a file that changed on disk since it was read. The
//! explorer's editor, `ccmt refine -o` and `ccmt bench map --after-edit` all edit scenarios
//! through it; the checked model of a document comes from `model` (`ScenarioDocument::model`).
//!
//! The text is the single source of truth: an edit rewrites one value in it, and the scenario
//! is read back from the text by the same code that reads scenario files.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use toml_edit::{Array, DocumentMut, Item, Value};

use super::source::{KeyPath, Segment};
use super::{ParsedScenario, ScenarioError};

/// What a file looked like when it was read or written, to notice changes made by others.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileStamp {
    pub len: u64,
    pub modified: Option<SystemTime>,
    pub text: String,
}

impl FileStamp {
    pub fn read(path: &Path) -> Option<Self> {
        let meta = std::fs::metadata(path).ok()?;
        let text = crate::bounded::read_text(path, super::MAX_SCENARIO_BYTES).ok()?;
        Some(Self {
            len: meta.len(),
            modified: meta.modified().ok(),
            text,
        })
    }
}

/// A scenario being edited.
#[derive(Debug, Clone)]
pub struct ScenarioDocument {
    /// The file, or `None` for a scenario that came as text (the embedded default, a test's).
    pub path: Option<PathBuf>,
    /// How the scenario is named in messages.
    pub origin: String,
    /// Where relative paths in the scenario are resolved.
    pub base_dir: PathBuf,
    pub doc: DocumentMut,
    /// The text as last read or saved: edits are unsaved while the document differs from it.
    pub saved_text: String,
    /// The file as last read or saved.
    pub disk: Option<FileStamp>,
}

impl ScenarioDocument {
    /// Reads a scenario file (not yet checked as a model: `model` does that).
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        let text = super::read_text(path)?;
        let origin = path.display().to_string();
        let base_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::from_text(Some(path.to_path_buf()), &origin, &base_dir, &text)
    }

    /// A scenario from text; `path` is the file it stands for, if any.
    pub fn from_text(
        path: Option<PathBuf>,
        origin: &str,
        base_dir: &Path,
        text: &str,
    ) -> Result<Self, ScenarioError> {
        // Parse with the scenario reader first: its errors are located and worded for people.
        super::parse(origin, text, base_dir)?;
        let doc: DocumentMut = text
            .parse()
            .map_err(|e: toml_edit::TomlError| ScenarioError {
                origin: origin.to_string(),
                line_col: None,
                key: String::new(),
                message: e.message().to_string(),
            })?;
        let disk = path.as_deref().and_then(FileStamp::read);
        Ok(Self {
            path,
            origin: origin.to_string(),
            base_dir: base_dir.to_path_buf(),
            doc,
            saved_text: text.to_string(),
            disk,
        })
    }

    pub fn text(&self) -> String {
        self.doc.to_string()
    }

    pub fn is_dirty(&self) -> bool {
        self.text() != self.saved_text
    }

    /// The document as the scenario reader reads it.
    pub fn parsed(&self) -> Result<ParsedScenario, ScenarioError> {
        super::parse(&self.origin, &self.text(), &self.base_dir)
    }

    /// The same text read as another document would be, with one value replaced (the
    /// original untouched).
    pub fn with_value(&self, key: &KeyPath, value: Value) -> Result<DocumentMut, String> {
        let mut doc = self.doc.clone();
        set_value(&mut doc, key, value)?;
        Ok(doc)
    }

    /// Whether the file on disk differs from what was last read or saved.
    pub fn changed_on_disk(&self) -> bool {
        match (&self.path, &self.disk) {
            (Some(path), Some(stamp)) => FileStamp::read(path).as_ref() != Some(stamp),
            (Some(path), None) => path.exists(),
            _ => false,
        }
    }

    /// Saves atomically (temporary file, sync, rename) to `path`, which becomes the file.
    pub fn save_to(&mut self, path: &Path) -> std::io::Result<()> {
        let text = self.text();
        crate::fsutil::write_atomic(path, text.as_bytes())?;
        self.path = Some(path.to_path_buf());
        self.origin = path.display().to_string();
        self.base_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        self.saved_text = text;
        self.disk = FileStamp::read(path);
        Ok(())
    }
}

/// The item at a key path.
pub fn get<'a>(doc: &'a DocumentMut, key: &KeyPath) -> Option<&'a Item> {
    let mut item = doc.as_item();
    for segment in &key.0 {
        item = match segment {
            Segment::Key(k) => item.get(k.as_str())?,
            Segment::Index(i) => item.get(*i)?,
        };
    }
    Some(item)
}

/// The text a value shows: as written in the file (a string without its quotes).
pub fn value_text(doc: &DocumentMut, key: &KeyPath) -> String {
    match get(doc, key).and_then(Item::as_value) {
        Some(Value::String(s)) => s.value().to_string(),
        Some(v) => v.clone().decorated("", "").to_string(),
        None => String::new(),
    }
}

/// The number a value holds (an expression string such as "2/3" counts).
pub fn value_number(doc: &DocumentMut, key: &KeyPath) -> Option<f64> {
    match get(doc, key)?.as_value()? {
        Value::Integer(i) => Some(*i.value() as f64),
        Value::Float(f) => Some(*f.value()),
        Value::String(s) => super::de::parse_expression(s.value()).ok(),
        _ => None,
    }
}

/// Optional keys a scenario may leave out that an edit may add to their table (which must
/// exist): typing a mission time, say, in a scenario that gives none.
const INSERTABLE: &[&str] = &["mission_time", "truncate_by"];

/// Replaces the value at a key path, keeping its comments and spacing; an absent optional key
/// (`INSERTABLE`) is added to its table, any other absent key refused.
pub fn set_value(doc: &mut DocumentMut, key: &KeyPath, value: Value) -> Result<(), String> {
    if get(doc, key).is_none() {
        return insert_value(doc, key, value);
    }
    let mut item = doc.as_item_mut();
    for segment in &key.0 {
        item = match segment {
            Segment::Key(k) => item.get_mut(k.as_str()),
            Segment::Index(i) => item.get_mut(*i),
        }
        .ok_or_else(|| format!("`{key}` is not in the scenario"))?;
    }
    let old = item
        .as_value_mut()
        .ok_or_else(|| format!("`{key}` is a table, not a value"))?;
    let decor = old.decor().clone();
    *old = value;
    *old.decor_mut() = decor;
    Ok(())
}

fn insert_value(doc: &mut DocumentMut, key: &KeyPath, value: Value) -> Result<(), String> {
    let missing = || format!("`{key}` is not in the scenario");
    let (Some((Segment::Key(last), parent)), true) = (key.0.split_last(), key.0.len() > 1) else {
        return Err(missing());
    };
    if !INSERTABLE.contains(&last.as_str()) {
        return Err(missing());
    }
    let mut item = doc.as_item_mut();
    for segment in parent {
        item = match segment {
            Segment::Key(k) => item.get_mut(k.as_str()),
            Segment::Index(i) => item.get_mut(*i),
        }
        .ok_or_else(missing)?;
    }
    let table = item.as_table_like_mut().ok_or_else(missing)?;
    table.insert(last, Item::Value(value));
    Ok(())
}

/// The key path a dotted key names in `doc` (`system.brake_delivery.1`: a number after an
/// array is an index), or the first part that names nothing.
pub fn key_path(doc: &DocumentMut, dotted: &str) -> Result<KeyPath, String> {
    let mut key = KeyPath::root();
    let mut item = Some(doc.as_item());
    for part in dotted.split('.') {
        let at = item.ok_or_else(|| part.to_string())?;
        let index = part.parse::<usize>().ok();
        let is_array = matches!(at, Item::ArrayOfTables(_) | Item::Value(Value::Array(_)));
        (key, item) = match (is_array, index) {
            (true, Some(i)) => (key.index(i), at.get(i)),
            _ => (key.key(part), at.get(part)),
        };
        if item.is_none() {
            return Err(part.to_string());
        }
    }
    Ok(key)
}

/// Replaces each variable's partition by its boundaries (refinement's result): the equal
/// grid's `lower`, `upper`, `cells` and any `refine` list give way to a `boundaries` list;
/// comments and the rest of the file stay.
pub fn set_partitions(doc: &mut DocumentMut, boundaries: &[Vec<f64>]) -> Result<(), String> {
    let Some(tables) = doc
        .get_mut("variables")
        .and_then(Item::as_array_of_tables_mut)
    else {
        return Err(
            "the variables are not [[variables]] tables; cannot write them refined".to_string(),
        );
    };
    for (table, list) in tables.iter_mut().zip(boundaries) {
        for key in ["lower", "upper", "cells", "refine"] {
            table.remove(key);
        }
        let mut array = Array::new();
        for &x in list {
            array.push(x);
        }
        table.insert("boundaries", Item::Value(Value::Array(array)));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "# a comment\n[analysis]\ndepth = 2 # steps\ntruncation = 1e-8\n\n[system]\nkind = \"drift\"\nv = { x = \"2/3\" }\nd = [1.0, 0.5]\n";

    #[test]
    fn a_value_is_replaced_keeping_comments() {
        let mut doc: DocumentMut = TEXT.parse().unwrap();
        let key = KeyPath::root().key("analysis").key("depth");
        set_value(&mut doc, &key, Value::from(3)).unwrap();
        let text = doc.to_string();
        assert!(text.contains("depth = 3 # steps"), "{text}");
        assert!(text.starts_with("# a comment\n"));
        assert_eq!(
            value_text(&doc, &KeyPath::root().key("system").key("v").key("x")),
            "2/3"
        );
        assert!(
            set_value(
                &mut doc,
                &KeyPath::root().key("analysis").key("nope"),
                Value::from(1)
            )
            .is_err()
        );
        // Nothing was inserted by the failed lookup.
        assert!(!doc.to_string().contains("nope"));
        // An optional key is added to its table.
        let mission = KeyPath::root().key("analysis").key("mission_time");
        set_value(&mut doc, &mission, Value::from("40 s")).unwrap();
        assert_eq!(value_text(&doc, &mission), "40 s");
    }

    #[test]
    fn dotted_keys_name_array_elements_by_index() {
        let doc: DocumentMut = TEXT.parse().unwrap();
        let k = key_path(&doc, "system.d.1").unwrap();
        assert_eq!(k, KeyPath::root().key("system").key("d").index(1));
        assert_eq!(value_number(&doc, &k), Some(0.5));
        assert_eq!(
            key_path(&doc, "system.v.x").unwrap(),
            KeyPath::root().key("system").key("v").key("x")
        );
        assert_eq!(key_path(&doc, "system.d.5").unwrap_err(), "5");
        assert_eq!(key_path(&doc, "system.nope.x").unwrap_err(), "nope");
    }

    #[test]
    fn partitions_become_boundary_lists() {
        let text = "[[variables]]\nname = \"x\" # the cart\nlower = 0\nupper = 10\ncells = 10\n";
        let mut doc: DocumentMut = text.parse().unwrap();
        set_partitions(&mut doc, &[vec![0.0, 5.0, 10.0]]).unwrap();
        let out = doc.to_string();
        assert!(out.contains("name = \"x\" # the cart"), "{out}");
        assert!(out.contains("boundaries = [0.0, 5.0, 10.0]"), "{out}");
        assert!(!out.contains("cells"), "{out}");
    }
}
