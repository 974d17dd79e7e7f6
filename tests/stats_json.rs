//! The statistics JSON derived with serde from `report::Stats` has exactly
//! the fields and values of the JSON the CLI used to assemble by hand with
//! `json!` (that code is kept below as the reference), for both engines,
//! with and without a BVH, packets and single rays.

use serde_json::{json, Value};
use std::path::Path;
use wavetrace::render::{Accel, Traversal};
use wavetrace::wavefront::{KernelStats, WaveStats};
use wavetrace::{Engine, RenderOptions, RenderResult, Scene, Stats};

/// The hand-written JSON of src/cli/commands.rs before issue 12, verbatim.
fn stats_json_by_hand(
    scene_path: &Path,
    engine: Engine,
    o: &RenderOptions,
    load: f64,
    r: &RenderResult,
    scene: &Scene,
) -> Value {
    let render_s = r.seconds;
    let c = &r.counts;
    let threads = if o.threads == 0 { rayon::current_num_threads() } else { o.threads };
    let win = o.window();
    let bvh = scene.accel(o.accel);
    let mut v = json!({
        "engine": engine.name(),
        "scene": scene_path.display().to_string(),
        "width": win.x1 - win.x0, "height": win.y1 - win.y0,
        "spp": o.spp, "max_depth": o.max_depth, "threads": threads,
        "seconds": { "load": load, "build": r.build_seconds, "render": render_s, "prepare": r.prepare_seconds },
        "rays": {
            "primary": c.primary, "primary_hits": c.primary_hits, "shadow": c.shadow,
            "reflection": c.reflection, "refraction": c.refraction, "total": c.total()
        },
        "mrays_per_second": c.total() as f64 / render_s.max(1e-12) / 1e6,
        "bvh": { "nodes": bvh.nodes.len(), "leaves": bvh.leaf_count(), "depth": bvh.depth(),
                 "unbounded": bvh.unbounded.len(), "build_seconds": bvh.build_seconds,
                 "wide_nodes": bvh.wide.nodes.len(), "wide_depth": bvh.wide.depth },
    });
    if let Some(w) = &r.wave {
        v["wavefront"] = wave_json(w);
    }
    v
}

fn wave_json(w: &WaveStats) -> Value {
    let k = |s: &KernelStats| {
        let lanes = wavetrace::math::lanes::LANES as f64;
        json!({
            "kernel_calls": s.calls,
            "rays": s.rays,
            "mean_rays_per_call": s.rays as f64 / (s.calls.max(1)) as f64,
            "block_occupancy": s.rays as f64 / (s.blocks.max(1) as f64 * lanes),
            "traversal_lane_occupancy": s.work.active_lanes as f64 / (s.work.nodes.max(1) as f64 * lanes),
            "node_visits_per_ray": s.work.active_lanes as f64 / s.rays.max(1) as f64,
            "packet_nodes_per_ray": s.work.nodes as f64 / s.rays.max(1) as f64,
            "packet_prim_tests_per_ray": s.work.prims as f64 / s.rays.max(1) as f64,
            "single_ray_nodes_per_ray": s.work.single_nodes as f64 / s.rays.max(1) as f64,
            "single_ray_prim_tests_per_ray": s.work.single_prims as f64 / s.rays.max(1) as f64,
        })
    };
    let st = &w.stages;
    let per_kind = |rays: u64, secs: f64| if secs > 0.0 { rays as f64 / secs / 1e6 } else { 0.0 };
    json!({
        "primary": k(&w.primary), "reflection": k(&w.reflection),
        "refraction": k(&w.refraction), "shadow": k(&w.shadow),
        "waves": w.waves, "tiles": w.tiles, "queue_bytes_per_worker": w.queue_bytes,
        "traversal": {
            "primary": w.primary_kernel,
            "secondary": w.secondary_kernel,
        },
        "stage_seconds": st,
        "stage_seconds_total": st.total(),
        "kernel_mrays_per_second": {
            "primary": per_kind(w.primary.rays, st.intersect_primary),
            "reflection": per_kind(w.reflection.rays, st.intersect_reflection),
            "refraction": per_kind(w.refraction.rays, st.intersect_refraction),
            "shadow": per_kind(w.shadow.rays, st.shadow),
        },
        "rays_per_depth": w.rays_per_depth,
    })
}

/// Every leaf of `v`, as `path = value`, to show which one differs.
fn leaves(v: &Value, path: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => m.iter().for_each(|(k, x)| leaves(x, format!("{path}.{k}"), out)),
        Value::Array(a) => a.iter().enumerate().for_each(|(i, x)| leaves(x, format!("{path}[{i}]"), out)),
        _ => out.push(format!("{path} = {v}")),
    }
}

#[test]
fn derived_stats_json_equals_the_hand_written_one() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cases = [
        ("scenes/half_mirror_and_glass.toml", Accel::Bvh, Traversal::Auto, 0),
        ("scenes/whitted1980.toml", Accel::None, Traversal::Packet, 2),
        ("data/spd/teapot_s1.nff", Accel::Bvh, Traversal::Ray, 1),
    ];
    let mut compared = 0;
    for (file, accel, traversal, threads) in cases {
        let path = root.join(file);
        let scene = Scene::load(&path).unwrap();
        let mut o = RenderOptions::for_scene(&scene);
        (o.width, o.height, o.spp, o.threads, o.accel, o.traversal) = (40, 30, 2, threads, accel, traversal);
        for engine in [Engine::Recursive, Engine::Wavefront] {
            let r = wavetrace::try_render(&scene, &o, engine).unwrap();
            let derived = serde_json::to_value(Stats::new(&path, engine, &o, 0.125, &r, &scene)).unwrap();
            let by_hand = stats_json_by_hand(&path, engine, &o, 0.125, &r, &scene);
            let (mut a, mut b) = (Vec::new(), Vec::new());
            leaves(&derived, String::new(), &mut a);
            leaves(&by_hand, String::new(), &mut b);
            assert_eq!(a, b, "{file} {engine:?}");
            assert_eq!(derived, by_hand);
            assert_eq!(derived.get("wavefront").is_some(), engine == Engine::Wavefront);
            compared += 1;
        }
    }
    assert_eq!(compared, 6);
}
