//! Inputs the fuzz targets of `fuzz/` found, kept so that what they broke
//! stays fixed. Each file of `tests/fuzz_inputs/<target>/` is replayed the way
//! its target ran it (fuzz/README.md says how each target reads its input):
//!
//! - `nff_parse`, `toml_parse`: parsing gives `Ok` or an `Err`, never a panic;
//! - `obj_load`: the bytes as `x.obj` (and, after a 0x00 byte, `x.mtl`), placed
//!   by a TOML scene as a mesh, load or fail, never panic;
//! - `render_compare`: the NFF, if it loads, rendered 8×8 by both engines
//!   (depth `1 + last byte % 6`, one thread) gives the same bits and ray
//!   counts, and finite pixels.
//!
//! Adding a file to a folder adds it to its test. Inputs in
//! `tests/fuzz_inputs/open/<target>/` reproduce bugs not yet fixed: their
//! tests are `#[ignore]`d (`cargo test --release --test fuzz_regressions --
//! --ignored` runs them) and fail until the bug is fixed; then move the file
//! up into `tests/fuzz_inputs/<target>/`.

use std::path::{Path, PathBuf};
use wavetrace::geometry::Ray;
use wavetrace::render::Traversal;
use wavetrace::scene::{format, nff};
use wavetrace::{render, Engine, RenderOptions};

fn inputs(dir: &str) -> Vec<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_inputs").join(dir);
    let mut v: Vec<PathBuf> = match std::fs::read_dir(&d) {
        Ok(rd) => rd.map(|e| e.unwrap().path()).filter(|p| p.is_file()).collect(),
        Err(_) => Vec::new(),
    };
    v.sort();
    v
}

fn text_of(path: &Path) -> String {
    String::from_utf8_lossy(&std::fs::read(path).unwrap()).into_owned()
}

/// Lines as the parsers count them.
fn line_count(text: &str) -> usize {
    text.bytes().filter(|&b| b == b'\n').count() + 1
}

fn nff_case(path: &Path) {
    let text = text_of(path);
    if let Err(e) = nff::parse(&text, Path::new("fuzz.nff")) {
        if let Some(l) = e.line {
            assert!((1..=line_count(&text)).contains(&l), "{}: error line {l} outside the file: {e}", path.display());
        }
    }
}

fn toml_case(path: &Path) {
    let text = text_of(path);
    if let Err(e) = format::parse(&text, Path::new("fuzz.toml")) {
        if let Some(l) = e.line {
            assert!((1..=line_count(&text)).contains(&l), "{}: error line {l} outside the file: {e}", path.display());
        }
    }
}

const OBJ_SCENE: &str = r#"
[camera]
from = [0, 0, 5]
at = [0, 0, 0]
fov = 40
width = 8
height = 8

[[light]]
position = [5, 5, 5]

[materials.red]
preset = "diffuse"
color = [0.8, 0.1, 0.1]
"#;

fn obj_case(path: &Path) {
    let data = std::fs::read(path).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], Some(&data[i + 1..])),
        None => (&data[..], None),
    };
    std::fs::write(dir.path().join("x.obj"), obj).unwrap();
    if let Some(m) = mtl {
        std::fs::write(dir.path().join("x.mtl"), m).unwrap();
    }
    let material = if mtl.is_none() { "material = \"red\"\n" } else { "" };
    for smooth in [false, true] {
        let text = format!("{OBJ_SCENE}\n[[object]]\ntype = \"mesh\"\nfile = \"x.obj\"\nsmooth = {smooth}\n{material}");
        if let Ok(scene) = format::parse(&text, &dir.path().join("scene.toml")) {
            let _ = scene.bvh();
        }
    }
}

fn render_case(path: &Path) {
    let data = std::fs::read(path).unwrap();
    let Some(&last) = data.last() else { return };
    let text = String::from_utf8_lossy(&data);
    let Ok(scene) = nff::parse(&text, Path::new("fuzz.nff")) else { return };
    let mut opts = RenderOptions::for_scene(&scene);
    opts.width = 8;
    opts.height = 8;
    opts.threads = 1;
    opts.max_depth = 1 + (last % 6) as u32;
    let r = render(&scene, &opts, Engine::Recursive);
    let name = path.display();
    // Packets, and single rays through the 8-wide BVH.
    for traversal in [Traversal::Packet, Traversal::Ray] {
        opts.traversal = traversal;
        let w = render(&scene, &opts, Engine::Wavefront);
        assert_eq!(r.counts, w.counts, "{name} ({traversal:?}): ray counts differ");
        assert!(
            r.image.bits_equal(&w.image),
            "{name} ({traversal:?}): images differ at {:?}",
            r.image.diff_pixels(&w.image)
        );
    }
    assert_eq!(r.image.first_non_finite(), None, "{name}: non-finite pixel");
}

fn run_all(dir: &str, case: fn(&Path)) {
    for p in inputs(dir) {
        case(&p);
    }
}

#[test]
fn nff_parse_inputs() {
    run_all("nff_parse", nff_case);
}

#[test]
fn toml_parse_inputs() {
    run_all("toml_parse", toml_case);
}

#[test]
fn obj_load_inputs() {
    run_all("obj_load", obj_case);
}

#[test]
fn render_compare_inputs() {
    let v = inputs("render_compare");
    assert!(!v.is_empty(), "tests/fuzz_inputs/render_compare is empty");
    for p in v {
        render_case(&p);
    }
}

