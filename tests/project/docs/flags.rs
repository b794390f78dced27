//! The commands and flags the docs name against the binary's `--help`.
//!
//! What counts as naming a flag of a command, read from the Markdown:
//!
//! - a command line: a line of a ```` ```sh ```` or untagged fenced block, a code span, or the
//!   command of an output marker (`<!-- output: … -->`), whose first word is `ccmt` (or a path
//!   ending in `/ccmt`), or a code span whose first word is one of ccmt's commands (`` `run
//!   --top N` ``). Its words after `ccmt` name the command (`ccmt bench map`); every word that
//!   starts with `-` after them is a flag of that command. A line is cut into commands at
//!   ` | `, `;`, `&&` and `||`, and a `# comment` is dropped; an indented line of a fenced
//!   block continues the command of the line above it (the synopsis of docs/cli.md). Commands
//!   of other programs (`cargo test --locked`, `sbatch --array=I`) are not read.
//! - a code span that starts with a flag (`` `--top N` ``): a flag of the command the section
//!   is about, that is of the commands a heading names in code (`` ## `ccmt run` ``), a
//!   deeper heading keeping its parent's; outside such sections, a flag of any command.
//!
//! Every flag so named must be in the `--help` of its command (or of one of its section's
//! commands), every word where a command is expected must be a command, and every option of
//! every command's `--help` must be named in docs/cli.md under that command.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

use super::{Line, ccmt, code_spans, documents, heading, lines, paragraphs, read};

/// One command's `--help`: its options (and whether each takes a value) and its subcommands.
#[derive(Debug, Default)]
struct Help {
    flags: BTreeMap<String, bool>,
    subcommands: Vec<String>,
}

/// Every command's help, by its path (`[]` for `ccmt` itself, `["bench", "map"]`).
struct Helps(BTreeMap<Vec<String>, Help>);

