//! The benchmark proper: load scenes, extract their triangles, build an
//! Embree scene and a triangles-only wavetrace scene from the same list,
//! make the rays, check the hits agree, and time the four traversals.

use crate::embree;
use clap::Parser;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use wavetrace::frame::stats::RayKind;
use wavetrace::geometry::RayHit8;
use wavetrace::geometry::{Ray, Shape, Triangle};
use wavetrace::math::lanes::{mask_first, Real, F8, LANES};
use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{cross, dot, normalize, Vec3, Vec3x8, V3};
use wavetrace::reference::Traverser;
use wavetrace::render::RenderOptions;
use wavetrace::scene::obj::{load_mesh, MeshMaterial, MeshTransform};
use wavetrace::scene::{Camera, Falloff, Light, Material, SceneBuilder};
use wavetrace::transport::camera::PrimaryRays;
use wavetrace::wavefront::packet64::{Traverser64, GROUPS};
use wavetrace::wavefront::traverse::{RayBlock, TraversalCounters, Traverser8};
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
    /// Order of the primary 4×2 packets: `tiles` (8×8 pixel tiles in
    /// row-major order, the packets of a tile in turn, so that 2 and 8
    /// consecutive packets make the 8×2 and 8×8 blocks of `rtcIntersect16`
    /// and of wavetrace's 64-ray packets) or `rows` (row-major over the
    /// image, the order before issue 13).
    #[arg(long, default_value = "tiles")]
    packet_order: String,
    /// Also write the results as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Without Embree, say so and exit 0 instead of failing (this build has
    /// Embree, so the flag changes nothing here).
    #[arg(long = "skip-if-missing")]
    skip_if_missing: bool,
}

/// Up to eight rays, structure of arrays.
#[derive(Clone, Copy, Default)]
struct Packet {
    o: [[f32; LANES]; 3],
    d: [[f32; LANES]; 3],
    /// Each ray's `t_max` (∞ but for shadow rays).
    tmax: [f32; LANES],
    n: usize,
}