/* ---------- open: bugs found and not yet fixed ---------- */

/// A non-planar NFF polygon (plane from its first three vertices, a fourth
/// far off it) is hit where the box of its vertices does not reach: the BVH
/// missed hits brute force found, and the engines disagreed
/// (`render_compare/nonplanar_polygon_bounds.nff`). Its bounds now cover
/// the vertices lifted onto the plane; every traversal equals brute force.
#[test]
fn nonplanar_polygon_bvh_equals_brute_force() {
    use wavetrace::math::rng::Rng;
    use wavetrace::math::vec::normalize;
    use wavetrace::reference::Traverser;
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_inputs/render_compare/nonplanar_polygon_bounds.nff");
    let scene = nff::parse(&text_of(&path), &path).unwrap();
    let tr = Traverser::new(&scene);
    let mut r = Rng::new(7);
    let mut bad = 0;
    for _ in 0..200_000 {
        let o = r.v3(-15.0, 15.0);
        let d = normalize(r.v3(-1.0, 1.0));
        if tr.intersect1(o, d, f32::INFINITY) != tr.intersect1_brute(o, d, f32::INFINITY) {
            bad += 1;
        }
    }
    assert_eq!(bad, 0, "{bad} of 200000 rays: BVH closest hit differs from brute force");
}

/// The cause of `render_compare/far_cone_cancellation.nff`, without the
/// renderer: a thin cylinder seen from 770 and 5000 units away. Every ray
/// passes at least 0.12 from its axis line (radius 0.074), so none may hit;
/// the textbook quadratic `B² − A·C` cancelled and accepted some, at points
/// outside the cylinder's padded box, where a BVH may or may not look
/// depending on traversal order. (Fixed by re-originating the ray near the
/// cone, as the sphere's robust discriminant fixed the sphere.)
#[test]
fn cylinder_rejects_far_misses() {
    use wavetrace::geometry::Cone;
    use wavetrace::math::vec::V3;
    let base = V3::new(0.930995f32, 2.61313, 0.0);
    let apex = V3::new(0.287693f32, 1.7277, 0.0);
    let c = Cone::new(base, 0.07412, apex, 0.07412);
    let mid = V3::new((base.x + apex.x) / 2.0, (base.y + apex.y) / 2.0, 0.0);
    let mut accepted = Vec::new();
    for dist in [770.0f32, 5000.0] {
        for i in 0..2000 {
            let off = 0.12 + (i % 100) as f32 * 0.01;
            let ang = (i / 100) as f32 * 0.314;
            let o = V3::new(mid.x + dist * ang.cos(), mid.y + dist * ang.sin(), off);
            let d = V3::new(-ang.cos(), -ang.sin(), 0.0);
            let h = c.intersect(&Ray::<f32>::new(o, d), f32::INFINITY);
            if h.mask {
                accepted.push((dist, off, h.t));
            }
        }
    }
    assert!(
        accepted.is_empty(),
        "{} of 4000 missing rays hit, e.g. (distance, miss height, t) {:?}",
        accepted.len(),
        &accepted[..accepted.len().min(5)]
    );
}

/* ---------- open: bugs found and not yet fixed ---------- */

/// Inputs of bugs found and not yet fixed (none at the moment: the long-cone
/// and huge-coefficient inputs moved up once the cone re-origins at the axis
/// and the loaders refuse reflectances above 1).
#[test]
#[ignore = "open bugs (fuzz/README.md); empty when every finding is fixed"]
fn open_render_compare_inputs() {
    let failed: Vec<String> = inputs("open/render_compare")
        .into_iter()
        .filter(|p| std::panic::catch_unwind(|| render_case(p)).is_err())
        .map(|p| p.display().to_string())
        .collect();
    assert!(failed.is_empty(), "still failing: {failed:?}");
}

/// The cause of `render_compare/long_cone_far_from_middle.nff`: every
/// hit `Cone::intersect` accepts on a long needle (base (1, 1, 0.24),
/// radius 0.0625, apex (1, 18, 7625)) must lie in its box, widened by 0.01;
/// rays from ±15 aimed near the base find accepted hits a unit outside it.
#[test]
fn long_cone_hits_stay_in_its_box() {
    use wavetrace::geometry::Cone;
    use wavetrace::math::rng::Rng;
    use wavetrace::math::vec::{normalize, V3};
    let c = Cone::new(V3::new(1.0, 1.0, 0.24), 0.0625, V3::new(1.0, 18.0, 7625.0), 0.0);
    let b = c.bounds();
    let slack = 0.01;
    let mut r = Rng::new(3);
    let mut outside = Vec::new();
    for _ in 0..200_000 {
        let o = r.v3(-15.0, 15.0);
        let d = normalize(r.v3(-3.0, 3.0) - o);
        let h = c.intersect(&Ray::<f32>::new(o, d), f32::INFINITY);
        if h.mask {
            let p = V3::new(o.x + h.t * d.x, o.y + h.t * d.y, o.z + h.t * d.z);
            let inside = p.x >= b.min.x - slack
                && p.x <= b.max.x + slack
                && p.y >= b.min.y - slack
                && p.y <= b.max.y + slack
                && p.z >= b.min.z - slack
                && p.z <= b.max.z + slack;
            if !inside {
                outside.push(p);
            }
        }
    }
    assert!(
        outside.is_empty(),
        "{} accepted hits outside the box {:?}, e.g. {:?}",
        outside.len(),
        b,
        &outside[..outside.len().min(3)]
    );
}
