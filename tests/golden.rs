//! Golden images: the equivalence tests compare the engines with each other,
//! so they cannot see a change to a formula both engines share. This test
//! renders every scene in `scenes/` and every SPD file of size 1 and 2 (`data/spd/`) at a
//! fixed small size with both engines and compares a hash of the f32 image
//! (every channel's bits, FNV-1a 64) and the ray counts with
//! `tests/golden/hashes.txt`, which records the platform it was made on
//! (target, libm, instruction set). Where the platform differs it says
//! "skipped" (another libm's `powf`/`exp` may round differently).
//!
//! After a deliberate change of the images, rewrite the file with
//! `WAVETRACE_UPDATE_GOLDEN=1 cargo test --release --test golden` and say in
//! the commit message which images changed and why.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use wavetrace::{render, Engine, RenderOptions, Scene};

#[path = "support/image_hash.rs"]
mod image_hash;
use image_hash::{image_hash, platform};

const FILE: &str = "tests/golden/hashes.txt";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The scenes of the golden set, by name.
fn scenes() -> Vec<(String, PathBuf)> {
    let mut v = Vec::new();
    let mut add_dir = |dir: &Path, keep: &dyn Fn(&str) -> bool| {
        let Ok(rd) = std::fs::read_dir(dir) else { return };
        let mut files: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for f in files {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            if keep(&name) {
                v.push((name, f));
            }
        }
    };
    add_dir(&root().join("scenes"), &|n| n.ends_with(".toml"));
    add_dir(&root().join("data/spd"), &|n| n.ends_with("_s1.nff") || n.ends_with("_s2.nff"));
    v
}

/// `hash counts` of one scene at 64×48, depth 5, both engines (which must agree).
fn fingerprint(path: &Path) -> Result<String, String> {
    let scene = Scene::load(path).map_err(|e| e.to_string())?;
    let mut opts = RenderOptions::for_scene(&scene);
    opts.width = 64;
    opts.height = 48;
    let a = render(&scene, &opts, Engine::Wavefront);
    let b = render(&scene, &opts, Engine::Recursive);
    assert!(a.image.bits_equal(&b.image) && a.counts == b.counts, "{}: the engines disagree", path.display());
    let h = image_hash(&a.image);
    let c = a.counts;
    Ok(format!(
        "{h:016x} primary={} hits={} shadow={} reflection={} refraction={}",
        c.primary, c.primary_hits, c.shadow, c.reflection, c.refraction
    ))
}

#[test]
fn images_equal_their_golden_hashes() {
    let path = root().join(FILE);
    let here = platform();
    let mut got = BTreeMap::new();
    for (name, p) in scenes() {
        match fingerprint(&p) {
            Ok(f) => {
                got.insert(name, f);
            }
            Err(e) => eprintln!("skipped {name}: {e}"),
        }
    }
    if std::env::var_os("WAVETRACE_UPDATE_GOLDEN").is_some() {
        let mut text = format!("# wavetrace golden image hashes (tests/golden.rs), 64x48, depth 5\nplatform {here}\n");
        for (n, f) in &got {
            text.push_str(&format!("{n} {f}\n"));
        }
        std::fs::write(&path, text).unwrap();
        eprintln!("wrote {} ({} scenes)", path.display(), got.len());
        return;
    }
    let text = std::fs::read_to_string(&path).expect("tests/golden/hashes.txt");
    let made_on = text.lines().find_map(|l| l.strip_prefix("platform ")).expect("a platform line");
    if made_on != here {
        eprintln!("skipped: golden hashes were made on {made_on}, this is {here}");
        return;
    }
    let want: BTreeMap<&str, &str> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("platform "))
        .filter_map(|l| l.split_once(' '))
        .collect();
    let mut bad = Vec::new();
    for (name, f) in &got {
        match want.get(name.as_str()) {
            Some(w) if w == f => {}
            Some(w) => bad.push(format!("{name}: golden {w}, now {f}")),
            None => bad.push(format!("{name}: not in {FILE}")),
        }
    }
    // Every scene the file names is in the repository (scenes/, data/spd/), so each must render.
    for name in want.keys() {
        if !got.contains_key(*name) {
            bad.push(format!("{name}: in {FILE} but not rendered (missing or failed to load)"));
        }
    }
    assert!(bad.is_empty(), "images changed (rerun with WAVETRACE_UPDATE_GOLDEN=1 if on purpose):\n{}", bad.join("\n"));
}
