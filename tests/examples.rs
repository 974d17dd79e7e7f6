//! Every example the user is shown runs: each `Example` line of each
//! command's `--help`, and each ```sh block of README.md not marked
//! `<!-- not-run: REASON -->` on the line before it (README, "Examples that
//! run"). They run in order in a scratch directory holding links to
//! `scenes/` and `data/`, with the built `wavetrace` first on `PATH`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bin_dir() -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_wavetrace")).parent().unwrap().to_path_buf()
}

/// A scratch directory that looks like the repository's root to the examples.
fn scratch() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for sub in ["scenes", "data"] {
        std::os::unix::fs::symlink(root().join(sub), d.path().join(sub)).unwrap();
    }
    d
}

/// Run `script` with bash in `dir`; panics with its output unless it exits 0.
fn run_script(dir: &Path, script: &str, what: &str) {
    let path = format!("{}:{}", bin_dir().display(), std::env::var("PATH").unwrap_or_default());
    let o = Command::new("bash")
        .args(["-euo", "pipefail", "-c", script])
        .current_dir(dir)
        .env("PATH", path)
        .output()
        .expect("run bash");
    assert!(
        o.status.success(),
        "{what} failed ({}):\n{script}\nstdout: {}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Whether `program` is found on `PATH`.
fn on_path(program: &str) -> bool {
    Command::new("bash").args(["-c", &format!("command -v {program}")]).output().is_ok_and(|o| o.status.success())
}

/// The ```sh blocks of a Markdown text, each with whether it is marked
/// not-run, and its first line number.
fn sh_blocks(md: &str) -> Vec<(usize, bool, String)> {
    let lines: Vec<&str> = md.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim_end() == "```sh" {
            let skip = i > 0 && lines[i - 1].trim_start().starts_with("<!-- not-run:");
            let start = i + 1;
            let mut j = start;
            while j < lines.len() && lines[j].trim_end() != "```" {
                j += 1;
            }
            out.push((start + 1, skip, lines[start..j].join("\n")));
            i = j;
        }
        i += 1;
    }
    out
}

/// The example command lines of a help text: the indented `wavetrace ...`
/// lines after an `Example:` or `Examples:` heading.
fn help_examples(help: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut inside = false;
    for line in help.lines() {
        if line.starts_with("Example") {
            inside = true;
        } else if inside && line.starts_with("  wavetrace ") {
            out.push(line.trim().to_string());
        } else if !line.starts_with("  ") {
            inside = false;
        }
    }
    out
}

const COMMANDS: [&str; 6] = ["render", "compare", "bench", "raytree", "info", "gen"];

#[test]
fn every_help_example_runs() {
    let mut ran = 0;
    for cmd in COMMANDS {
        let o = Command::new(env!("CARGO_BIN_EXE_wavetrace")).args([cmd, "--help"]).output().unwrap();
        assert!(o.status.success());
        let help = String::from_utf8_lossy(&o.stdout).to_string();
        let examples = help_examples(&help);
        assert!(!examples.is_empty(), "{cmd} --help shows no example:\n{help}");
        let dir = scratch();
        for e in &examples {
            assert!(e.starts_with(&format!("wavetrace {cmd} ")), "{cmd}: example of another command: {e}");
            run_script(dir.path(), e, &format!("`{cmd} --help` example"));
            ran += 1;
        }
    }
    assert!(ran >= COMMANDS.len());
}

#[test]
fn every_runnable_readme_block_runs() {
    let md = std::fs::read_to_string(root().join("README.md")).unwrap();
    let blocks = sh_blocks(&md);
    let runnable: Vec<_> = blocks.iter().filter(|b| !b.1).collect();
    assert!(runnable.len() >= 3, "{blocks:?}");
    // The marker is for what cannot run here: every block left unmarked
    // uses the installed binary, never cargo (which would build or recurse).
    let dir = scratch();
    for (line, _, text) in runnable {
        assert!(!text.contains("cargo "), "README.md:{line}: a runnable block runs cargo; mark it not-run");
        // The GNU parallel recipe needs the tool (README: "apt-get install
        // parallel"; .ci/run installs it): without it, say skipped.
        if text.contains("parallel ") && !on_path("parallel") {
            eprintln!("README.md:{line}: skipped (GNU parallel is not installed)");
            continue;
        }
        run_script(dir.path(), text, &format!("README.md:{line}"));
    }
    // The block .ci/run executes is the first one, and is marked (it is run there).
    assert!(blocks[0].1 && blocks[0].2.contains("cargo test --release"), "{:?}", blocks[0]);
}

#[test]
fn the_parsers_find_examples_and_markers() {
    let md = "a\n<!-- not-run: why -->\n```sh\nx\n```\n```sh\ny\nz\n```\n```\nout\n```\n";
    let b = sh_blocks(md);
    assert_eq!(b, vec![(4, true, "x".to_string()), (7, false, "y\nz".to_string())]);
    let help = "Usage\n\nExamples:\n  wavetrace gen a\n  wavetrace gen b\nExit status 1\n  wavetrace not-an-example\n";
    assert_eq!(help_examples(help), vec!["wavetrace gen a", "wavetrace gen b"]);
}