impl Packet {
    fn push(&mut self, o: Vec3, d: Vec3) {
        self.push_t(o, d, f32::INFINITY);
    }
    fn push_t(&mut self, o: Vec3, d: Vec3, tmax: f32) {
        let i = self.n;
        self.tmax[i] = tmax;
        for (k, (a, b)) in o.to_array().into_iter().zip(d.to_array()).enumerate() {
            self.o[k][i] = a;
            self.d[k][i] = b;
        }
        self.n += 1;
    }
    /// The packet's rays set up for single-ray traversal.
    fn block(&self) -> RayBlock {
        let v = |c: &[[f32; LANES]; 3]| V3::new(F8::from(c[0]), F8::from(c[1]), F8::from(c[2]));
        RayBlock::new(v(&self.o), v(&self.d))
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
    /// The scene's lights (for a mesh: one above the camera), for shadow rays.
    lights: Vec<Light>,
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
    let (camera, prims, lights) = if ext == "obj" {
        let mut b = SceneBuilder::new(name.clone());
        load_mesh(path, &MeshTransform::default(), false, &MeshMaterial::Override(Material::default()), &mut b)
            .map_err(|e| e.to_string())?;
        let cam = frame_camera(&b.prims);
        let above = (cam.from - cam.at).scale(0.5) + V3::new(0.0, 1.0, 0.0).scale(length(cam.from - cam.at));
        let light = Light { position: cam.from + above, color: Vec3::ONE, falloff: Falloff::None };
        (cam, b.prims, vec![light])
    } else {
        let s = Scene::load(path).map_err(|e| e.to_string())?;
        (s.camera, s.prims, s.lights)
    };
    let mut ex = Extracted {
        name,
        camera,
        tris: Vec::new(),
        lights,
        from_polygons: 0,
        concave_polygons: 0,
        dropped: BTreeMap::new(),
    };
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
    b.lights = ex.lights.clone();
    let m = b.material(Material::default());
    for t in &ex.tris {
        b.push(Shape::Triangle(Triangle::new(t[0], t[1], t[2], None)), m);
    }
    b.build()
}

/* ---------- rays ---------- */

fn length(v: Vec3) -> f32 {
    dot(v, v).sqrt()
}

/// Primary rays at pixel centres, in 4×2 pixel packets (partial at the
/// edges), in 8×8 pixel tiles (`tiles`) or rows of packets over the image.
fn primary_packets(scene: &Scene, w: u32, h: u32, tiles: bool) -> Vec<Packet> {
    let cam = PrimaryRays::new(scene.camera.frame(), w, h, 1, 0);
    let mut out = Vec::new();
    let mut starts = Vec::new();
    if tiles {
        for ty in (0..h).step_by(8) {
            for tx in (0..w).step_by(8) {
                for by in (ty..(ty + 8).min(h)).step_by(2) {
                    for bx in (tx..(tx + 8).min(w)).step_by(4) {
                        starts.push((bx, by));
                    }
                }
            }
        }
    } else {
        for by in (0..h).step_by(2) {
            for bx in (0..w).step_by(4) {
                starts.push((bx, by));
            }
        }
    }
    for (bx, by) in starts {
        {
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

/// The intersection context Embree's users pass for coherent (primary,
/// shadow) or incoherent (secondary, random) rays.
fn context(coherent: bool) -> embree::RTCIntersectContext {
    embree::RTCIntersectContext::new(if coherent {
        embree::RTC_INTERSECT_CONTEXT_FLAG_COHERENT
    } else {
        embree::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT
    })
}

// Out of line, so a profile names each kernel's loop.
#[inline(never)]
fn run_embree1(sc: &embree::Scene, packets: &[Packet], coherent: bool, out: &mut [H]) {
    let mut ctx = context(coherent);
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

#[inline(never)]
fn run_embree8(sc: &embree::Scene, packets: &[Packet], coherent: bool, out: &mut [H]) {
    let mut ctx = context(coherent);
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

/// `rtcIntersect16` on two consecutive 4×2 packets at a time (an 8×2 pixel
/// block in tile order).
#[inline(never)]
fn run_embree16(sc: &embree::Scene, packets: &[Packet], coherent: bool, out: &mut [H]) {
    let mut ctx = context(coherent);
    let mut rh = embree::RTCRayHit16::default();
    for (ci, pair) in packets.chunks(2).enumerate() {
        let mut valid = embree::Valid16([0; 16]);
        for (h, p) in pair.iter().enumerate() {
            for l in 0..LANES {
                let k = h * LANES + l;
                valid.0[k] = if l < p.n { -1 } else { 0 };
                rh.ray.org_x[k] = p.o[0][l];
                rh.ray.org_y[k] = p.o[1][l];
                rh.ray.org_z[k] = p.o[2][l];
                rh.ray.dir_x[k] = p.d[0][l];
                rh.ray.dir_y[k] = p.d[1][l];
                rh.ray.dir_z[k] = p.d[2][l];
            }
        }
        rh.ray.tnear = [0.0; 16];
        rh.ray.time = [0.0; 16];
        rh.ray.tfar = [f32::INFINITY; 16];
        rh.ray.mask = [u32::MAX; 16];
        rh.ray.id = [0; 16];
        rh.ray.flags = [0; 16];
        rh.hit.geom_id = [embree::RTC_INVALID_GEOMETRY_ID; 16];
        rh.hit.inst_id = [[embree::RTC_INVALID_GEOMETRY_ID; 16]];
        sc.intersect16(&valid, &mut ctx, &mut rh);
        for (h, p) in pair.iter().enumerate() {
            for l in 0..p.n {
                let k = h * LANES + l;
                out[(2 * ci + h) * LANES + l] = if rh.hit.geom_id[k] == embree::RTC_INVALID_GEOMETRY_ID {
                    MISS
                } else {
                    H { prim: rh.hit.prim_id[k], t: rh.ray.tfar[k] }
                };
            }
        }
    }
}

/// The lane form of up to eight packets, written into arrays reused from
/// packet to packet, as the wavefront engine's intersect stage fills its
/// own (`wavefront::intersect`). Returning fresh arrays by value copied
/// them, about 4 KB, twice per packet (PERF.md §26).
struct Lanes {
    r: [Ray<F8>; GROUPS],
    act: [F8; GROUPS],
    tmax: [F8; GROUPS],
}

impl Lanes {
    fn new() -> Self {
        let zero = Ray::new(V3::new(F8::ZERO, F8::ZERO, F8::ZERO), V3::new(F8::ONE, F8::ONE, F8::ONE));
        Lanes { r: [zero; GROUPS], act: [F8::ZERO; GROUPS], tmax: [F8::ZERO; GROUPS] }
    }

    /// Load `group` (at most [`GROUPS`] packets) into the first `group.len()` slots.
    #[inline(always)]
    fn load(&mut self, group: &[Packet]) {
        for (g, p) in group.iter().enumerate() {
            let o: Vec3x8 = V3::new(F8::from(p.o[0]), F8::from(p.o[1]), F8::from(p.o[2]));
            let d: Vec3x8 = V3::new(F8::from(p.d[0]), F8::from(p.d[1]), F8::from(p.d[2]));
            self.r[g] = Ray::new(o, d);
            self.act[g] = mask_first(p.n);
            self.tmax[g] = F8::from(p.tmax);
        }
    }
}

/// wavetrace's large packets: eight consecutive 4×2 packets (an 8×8 pixel
/// tile in tile order) per `intersect64`.
#[inline(never)]
fn run_wavetrace64(tr: &Traverser64, packets: &[Packet], out: &mut [H], ctr: &mut TraversalCounters) {
    let miss = RayHit8::miss(F8::ZERO);
    let mut best = [miss; GROUPS];
    let mut x = Lanes::new();
    for (ci, group) in packets.chunks(GROUPS).enumerate() {
        let n = group.len();
        x.load(group);
        tr.intersect64(&x.r[..n], &x.tmax[..n], &x.act[..n], &mut best[..n], ctr);
        for (g, p) in group.iter().enumerate() {
            let (prim, t) = (best[g].prim.to_array(), best[g].t.to_array());
            for l in 0..p.n {
                out[(ci * GROUPS + g) * LANES + l] =
                    if prim[l] < 0 { MISS } else { H { prim: prim[l] as u32, t: t[l] } };
            }
        }
    }
}

#[inline(never)]
fn run_wavetrace1(tr: &Traverser, packets: &[Packet], out: &mut [H]) {
    for (pi, p) in packets.iter().enumerate() {
        for l in 0..p.n {
            let (o, d) = p.ray(l);
            let h = tr.intersect1(o, d, f32::INFINITY);
            out[pi * LANES + l] = h.hit().map_or(MISS, |prim| H { prim, t: h.t });
        }
    }
}

/// The wavefront engine's single-ray traversal of its 8-wide BVH (the
/// counterpart of `rtcIntersect1` on Embree's BVH8).
#[inline(never)]
fn run_wavetrace_wide1(tr: &Traverser8, packets: &[Packet], out: &mut [H], ctr: &mut TraversalCounters) {
    let mut stack = tr.wide_stack();
    for (pi, p) in packets.iter().enumerate() {
        // Set up eight at a time, as the wavefront engine does.
        let block = p.block();
        for l in 0..p.n {
            let h = tr.intersect1_lane(&block, l, f32::INFINITY, &mut stack, ctr);
            out[pi * LANES + l] = h.hit().map_or(MISS, |prim| H { prim, t: h.t });
        }
    }
}

#[inline(never)]
fn run_wavetrace8(tr: &Traverser8, packets: &[Packet], out: &mut [H], ctr: &mut TraversalCounters) {
    let inf = F8::splat(f32::INFINITY);
    for (pi, p) in packets.iter().enumerate() {
        let o: Vec3x8 = V3::new(F8::from(p.o[0]), F8::from(p.o[1]), F8::from(p.o[2]));
        let d: Vec3x8 = V3::new(F8::from(p.d[0]), F8::from(p.d[1]), F8::from(p.d[2]));
        let h = tr.intersect8(o, d, inf, mask_first(p.n), ctr);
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

/// Median seconds per pass of each of `N` traversals (`go(e, res)` runs
/// traversal `e` once and returns its seconds): a warm-up pass of each,
/// whose answers land in `res` and which sets how many passes make one
/// timed run of at least `min_run_s`, then `runs` timed runs interleaved
/// run by run, so drift on a shared machine touches all alike.
fn interleaved<R, const N: usize>(
    runs: usize,
    min_run_s: f64,
    res: &mut R,
    mut go: impl FnMut(usize, &mut R) -> f64,
) -> [f64; N] {
    let mut reps = [1usize; N];
    for (e, r) in reps.iter_mut().enumerate() {
        let t = go(e, res);
        *r = ((min_run_s / t.max(1e-9)).ceil() as usize).clamp(1, 10_000);
    }
    let mut times: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
    for _ in 0..runs {
        for e in 0..N {
            let t: f64 = (0..reps[e]).map(|_| go(e, res)).sum();
            times[e].push(t / reps[e] as f64);
        }
    }
    std::array::from_fn(|e| median(times[e].clone()))
}

struct KindResult {
    kind: &'static str,
    rays: usize,
    /// Mrays/s: embree1, embree8, wavetrace1, wavetrace8, wavetrace wide1,
    /// embree16, wavetrace64.
    mrays: [f64; 7],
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
    w64: &Traverser64,
    runs: usize,
    min_run_s: f64,
) -> (KindResult, Vec<H>) {
    let rays: usize = packets.iter().map(|p| p.n).sum();
    let len = packets.len() * LANES;
    let mut res: [Vec<H>; 7] = std::array::from_fn(|_| vec![MISS; len]);
    let mut ctr = TraversalCounters::default();
    let go = |e: usize, res: &mut [Vec<H>; 7]| {
        let t0 = Instant::now();
        match e {
            0 => run_embree1(es, packets, coherent, &mut res[0]),
            1 => run_embree8(es, packets, coherent, &mut res[1]),
            2 => run_wavetrace1(w1, packets, &mut res[2]),
            3 => run_wavetrace8(w8, packets, &mut res[3], &mut ctr),
            4 => run_wavetrace_wide1(w8, packets, &mut res[4], &mut ctr),
            5 => run_embree16(es, packets, coherent, &mut res[5]),
            _ => run_wavetrace64(w64, packets, &mut res[6], &mut ctr),
        }
        t0.elapsed().as_secs_f64()
    };
    let secs: [f64; 7] = interleaved(runs, min_run_s, &mut res, go);
    let mrays = std::array::from_fn(|e| rays as f64 / secs[e].max(1e-12) / 1e6);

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
            if !agree(res[1][i], a) || !agree(res[5][i], a) {
                e8 += 1;
            }
            for w in [res[3][i], res[4][i], res[6][i]] {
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
    let [_, _, w1hits, _, _, _, _] = res;
    (r, w1hits)
}

/* ---------- shadow rays: any hit ---------- */

/// The shadow rays the wavefront engine casts at `w × h` (default options,
/// one sample: with the triangles' white diffuse material, the shadow rays
/// of the primary hits), in its queue order, packed densely.
fn shadow_packets(scene: &Scene, w: u32, h: u32) -> Vec<Packet> {
    let mut opts = RenderOptions::at_size(w, h);
    opts.threads = 1;
    let rays = wavetrace::wavefront::capture_rays(scene, &opts);
    let mut out = Vec::new();
    let mut p = Packet::default();
    for r in rays.iter().filter(|r| r.kind == RayKind::Shadow) {
        p.push_t(r.o, r.d, r.t_max);
        if p.n == LANES {
            out.push(p);
            p = Packet::default();
        }
    }
    if p.n > 0 {
        out.push(p);
    }
    out
}

/// `rtcOccluded8` per packet (context flag COHERENT): `true` where blocked.
#[inline(never)]
fn run_embree_occ8(sc: &embree::Scene, packets: &[Packet], out: &mut [bool]) {
    let mut ctx = embree::RTCIntersectContext::new(embree::RTC_INTERSECT_CONTEXT_FLAG_COHERENT);
    let mut ray = embree::RTCRay8::default();
    for (pi, p) in packets.iter().enumerate() {
        let mut valid = embree::Valid8([0; 8]);
        for (l, v) in valid.0.iter_mut().enumerate() {
            *v = if l < p.n { -1 } else { 0 };
        }
        ray.org_x = p.o[0];
        ray.org_y = p.o[1];
        ray.org_z = p.o[2];
        ray.dir_x = p.d[0];
        ray.dir_y = p.d[1];
        ray.dir_z = p.d[2];
        ray.tnear = [0.0; 8];
        ray.time = [0.0; 8];
        ray.tfar = p.tmax;
        ray.mask = [u32::MAX; 8];
        ray.id = [0; 8];
        ray.flags = [0; 8];
        sc.occluded8(&valid, &mut ctx, &mut ray);
        for l in 0..p.n {
            out[pi * LANES + l] = ray.tfar[l] == f32::NEG_INFINITY;
        }
    }
}

#[inline(never)]
fn run_wavetrace_occ8(tr: &Traverser8, packets: &[Packet], out: &mut [bool], ctr: &mut TraversalCounters) {
    for (pi, p) in packets.iter().enumerate() {
        let o: Vec3x8 = V3::new(F8::from(p.o[0]), F8::from(p.o[1]), F8::from(p.o[2]));
        let d: Vec3x8 = V3::new(F8::from(p.d[0]), F8::from(p.d[1]), F8::from(p.d[2]));
        let b = tr.occluded8(o, d, F8::from(p.tmax), mask_first(p.n), ctr);
        for l in 0..p.n {
            out[pi * LANES + l] = wavetrace::math::lanes::mask_lane(b, l);
        }
    }
}

#[inline(never)]
fn run_wavetrace_occ64(tr: &Traverser64, packets: &[Packet], out: &mut [bool], ctr: &mut TraversalCounters) {
    let mut blocked = [F8::ZERO; GROUPS];
    let mut x = Lanes::new();
    for (ci, group) in packets.chunks(GROUPS).enumerate() {
        let n = group.len();
        x.load(group);
        tr.occluded64(&x.r[..n], &x.tmax[..n], &x.act[..n], &mut blocked[..n], ctr);
        for (g, p) in group.iter().enumerate() {
            for l in 0..p.n {
                out[(ci * GROUPS + g) * LANES + l] = wavetrace::math::lanes::mask_lane(blocked[g], l);
            }
        }
    }
}

#[inline(never)]
fn run_wavetrace_occ_wide1(tr: &Traverser8, packets: &[Packet], out: &mut [bool], ctr: &mut TraversalCounters) {
    let mut stack = tr.wide_stack();
    for (pi, p) in packets.iter().enumerate() {
        let block = p.block();
        for l in 0..p.n {
            out[pi * LANES + l] = tr.occluded1_lane(&block, l, p.tmax[l], &mut stack, ctr);
        }
    }
}

#[inline(never)]
fn run_wavetrace_any1(tr: &Traverser, packets: &[Packet], out: &mut [bool]) {
    for (pi, p) in packets.iter().enumerate() {
        for l in 0..p.n {
            let (o, d) = p.ray(l);
            out[pi * LANES + l] = tr.occluded1(o, d, p.tmax[l]);
        }
    }
}

struct ShadowResult {
    rays: usize,
    /// Mrays/s: embree occluded8, wavetrace occluded1 (reference), occluded8
    /// (binary-tree packets), Traverser8::occluded1 (wide single), occluded64.
    mrays: [f64; 5],
    /// Rays where Embree and the reference disagree.
    disagree: usize,
    /// Rays where a wavefront kernel differs from the reference (promised 0).
    wavetrace_diff: usize,
    blocked_fraction: f64,
}

#[allow(clippy::too_many_arguments)]
fn measure_shadow(
    packets: &[Packet],
    es: &embree::Scene,
    w1: &Traverser,
    w8: &Traverser8,
    w64: &Traverser64,
    runs: usize,
    min_run_s: f64,
) -> ShadowResult {
    let rays: usize = packets.iter().map(|p| p.n).sum();
    let len = packets.len() * LANES;
    let mut res: [Vec<bool>; 5] = std::array::from_fn(|_| vec![false; len]);
    let mut ctr = TraversalCounters::default();
    let go = |e: usize, res: &mut [Vec<bool>; 5]| {
        let t0 = Instant::now();
        match e {
            0 => run_embree_occ8(es, packets, &mut res[0]),
            1 => run_wavetrace_any1(w1, packets, &mut res[1]),
            2 => run_wavetrace_occ8(w8, packets, &mut res[2], &mut ctr),
            3 => run_wavetrace_occ_wide1(w8, packets, &mut res[3], &mut ctr),
            _ => run_wavetrace_occ64(w64, packets, &mut res[4], &mut ctr),
        }
        t0.elapsed().as_secs_f64()
    };
    let secs: [f64; 5] = interleaved(runs, min_run_s, &mut res, go);
    let mrays = std::array::from_fn(|e| rays as f64 / secs[e].max(1e-12) / 1e6);
    let (mut disagree, mut wdiff, mut blocked) = (0, 0, 0);
    for (pi, p) in packets.iter().enumerate() {
        for l in 0..p.n {
            let i = pi * LANES + l;
            disagree += (res[0][i] != res[1][i]) as usize;
            wdiff += (2..5).filter(|&e| res[e][i] != res[1][i]).count();
            blocked += res[1][i] as usize;
        }
    }
    ShadowResult {
        rays,
        mrays,
        disagree,
        wavetrace_diff: wdiff,
        blocked_fraction: if rays == 0 { 0.0 } else { blocked as f64 / rays as f64 },
    }
}

pub fn main() -> i32 {
    let args = Args::parse();
    let _ = args.skip_if_missing;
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
    let cpu = wavetrace::bench::provenance::cpu_model();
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
    let mut table: Vec<Vec<String>> = Vec::new();
    let mut shadow_table: Vec<Vec<String>> = Vec::new();
    let mut shadow_rows: Vec<Value> = Vec::new();
    let mut shadow_lines: Vec<String> = Vec::new();
    let tiles = match args.packet_order.as_str() {
        "tiles" => true,
        "rows" => false,
        o => {
            eprintln!("error: --packet-order {o}: expected tiles or rows");
            return 2;
        }
    };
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
        let w64 = Traverser64::with_accel(&ws, wavetrace::render::Accel::Bvh);
        let prim = primary_packets(&ws, args.width, args.height, tiles);
        let (rp, hits) = measure("primary", &prim, true, &es, &w1, &w8, &w64, args.runs, min_run_s);
        let (refl, rand) = secondary_packets(&ws, &prim, &hits, args.seed);
        let (rr, _) = measure("reflection", &refl, false, &es, &w1, &w8, &w64, args.runs, min_run_s);
        let (rn, _) = measure("random", &rand, false, &es, &w1, &w8, &w64, args.runs, min_run_s);
        let shadows = shadow_packets(&ws, args.width, args.height);
        let sr = measure_shadow(&shadows, &es, &w1, &w8, &w64, args.runs, min_run_s);
        if sr.wavetrace_diff > 0 {
            eprintln!(
                "warning: {} shadow: wavetrace kernels differ from the reference's occluded1 on {} rays",
                ex.name, sr.wavetrace_diff
            );
        }
        let lit = prim.iter().flat_map(|p| (0..p.n).map(move |l| (p, l))).zip(&hits);
        let shadow_rays = crate::shadow::shadow_rays(
            &ws,
            lit.filter(|(_, h)| h.prim != u32::MAX).map(|((p, l), h)| {
                let (o, d) = p.ray(l);
                (o, d, h.t, h.prim)
            }),
        );
        let (sm, blocked, sdiff, wdiff) = crate::shadow::measure(&shadow_rays, &es, &w8, args.runs, min_run_s);
        shadow_lines.push(format!(
            "| {:10} | {:6} | {:8.1} | {:7.2} | {:7.2} | {:9.2} | {:8.2} | {:10.2} | {:>8} |",
            ex.name,
            shadow_rays.len(),
            100.0 * blocked,
            sm[0],
            sm[1],
            sm[2],
            sm[1] / sm[0],
            sm[2] / sm[0],
            format!("{sdiff}/{wdiff}")
        ));
        rows.push(json!({
            "scene": ex.name,
            "kind": "shadow",
            "rays": shadow_rays.len(),
            "blocked_fraction": blocked,
            "mrays_per_s": { "embree_occluded1": sm[0], "wavetrace_occluded1": sm[1], "wavetrace_occluded1_cached": sm[2] },
            "ratio_occluded1_over_embree": sm[1] / sm[0],
            "ratio_occluded1_cached_over_embree": sm[2] / sm[0],
            "embree_vs_wavetrace_differences": sdiff,
            "occluded1_vs_cached_differences": wdiff,
        }));
        if wdiff > 0 {
            failed = true;
            eprintln!("FAIL: {} shadow: occluded1 and occluded1_cached differ on {wdiff} rays", ex.name);
        }
        shadow_table.push(vec![
            ex.name.clone(),
            sr.rays.to_string(),
            format!("{:.1}", 100.0 * sr.blocked_fraction),
            format!("{:.2}", sr.mrays[0]),
            format!("{:.2}", sr.mrays[1]),
            format!("{:.2}", sr.mrays[2]),
            format!("{:.2}", sr.mrays[3]),
            format!("{:.2}", sr.mrays[4]),
            format!("{:.2}", sr.mrays[2] / sr.mrays[0]),
            format!("{:.2}", sr.mrays[4] / sr.mrays[0]),
            format!("{}/{}", sr.disagree, sr.wavetrace_diff),
        ]);
        shadow_rows.push(json!({
            "scene": ex.name,
            "kind": "shadow",
            "rays": sr.rays,
            "blocked_fraction": sr.blocked_fraction,
            "mrays_per_s": {
                "embree_occluded8": sr.mrays[0],
                "wavetrace_any_hit1": sr.mrays[1],
                "wavetrace_occluded8": sr.mrays[2],
                "wavetrace_occluded_wide1": sr.mrays[3],
                "wavetrace_occluded64": sr.mrays[4],
            },
            "ratio_occluded64_over_embree_occluded8": sr.mrays[4] / sr.mrays[0],
            "embree_vs_wavetrace_differences": sr.disagree,
            "wavetrace_kernel_differences": sr.wavetrace_diff,
        }));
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
            let ratio64 = r.mrays[6] / r.mrays[1];
            let ratio64_16 = r.mrays[6] / r.mrays[5];
            table.push(vec![
                ex.name.clone(),
                ex.tris.len().to_string(),
                r.kind.to_string(),
                r.rays.to_string(),
                format!("{:.2}", r.mrays[0]),
                format!("{:.2}", r.mrays[1]),
                format!("{:.2}", r.mrays[2]),
                format!("{:.2}", r.mrays[3]),
                format!("{:.2}", r.mrays[4]),
                format!("{:.2}", r.mrays[5]),
                format!("{:.2}", r.mrays[6]),
                format!("{ratio8:.2}"),
                format!("{ratio1:.2}"),
                format!("{ratio_w1:.2}"),
                format!("{ratio64:.2}"),
                format!("{ratio64_16:.2}"),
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
                    "embree16": r.mrays[5],
                    "wavetrace64": r.mrays[6],
                },
                "ratio_wavetrace64_over_embree8": ratio64,
                "ratio_wavetrace64_over_embree16": ratio64_16,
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
    print_shadow_table(&shadow_table);
    println!("\nShadow rays, any hit (Mrays/s, one thread): Embree rtcOccluded1, wavetrace Traverser8::occluded1 and occluded1_cached (the previous ray's blocker first)");
    println!("| scene      |   rays | blocked% | embree1 | wt occ1 | wt cached | occ1/em1 | cached/em1 | diff e/w |");
    println!("|------------|--------|----------|---------|---------|-----------|----------|------------|----------|");
    for l in &shadow_lines {
        println!("{l}");
    }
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
            "packet_order": args.packet_order,
            "rows": rows,
            "shadow_rows": shadow_rows,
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

fn print_rows(head: &[&str], rows: &[Vec<String>], left: &[usize]) {
    let mut w: Vec<usize> = head.iter().map(|h| h.len()).collect();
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
                |(i, c)| {
                    if left.contains(&i) {
                        format!("{:<w$}", c, w = w[i])
                    } else {
                        format!("{:>w$}", c, w = w[i])
                    }
                },
            )
            .collect();
        println!("| {} |", s.join(" | "));
    };
    line(head);
    let sep: Vec<String> = w.iter().map(|&n| "-".repeat(n)).collect();
    println!("|-{}-|", sep.join("-|-"));
    for r in rows {
        let cells: Vec<&str> = r.iter().map(|s| s.as_str()).collect();
        line(&cells);
    }
}

fn print_table(rows: &[Vec<String>]) {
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
        "embree16",
        "wt64",
        "wt8/em8",
        "wt1/em1",
        "wide1/em1",
        "wt64/em8",
        "wt64/em16",
        "agree%",
        "diff8 e/w",
    ];
    println!();
    println!("Mrays/s (closest hit, one thread); agree% = Embree rtcIntersect1 vs wavetrace Traverser::intersect1");
    print_rows(&head, rows, &[0, 2]);
    println!("wt wide1: the wavefront engine's single rays over its 8-wide BVH (Traverser8::intersect1_lane, set up eight at a time)");
    println!(
        "embree16: rtcIntersect16 on 8x2 pixel blocks; wt64: wavetrace's intersect64 on 8x8 pixel blocks (packet64)"
    );
    println!("diff8 e/w: rays where Embree rtcIntersect8/16 differs from rtcIntersect1 / wavetrace intersect8, Traverser8::intersect1 or intersect64 from the reference's intersect1 (bits)");
}

fn print_shadow_table(rows: &[Vec<String>]) {
    let head = [
        "scene",
        "shadow rays",
        "blocked%",
        "em occ8",
        "wt any1",
        "wt occ8",
        "wt wide1",
        "wt occ64",
        "occ8/em",
        "occ64/em",
        "diff e/w",
    ];
    println!();
    println!("Mrays/s (any hit, the shadow rays the wavefront engine casts, in its queue order; one thread)");
    print_rows(&head, rows, &[0]);
    println!("em occ8: rtcOccluded8 (COHERENT); wt any1: the reference's occluded1; wt occ8: occluded8 (binary-tree packets);");
    println!("wt wide1: Traverser8::occluded1_lane (set up eight at a time); wt occ64: occluded64 (packet64). diff e/w: Embree vs reference / wavetrace kernels vs reference");
}
