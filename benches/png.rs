//! Writing a 513×513 PNG (issue 13: no fixed stage above 10 ms): the
//! library's encoder (`io::encode_png`: sRGB conversion through the
//! threshold table plus deflate at the fast setting) beside what it did
//! before (a `powf` per channel, the image crate's default deflate), the
//! deflate settings on the same 8-bit raster, and the whole
//! `io::write_image` to a file. The frame is
//! SPD `balls_s2` at 513², so the raster has a real image's structure.

use criterion::{criterion_group, criterion_main, Criterion};
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::ImageEncoder;
use std::path::Path;
use wavetrace::io::{self, PngOptions};
use wavetrace::{render, Engine, RenderOptions, Scene};

fn encode_with(rgb: &[u8], n: u32, c: CompressionType, f: FilterType) -> Vec<u8> {
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, c, f)
        .write_image(rgb, n, n, image::ExtendedColorType::Rgb8)
        .expect("encodes");
    out
}

fn png(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(&root.join("data/spd/balls_s2.nff")).expect("scene");
    let mut o = RenderOptions::for_scene(&scene);
    let n = 513;
    (o.width, o.height) = (n, n);
    let img = render(&scene, &o, Engine::Wavefront).image;
    let opts = PngOptions::default();
    let rgb = io::to_srgb8_image(&img, &opts);
    let fast = io::encode_png(&img, &opts, Path::new("x.png")).expect("encodes");
    let default = encode_with(&rgb, n, CompressionType::Default, FilterType::Adaptive);
    eprintln!("513² PNG: {} bytes fast (the library's), {} bytes at the default setting", fast.len(), default.len());
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("frame.png");
    let mut g = c.benchmark_group("png513");
    g.bench_function("encode_png (library: srgb + fast deflate)", |b| {
        b.iter(|| io::encode_png(&img, &opts, Path::new("x.png")).expect("encodes"))
    });
    g.bench_function("srgb conversion only", |b| b.iter(|| io::to_srgb8_image(&img, &opts)));
    // What the conversion cost before the threshold table: a powf per channel.
    let by_formula = || -> Vec<u8> {
        let q = |c: f32| {
            let x = opts.tonemap.apply(opts.exposure * c);
            io::srgb8_of_unit_by_formula(if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) })
        };
        img.pixels.iter().flat_map(|p| p.map(q)).collect()
    };
    assert_eq!(by_formula(), rgb, "the table gives the formula's bytes");
    g.bench_function("srgb conversion by the powf formula (before)", |b| b.iter(by_formula));
    g.bench_function("encode as before (powf formula + default deflate)", |b| {
        b.iter(|| encode_with(&by_formula(), n, CompressionType::Default, FilterType::Adaptive))
    });
    for (name, comp, filter) in [
        ("deflate fast, Up filter", CompressionType::Fast, FilterType::Up),
        ("deflate fast, no filter", CompressionType::Fast, FilterType::NoFilter),
        ("deflate fast, adaptive filter", CompressionType::Fast, FilterType::Adaptive),
        ("deflate default, adaptive filter (before)", CompressionType::Default, FilterType::Adaptive),
    ] {
        g.bench_function(name, |b| b.iter(|| encode_with(&rgb, n, comp, filter)));
    }
    g.bench_function("write_image to a file (atomic, fsync)", |b| {
        b.iter(|| io::write_image(&img, &path, &opts).expect("writes"))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = png
}
criterion_main!(benches);
