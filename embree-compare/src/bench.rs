//! The benchmark proper: load scenes, extract their triangles, build an
//! Embree scene and a triangles-only wavetrace scene from the same list,
//! make the rays, check the hits agree, and time the four traversals.

use crate::embree;
use clap::Parser;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use wavetrace::camera::PrimaryRays;
use wavetrace::geometry::{Shape, Triangle};
use wavetrace::lanes::{mask_first, Real, F8, LANES};
use wavetrace::randscene::Rng;
use wavetrace::reference::Traverser;
use wavetrace::scene::obj::{load_mesh, MeshMaterial, MeshTransform};
use wavetrace::scene::{Camera, Material, SceneBuilder};
use wavetrace::vec::{cross, dot, normalize, Vec3, Vec3x8, V3};
use wavetrace::wavefront::traverse::{TraversalCounters, Traverser8};
use wavetrace::Scene;

#[derive(Parser, Debug)]
#[command(
    name = "embree-compare",
    about = "Time wavetrace's BVH traversal against Embree 3 on the same triangles and rays (one thread)"
)]
struct Args {
    /// Scenes: .nff / .toml (triangles and polygons are used; other primitives
    /// are dropped) or .obj meshes (framed by an automatic camera).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    #[arg(long, default_value_t = 512)]
    width: u32,
    #[arg(long, default_value_t = 512)]
    height: u32,
    /// Timed runs per measurement; the median is reported.
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Each timed run repeats the pass over all rays until it lasts about
    /// this long (ms), so short passes are not at the mercy of one preemption.
    #[arg(long, default_value_t = 100.0)]
    min_run_ms: f64,
    /// Seed of the random-direction rays.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Embree build quality: low, medium or high.
    #[arg(long, default_value = "high")]
    quality: String,
    /// Set RTC_SCENE_FLAG_ROBUST on the Embree scene.
    #[arg(long)]
    robust: bool,
    /// Embree device configuration string (e.g. "verbose=1").
    #[arg(long, default_value = "")]
    embree_config: String,
    /// Fail (exit 1) when Embree and wavetrace agree on fewer hits than this (%).
    #[arg(long, default_value_t = 99.0)]
    min_agreement: f64,
    /// Also write the results as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Up to eight rays, structure of arrays.
#[derive(Clone, Copy, Default)]
struct Packet {
    o: [[f32; LANES]; 3],
    d: [[f32; LANES]; 3],
    n: usize,
}

impl Packet {
    fn push(&mut self, o: Vec3, d: Vec3) {
        let i = self.n;
        for (k, (a, b)) in o.to_array().into_iter().zip(d.to_array()).enumerate() {
            self.o[k][i] = a;
            self.d[k][i] = b;
        }
        self.n += 1;
    }
    fn ray(&self, i: usize) -> (Vec3, Vec3) {
        (V3::new(self.o[0][i], self.o[1][i], self.o[2][i]), V3::new(self.d[0][i], self.d[1][i], self.d[2][i]))
    }
}

/// Pack a ray list into dense packets of eight, in order.
fn pack(rays: &[(Vec3, Vec3)]) -> Vec<Packet> {
    rays.chunks(LANES)
        .map(|c| {
            let mut p = Packet::default();
            for &(o, d) in c {
                p.push(o, d);
            }
            p
        })
        .collect()
}

/// One ray's answer: primitive (`u32::MAX` on a miss) and distance.
#[derive(Clone, Copy, Debug, PartialEq)]
struct H {
    prim: u32,
    t: f32,
}
const MISS: H = H { prim: u32::MAX, t: f32::INFINITY };

/* ---------- scenes and triangles ---------- */

struct Extracted {
    name: String,
    camera: Camera,
    tris: Vec<[Vec3; 3]>,
    from_polygons: usize,
    concave_polygons: usize,
    dropped: BTreeMap<&'static str, usize>,
}

/// A camera for a mesh with no camera of its own: looking at the centre of
/// its box from the +z side, a little to the right and above.
fn frame_camera(prims: &[Shape]) -> Camera {
    let mut b = wavetrace::geometry::Aabb::EMPTY;
    for p in prims {
        if let Some(pb) = p.bounds() {
            b = b.union(&pb);
        }
    }
    let c = b.center();
    let s = b.diagonal();
    let dir = normalize(V3::new(0.35f32, 0.3, 1.0));
    Camera { from: c + dir.scale(1.25 * s), at: c, up: V3::new(0.0, 1.0, 0.0), fov_deg: 40.0 }
}

fn load(path: &Path) -> Result<Extracted, String> {
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene").to_string();
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let (camera, prims) = if ext == "obj" {
        let mut b = SceneBuilder::new(name.clone());
        load_mesh(path, &MeshTransform::default(), false, &MeshMaterial::Override(Material::default()), &mut b)
            .map_err(|e| e.to_string())?;
        (frame_camera(&b.prims), b.prims)
    } else {
        let s = Scene::load(path).map_err(|e| e.to_string())?;
        (s.camera, s.prims)
    };
    let mut ex =
        Extracted { name, camera, tris: Vec::new(), from_polygons: 0, concave_polygons: 0, dropped: BTreeMap::new() };
    for p in &prims {
        match p {
            Shape::Triangle(t) => {
                // v0 and the two edges as stored: the vertices wavetrace tests.
                ex.tris.push(t.vertices());
            }
            Shape::Polygon(poly) => {
                let v = &poly.vertices;
                if v.len() < 3 {
                    continue;
                }
                if is_concave(v) {
                    ex.concave_polygons += 1;
                }
                for i in 1..v.len() - 1 {
                    ex.tris.push([v[0], v[i], v[i + 1]]);
                    ex.from_polygons += 1;
                }
            }
            other => *ex.dropped.entry(other.kind().name()).or_insert(0) += 1,
        }
    }
    Ok(ex)
}

/// A planar polygon is concave when its turns do not all have one sign.
fn is_concave(v: &[Vec3]) -> bool {
    let n = v.len();
    let mut normal = Vec3::ZERO;
    for i in 0..n {
        normal = normal + cross(v[i], v[(i + 1) % n]);
    }
    let mut pos = false;
    let mut neg = false;
    for i in 0..n {
        let a = v[(i + 1) % n] - v[i];
        let b = v[(i + 2) % n] - v[(i + 1) % n];
        let s = dot(cross(a, b), normal);
        pos |= s > 0.0;
        neg |= s < 0.0;
    }
    pos && neg
}

/// The wavetrace side: the same triangles, in the same order (so wavetrace's
/// primitive index equals Embree's primID), and the original camera.
fn wavetrace_scene(ex: &Extracted, w: u32, h: u32) -> Scene {
    let mut b = SceneBuilder::new(format!("{} (triangles)", ex.name));
    b.camera = ex.camera.clone();
    b.width = w;
    b.height = h;
    let m = b.material(Material::default());
    for t in &ex.tris {
        b.push(Shape::Triangle(Triangle::new(t[0], t[1], t[2], None)), m);
    }
    b.build()
}

/* ---------- rays ---------- */

/// Primary rays at pixel centres, in 4×2 pixel packets (partial at the edges).
fn primary_packets(scene: &Scene, w: u32, h: u32) -> Vec<Packet> {
    let cam = PrimaryRays::new(scene.camera.frame(), w, h, 1, 0);
    let mut out = Vec::new();
    for by in (0..h).step_by(2) {
        for bx in (0..w).step_by(4) {
            let mut p = Packet::default();
            for y in by..(by + 2).min(h) {
                for x in bx..(bx + 4).min(w) {
                    let (o, d) = cam.ray(x, y, 0);
                    p.push(o, d);
                }
            }
            out.push(p);
        }
    }
    out
}

/// From each primary hit (wavetrace's reference answer): the mirror
/// reflection `R = D − 2(D·N)N` and one uniformly random direction in the
/// hemisphere of `N`, both from the hit point offset by `1e-4·S` along `N`
/// (N = the triangle's geometric normal, turned to face the incoming ray).
/// Kept in the primary packets' order, then packed densely.
fn secondary_packets(scene: &Scene, primary: &[Packet], hits: &[H], seed: u64) -> (Vec<Packet>, Vec<Packet>) {
    let mut rng = Rng::new(seed);
    let eps = 1e-4 * scene.scene_scale;
    let (mut refl, mut rand) = (Vec::new(), Vec::new());
    for (pi, p) in primary.iter().enumerate() {
        for l in 0..p.n {
            let hit = hits[pi * LANES + l];
            if hit.prim == u32::MAX {
                continue;
            }
            let (o, d) = p.ray(l);
            let Shape::Triangle(tri) = &scene.prims[hit.prim as usize] else { unreachable!() };
            let mut n = tri.ng;
            if dot(n, d) > 0.0 {
                n = n.neg();
            }
            let x = o + d.scale(hit.t) + n.scale(eps);
            let r = normalize(d - n.scale(2.0 * dot(d, n)));
            refl.push((x, r));
            let z = 1.0 - 2.0 * rng.f();
            let phi = std::f32::consts::TAU * rng.f();
            let s = (1.0 - z * z).max_cs(0.0).sqrt();
            let mut q = V3::new(s * phi.cos(), s * phi.sin(), z);
            if dot(q, n) < 0.0 {
                q = q.neg();
            }
            rand.push((x, q));
        }
    }
    (pack(&refl), pack(&rand))
}

/* ---------- the four traversals ---------- */

fn run_embree1(sc: &embree::Scene, packets: &[Packet], coherent: bool, out: &mut [H]) {
    let mut ctx = embree::RTCIntersectContext::new(if coherent {
        embree::RTC_INTERSECT_CONTEXT_FLAG_COHERENT
    } else {
        embree::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT
    });
    for (pi, p) in packets.iter().enumerate() {
        for l in 0..p.n {
            let mut rh = embree::RTCRayHit {
                ray: embree::RTCRay {
                    org_x: p.o[0][l],
                    org_y: p.o[1][l],
                    org_z: p.o[2][l],
                    tnear: 0.0,
                    dir_x: p.d[0][l],
                    dir_y: p.d[1][l],
                    dir_z: p.d[2][l],
                    time: 0.0,
                    tfar: f32::INFINITY,
                    mask: u32::MAX,
                    id: 0,
                    flags: 0,
                },
                hit: embree::RTCHit {
                    geom_id: embree::RTC_INVALID_GEOMETRY_ID,
                    inst_id: [embree::RTC_INVALID_GEOMETRY_ID],
                    ..Default::default()
                },
            };
            sc.intersect1(&mut ctx, &mut rh);
            out[pi * LANES + l] = if rh.hit.geom_id == embree::RTC_INVALID_GEOMETRY_ID {
                MISS
            } else {
                H { prim: rh.hit.prim_id, t: rh.ray.tfar }
            };
        }
    }
}

fn run_embree8(sc: &embree::Scene, packets: &[Packet], coherent: bool, out: &mut [H]) {
    let mut ctx = embree::RTCIntersectContext::new(if coherent {
        embree::RTC_INTERSECT_CONTEXT_FLAG_COHERENT
    } else {
        embree::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT
    });
    let mut rh = embree::RTCRayHit8::default();
    for (pi, p) in packets.iter().enumerate() {
        let mut valid = embree::Valid8([0; 8]);
        for (l, v) in valid.0.iter_mut().enumerate() {
            *v = if l < p.n { -1 } else { 0 };
        }
        rh.ray.org_x = p.o[0];
        rh.ray.org_y = p.o[1];
        rh.ray.org_z = p.o[2];
        rh.ray.dir_x = p.d[0];
        rh.ray.dir_y = p.d[1];
        rh.ray.dir_z = p.d[2];
        rh.ray.tnear = [0.0; 8];
        rh.ray.time = [0.0; 8];
        rh.ray.tfar = [f32::INFINITY; 8];
        rh.ray.mask = [u32::MAX; 8];
        rh.ray.id = [0; 8];
        rh.ray.flags = [0; 8];
        rh.hit.geom_id = [embree::RTC_INVALID_GEOMETRY_ID; 8];
        rh.hit.inst_id = [[embree::RTC_INVALID_GEOMETRY_ID; 8]];
        sc.intersect8(&valid, &mut ctx, &mut rh);
        for l in 0..p.n {
            out[pi * LANES + l] = if rh.hit.geom_id[l] == embree::RTC_INVALID_GEOMETRY_ID {
                MISS
            } else {
                H { prim: rh.hit.prim_id[l], t: rh.ray.tfar[l] }
            };
        }
    }
}

fn run_wavetrace1(tr: &Traverser, packets: &[Packet], out: &mut [H]) {
    for (pi, p) in packets.iter().enumerate() {
        for l in 0..p.n {
            let (o, d) = p.ray(l);
            out[pi * LANES + l] = match tr.closest_hit(o, d, f32::INFINITY) {
                Some(h) => H { prim: h.prim, t: h.t },
                None => MISS,
            };
        }
    }
}

/// The wavefront engine's single-ray traversal of its 8-wide BVH (the
/// counterpart of `rtcIntersect1` on Embree's BVH8).
fn run_wavetrace_wide1(tr: &Traverser8, packets: &[Packet], out: &mut [H], ctr: &mut TraversalCounters) {
    let mut stack = tr.wide_stack();
    for (pi, p) in packets.iter().enumerate() {
        for l in 0..p.n {
            let (o, d) = p.ray(l);
            let h = tr.closest_by_ray(o, d, f32::INFINITY, &mut stack, ctr);
            out[pi * LANES + l] = if h.prim < 0 { MISS } else { H { prim: h.prim as u32, t: h.t } };
        }
    }
}

fn run_wavetrace8(tr: &Traverser8, packets: &[Packet], out: &mut [H], ctr: &mut TraversalCounters) {
    let inf = F8::splat(f32::INFINITY);
    for (pi, p) in packets.iter().enumerate() {
        let o: Vec3x8 = V3::new(F8::from(p.o[0]), F8::from(p.o[1]), F8::from(p.o[2]));
        let d: Vec3x8 = V3::new(F8::from(p.d[0]), F8::from(p.d[1]), F8::from(p.d[2]));
        let h = tr.closest8(o, d, inf, mask_first(p.n), ctr);
        let prim = h.prim.to_array();
        let t = h.t.to_array();
        for l in 0..p.n {
            out[pi * LANES + l] = if prim[l] < 0 { MISS } else { H { prim: prim[l] as u32, t: t[l] } };
        }
    }
}

/* ---------- comparison and timing ---------- */

/// Same answer: both miss, or the same triangle, or the same `t` within
/// 1e-4 relative (a different triangle at the same point: an edge or vertex
/// shared by two triangles, or coplanar overlap).
fn agree(a: H, b: H) -> bool {
    match (a.prim == u32::MAX, b.prim == u32::MAX) {
        (true, true) => true,
        (false, false) => a.prim == b.prim || (a.t - b.t).abs() <= 1e-4 * a.t.abs().max_cs(b.t.abs()),
        _ => false,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

struct KindResult {
    kind: &'static str,
    rays: usize,
    /// Mrays/s: embree1, embree8, wavetrace1, wavetrace8, wavetrace wide1.
    mrays: [f64; 5],
    /// Embree 1-ray vs wavetrace single-ray, % of rays.
    agreement: f64,
    disagree: usize,
    /// Rays where one hits and the other misses.
    hit_miss: usize,
    /// Embree 8-wide answers that differ from Embree 1-ray (not `agree`).
    embree8_vs_1: usize,
    /// wavetrace 8-wide (packets, or single rays over the wide BVH) answers
    /// not bit-identical to its reference single-ray ones.
    wavetrace8_vs_1: usize,
    hit_fraction: f64,
}

#[allow(clippy::too_many_arguments)]
fn measure(
    kind: &'static str,
    packets: &[Packet],
    coherent: bool,
    es: &embree::Scene,
    w1: &Traverser,
    w8: &Traverser8,
    runs: usize,
    min_run_s: f64,
) -> (KindResult, Vec<H>) {
    let rays: usize = packets.iter().map(|p| p.n).sum();
    let len = packets.len() * LANES;
    let mut res: [Vec<H>; 5] = std::array::from_fn(|_| vec![MISS; len]);
    let mut ctr = TraversalCounters::default();
    let mut go = |e: usize, res: &mut [Vec<H>; 5]| {
        let t0 = Instant::now();
        match e {
            0 => run_embree1(es, packets, coherent, &mut res[0]),
            1 => run_embree8(es, packets, coherent, &mut res[1]),
            2 => run_wavetrace1(w1, packets, &mut res[2]),
            3 => run_wavetrace8(w8, packets, &mut res[3], &mut ctr),
            _ => run_wavetrace_wide1(w8, packets, &mut res[4], &mut ctr),
        }
        t0.elapsed().as_secs_f64()
    };
    /* a warm-up pass of each, whose answers are compared; it also sets how
    many passes make one timed run */
    let mut reps = [1usize; 5];
    for (e, r) in reps.iter_mut().enumerate() {
        let t = go(e, &mut res);
        *r = ((min_run_s / t.max(1e-9)).ceil() as usize).clamp(1, 10_000);
    }
    let mut times: [Vec<f64>; 5] = Default::default();
    for _ in 0..runs {
        // interleaved, so drift on a shared machine touches all five alike
        for e in 0..5 {
            let t: f64 = (0..reps[e]).map(|_| go(e, &mut res)).sum();
            times[e].push(t / reps[e] as f64);
        }
    }
    let mrays = std::array::from_fn(|e| rays as f64 / median(times[e].clone()).max(1e-12) / 1e6);

    let (mut disagree, mut hit_miss, mut e8, mut w8d, mut hits) = (0, 0, 0, 0, 0);
    for (pi, p) in packets.iter().enumerate() {
        for l in 0..p.n {
            let i = pi * LANES + l;
            let (a, b) = (res[0][i], res[2][i]);
            if !agree(a, b) {
                disagree += 1;
                if (a.prim == u32::MAX) != (b.prim == u32::MAX) {
                    hit_miss += 1;
                }
            }
            if !agree(res[1][i], a) {
                e8 += 1;
            }
            for w in [res[3][i], res[4][i]] {
                if w.prim != b.prim || w.t.to_bits() != b.t.to_bits() {
                    w8d += 1;
                }
            }
            if b.prim != u32::MAX {
                hits += 1;
            }
        }
    }
    let pct = |n: usize| if rays == 0 { 100.0 } else { 100.0 * (rays - n) as f64 / rays as f64 };
    let r = KindResult {
        kind,
        rays,
        mrays,
        agreement: pct(disagree),
        disagree,
        hit_miss,
        embree8_vs_1: e8,
        wavetrace8_vs_1: w8d,
        hit_fraction: if rays == 0 { 0.0 } else { hits as f64 / rays as f64 },
    };
    let [_, _, w1hits, _, _] = res;
    (r, w1hits)
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

pub fn main() -> i32 {
    let args = Args::parse();
    let quality = match args.quality.as_str() {
        "low" => embree::RTC_BUILD_QUALITY_LOW,
        "medium" => embree::RTC_BUILD_QUALITY_MEDIUM,
        "high" => embree::RTC_BUILD_QUALITY_HIGH,
        q => {
            eprintln!("error: --quality {q}: expected low, medium or high");
            return 2;
        }
    };
    if args.width == 0 || args.height == 0 || args.runs == 0 {
        eprintln!("error: --width, --height and --runs must be positive");
        return 2;
    }
    let min_run_s = args.min_run_ms.max(0.0) / 1e3;
    let flags = if args.robust { embree::RTC_SCENE_FLAG_ROBUST } else { embree::RTC_SCENE_FLAG_NONE };
    let device = match embree::Device::new(&args.embree_config) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return 1;
        }
    };
    let version = device.version();
    let native8 = device.property(embree::RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED) != 0;
    let culling = device.property(embree::RTC_DEVICE_PROPERTY_BACKFACE_CULLING_ENABLED) != 0;
    let tasking = embree::tasking_name(device.property(embree::RTC_DEVICE_PROPERTY_TASKING_SYSTEM));
    let cpu = cpu_model();
    println!(
        "Embree {version} (native ray8: {native8}, backface culling: {culling}, tasking: {tasking}), build quality {}{}; \
         CPU {cpu}; {}x{}, median of {} runs (each >= {} ms), one thread",
        args.quality,
        if args.robust { ", robust" } else { "" },
        args.width,
        args.height,
        args.runs,
        args.min_run_ms
    );

    let mut rows: Vec<Value> = Vec::new();
    let mut table: Vec<[String; 14]> = Vec::new();
    let mut failed = false;
    for path in &args.scenes {
        let ex = match load(path) {
            Ok(e) => e,
            Err(e) => {
                eprintln!("error: {}: {e}", path.display());
                return 1;
            }
        };
        if ex.tris.is_empty() {
            eprintln!("warning: {}: no triangles or polygons; skipped", path.display());
            continue;
        }
        let ws = wavetrace_scene(&ex, args.width, args.height);
        let t0 = Instant::now();
        let _ = ws.bvh();
        let w_build = t0.elapsed().as_secs_f64() * 1e3;
        let tri_arrays: Vec<[[f32; 3]; 3]> =
            ex.tris.iter().map(|t| [t[0].to_array(), t[1].to_array(), t[2].to_array()]).collect();
        let t0 = Instant::now();
        let es = match embree::Scene::triangles(&device, &tri_arrays, quality, flags) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {}: {e}", path.display());
                return 1;
            }
        };
        let e_build = t0.elapsed().as_secs_f64() * 1e3;
        let dropped: Vec<String> = ex.dropped.iter().map(|(k, n)| format!("{n} {k}")).collect();
        println!(
            "{}: {} triangles ({} from polygons{}{}); build: Embree {:.1} ms, wavetrace BVH {:.1} ms",
            ex.name,
            ex.tris.len(),
            ex.from_polygons,
            if ex.concave_polygons > 0 {
                format!(", {} concave polygons fanned: both engines trace the same fans", ex.concave_polygons)
            } else {
                String::new()
            },
            if dropped.is_empty() { String::new() } else { format!("; dropped {}", dropped.join(", ")) },
            e_build,
            w_build
        );

        let w1 = Traverser::new(&ws);
        let w8 = Traverser8::new(&ws);
        let prim = primary_packets(&ws, args.width, args.height);
        let (rp, hits) = measure("primary", &prim, true, &es, &w1, &w8, args.runs, min_run_s);
        let (refl, rand) = secondary_packets(&ws, &prim, &hits, args.seed);
        let (rr, _) = measure("reflection", &refl, false, &es, &w1, &w8, args.runs, min_run_s);
        let (rn, _) = measure("random", &rand, false, &es, &w1, &w8, args.runs, min_run_s);
        for r in [rp, rr, rn] {
            if r.rays > 0 && r.agreement < args.min_agreement {
                failed = true;
                eprintln!(
                    "FAIL: {} {}: Embree and wavetrace agree on {:.3}% of rays (< {}%)",
                    ex.name, r.kind, r.agreement, args.min_agreement
                );
            }
            if r.wavetrace8_vs_1 > 0 {
                eprintln!(
                    "warning: {} {}: wavetrace 8-wide differs from single-ray on {} rays",
                    ex.name, r.kind, r.wavetrace8_vs_1
                );
            }
            let ratio8 = r.mrays[3] / r.mrays[1];
            let ratio1 = r.mrays[2] / r.mrays[0];
            let ratio_w1 = r.mrays[4] / r.mrays[0];
            table.push([
                ex.name.clone(),
                ex.tris.len().to_string(),
                r.kind.to_string(),
                r.rays.to_string(),
                format!("{:.2}", r.mrays[0]),
                format!("{:.2}", r.mrays[1]),
                format!("{:.2}", r.mrays[2]),
                format!("{:.2}", r.mrays[3]),
                format!("{:.2}", r.mrays[4]),
                format!("{ratio8:.2}"),
                format!("{ratio1:.2}"),
                format!("{ratio_w1:.2}"),
                format!("{:.3}", r.agreement),
                format!("{}/{}", r.embree8_vs_1, r.wavetrace8_vs_1),
            ]);
            rows.push(json!({
                "scene": ex.name,
                "path": path.display().to_string(),
                "triangles": ex.tris.len(),
                "triangles_from_polygons": ex.from_polygons,
                "concave_polygons": ex.concave_polygons,
                "dropped": ex.dropped,
                "embree_build_ms": e_build,
                "wavetrace_bvh_build_ms": w_build,
                "kind": r.kind,
                "rays": r.rays,
                "hit_fraction": r.hit_fraction,
                "mrays_per_s": {
                    "embree1": r.mrays[0],
                    "embree8": r.mrays[1],
                    "wavetrace1": r.mrays[2],
                    "wavetrace8": r.mrays[3],
                    "wavetrace_wide1": r.mrays[4],
                },
                "ratio_wavetrace8_over_embree8": ratio8,
                "ratio_wavetrace1_over_embree1": ratio1,
                "ratio_wavetrace_wide1_over_embree1": ratio_w1,
                "agreement_pct": r.agreement,
                "disagreeing_rays": r.disagree,
                "hit_vs_miss_rays": r.hit_miss,
                "embree8_vs_embree1_differences": r.embree8_vs_1,
                "wavetrace8_vs_wavetrace1_differences": r.wavetrace8_vs_1,
            }));
        }
    }

