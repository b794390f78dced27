//! The layering of the code, derived from its `use` lines and paths and checked: no two sibling
//! modules import each other (directly or round a circle), no module of the engine imports one
//! of a later layer (the layers are listed below and in ARCHITECTURE.md), and neither front end
//! imports the other. The graph is read from the source files themselves, so it cannot drift
//! from the code; a failure names the files whose lines make the edge.
//!
//! What counts as an import: every path that starts with `crate::`, `super::` or `self::`, or
//! with the name of a child module, in a `use` tree or anywhere in the code (comments and
//! string literals are skipped). A name that a module re-exports (`pub use child::Thing`) is
//! followed to the module that defines it, so `use super::Thing` from a sibling is seen as the
//! import of the sibling it is. Items of a parent module (its own `mod.rs`) may be used by its
//! children and the parent may use its children: that is how Rust modules are laid out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The engine's layers, top first: a module may import modules of its own layer (without a
/// circle) and of the layers above it.
const ENGINE_LAYERS: &[&[&str]] = &[
    &[
        "format",
        "random",
        "fsutil",
        "bounded",
        "resources",
        "truncation",
    ],
    &["space"],
    &["scenario"],
    &["components", "topevent", "system"],
    &["map"],
    &["model"],
    &["markov"],
    &["bpa", "montecarlo"],
    &[
        "weight",
        "importance",
        "uncertainty",
        "decompose",
        "classes",
        "confirm",
    ],
    &["analysis"],
    &["refine"],
    &["report", "export", "synthetic"],
    &["jobs"],
];

/// The front end's layers: what both front ends share, then the two, which never import each
/// other.
const FRONT_LAYERS: &[&[&str]] = &[&["exit", "interrupt", "printable"], &["cli", "tui"]];

/// One module of a crate: the file that holds it, its children and its re-exports.
#[derive(Debug, Default)]
struct Module {
    file: PathBuf,
    children: BTreeSet<String>,
    /// `pub use a::b::Name` (or `as Name`): Name → the path it names.
    reexports: BTreeMap<String, Vec<String>>,
}

/// A crate's modules by path (`[]` is the crate root) and the edges between them, each with the
/// file whose text makes it.
struct Crate {
    modules: BTreeMap<Vec<String>, Module>,
    /// (from module, to module) → a file that makes the edge.
    edges: BTreeMap<(Vec<String>, Vec<String>), PathBuf>,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file under the crate's `src` (`lib.rs` and `main.rs` are the root).
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if !(stem == "mod" || (parts.is_empty() && (stem == "lib" || stem == "main"))) {
        parts.push(stem.to_string());
    }
    parts
}

