//! How render time per ray grows with scene size, for both engines: the
//! sphereflake at levels 1–5 (10 to 66,430 spheres, made by `wavetrace::tools::gen`,
//! identical to SPD's balls_s1–s5) and the Stanford dragon ladder (11k to
//! 871k triangles, from data/mesh; the 203k and 871k ones are skipped until
//! `scripts/fetch_data.sh` has fetched them). One thread, SIZE×SIZE (513 by
//! default, Haines' rule), depth 5;
//! each point is the median of interleaved runs after a warm-up that checks
//! the engines agree bit for bit. Prints a Markdown table and writes the plot
//! (Mrays/s against primitive count, `.png` or `.svg` by the name) to
//! `target/perf/scaling.png`, to `--out PATH`, or, with `--update-docs`, over
//! the committed `docs/perf/scaling.png` (only then).
//!
//! Run: `cargo run --release --example scaling [-- RUNS [SIZE]] [--out PATH | --update-docs]`

use std::path::{Path, PathBuf};
use wavetrace::io::plot::{Axis, Chart, LineChart, Series};
use wavetrace::{render, Engine, RenderOptions, Scene};

/// The command line: `[RUNS [SIZE]] [--out PATH | --update-docs]`.
#[derive(Debug, PartialEq)]
struct Args {
    runs: usize,
    size: u32,
    out: PathBuf,
}

/// Parses the arguments after the program name; `root` is the repository.
fn parse_args(args: &[String], root: &Path) -> Result<Args, String> {
    let (mut runs, mut size, mut out, mut docs) = (None, None, None, false);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--update-docs" => docs = true,
            "--out" => out = Some(PathBuf::from(it.next().ok_or("--out needs a path")?)),
            _ if runs.is_none() => {
                runs = Some(a.parse().map_err(|_| format!("RUNS must be a whole number, not {a:?}"))?)
            }
            _ if size.is_none() => {
                size = Some(a.parse().map_err(|_| format!("SIZE must be a whole number, not {a:?}"))?)
            }
            _ => return Err(format!("unexpected argument {a:?}")),
        }
    }
    let out = match (out, docs) {
        (Some(_), true) => return Err("--out and --update-docs exclude each other".into()),
        (Some(p), false) => p,
        (None, true) => root.join("docs/perf/scaling.png"),
        (None, false) => {
            let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"));
            target.join("perf/scaling.png")
        }
    };
    Ok(Args { runs: runs.unwrap_or(3), size: size.unwrap_or(513), out })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// (primitives, wavefront Mrays/s, recursive Mrays/s, µs per ray wavefront, recursive).
fn measure(scene: &Scene, runs: usize, size: u32) -> (usize, f64, f64, f64, f64) {
    let mut o = RenderOptions::for_scene(scene);
    o.width = size;
    o.height = size;
    o.threads = 1;
    let a = render(scene, &o, Engine::Recursive);
    let b = render(scene, &o, Engine::Wavefront);
    assert!(a.image.bits_equal(&b.image) && a.counts == b.counts, "{}: engines differ", scene.name);
    let (mut tw, mut tr) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        tr.push(render(scene, &o, Engine::Recursive).seconds);
        tw.push(render(scene, &o, Engine::Wavefront).seconds);
    }
    let rays = a.counts.total() as f64;
    let (w, r) = (median(tw), median(tr));
    (scene.prims.len(), rays / w / 1e6, rays / r / 1e6, w / rays * 1e6, r / rays * 1e6)
}

