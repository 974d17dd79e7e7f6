//! Nothing outside the repository: a fresh clone must build, render its
//! scenes and pass its tests with no folder beside it.
//!
//! - No tracked file (`git ls-files`) names a path outside the checkout: the
//!   strings in [`OUTSIDE`] (the name of the old asset folder beside the
//!   checkout, `shared`, followed by a slash, whatever comes before it: `..`,
//!   `../..` or an absolute path; the `WAVETRACE_...` variable that pointed
//!   at that folder; the absolute `/work` prefix followed by a slash) may
//!   appear only on a *credit line*: a line of a file
//!   under `data/` whose text, after any leading `#`, `-`, `*`, `>` and
//!   spaces, begins with `Credit` (any case). Such lines say who made the
//!   data; nothing reads a path from them.
//! - Every file a scene in `scenes/` reads (`file = ...`, `envmap = ...`)
//!   lies inside the checkout and is tracked by git: a scene that works only
//!   because of an untracked or git-ignored file (such as the fetched large
//!   dragons) would break in a clone.
//!
//! Outside a git checkout (a source tarball) the test says "skipped".

use std::path::{Path, PathBuf};
use std::process::Command;

/// Strings that point outside the repository. Built with `concat!` so that
/// this file does not contain them itself.
const OUTSIDE: [&str; 3] = [concat!("shared", "/"), concat!("WAVETRACE_", "SHARED"), concat!("/wo", "rk/")];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The tracked files, relative to the root; `None` outside a git checkout.
fn tracked() -> Option<Vec<String>> {
    let out = Command::new("git").arg("-C").arg(root()).args(["ls-files", "-z"]).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let names: Vec<String> = out
        .stdout
        .split(|&b| b == 0)
        .filter(|n| !n.is_empty())
        .map(|n| String::from_utf8_lossy(n).into_owned())
        .collect();
    (!names.is_empty()).then_some(names)
}

/// A credit line (see the module comment): in a file under `data/`, text
/// beginning with "Credit" after list, quote and comment markers.
fn is_credit_line(path: &str, line: &str) -> bool {
    path.starts_with("data/")
        && line.trim_start_matches(['#', '-', '*', '>', ' ', '\t']).to_ascii_lowercase().starts_with("credit")
}

/// `path:line: text` for every line of `text` that names a place outside
/// the repository and is not a credit line.
fn outside_refs(path: &str, text: &str) -> Vec<String> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| OUTSIDE.iter().any(|s| l.contains(s)) && !is_credit_line(path, l))
        .map(|(k, l)| format!("{path}:{}: {}", k + 1, l.trim()))
        .collect()
}

#[test]
fn the_outside_reference_check_sees_what_it_should() {
    let old = concat!("../sha", "red/spd/balls_s1.nff");
    assert_eq!(outside_refs("tests/x.rs", &format!("ok\nlet p = \"{old}\";\n")).len(), 1);
    assert_eq!(outside_refs("README.md", concat!("`/wo", "rk/spd`")).len(), 1);
    assert_eq!(outside_refs("scripts/x.sh", concat!("SPD=${WAVETRACE_", "SHARED}/spd")).len(), 1);
    // A credit line is allowed only under data/.
    let credit = format!("Credit: first published in {old}");
    assert!(outside_refs("data/spd/README.md", &format!("- {credit}")).is_empty());
    assert!(outside_refs("data/mesh/x.obj", &format!("# {credit}")).is_empty());
    assert_eq!(outside_refs("README.md", &credit).len(), 1);
    assert_eq!(outside_refs("data/spd/README.md", &format!("see {old}")).len(), 1);
    // The words alone are fine.
    assert!(outside_refs("ARCHITECTURE.md", "shared by both engines; a shared edge").is_empty());
}

#[test]
fn no_tracked_file_points_outside_the_repository() {
    let Some(files) = tracked() else {
        eprintln!("skipped: {} is not a git checkout", root().display());
        return;
    };
    let mut bad = Vec::new();
    for f in &files {
        let p = root().join(f);
        // A tracked file deleted in the working tree, or a submodule: nothing to read.
        let Ok(bytes) = std::fs::read(&p) else { continue };
        bad.extend(outside_refs(f, &String::from_utf8_lossy(&bytes)));
    }
    assert!(
        bad.is_empty(),
        "{} line(s) in tracked files point outside the repository (use data/, relative to the repository or the scene file):\n{}",
        bad.len(),
        bad.join("\n")
    );
}

/// The values of every `file` and `envmap` key anywhere in a TOML document.
fn asset_paths(v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                match (k.as_str(), x) {
                    ("file" | "envmap", toml::Value::String(s)) => out.push(s.clone()),
                    _ => asset_paths(x, out),
                }
            }
        }
        toml::Value::Array(a) => a.iter().for_each(|x| asset_paths(x, out)),
        _ => {}
    }
}

#[test]
fn every_file_a_scene_reads_is_tracked_inside_the_repository() {
    let Some(files) = tracked() else {
        eprintln!("skipped: {} is not a git checkout", root().display());
        return;
    };
    let root = root().canonicalize().unwrap();
    let mut n = 0;
    let mut bad = Vec::new();
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(root.join("scenes")).unwrap().map(|e| e.unwrap().path()).collect();
    scenes.sort();
    for scene in scenes.iter().filter(|p| p.extension().is_some_and(|e| e == "toml")) {
        let doc: toml::Value = toml::from_str(&std::fs::read_to_string(scene).unwrap()).unwrap();
        let mut paths = Vec::new();
        asset_paths(&doc, &mut paths);
        for rel in paths {
            n += 1;
            let what = format!("{}: {rel}", scene.strip_prefix(&root).unwrap().display());
            let Ok(p) = scene.parent().unwrap().join(&rel).canonicalize() else {
                bad.push(format!("{what}: not found"));
                continue;
            };
            match p.strip_prefix(&root).map(Path::to_path_buf) {
                Err(_) => bad.push(format!("{what}: outside the repository ({})", p.display())),
                Ok(r) if !files.iter().any(|f| Path::new(f) == r) => {
                    bad.push(format!("{what}: {} is not tracked by git", r.display()))
                }
                Ok(_) => {}
            }
        }
    }
    assert!(bad.is_empty(), "scenes read files a clone would not have:\n{}", bad.join("\n"));
    assert!(n >= 3, "expected the bunny, dragon and bowling-ball assets, found {n} paths");
}
