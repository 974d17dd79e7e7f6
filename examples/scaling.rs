//! How render time per ray grows with scene size, for both engines: the
//! sphereflake at levels 1–5 (10 to 66,430 spheres, made by `wavetrace::gen`,
//! identical to SPD's balls_s1–s5) and the Stanford dragon ladder (11k to
//! 871k triangles, from data/mesh; the 203k and 871k ones are skipped until
//! `scripts/fetch_data.sh` has fetched them). One thread, SIZE×SIZE (513 by
//! default, Haines' rule), depth 5;
//! each point is the median of interleaved runs after a warm-up that checks
//! the engines agree bit for bit. Prints a Markdown table and writes the plot
//! `docs/perf/scaling.png` (Mrays/s against primitive count).
//!
//! Run: `cargo run --release --example scaling [-- RUNS [SIZE]]`

use std::path::Path;
use wavetrace::plot::{write_plot, Series};
use wavetrace::{render, Engine, RenderOptions, Scene};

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
    let runs: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(3);
    let size: u32 = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(513);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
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
        let text = wavetrace::gen::sphereflake(level);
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
    let out = root.join("docs/perf/scaling.png");
    let _ = std::fs::create_dir_all(out.parent().unwrap());
    write_plot(
        &[flake.0, flake.1, drag.0, drag.1],
        "primitives",
        &format!("Mrays/s (1 thread, {size}x{size})"),
        true,
        720,
        420,
        &out,
    )
    .expect("plot");
    eprintln!("wrote {}", out.display());
}
