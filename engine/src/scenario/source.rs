//! Where a scenario's keys are in its file: key paths, the span of every key and value, and
//! the error type that names the file, line, column, key and what would be valid.

use std::collections::HashMap;
use std::fmt;
use std::ops::Range;

use toml::de::{DeTable, DeValue};

/// A path to a key in a scenario document: `variables[2].lower`. Indices are stored 0-based and
/// printed 1-based, the way a person counts `[[variables]]` entries in a file.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct KeyPath(pub Vec<Segment>);

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Segment {
    Key(String),
    Index(usize),
}

impl KeyPath {
    pub fn root() -> Self {
        Self(Vec::new())
    }

    pub fn key(&self, key: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Segment::Key(key.to_string()));
        p
    }

    pub fn index(&self, i: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Segment::Index(i));
        p
    }

    pub fn parse(dotted: &str) -> Self {
        let mut p = Self::root();
        for part in dotted.split('.').filter(|s| !s.is_empty()) {
            p = p.key(part);
        }
        p
    }

    pub fn join(&self, other: &KeyPath) -> Self {
        let mut p = self.clone();
        p.0.extend(other.0.iter().cloned());
        p
    }

    fn parent(&self) -> Option<Self> {
        if self.0.is_empty() {
            None
        } else {
            Some(Self(self.0[..self.0.len() - 1].to_vec()))
        }
    }

    /// Converts a serde_path_to_error path (0-based indices).
    pub fn from_serde(path: &serde_path_to_error::Path) -> Self {
        let mut p = Self::root();
        for segment in path.iter() {
            match segment {
                serde_path_to_error::Segment::Seq { index } => p = p.index(*index),
                serde_path_to_error::Segment::Map { key } => p = p.key(key),
                serde_path_to_error::Segment::Enum { variant } => p = p.key(variant),
                serde_path_to_error::Segment::Unknown => {}
            }
        }
        p
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        for segment in &self.0 {
            match segment {
                Segment::Key(k) => {
                    if !first {
                        f.write_str(".")?;
                    }
                    f.write_str(k)?;
                }
                Segment::Index(i) => write!(f, "[{}]", i + 1)?,
            }
            first = false;
        }
        Ok(())
    }
}

/// A problem found in a scenario, before it is placed in a file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    pub key: KeyPath,
    pub message: String,
}

impl Problem {
    pub fn new(key: KeyPath, message: impl Into<String>) -> Self {
        Self {
            key,
            message: message.into(),
        }
    }
}

/// A scenario that cannot be used, with where and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct ScenarioError {
    /// The file name, or a description of where the text came from.
    pub origin: String,
    /// 1-based line and column, when the text is known.
    pub line_col: Option<(usize, usize)>,
    /// The key at fault; empty for errors of the whole document (syntax).
    pub key: String,
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.origin)?;
        if let Some((line, col)) = self.line_col {
            write!(f, ":{line}:{col}")?;
        }
        f.write_str(": ")?;
        if !self.key.is_empty() {
            write!(f, "`{}`: ", self.key)?;
        }
        f.write_str(&self.message)
    }
}

/// The text of a scenario and the spans of its keys, to place problems.
#[derive(Debug, Clone, Default)]
pub struct SourceMap {
    pub origin: String,
    text: String,
    /// Start of each line, in bytes.
    line_starts: Vec<usize>,
    /// Span of the key (where there is one) or else the value, for every path in the file.
    spans: HashMap<KeyPath, Range<usize>>,
}

impl SourceMap {
    /// Maps a parsed document.
    pub fn new(origin: &str, text: &str, root: &DeTable<'_>) -> Self {
        let mut map = Self::without_spans(origin, text);
        map.walk_table(&KeyPath::root(), root);
        map
    }

    /// A source whose keys cannot be placed (it did not parse, or it has no file).
    pub fn without_spans(origin: &str, text: &str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Self {
            origin: origin.to_string(),
            text: text.to_string(),
            line_starts,
            spans: HashMap::new(),
        }
    }

    fn walk_table(&mut self, path: &KeyPath, table: &DeTable<'_>) {
        for (key, value) in table.iter() {
            let child = path.key(key.get_ref());
            self.spans.insert(child.clone(), key.span());
            self.walk_value(&child, value.get_ref(), value.span());
        }
    }

