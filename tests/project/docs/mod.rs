//! The documentation's own checks, so that the README, ARCHITECTURE.md, CONTRIBUTING.md and
//! docs/ cannot drift from the program:
//!
//! - `flags`: every `ccmt COMMAND` and every `--flag` the README and docs/*.md name exists in
//!   the `--help` of that command, and every option of every command is described in
//!   docs/cli.md;
//! - `snippets`: every ```` ```toml ```` block of docs/scenario.md is what its marker says: a
//!   whole scenario `ccmt check` accepts, a fragment that, put into its base scenario, is
//!   accepted, or an invalid value that is refused with the message it names;
//! - `outputs`: every block of shown command output is what the binary prints now
//!   (`scripts/docs-outputs.sh --check` on the fast blocks, with the binary cargo built for
//!   the tests), and the README's tour excerpt is the top of the captured screen;
//! - `links`: every relative link of the README and docs/*.md reaches a file, and every
//!   `#anchor` a heading; every repository path named in a code span exists.
//!
//! The binary is the one cargo builds for this test (`CARGO_BIN_EXE_ccmt`, opt-level 1), so
//! what runs here is kept cheap: `--help`, `ccmt check`, and the shown outputs not marked slow.

mod flags;
mod links;
mod outputs;
mod snippets;

use std::path::{Path, PathBuf};

/// The repository's root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The binary under test.
pub fn ccmt() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_ccmt"))
}

/// The documents these checks read: the README and every page under docs/, as paths relative
/// to the root.
pub fn documents() -> Vec<PathBuf> {
    let mut pages: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/ is readable")
        .map(|entry| entry.expect("a docs/ entry").path())
        .filter(|path| path.extension().is_some_and(|e| e == "md"))
        .map(|path| path.strip_prefix(root()).unwrap().to_path_buf())
        .collect();
    pages.sort();
    let mut all = vec![
        PathBuf::from("README.md"),
        PathBuf::from("ARCHITECTURE.md"),
        PathBuf::from("CONTRIBUTING.md"),
    ];
    all.extend(pages);
    all
}

pub fn read(path: &Path) -> String {
    std::fs::read_to_string(root().join(path)).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A line of a Markdown document, with what the checks need to know about where it stands.
pub struct Line<'a> {
    /// 1-based.
    pub number: usize,
    pub text: &'a str,
    /// Inside a fenced block: the fence's info string (`sh`, `text`, `toml`, or empty).
    pub fence: Option<&'a str>,
    /// The opening or closing line of a fenced block.
    pub is_fence: bool,
}

/// The lines of a document with their fences resolved (``` fences only, as these docs use).
pub fn lines(text: &str) -> Vec<Line<'_>> {
    let mut out = Vec::new();
    let mut fence: Option<&str> = None;
    for (i, text) in text.lines().enumerate() {
        let trimmed = text.trim_start();
        if let Some(info) = trimmed.strip_prefix("```") {
            if fence.is_some() && info.trim().is_empty() {
                out.push(Line {
                    number: i + 1,
                    text,
                    fence,
                    is_fence: true,
                });
                fence = None;
                continue;
            }
            if fence.is_none() {
                fence = Some(info.trim());
                out.push(Line {
                    number: i + 1,
                    text,
                    fence,
                    is_fence: true,
                });
                continue;
            }
        }
        out.push(Line {
            number: i + 1,
            text,
            fence,
            is_fence: false,
        });
    }
    out
}

/// The code spans of a line of prose (`` `like this` ``).
pub fn code_spans(text: &str) -> Vec<&str> {
    let mut spans = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find('`') {
        let ticks = rest[start..].chars().take_while(|&c| c == '`').count();
        let after = &rest[start + ticks..];
        let closing = "`".repeat(ticks);
        match after.find(&closing) {
            Some(end) => {
                spans.push(after[..end].trim());
                rest = &after[end + ticks..];
            }
            None => break,
        }
    }
    spans
}

/// The level and text of a Markdown heading (`## Title` gives 2 and `Title`).
pub fn heading(text: &str) -> Option<(usize, &str)> {
    let level = text.chars().take_while(|&c| c == '#').count();
    if level == 0 || level > 6 || !text[level..].starts_with(' ') {
        return None;
    }
    Some((level, text[level..].trim()))
}

/// The prose of a document as paragraphs, each one string with its first line's number: a
/// code span may run across a line break, which a line-by-line reading would cut in two. A
/// heading is a paragraph of its own; list items and blank lines and fences end a paragraph.
pub fn paragraphs(lines: &[Line<'_>]) -> Vec<(usize, String)> {
    let mut out: Vec<(usize, String)> = Vec::new();
    let mut current: Option<(usize, String)> = None;
    for line in lines {
        let prose = line.fence.is_none() && !line.is_fence;
        let text = line.text.trim();
        let item = text.starts_with("- ") || text.starts_with("* ") || text.starts_with("| ");
        let is_heading = heading(line.text).is_some();
        if !prose || text.is_empty() || item || is_heading {
            out.extend(current.take());
        }
        if !prose || text.is_empty() {
            continue;
        }
        if is_heading {
            out.push((line.number, text.to_string()));
            continue;
        }
        match current.as_mut() {
            Some((_, paragraph)) => {
                paragraph.push(' ');
                paragraph.push_str(text);
            }
            None => current = Some((line.number, text.to_string())),
        }
    }
    out.extend(current);
    out
}
