//! The TOML snippets of docs/scenario.md against `ccmt check`, as the page's own convention
//! says (its top): each ```` ```toml ```` block follows a marker, `<!-- toml: whole -->` or
//! `<!-- toml: fragment of scenarios/NAME.toml -->`, optionally with `, refused: TEXT`.

use std::process::Command;

use toml_edit::{DocumentMut, Item, Table};

use super::{ccmt, lines, read, root};

const PAGE: &str = "docs/scenario.md";

/// What a marker says a snippet is.
#[derive(Debug)]
struct Snippet {
    line: usize,
    /// The base scenario of a fragment; `None` for a whole scenario.
    base: Option<String>,
    /// For a snippet that must be refused, the words its message must contain.
    refused: Option<String>,
    text: String,
}

fn parse_marker(marker: &str) -> Result<(Option<String>, Option<String>), String> {
    let (kind, refused) = match marker.split_once(", refused: ") {
        Some((kind, text)) => (kind.trim(), Some(text.trim().to_string())),
        None => (marker.trim(), None),
    };
    if kind == "whole" {
        return Ok((None, refused));
    }
    match kind.strip_prefix("fragment of ") {
        Some(base) if !base.trim().is_empty() => Ok((Some(base.trim().to_string()), refused)),
        _ => Err(format!(
            "`{kind}` is neither `whole` nor `fragment of BASE`"
        )),
    }
}

fn snippets() -> Vec<Snippet> {
    let text = read(PAGE.as_ref());
    let lines = lines(&text);
    let mut out = Vec::new();
    let mut problems = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = &lines[i];
        if line.is_fence && line.fence == Some("toml") {
            let marker = i
                .checked_sub(1)
                .map(|j| lines[j].text.trim())
                .and_then(|t| t.strip_prefix("<!-- toml: "))
                .and_then(|t| t.strip_suffix("-->"));
            let mut body = String::new();
            let mut j = i + 1;
            while j < lines.len() && !lines[j].is_fence {
                body.push_str(lines[j].text);
                body.push('\n');
                j += 1;
            }
            match marker.map(parse_marker) {
                Some(Ok((base, refused))) => out.push(Snippet {
                    line: line.number,
                    base,
                    refused,
                    text: body,
                }),
                Some(Err(e)) => problems.push(format!("{PAGE}:{}: {e}", line.number)),
                None => problems.push(format!(
                    "{PAGE}:{}: a ```toml block without its marker on the line before \
                     (`<!-- toml: whole -->` or `<!-- toml: fragment of BASE -->`)",
                    line.number
                )),
            }
            i = j + 1;
            continue;
        }
        i += 1;
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    out
}

/// Puts a fragment into its base: each table the fragment defines, and each other top-level
/// value, takes the place of the base's entry of that name; a table only implied by a dotted
/// header (`system` in `[system.tuning]`) is descended into.
fn put(base: &mut Table, fragment: &Table) {
    for (key, item) in fragment.iter() {
        match (item, base.get_mut(key)) {
            (Item::Table(inner), Some(Item::Table(existing))) if inner.is_implicit() => {
                put(existing, inner)
            }
            _ => {
                base.insert(key, item.clone());
            }
        }
    }
}

fn scenario_of(snippet: &Snippet) -> String {
    let fragment: DocumentMut = snippet
        .text
        .parse()
        .unwrap_or_else(|e| panic!("{PAGE}:{}: the snippet is not TOML: {e}", snippet.line));
    match &snippet.base {
        None => snippet.text.clone(),
        Some(base) => {
            let mut document: DocumentMut = std::fs::read_to_string(root().join(base))
                .unwrap_or_else(|e| panic!("{PAGE}:{}: base {base}: {e}", snippet.line))
                .parse()
                .unwrap_or_else(|e| panic!("{PAGE}:{}: base {base}: {e}", snippet.line));
            put(document.as_table_mut(), fragment.as_table());
            document.to_string()
        }
    }
}

#[test]
fn every_toml_snippet_of_the_scenario_reference_is_what_its_marker_says() {
    let snippets = snippets();
    assert!(
        snippets.len() >= 10,
        "only {} TOML snippets in {PAGE}",
        snippets.len()
    );
    assert!(
        snippets.iter().any(|s| s.base.is_none()),
        "no whole scenario in {PAGE}"
    );
    assert!(
        snippets.iter().any(|s| s.refused.is_some()),
        "no refused snippet in {PAGE}"
    );
    let dir = tempfile::tempdir().unwrap();
    let mut problems = Vec::new();
    for snippet in &snippets {
        let file = dir
            .path()
            .join(format!("snippet-at-line-{}.toml", snippet.line));
        std::fs::write(&file, scenario_of(snippet)).unwrap();
        let out = Command::new(ccmt())
            .args(["--quiet", "check"])
            .arg(&file)
            .output()
            .expect("ccmt runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let what = match &snippet.base {
            Some(base) => format!("put into {base}"),
            None => "as a whole scenario".to_string(),
        };
        match (&snippet.refused, out.status.code()) {
            (None, Some(0)) => {}
            (None, _) => problems.push(format!(
                "{PAGE}:{}: the snippet, {what}, is refused:\n{stderr}",
                snippet.line
            )),
            (Some(words), Some(2)) if stderr.contains(words.as_str()) => {}
            (Some(words), code) => problems.push(format!(
                "{PAGE}:{}: the snippet, {what}, must be refused (exit status 2) with a message \
                 containing `{words}`; it gave {code:?}:\n{stderr}",
                snippet.line
            )),
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn a_fragment_replaces_the_sections_it_defines_and_descends_into_implied_ones() {
    let base: DocumentMut = "[a]\nx = 1\ny = 2\n[b]\nz = 3\n[b.c]\nw = 4\n"
        .parse()
        .unwrap();
    let fragment: DocumentMut = "[a]\nx = 5\n[b.c]\nw = 6\n".parse().unwrap();
    let mut merged = base.clone();
    put(merged.as_table_mut(), fragment.as_table());
    let merged: toml::Table = toml::from_str(&merged.to_string()).unwrap();
    let expected: toml::Table = toml::from_str("[a]\nx = 5\n[b]\nz = 3\n[b.c]\nw = 6\n").unwrap();
    assert_eq!(merged, expected);
}
