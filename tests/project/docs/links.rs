//! Links and paths in the README and docs/*.md: every relative link reaches a file or folder,
//! every `#anchor` a heading of the page it points into (GitHub's anchors), and every
//! repository path a code span names (`tests/cli/cli.rs`, `scenarios/paper-baseline.toml`) exists.

use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

use super::{code_spans, documents, heading, lines, paragraphs, read, root};

/// GitHub's anchor of a heading: lower case, every character but letters, digits, spaces,
/// `-` and `_` dropped, spaces made `-`.
fn slug(title: &str) -> String {
    title
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a page, a repeated heading numbered as GitHub numbers it (`-1`, `-2`).
fn anchors(path: &Path) -> BTreeSet<String> {
    let text = read(path);
    let mut seen = BTreeSet::new();
    for line in lines(&text) {
        if line.fence.is_some() || line.is_fence {
            continue;
        }
        if let Some((_, title)) = heading(line.text) {
            let base = slug(title);
            let mut anchor = base.clone();
            let mut n = 0;
            while seen.contains(&anchor) {
                n += 1;
                anchor = format!("{base}-{n}");
            }
            seen.insert(anchor);
        }
    }
    seen
}

/// `a/b/../c` as `a/c`, without asking the file system.
fn normal(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// The targets of the Markdown links of a piece of prose, code spans left out.
fn link_targets(prose: &str) -> Vec<String> {
    let mut text = prose.to_string();
    for span in code_spans(prose) {
        text = text.replacen(span, "", 1);
    }
    let mut out = Vec::new();
    let mut rest = text.as_str();
    while let Some(at) = rest.find("](") {
        let after = &rest[at + 2..];
        let mut depth = 0;
        let mut end = None;
        for (i, c) in after.char_indices() {
            match c {
                '(' => depth += 1,
                ')' if depth == 0 => {
                    end = Some(i);
                    break;
                }
                ')' => depth -= 1,
                ' ' => break,
                _ => {}
            }
        }
        match end {
            Some(end) => {
                out.push(after[..end].to_string());
                rest = &after[end..];
            }
            None => rest = after,
        }
    }
    out
}

#[test]
fn every_relative_link_reaches_a_file_and_every_anchor_a_heading() {
    let mut problems = Vec::new();
    let mut links = 0;
    for doc in documents() {
        let text = read(&doc);
        let dir = doc.parent().unwrap_or(Path::new(""));
        for (number, paragraph) in paragraphs(&lines(&text)) {
            for target in link_targets(&paragraph) {
                if target.contains("://") || target.starts_with("mailto:") {
                    continue;
                }
                links += 1;
                let place = format!("{}:{number}", doc.display());
                let (file, anchor) = match target.split_once('#') {
                    Some((file, anchor)) => (file, Some(anchor)),
                    None => (target.as_str(), None),
                };
                let linked = if file.is_empty() {
                    doc.clone()
                } else {
                    normal(&dir.join(file))
                };
                if !root().join(&linked).exists() {
                    problems.push(format!("{place}: `{target}`: no {}", linked.display()));
                    continue;
                }
                if let Some(anchor) = anchor
                    && linked.extension().is_some_and(|e| e == "md")
                    && !anchors(&linked).contains(anchor)
                {
                    problems.push(format!(
                        "{place}: `{target}`: {} has no heading with the anchor #{anchor}",
                        linked.display()
                    ));
                }
            }
        }
    }
    assert!(
        links > 50,
        "only {links} relative links found: is the reader still finding them?"
    );
    assert!(
        problems.is_empty(),
        "broken links:\n{}",
        problems.join("\n")
    );
}

#[test]
fn every_repository_path_a_code_span_names_exists() {
    const TOP: &[&str] = &[
        "docs/",
        "scenarios/",
        "tests/",
        "scripts/",
        "assets/",
        "bench/",
        "benches/",
        "src/",
        "engine/",
        ".ci/",
    ];
    let mut problems = Vec::new();
    let mut paths = 0;
    for doc in documents() {
        let text = read(&doc);
        for (number, paragraph) in paragraphs(&lines(&text)) {
            for span in code_spans(&paragraph) {
                for word in span.split_whitespace() {
                    let word = word.trim_end_matches([',', ';', ':', ')', '.']);
                    let word = word.trim_start_matches('(');
                    let plain = word
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '/' | '.' | '_' | '-'));
                    // Placeholders (`scenarios/NAME.toml`) are in capitals.
                    let placeholder = word.chars().any(|c| c.is_ascii_uppercase());
                    if !plain || placeholder || !TOP.iter().any(|t| word.starts_with(t)) {
                        continue;
                    }
                    paths += 1;
                    if !root().join(word).exists() {
                        problems.push(format!(
                            "{}:{number}: `{word}` names no file of the repository",
                            doc.display()
                        ));
                    }
                }
            }
        }
    }
    assert!(paths > 50, "only {paths} paths found in code spans");
    assert!(
        problems.is_empty(),
        "paths that do not exist:\n{}",
        problems.join("\n")
    );
}

#[test]
fn anchors_are_githubs() {
    assert_eq!(
        slug("The 1.3 s design, depth 2, ε = 1e-8"),
        "the-13-s-design-depth-2-ε--1e-8"
    );
    assert_eq!(
        slug("`ccmt map --shard`, `ccmt merge`, `ccmt slurm`: a map built across machines"),
        "ccmt-map---shard-ccmt-merge-ccmt-slurm-a-map-built-across-machines"
    );
    assert_eq!(slug("`[top_event]`"), "top_event");
}
