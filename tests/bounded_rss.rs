//! Memory without bound (issue 11, item 1), measured: every command that
//! traces or holds ray trees runs `tests/deep/nested.toml` (a glass sphere
//! inside a mirror sphere; about 200,000 rays per pixel at depth 24) in a
//! child process whose peak RSS must stay under 64 MiB. Before the fix the
//! wavefront engine held each whole depth of a tile (8×8 pixels at depth
//! 24: over 500 MB), `--aov rays|depth` and `--check-finite` stored whole
//! trees (and printed them in O(n²)), `raytree` printed any tree.
//!
//! Peak memory is `getrusage(RUSAGE_CHILDREN).ru_maxrss`: the largest of
//! this binary's finished children. Linux counts into a child's peak the
//! memory it shared with this process before `exec`, so this binary renders
//! nothing itself (the in-process tests are in `tests/bounded.rs`) and every
//! test here asserts the same bound: the reading after each child bounds it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn deep(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/deep").join(name)
}

const LIMIT_KB: i64 = 64 * 1024;

/// Peak resident set of the largest finished child, in KiB.
fn children_max_rss_kb() -> i64 {
    // SAFETY: getrusage writes one `rusage` into the zeroed struct we own.
    unsafe {
        let mut ru: libc::rusage = std::mem::zeroed();
        assert_eq!(libc::getrusage(libc::RUSAGE_CHILDREN, &mut ru), 0);
        ru.ru_maxrss
    }
}

/// Run the binary with `args`, killing it after `limit`; returns its output
/// and the children's peak RSS after it ended. Output goes through files,
/// so a child that prints much never blocks on a full pipe.
fn run_bounded(args: &[&str], limit: Duration) -> (Output, i64) {
    let dir = tempfile::tempdir().unwrap();
    let (o, e) = (dir.path().join("stdout"), dir.path().join("stderr"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_wavetrace"))
        .args(args)
        .stdout(Stdio::from(std::fs::File::create(&o).unwrap()))
        .stderr(Stdio::from(std::fs::File::create(&e).unwrap()))
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("wavetrace {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = Output { status, stdout: std::fs::read(&o).unwrap(), stderr: std::fs::read(&e).unwrap() };
    (out, children_max_rss_kb())
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn depth_24_renders_in_under_64_mib_in_both_engines() {
    let dir = tempfile::tempdir().unwrap();
    let scene = deep("nested.toml");
    let s = scene.to_str().unwrap();
    let mut images = Vec::new();
    let mut rays = Vec::new();
    for engine in ["recursive", "wavefront"] {
        let img = dir.path().join(format!("{engine}.pfm"));
        let stats = dir.path().join(format!("{engine}.json"));
        let args = [
            "render",
            s,
            "--engine",
            engine,
            "--max-depth",
            "24",
            "--quiet",
            "-o",
            img.to_str().unwrap(),
            "--stats",
            stats.to_str().unwrap(),
        ];
        let (out, rss) = run_bounded(&args, Duration::from_secs(120));
        assert!(out.status.success(), "{engine}: {:?} {}", out.status, text(&out.stderr));
        eprintln!("{engine}: peak RSS {rss} KiB");
        assert!(rss < LIMIT_KB, "{engine}: peak RSS {rss} KiB at depth 24 (limit {LIMIT_KB} KiB)");
        images.push(std::fs::read(&img).unwrap());
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        rays.push(v["rays"].clone());
    }
    assert_eq!(images[0], images[1], "the engines' images differ");
    assert_eq!(rays[0], rays[1]);
    // The tree is deep for real: millions of rays for 64 pixels.
    assert!(rays[0]["total"].as_u64().unwrap() > 10_000_000, "{}", rays[0]);
}

#[test]
fn ray_tree_commands_stay_bounded_on_deep_trees() {
    let dir = tempfile::tempdir().unwrap();
    let (nested, hot) = (deep("nested.toml"), deep("hot.toml"));
    let (n, h) = (nested.to_str().unwrap(), hot.to_str().unwrap());
    let limit = Duration::from_secs(60);

    // raytree: the tree of 196,416 rays is counted, not stored, and refused.
    let (out, rss) = run_bounded(&["raytree", n, "--pixel", "3,3", "--max-depth", "24"], limit);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("196416 rays") && err.contains("100000"), "{err}");
    assert!(out.stdout.is_empty());
    eprintln!("raytree: peak RSS {rss} KiB");
    assert!(rss < LIMIT_KB, "raytree: peak RSS {rss} KiB");
    // A tree within the limit still prints, identically in both engines.
    let a = run_bounded(&["raytree", n, "--pixel", "3,3", "--max-depth", "14", "--engine", "recursive"], limit).0;
    let b = run_bounded(&["raytree", n, "--pixel", "3,3", "--max-depth", "14", "--engine", "wavefront"], limit).0;
    assert!(a.status.success() && b.status.success());
    let (ta, tb) = (text(&a.stdout), text(&b.stdout));
    assert_eq!(ta.lines().skip(1).collect::<Vec<_>>(), tb.lines().skip(1).collect::<Vec<_>>());
    assert!(ta.lines().count() > 1000, "{}", ta.lines().count());

    // --aov rays|depth: one pixel at depth 28 (1.3 million rays) is counted
    // without storing its tree (stored, it took 84 MB).
    let png = dir.path().join("a.png");
    let args = [
        "render",
        n,
        "--engine",
        "recursive",
        "--crop",
        "3,3,4,4",
        "--max-depth",
        "28",
        "--quiet",
        "-o",
        png.to_str().unwrap(),
        "--aov",
        "rays",
        "--aov",
        "depth",
    ];
    let (out, rss) = run_bounded(&args, limit);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(dir.path().join("a.aov-rays.png").is_file() && dir.path().join("a.aov-depth.png").is_file());
    eprintln!("--aov at depth 28: peak RSS {rss} KiB");
    assert!(rss < LIMIT_KB, "--aov at depth 28: peak RSS {rss} KiB");

    // --check-finite: the NaN pixel is reported; its tree (141,126 rays at
    // depth 24) is too big to print and is not stored (it took 53 s before).
    let pfm = dir.path().join("h.pfm");
    let args = ["render", h, "--max-depth", "24", "--quiet", "--check-finite", "-o", pfm.to_str().unwrap()];
    let (out, rss) = run_bounded(&args, limit);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("non-finite pixel at (1, 0)"), "{err}");
    assert!(err.contains("141126 rays, more than the 100000 printed"), "{err}");
    assert!(!pfm.exists());
    eprintln!("--check-finite: peak RSS {rss} KiB");
    assert!(rss < LIMIT_KB, "--check-finite: peak RSS {rss} KiB");
}