    print_table(&table);
    if let Some(p) = &args.json {
        let doc = json!({
            "embree_version": version,
            "embree_native_ray8": native8,
            "embree_backface_culling": culling,
            "embree_build_quality": args.quality,
            "embree_robust": args.robust,
            "cpu": cpu,
            "threads": 1,
            "width": args.width,
            "height": args.height,
            "runs": args.runs,
            "min_run_ms": args.min_run_ms,
            "statistic": "median",
            "seed": args.seed,
            "rows": rows,
        });
        if let Err(e) = std::fs::write(p, serde_json::to_string_pretty(&doc).unwrap() + "\n") {
            eprintln!("error: cannot write {}: {e}", p.display());
            return 1;
        }
        println!("wrote {}", p.display());
    }
    if failed {
        1
    } else {
        0
    }
}

fn print_table(rows: &[[String; 14]]) {
    let head = [
        "scene",
        "triangles",
        "kind",
        "rays",
        "embree1",
        "embree8",
        "wavetrace1",
        "wavetrace8",
        "wt wide1",
        "wt8/em8",
        "wt1/em1",
        "wide1/em1",
        "agree%",
        "diff8 e/w",
    ];
    let mut w: [usize; 14] = std::array::from_fn(|i| head[i].len());
    for r in rows {
        for (i, c) in r.iter().enumerate() {
            w[i] = w[i].max(c.len());
        }
    }
    let line = |cells: &[&str]| {
        let s: Vec<String> = cells
            .iter()
            .enumerate()
            .map(
                |(i, c)| if i == 0 || i == 2 { format!("{:<w$}", c, w = w[i]) } else { format!("{:>w$}", c, w = w[i]) },
            )
            .collect();
        println!("| {} |", s.join(" | "));
    };
    println!();
    println!("Mrays/s (closest hit, one thread); agree% = Embree rtcIntersect1 vs wavetrace Traverser::closest_hit");
    line(&head);
    let sep: Vec<String> = w.iter().map(|&n| "-".repeat(n)).collect();
    println!("|-{}-|", sep.join("-|-"));
    for r in rows {
        let cells: Vec<&str> = r.iter().map(|s| s.as_str()).collect();
        line(&cells);
    }
    println!("wt wide1: the wavefront engine's single rays over its 8-wide BVH (closest_by_ray)");
    println!("diff8 e/w: rays where Embree rtcIntersect8 differs from rtcIntersect1 / wavetrace closest8 or closest_by_ray from closest_hit (bits)");
}