fn help_of(path: &[String]) -> Help {
    let out = Command::new(ccmt())
        .args(path)
        .arg("--help")
        .output()
        .expect("ccmt runs");
    assert!(
        out.status.success(),
        "ccmt {} --help failed",
        path.join(" ")
    );
    let text = String::from_utf8(out.stdout).expect("help is UTF-8");
    let mut help = Help::default();
    let mut section = "";
    for line in text.lines() {
        if !line.starts_with(' ') && line.ends_with(':') {
            section = line;
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        match section {
            "Commands:" if !words.is_empty() => help.subcommands.push(words[0].to_string()),
            "Options:" => {
                let mut names = Vec::new();
                let mut takes_value = false;
                for word in &words {
                    let word = word.trim_end_matches(',');
                    if is_flag(word) {
                        names.push(word.to_string());
                    } else {
                        takes_value = word.starts_with('<');
                        break;
                    }
                }
                for name in names {
                    help.flags.insert(name, takes_value);
                }
            }
            _ => {}
        }
    }
    help
}

impl Helps {
    fn load() -> Helps {
        let mut all = BTreeMap::new();
        let mut todo = vec![Vec::<String>::new()];
        while let Some(path) = todo.pop() {
            let help = help_of(&path);
            for sub in &help.subcommands {
                if sub != "help" {
                    let mut deeper = path.clone();
                    deeper.push(sub.clone());
                    todo.push(deeper);
                }
            }
            all.insert(path, help);
        }
        Helps(all)
    }

    fn get(&self, path: &[String]) -> &Help {
        &self.0[path]
    }

    /// The command paths that have no subcommands (`run`, `bench map`), with `tui`.
    fn leaves(&self) -> Vec<&Vec<String>> {
        self.0
            .iter()
            .filter(|(path, help)| !path.is_empty() && help.subcommands.is_empty())
            .map(|(path, _)| path)
            .collect()
    }

    /// `path` and every command under it.
    fn under(&self, path: &[String]) -> Vec<Vec<String>> {
        self.0
            .keys()
            .filter(|p| p.starts_with(path))
            .cloned()
            .collect()
    }
}

fn is_flag(word: &str) -> bool {
    let name = word.trim_start_matches('-');
    let dashes = word.len() - name.len();
    (dashes == 1 && name.len() == 1 || dashes == 2 && name.len() > 1)
        && name.starts_with(|c: char| c.is_ascii_alphabetic())
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
}

/// A word of a command line with the brackets, ellipses and punctuation of a synopsis or of
/// prose taken off, and a flag's `=VALUE` dropped.
fn clean(word: &str) -> &str {
    let word = word.trim_start_matches(['[', '(', '"', '\'']);
    let word = word.trim_end_matches([']', ')', '.', ',', ';', ':', '…', '"', '\'']);
    if word.starts_with('-') {
        word.split('=').next().unwrap_or(word)
    } else {
        word
    }
}

/// A flag named somewhere, and which commands it must belong to (one of them).
#[derive(Debug)]
struct Mention {
    place: String,
    flag: String,
    commands: Vec<Vec<String>>,
    /// Named outside any command's section: it may belong to any command.
    anywhere: bool,
}

#[derive(Default)]
struct Reading {
    mentions: Vec<Mention>,
    problems: Vec<String>,
}

impl Reading {
    /// One command of a command line, its first word `ccmt` (already taken off): resolves the
    /// command, records its flags, and says which command it was.
    fn command(&mut self, helps: &Helps, words: &[&str], place: &str) -> Vec<String> {
        let mut path: Vec<String> = Vec::new();
        let mut resolving = true;
        let mut value_next = false;
        for raw in words {
            let word = clean(raw);
            if value_next {
                value_next = false;
                continue;
            }
            if is_flag(word) {
                let help = helps.get(&path);
                value_next = help.flags.get(word).copied().unwrap_or(false);
                self.mentions.push(Mention {
                    place: place.to_string(),
                    flag: word.to_string(),
                    commands: vec![path.clone()],
                    anywhere: false,
                });
                continue;
            }
            if resolving && !helps.get(&path).subcommands.is_empty() {
                let plain = !word.is_empty() && word.chars().all(|c| c.is_ascii_lowercase());
                if plain && helps.get(&path).subcommands.iter().any(|s| s == word) {
                    path.push(word.to_string());
                    continue;
                }
                if plain {
                    self.problems.push(format!(
                        "{place}: `ccmt {}{word}` names no command (the commands: {})",
                        path.iter().map(|p| format!("{p} ")).collect::<String>(),
                        helps.get(&path).subcommands.join(", ")
                    ));
                }
            }
            resolving = false;
        }
        path
    }

    /// A line (or code span) of shell: its commands, cut at pipes and separators. Gives the
    /// command of its last `ccmt` command, for the lines that continue it.
    fn shell(&mut self, helps: &Helps, text: &str, place: &str) -> Option<Vec<String>> {
        let text = match text.find(" #") {
            Some(at) => &text[..at],
            None => text,
        };
        let text = text.trim();
        if text.starts_with('#') {
            return None;
        }
        let mut last = None;
        let separated = text
            .replace(" | ", " ; ")
            .replace("&&", ";")
            .replace("||", ";");
        for segment in separated.split(';') {
            let words: Vec<&str> = segment.split_whitespace().collect();
            // `do`, `then`, `time` and variable assignments come before the program.
            let start = words
                .iter()
                .position(|w| !matches!(*w, "do" | "then" | "else" | "time") && !w.contains('='))
                .unwrap_or(words.len());
            let Some(program) = words.get(start) else {
                continue;
            };
            let program = clean(program);
            if program == "ccmt" || program.ends_with("/ccmt") {
                last = Some(self.command(helps, &words[start + 1..], place));
            }
        }
        last
    }
}

/// The commands a heading names in code: `` `ccmt map --shard`, `ccmt merge` `` gives map and
/// merge, `` `ccmt bench` `` every bench command.
fn heading_commands(helps: &Helps, title: &str) -> Vec<Vec<String>> {
    let mut commands = Vec::new();
    for span in code_spans(title) {
        let mut words = span.split_whitespace();
        if words.next() != Some("ccmt") {
            continue;
        }
        let mut path: Vec<String> = Vec::new();
        for word in words {
            if helps.get(&path).subcommands.iter().any(|s| s == word) {
                path.push(word.to_string());
            } else {
                break;
            }
        }
        commands.extend(helps.under(&path));
    }
    commands
}

/// Reads one document: its command lines, code spans and headings.
fn read_document(helps: &Helps, path: &Path, reading: &mut Reading) {
    let text = read(path);
    let lines: Vec<Line<'_>> = lines(&text);
    let name = path.display().to_string();
    let everything: Vec<Vec<String>> = helps.0.keys().cloned().collect();

    // Fenced blocks and output markers, line by line.
    let mut continued: Option<Vec<String>> = None;
    let mut previous_backslash = false;
    for line in &lines {
        let place = format!("{name}:{}", line.number);
        if let Some(command) = line
            .text
            .strip_prefix("<!-- output: ")
            .or_else(|| line.text.strip_prefix("<!-- output slow: "))
        {
            let command = command.trim_end().trim_end_matches("-->");
            reading.shell(helps, command, &place);
            continue;
        }
        match line.fence {
            Some(info) if !line.is_fence && (info.is_empty() || info == "sh") => {
                // A synopsis continues on indented lines of options (`[--top N]`), a shell
                // command on the line after a trailing backslash.
                let trimmed = line.text.trim_start();
                let continues = line.text.starts_with(char::is_whitespace)
                    && (trimmed.starts_with('[') || trimmed.starts_with('-'))
                    || previous_backslash;
                previous_backslash = line.text.trim_end().ends_with('\\');
                match (&continued, continues) {
                    (Some(path), true) if !line.text.trim().is_empty() => {
                        let path = path.clone();
                        let mut words = vec!["ccmt"];
                        words.extend(path.iter().map(String::as_str));
                        let joined = format!("{} {}", words.join(" "), line.text.trim());
                        reading.shell(helps, &joined, &place);
                    }
                    _ => continued = reading.shell(helps, line.text, &place),
                }
            }
            _ => {
                continued = None;
                previous_backslash = false;
            }
        }
    }

    // Prose: headings set the section's commands, code spans name commands and flags.
    let mut sections: Vec<(usize, Vec<Vec<String>>)> = Vec::new();
    for (number, paragraph) in paragraphs(&lines) {
        let place = format!("{name}:{number}");
        if let Some((level, title)) = heading(&paragraph) {
            sections.retain(|(l, _)| *l < level);
            let commands = heading_commands(helps, title);
            if !commands.is_empty() {
                sections.push((level, commands));
            }
            continue;
        }
        let (context, anywhere) = match sections.last() {
            Some((_, commands)) => (commands.clone(), false),
            None => (everything.clone(), true),
        };
        for span in code_spans(&paragraph) {
            let words: Vec<&str> = span.split_whitespace().collect();
            let Some(first) = words.first() else { continue };
            let first = clean(first);
            if first == "ccmt" || first.ends_with("/ccmt") {
                reading.shell(helps, span, &place);
            } else if helps.get(&[]).subcommands.iter().any(|s| s == first) {
                reading.shell(helps, &format!("ccmt {span}"), &place);
            } else if is_flag(first) {
                for word in &words {
                    let word = clean(word);
                    if is_flag(word) {
                        reading.mentions.push(Mention {
                            place: place.clone(),
                            flag: word.to_string(),
                            commands: context.clone(),
                            anywhere,
                        });
                    }
                }
            }
        }
    }
}

fn read_all(helps: &Helps, paths: &[std::path::PathBuf]) -> Reading {
    let mut reading = Reading::default();
    for path in paths {
        read_document(helps, path, &mut reading);
    }
    reading
}

fn show(path: &[String]) -> String {
    if path.is_empty() {
        "ccmt".to_string()
    } else {
        format!("ccmt {}", path.join(" "))
    }
}

#[test]
fn every_command_and_flag_the_docs_name_exists() {
    let helps = Helps::load();
    let mut reading = read_all(&helps, &documents());
    assert!(
        reading.mentions.len() > 300,
        "only {} flags found in the docs: is the extractor still reading them?",
        reading.mentions.len()
    );
    for mention in &reading.mentions {
        let known = mention
            .commands
            .iter()
            .any(|path| helps.get(path).flags.contains_key(&mention.flag));
        if !known {
            let commands: Vec<String> = mention.commands.iter().map(|p| show(p)).collect();
            let commands = if mention.anywhere {
                "any command".to_string()
            } else {
                commands.join(" or ")
            };
            reading.problems.push(format!(
                "{}: `{}` is not an option of {commands} (see its --help)",
                mention.place, mention.flag
            ));
        }
    }
    assert!(
        reading.problems.is_empty(),
        "the docs name commands or flags the binary does not have:\n{}",
        reading.problems.join("\n")
    );
}

#[test]
fn every_option_of_every_command_is_described_in_the_cli_page() {
    let helps = Helps::load();
    let reading = read_all(&helps, &[Path::new("docs/cli.md").to_path_buf()]);
    let global: BTreeSet<&str> = helps.get(&[]).flags.keys().map(String::as_str).collect();
    let mut missing = Vec::new();
    for path in helps.leaves() {
        for flag in helps.get(path).flags.keys() {
            if !flag.starts_with("--") || global.contains(flag.as_str()) {
                continue;
            }
            let described = reading
                .mentions
                .iter()
                .any(|m| &m.flag == flag && !m.anywhere && m.commands.contains(path));
            if !described {
                missing.push(format!("{} {flag}", show(path)));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "options in --help that docs/cli.md does not describe under their command:\n{}",
        missing.join("\n")
    );
}