fn dragon(file: &Path) -> Scene {
    let toml = format!(
        r#"ambient = [0.05, 0.05, 0.05]
[camera]
from = [-4.0, 7.0, 19.0]
at = [0.0, 2.5, 0.0]
fov = 35.0
[[light]]
position = [-8.0, 15.0, 10.0]
intensity = 400.0
[background]
color = [0.5, 0.6, 0.8]
[materials.floor]
checker = {{ a = [0.85, 0.85, 0.85], b = [0.2, 0.2, 0.2], scale = 1.5 }}
[materials.gold]
kd = [0.35, 0.22, 0.05]
ks = [0.5, 0.4, 0.2]
shininess = 40.0
kr = [0.4, 0.3, 0.1]
[[object]]
type = "plane"
normal = [0.0, 1.0, 0.0]
point = [0.0, 0.0, 0.0]
material = "floor"
[[object]]
type = "mesh"
file = "{}"
material = "gold"
scale = 50.0
translate = [0.0, -2.6, 0.0]
"#,
        file.display()
    );
    wavetrace::scene::format::parse(&toml, Path::new("dragon.toml")).expect("dragon scene")
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let Args { runs, size, out } = parse_args(&argv, root).unwrap_or_else(|e| {
        eprintln!("error: {e}\nusage: scaling [RUNS [SIZE]] [--out PATH | --update-docs]");
        std::process::exit(2)
    });
    let mut flake =
        (Series::new("sphereflake, wavefront", Vec::new()), Series::new("sphereflake, recursive", Vec::new()));
    let mut drag = (Series::new("dragon, wavefront", Vec::new()), Series::new("dragon, recursive", Vec::new()));
    println!(
        "| scene | primitives | wavefront Mrays/s | recursive Mrays/s | ratio | wavefront µs/ray | recursive µs/ray |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let row = |name: &str, m: (usize, f64, f64, f64, f64)| {
        println!("| {name} | {} | {:.2} | {:.2} | {:.2} | {:.3} | {:.3} |", m.0, m.1, m.2, m.1 / m.2, m.3, m.4);
    };
    for level in 1..=5 {
        let text = wavetrace::tools::gen::sphereflake(level);
        let scene = wavetrace::scene::nff::parse(&text, Path::new("sphereflake.nff")).expect("sphereflake");
        let m = measure(&scene, runs, size);
        row(&format!("sphereflake level {level}"), m);
        flake.0.points.push((m.0 as f64, m.1));
        flake.1.points.push((m.0 as f64, m.2));
    }
    for k in ["11k", "48k", "203k", "871k"] {
        let f = root.join("data/mesh").join(format!("dragon_{k}.obj"));
        if !f.is_file() {
            eprintln!("skipping {} (not found; scripts/fetch_data.sh fetches it)", f.display());
            continue;
        }
        let m = measure(&dragon(&f), runs, size);
        row(&format!("dragon {k}"), m);
        drag.0.points.push((m.0 as f64, m.1));
        drag.1.points.push((m.0 as f64, m.2));
    }
    if let Some(dir) = out.parent() {
        let _ = std::fs::create_dir_all(dir);
    }
    let chart = LineChart {
        title: String::new(),
        x: Axis::log("primitives"),
        y: Axis::linear(format!("Mrays/s (1 thread, {size}x{size})")),
        series: vec![flake.0, flake.1, drag.0, drag.1],
        size: (720, 420),
    };
    chart.write(&out).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    eprintln!("wrote {}", out.display());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Result<Args, String> {
        parse_args(&a.iter().map(|s| s.to_string()).collect::<Vec<_>>(), Path::new("/repo"))
    }

    #[test]
    fn the_committed_plot_is_written_only_when_asked() {
        let docs = Path::new("/repo/docs/perf/scaling.png");
        let a = args(&[]).unwrap();
        assert_ne!(a.out, docs);
        assert!(a.out.ends_with("perf/scaling.png"), "{a:?}");
        assert_eq!((a.runs, a.size), (3, 513));
        let a = args(&["5", "129"]).unwrap();
        assert_ne!(a.out, docs);
        assert_eq!((a.runs, a.size), (5, 129));
        assert_eq!(args(&["--out", "/tmp/x.svg", "1"]).unwrap().out, Path::new("/tmp/x.svg"));
        assert_eq!(args(&["--update-docs"]).unwrap().out, docs);
        assert!(args(&["--update-docs", "--out", "x.png"]).is_err());
        assert!(args(&["--out"]).is_err());
        assert!(args(&["x"]).is_err());
        assert!(args(&["1", "2", "3"]).is_err());
    }
}