    fn walk_value(&mut self, path: &KeyPath, value: &DeValue<'_>, span: Range<usize>) {
        match value {
            DeValue::Table(t) => self.walk_table(path, t),
            DeValue::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    let child = path.index(i);
                    // A `[[table]]` entry's own span covers its header.
                    self.spans.entry(child.clone()).or_insert(item.span());
                    self.walk_value(&child, item.get_ref(), item.span());
                }
            }
            _ => {
                self.spans.entry(path.clone()).or_insert(span);
            }
        }
    }

    /// 1-based line and column of a byte offset, counting characters.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.line_starts[line];
        let col = self.text[start..offset].chars().count() + 1;
        (line + 1, col)
    }

    /// The span of a path, or of its nearest ancestor present in the file.
    pub fn span_of(&self, path: &KeyPath) -> Option<Range<usize>> {
        let mut p = Some(path.clone());
        while let Some(q) = p {
            if let Some(span) = self.spans.get(&q) {
                return Some(span.clone());
            }
            p = q.parent();
        }
        None
    }

    /// Places a problem: at its key, or the nearest enclosing key the file has.
    pub fn locate(&self, problem: Problem) -> ScenarioError {
        let line_col = self.span_of(&problem.key).map(|s| self.line_col(s.start));
        ScenarioError {
            origin: self.origin.clone(),
            line_col,
            key: problem.key.to_string(),
            message: problem.message,
        }
    }

    /// Places an error at a byte span, for the parser's own errors.
    pub fn at_span(
        &self,
        span: Option<Range<usize>>,
        key: String,
        message: String,
    ) -> ScenarioError {
        ScenarioError {
            origin: self.origin.clone(),
            line_col: span.map(|s| self.line_col(s.start)),
            key,
            message,
        }
    }
}

/// The candidate nearest to `word`, if it is near enough to be a likely typo.
pub fn nearest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| {
            (
                strsim::jaro_winkler(&word.to_lowercase(), &c.to_lowercase()),
                c,
            )
        })
        .filter(|(score, _)| *score > 0.7)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}

/// Rewrites serde's messages for people: unknown keys and variants get the nearest valid
/// spelling; Rust type names become words.
pub fn humanize_serde_message(message: &str) -> String {
    let message = message.trim();
    for (prefix, what) in [("unknown field `", "key"), ("unknown variant `", "value")] {
        if let Some(rest) = message.strip_prefix(prefix)
            && let Some((word, tail)) = rest.split_once('`')
        {
            let valid = backticked(tail);
            if tail.contains("there are no fields") || valid.is_empty() {
                return format!("unknown {what} `{word}`; this table takes no keys");
            }
            let list = valid
                .iter()
                .map(|v| format!("`{v}`"))
                .collect::<Vec<_>>()
                .join(", ");
            return match nearest(word, valid.iter().map(String::as_str)) {
                Some(best) => {
                    format!("unknown {what} `{word}`: did you mean `{best}`? (valid: {list})")
                }
                None => format!("unknown {what} `{word}` (valid: {list})"),
            };
        }
    }
    if let Some(rest) = message.strip_prefix("missing field `")
        && let Some((word, _)) = rest.split_once('`')
    {
        return format!("missing key `{word}`");
    }
    let mut text = message.to_string();
    for (rust, words) in [
        ("expected i64", "expected a whole number"),
        ("expected u64", "expected a whole number"),
        ("expected u32", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected a string", "expected a string in quotes"),
        ("expected a sequence", "expected an array `[...]`"),
        ("expected a map", "expected a table"),
        ("invalid type: map", "found a table"),
        ("invalid type: sequence", "found an array"),
        ("invalid type: string", "found the string"),
        ("invalid type: integer", "found the integer"),
        ("invalid type: floating point", "found the number"),
        ("invalid type: boolean", "found the boolean"),
    ] {
        text = text.replace(rust, words);
    }
    text
}

fn backticked(text: &str) -> Vec<String> {
    text.split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 1)
        .map(|(_, s)| s.to_string())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_key_suggests_the_nearest() {
        let m = humanize_serde_message(
            "unknown field `lowr`, expected one of `name`, `lower`, `upper`, `cells`",
        );
        assert_eq!(
            m,
            "unknown key `lowr`: did you mean `lower`? (valid: `name`, `lower`, `upper`, `cells`)"
        );
        let m =
            humanize_serde_message("unknown variant `reachible`, expected `reachable` or `full`");
        assert!(m.contains("did you mean `reachable`?"), "{m}");
    }

    #[test]
    fn paths_print_one_based() {
        let p = KeyPath::root().key("variables").index(1).key("lower");
        assert_eq!(p.to_string(), "variables[2].lower");
    }

    #[test]
    fn spans_give_line_and_column() {
        let text = "a = 1\n[[v]]\nname = \"x\"\n[[v]]\n  name = \"y\"\n";
        let doc = toml::de::DeTable::parse(text).unwrap();
        let map = SourceMap::new("t.toml", text, doc.get_ref());
        let e = map.locate(Problem::new(
            KeyPath::root().key("v").index(1).key("name"),
            "bad",
        ));
        assert_eq!(e.line_col, Some((5, 3)));
        assert_eq!(e.to_string(), "t.toml:5:3: `v[2].name`: bad");
        // A key that is absent is placed at its nearest ancestor.
        let e = map.locate(Problem::new(
            KeyPath::root().key("v").index(0).key("unit"),
            "x",
        ));
        assert_eq!(e.line_col.map(|l| l.0), Some(2));
    }
}
