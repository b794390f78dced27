//! Shown command output against the binary: `scripts/docs-outputs.sh --check` on every block
//! not marked slow (the script says which it skipped), with the binary cargo built for this
//! test; and the README's tour excerpt against the screen `scripts/tour.sh` captured.

use std::process::Command;

use super::{ccmt, read, root};

#[test]
fn shown_output_is_what_the_binary_prints() {
    let out = Command::new("bash")
        .arg(root().join("scripts/docs-outputs.sh"))
        .arg("--check")
        .arg("--bin")
        .arg(ccmt())
        .current_dir(root())
        .output()
        .expect("bash runs scripts/docs-outputs.sh");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // What was checked and what was skipped, for the test's log.
    println!("{stdout}");
    assert!(
        out.status.success(),
        "shown output differs from what the binary prints (regenerate it with \
         `scripts/docs-outputs.sh --write` and read the prose around it):\n{stdout}\n{stderr}"
    );
    assert!(
        stdout.contains("block(s) current"),
        "the script checked nothing:\n{stdout}"
    );
}

#[test]
fn the_readme_tour_excerpt_is_the_top_of_the_captured_screen() {
    let readme = read("README.md".as_ref());
    let begin = readme
        .find("<!-- tour:begin")
        .expect("the README's tour:begin marker");
    let end = readme
        .find("<!-- tour:end -->")
        .expect("the README's tour:end marker");
    let excerpt: Vec<&str> = readme[begin..end]
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with("```"))
        .collect();
    let screen = read("docs/tour/2-tree-and-detail.txt".as_ref());
    let top: Vec<&str> = screen.lines().take(excerpt.len()).collect();
    assert!(
        excerpt.len() >= 10,
        "the tour excerpt has only {} lines",
        excerpt.len()
    );
    assert_eq!(
        excerpt, top,
        "the README's tour excerpt is not the top of the captured screen: \
        run scripts/tour.sh"
    );
}