/// The code of a file with comments, string and character literals blanked (lengths kept).
fn code_only(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(if b[i] == '\n' { '\n' } else { ' ' });
                    i += 1;
                }
            }
        } else if c == 'r' && (next == Some('"') || next == Some('#')) && !ident_before(&b, i) {
            // A raw string: r"…", r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == '"' && (0..hashes).all(|h| b.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            for &ch in &b[i..j.min(b.len())] {
                out.push(if ch == '\n' { '\n' } else { ' ' });
            }
            i = j;
        } else if c == '"' {
            out.push(' ');
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < b.len() {
                    out.push(if b[i] == '\n' { '\n' } else { ' ' });
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c == '\'' {
            // A character literal ('x', '\n', '\u{..}'), or a lifetime left as it is.
            let close = if next == Some('\\') {
                (i + 2..b.len().min(i + 12)).find(|&j| b[j] == '\'')
            } else if b.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match close {
                Some(j) => {
                    for _ in i..=j {
                        out.push(' ');
                    }
                    i = j + 1;
                }
                None => {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident_before(b: &[char], i: usize) -> bool {
    i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_')
}

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Ident(String),
    Path, // ::
    Punct(char),
}

fn tokens(code: &str) -> Vec<Token> {
    let b: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < b.len() && (b[i].is_alphanumeric() || b[i] == '_') {
                i += 1;
            }
            out.push(Token::Ident(b[start..i].iter().collect()));
        } else if c == ':' && b.get(i + 1) == Some(&':') {
            out.push(Token::Path);
            i += 2;
        } else if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() {
            while i < b.len() && (b[i].is_alphanumeric() || b[i] == '_' || b[i] == '.') {
                i += 1;
            }
        } else {
            out.push(Token::Punct(c));
            i += 1;
        }
    }
    out
}

/// A path a `use` tree names, with the name it is imported as when it is renamed.
type UsePath = (Vec<String>, Option<String>);

/// The full paths a `use` tree starting at `tokens[at]` names, and the index after its `;`.
fn use_paths(t: &[Token], at: usize) -> (Vec<UsePath>, usize) {
    fn tree(t: &[Token], mut i: usize, prefix: &[String], out: &mut Vec<UsePath>) -> usize {
        let mut path = prefix.to_vec();
        loop {
            match t.get(i) {
                Some(Token::Ident(s)) => {
                    path.push(s.clone());
                    i += 1;
                }
                Some(Token::Punct('*')) => {
                    path.push("*".into());
                    i += 1;
                }
                Some(Token::Punct('{')) => {
                    i += 1;
                    loop {
                        match t.get(i) {
                            Some(Token::Punct('}')) => return i + 1,
                            Some(Token::Punct(',')) => i += 1,
                            None => return i,
                            _ => i = tree(t, i, &path, out),
                        }
                    }
                }
                _ => break,
            }
            if t.get(i) == Some(&Token::Path) {
                i += 1;
                continue;
            }
            break;
        }
        let mut alias = None;
        if t.get(i) == Some(&Token::Ident("as".into())) {
            if let Some(Token::Ident(a)) = t.get(i + 1) {
                alias = Some(a.clone());
            }
            i += 2;
        }
        if path.len() > prefix.len() {
            out.push((path, alias));
        }
        i
    }
    let mut out = Vec::new();
    let mut i = tree(t, at, &[], &mut out);
    while i < t.len() && t[i] != Token::Punct(';') {
        i += 1;
    }
    (out, i + 1)
}

/// A path found in a file, with the inline-module nesting it was found in.
struct Found {
    path: Vec<String>,
    /// Inline modules (`mod tests { … }`) around it, innermost last.
    inline: Vec<String>,
    /// Whether it is a `pub use` (a re-export), with the name it exports.
    export: Option<String>,
}

fn paths_in(code: &str) -> (Vec<Found>, BTreeSet<String>) {
    let t = tokens(code);
    let mut found = Vec::new();
    let mut declared = BTreeSet::new();
    // Inline module frames: (name, brace depth at which it opened).
    let mut frames: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    while i < t.len() {
        match &t[i] {
            Token::Punct('{') => {
                depth += 1;
                i += 1;
            }
            Token::Punct('}') => {
                depth = depth.saturating_sub(1);
                if frames.last().is_some_and(|f| f.1 == depth) {
                    frames.pop();
                }
                i += 1;
            }
            Token::Ident(kw) if kw == "mod" => {
                if let Some(Token::Ident(name)) = t.get(i + 1) {
                    match t.get(i + 2) {
                        Some(Token::Punct(';')) if frames.is_empty() => {
                            declared.insert(name.clone());
                        }
                        Some(Token::Punct('{')) => {
                            frames.push((name.clone(), depth));
                            depth += 1;
                            i += 3;
                            continue;
                        }
                        _ => {}
                    }
                }
                i += 1;
            }
            Token::Ident(kw) if kw == "use" => {
                let public = i >= 1
                    && (t[i - 1] == Token::Ident("pub".into())
                        || (i >= 4
                            && t[i - 1] == Token::Punct(')')
                            && t[i - 4] == Token::Ident("pub".into())));
                let (paths, next) = use_paths(&t, i + 1);
                for (path, alias) in paths {
                    let export =
                        public.then(|| alias.clone().unwrap_or(path.last().unwrap().clone()));
                    found.push(Found {
                        path,
                        inline: frames.iter().map(|f| f.0.clone()).collect(),
                        export,
                    });
                }
                i = next;
            }
            Token::Ident(first) => {
                // A path in the code: `a::b::c`, taken whole.
                let preceded_by_path = i > 0 && t[i - 1] == Token::Path;
                if preceded_by_path || t.get(i + 1) != Some(&Token::Path) {
                    i += 1;
                    continue;
                }
                let mut path = vec![first.clone()];
                let mut j = i + 1;
                while t.get(j) == Some(&Token::Path) {
                    match t.get(j + 1) {
                        Some(Token::Ident(s)) => {
                            path.push(s.clone());
                            j += 2;
                        }
                        _ => break,
                    }
                }
                found.push(Found {
                    path,
                    inline: frames.iter().map(|f| f.0.clone()).collect(),
                    export: None,
                });
                i = j;
            }
            _ => i += 1,
        }
    }
    (found, declared)
}

impl Crate {
    fn read(src: &Path) -> Self {
        let mut files = Vec::new();
        rust_files(src, &mut files);
        let mut modules: BTreeMap<Vec<String>, Module> = BTreeMap::new();
        let mut texts = Vec::new();
        for file in files {
            let path = module_path(src, &file);
            let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
            // `main.rs` beside `lib.rs` is a second crate root (the binary): left out.
            if path.is_empty() && stem == "main" && src.join("lib.rs").exists() {
                continue;
            }
            let text = std::fs::read_to_string(&file).unwrap();
            let code = code_only(&text);
            let (found, declared) = paths_in(&code);
            let m = modules.entry(path.clone()).or_default();
            m.file = file.clone();
            m.children = declared;
            texts.push((path, file, found));
        }
        let mut c = Crate {
            modules,
            edges: BTreeMap::new(),
        };
        // Re-exports first: they are followed when edges are resolved.
        for (path, _, found) in &texts {
            for f in found.iter().filter(|f| f.inline.is_empty()) {
                if let Some(name) = &f.export
                    && let Some(abs) = c.absolute(path, &f.inline, &f.path)
                {
                    c.modules
                        .get_mut(path)
                        .unwrap()
                        .reexports
                        .insert(name.clone(), abs);
                }
            }
        }
        for (path, file, found) in &texts {
            for f in found {
                let Some(abs) = c.absolute(path, &f.inline, &f.path) else {
                    continue;
                };
                let target = c.resolve(&abs, 0);
                if &target != path {
                    c.edges
                        .entry((path.clone(), target))
                        .or_insert_with(|| file.clone());
                }
            }
        }
        c
    }

    /// The crate-absolute form of a path found in module `at` (inside inline modules
    /// `inline`), or `None` when it leaves the crate (std, another crate, a local name).
    fn absolute(&self, at: &[String], inline: &[String], path: &[String]) -> Option<Vec<String>> {
        let mut here: Vec<String> = at.to_vec();
        here.extend(inline.iter().cloned());
        let mut rest = path;
        match rest.first().map(String::as_str) {
            Some("crate") => {
                here.clear();
                rest = &rest[1..];
            }
            Some("self") => rest = &rest[1..],
            Some("super") => {
                while rest.first().map(String::as_str) == Some("super") {
                    here.pop()?;
                    rest = &rest[1..];
                }
            }
            Some(first) => {
                // A bare path is relative when it names a child module of the file's module
                // (inline modules have no file children).
                let file_module = self.modules.get(at)?;
                if !inline.is_empty() || !file_module.children.contains(first) {
                    return None;
                }
                here = at.to_vec();
            }
            None => return None,
        }
        // Inline modules are part of their file's module.
        let mut abs: Vec<String> = here;
        abs.extend(rest.iter().cloned());
        Some(abs)
    }

    /// The module a crate-absolute path leads to: the deepest module it names, or the module
    /// that defines a name re-exported there.
    fn resolve(&self, abs: &[String], hops: usize) -> Vec<String> {
        let mut at: Vec<String> = Vec::new();
        for (k, seg) in abs.iter().enumerate() {
            let m = match self.modules.get(&at) {
                Some(m) => m,
                None => break,
            };
            if m.children.contains(seg)
                && self
                    .modules
                    .contains_key(&[&at[..], std::slice::from_ref(seg)].concat())
            {
                at.push(seg.clone());
                continue;
            }
            if hops < 8
                && let Some(target) = m.reexports.get(seg)
            {
                let mut next = target.clone();
                next.extend(abs[k + 1..].iter().cloned());
                return self.resolve(&next, hops + 1);
            }
            break;
        }
        at
    }

    /// Edges between the children of `parent` (each child standing for its whole subtree).
    fn sibling_edges(&self, parent: &[String]) -> BTreeMap<(String, String), PathBuf> {
        let mut out = BTreeMap::new();
        for ((from, to), file) in &self.edges {
            if from.len() > parent.len()
                && to.len() > parent.len()
                && from.starts_with(parent)
                && to.starts_with(parent)
                && from[parent.len()] != to[parent.len()]
            {
                out.entry((from[parent.len()].clone(), to[parent.len()].clone()))
                    .or_insert_with(|| file.clone());
            }
        }
        out
    }
}

/// A circle in a graph, if there is one.
fn circle(edges: &BTreeMap<(String, String), PathBuf>) -> Option<Vec<String>> {
    let mut next: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (a, b) in edges.keys() {
        next.entry(a).or_default().push(b);
    }
    fn visit<'a>(
        n: &'a str,
        next: &BTreeMap<&'a str, Vec<&'a str>>,
        state: &mut BTreeMap<&'a str, u8>,
        stack: &mut Vec<&'a str>,
    ) -> Option<Vec<String>> {
        state.insert(n, 1);
        stack.push(n);
        for &m in next.get(n).into_iter().flatten() {
            match state.get(m) {
                Some(1) => {
                    let at = stack.iter().position(|&s| s == m).unwrap();
                    let mut c: Vec<String> = stack[at..].iter().map(|s| s.to_string()).collect();
                    c.push(m.to_string());
                    return Some(c);
                }
                Some(_) => {}
                None => {
                    if let Some(c) = visit(m, next, state, stack) {
                        return Some(c);
                    }
                }
            }
        }
        stack.pop();
        state.insert(n, 2);
        None
    }
    let mut state = BTreeMap::new();
    let nodes: Vec<&str> = next.keys().copied().collect();
    for n in nodes {
        if !state.contains_key(n) {
            let mut stack = Vec::new();
            if let Some(c) = visit(n, &next, &mut state, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

fn describe(c: &Crate, parent: &[String], cycle: &[String]) -> String {
    let edges = c.sibling_edges(parent);
    let mut lines = vec![format!(
        "an import circle among the children of `{}`: {}",
        if parent.is_empty() {
            "crate".to_string()
        } else {
            parent.join("::")
        },
        cycle.join(" → ")
    )];
    for w in cycle.windows(2) {
        let file = &edges[&(w[0].clone(), w[1].clone())];
        lines.push(format!("  {} → {}: {}", w[0], w[1], file.display()));
    }
    lines.join("\n")
}

fn circles(c: &Crate) -> Vec<String> {
    let mut problems = Vec::new();
    for parent in c.modules.keys() {
        if let Some(cycle) = circle(&c.sibling_edges(parent)) {
            problems.push(describe(c, parent, &cycle));
        }
    }
    problems
}

fn layer_problems(c: &Crate, layers: &[&[&str]], separate: &[(&str, &str)]) -> Vec<String> {
    let mut problems = Vec::new();
    let layer_of = |name: &str| layers.iter().position(|l| l.contains(&name));
    let top: BTreeSet<String> = c.modules[&Vec::<String>::new()].children.clone();
    for name in &top {
        if layer_of(name).is_none() {
            problems.push(format!(
                "the top-level module `{name}` is in no layer: add it to the layers in tests/project/layering.rs and ARCHITECTURE.md"
            ));
        }
    }
    for ((a, b), file) in c.sibling_edges(&[]) {
        let (Some(la), Some(lb)) = (layer_of(&a), layer_of(&b)) else {
            continue;
        };
        if lb > la {
            problems.push(format!(
                "`{a}` (layer {}) imports `{b}` (layer {}), a later layer: {}",
                la + 1,
                lb + 1,
                file.display()
            ));
        }
        if separate.contains(&(a.as_str(), b.as_str())) {
            problems.push(format!(
                "`{a}` imports `{b}`, which it must never do: {}",
                file.display()
            ));
        }
    }
    problems
}

fn engine() -> Crate {
    Crate::read(&root().join("engine/src"))
}

fn front() -> Crate {
    Crate::read(&root().join("src"))
}

#[test]
fn no_import_circle_in_the_engine() {
    let problems = circles(&engine());
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn no_import_circle_in_the_front_ends() {
    let problems = circles(&front());
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn engine_modules_import_only_their_layer_and_those_above() {
    let problems = layer_problems(&engine(), ENGINE_LAYERS, &[]);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn neither_front_end_imports_the_other() {
    let problems = layer_problems(&front(), FRONT_LAYERS, &[("cli", "tui"), ("tui", "cli")]);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The checker itself on a made-up crate: a circle through a re-export is found, and paths in
/// comments and strings are not imports.
#[test]
fn the_checker_sees_circles_through_reexports_and_ignores_comments() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir_all(src.join("a")).unwrap();
    std::fs::write(src.join("lib.rs"), "mod a;\nmod b;\nmod c;\n").unwrap();
    std::fs::write(src.join("a/mod.rs"), "mod inner;\npub use inner::Thing;\n").unwrap();
    std::fs::write(
        src.join("a/inner.rs"),
        "pub struct Thing;\nfn f() { crate::b::g(); }\n",
    )
    .unwrap();
    std::fs::write(
        src.join("b.rs"),
        "use crate::a::Thing;\npub fn g() {}\n// crate::c::h\nconst S: &str = \"crate::c::h\";\n",
    )
    .unwrap();
    std::fs::write(src.join("c.rs"), "use crate::b;\npub fn h() { b::g() }\n").unwrap();
    let c = Crate::read(src);
    let edges = c.sibling_edges(&[]);
    assert!(edges.contains_key(&("b".into(), "a".into())), "{edges:?}");
    assert!(edges.contains_key(&("a".into(), "b".into())), "{edges:?}");
    assert!(!edges.contains_key(&("b".into(), "c".into())), "{edges:?}");
    assert!(edges.contains_key(&("c".into(), "b".into())), "{edges:?}");
    let cycle = circle(&edges).expect("a ↔ b");
    assert!(cycle.contains(&"a".to_string()) && cycle.contains(&"b".to_string()));
    let problems = layer_problems(&c, &[&["a"], &["b"], &["c"]], &[]);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(
        problems[0].contains("`a` (layer 1) imports `b`"),
        "{problems:?}"
    );
}

/// The engine is a package of its own (`cargo package -p ccmt-engine`): every file it embeds
/// (`include_str!`, `include_bytes!`) lies inside `engine/`.
#[test]
fn the_engine_embeds_no_file_outside_its_package() {
    let engine = root().join("engine");
    let mut files = Vec::new();
    rust_files(&engine.join("src"), &mut files);
    let mut problems = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        for macro_name in ["include_str!(\"", "include_bytes!(\""] {
            for (at, _) in text.match_indices(macro_name) {
                let rest = &text[at + macro_name.len()..];
                let target = &rest[..rest.find('"').unwrap()];
                let path = file.parent().unwrap().join(target);
                let resolved = path.canonicalize().unwrap_or(path.clone());
                if !resolved.starts_with(engine.canonicalize().unwrap()) {
                    problems.push(format!("{}: embeds {target}", file.display()));
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
