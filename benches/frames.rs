//! Whole frames per engine, at one thread and at all threads, on scenes from
//! `scenes/` and Haines' SPD files (`data/spd/`).
//! Each scene is first rendered by both engines and checked bit for bit
//! before anything is timed. Sizes are small (128×96) so `cargo bench`
//! stays within minutes; `wavetrace bench` measures full-size frames.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;
use wavetrace::{render, Engine, RenderOptions, Scene};

fn scenes() -> Vec<(String, Scene)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut v = Vec::new();
    for name in ["whitted1980.toml", "spheres_mirror.toml", "cornell.toml"] {
        let p = root.join("scenes").join(name);
        v.push((name.to_string(), Scene::load(&p).expect("scene")));
    }
    for name in ["balls_s3.nff", "teapot_s3.nff", "gears_s2.nff"] {
        let p = root.join("data/spd").join(name);
        v.push((name.to_string(), Scene::load(&p).expect("spd scene")));
    }
    v
}

fn frames(c: &mut Criterion) {
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    for (name, scene) in scenes() {
        let mut o = RenderOptions::for_scene(&scene);
        o.width = 128;
        o.height = 96;
        let a = render(&scene, &o, Engine::Recursive);
        let b = render(&scene, &o, Engine::Wavefront);
        assert!(a.image.bits_equal(&b.image) && a.counts == b.counts, "{name}: engines differ");
        let mut g = c.benchmark_group(format!("frame/{name}"));
        g.throughput(Throughput::Elements(a.counts.total()));
        for threads in [1, all] {
            o.threads = threads;
            for engine in [Engine::Recursive, Engine::Wavefront] {
                g.bench_function(format!("{}/{}t", engine.name(), threads), |bch| {
                    bch.iter(|| render(&scene, &o, engine))
                });
            }
        }
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(2));
    targets = frames
}
criterion_main!(benches);
