//! The README's gallery: each `docs/gallery/NAME.png` is the render of
//! `scenes/NAME.toml` at 400×300 (the scene's other options as they are,
//! the wavefront engine), as `render -o NAME.png` writes it.
//! `docs/gallery/hashes.txt` records, for the platform it was made on, the
//! f32 image hash (that of tests/golden.rs) of each render; on that platform
//! this test renders every scene again and checks the hash, and that the
//! committed picture's pixels are that render's 8-bit encoding (pixels, not
//! PNG bytes). Elsewhere it says "skipped" for the renders (another libm may
//! round differently) and still checks that every scene has its picture.
//!
//! `scripts/gallery.sh` regenerates the pictures and the hash list (it runs
//! this test with `WAVETRACE_UPDATE_GALLERY=1`).

use std::path::{Path, PathBuf};
use wavetrace::io::{self as output, PngOptions};
use wavetrace::{render, Engine, RenderOptions, Scene};

#[path = "support/image_hash.rs"]
mod image_hash;
use image_hash::{image_hash, platform};

const WIDTH: u32 = 400;
const HEIGHT: u32 = 300;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn gallery() -> PathBuf {
    root().join("docs/gallery")
}

/// The scenes of the gallery: every `scenes/*.toml`, by name.
fn scenes() -> Vec<(String, PathBuf)> {
    let mut v: Vec<(String, PathBuf)> = std::fs::read_dir(root().join("scenes"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| (p.file_stem().unwrap().to_string_lossy().into_owned(), p))
        .collect();
    v.sort();
    v
}

fn render_at_gallery_size(path: &Path) -> wavetrace::frame::film::Image {
    let scene = Scene::load(path).unwrap_or_else(|e| panic!("{e}"));
    let mut o = RenderOptions::for_scene(&scene);
    o.width = WIDTH;
    o.height = HEIGHT;
    render(&scene, &o, Engine::Wavefront).image
}

#[test]
fn every_gallery_picture_is_a_fresh_render_of_its_scene() {
    let list = gallery().join("hashes.txt");
    let here = platform();
    if std::env::var_os("WAVETRACE_UPDATE_GALLERY").is_some() {
        let mut text = format!("# wavetrace gallery (tests/gallery.rs, scripts/gallery.sh): scenes/NAME.toml at {WIDTH}x{HEIGHT}, f32 image hash\nplatform {here}\n");
        for (name, p) in scenes() {
            let img = render_at_gallery_size(&p);
            output::write_image(&img, &gallery().join(format!("{name}.png")), &PngOptions::default()).unwrap();
            text.push_str(&format!("{name}.png {:016x}\n", image_hash(&img)));
            eprintln!("docs/gallery/{name}.png");
        }
        std::fs::write(&list, text).unwrap();
        return;
    }
    // Every scene has its picture and every picture its scene, on any platform.
    let mut pictures: Vec<String> = std::fs::read_dir(gallery())
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .filter(|n| n.ends_with(".png"))
        .collect();
    pictures.sort();
    let names: Vec<String> = scenes().into_iter().map(|(n, _)| format!("{n}.png")).collect();
    assert_eq!(pictures, names, "docs/gallery must hold one picture per scenes/*.toml (run scripts/gallery.sh)");
    let text = std::fs::read_to_string(&list).expect("docs/gallery/hashes.txt (run scripts/gallery.sh)");
    let recorded: Vec<(&str, &str)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("platform "))
        .filter_map(|l| l.split_once(' '))
        .collect();
    assert_eq!(recorded.iter().map(|(n, _)| n.to_string()).collect::<Vec<_>>(), names, "{}", list.display());
    let made_on = text.lines().find_map(|l| l.strip_prefix("platform ")).expect("a platform line");
    if made_on != here {
        eprintln!("skipped: the gallery was made on {made_on}, this is {here}");
        return;
    }
    let mut bad = Vec::new();
    for ((name, p), (_, want)) in scenes().iter().zip(&recorded) {
        let img = render_at_gallery_size(p);
        let got = format!("{:016x}", image_hash(&img));
        if got != *want {
            bad.push(format!("{name}: recorded {want}, rendered {got}"));
            continue;
        }
        let png = image::open(gallery().join(format!("{name}.png"))).unwrap().to_rgb8();
        if png.dimensions() != (WIDTH, HEIGHT) || png.as_raw() != &output::to_srgb8_image(&img, &PngOptions::default())
        {
            bad.push(format!("{name}.png: its pixels are not the render's"));
        }
    }
    assert!(bad.is_empty(), "the gallery is stale (run scripts/gallery.sh):\n{}", bad.join("\n"));
}
