//! `raytree --svg` and `--overlay`: the diagram has a node and an edge per
//! ray of the printed tree, coloured by kind; the overlay changes the
//! rendered image along the projected rays and nowhere else; and the
//! overlay's rays are the reference's tree, node for node.

use std::path::{Path, PathBuf};
use std::process::Command;
use wavetrace::frame::stats::RayKind;
use wavetrace::math::vec::{dot, Vec3};
use wavetrace::tools::overlay::{segments, Projection};
use wavetrace::{RenderOptions, Scene};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

fn wavetrace(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_wavetrace")).args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// The mirror-and-glass scene at 200×150; pixel (140, 80) looks into the
/// glass ball: 12 rays of every kind (the printed tree says how many).
const SIZE: [&str; 4] = ["--width", "200", "--height", "150"];
const PIXEL: (u32, u32) = (140, 80);

#[test]
fn the_svg_has_a_node_and_an_edge_per_ray_coloured_by_kind() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("tree.svg");
    let px = format!("{},{}", PIXEL.0, PIXEL.1);
    let sc = scene("half_mirror_and_glass.toml");
    let text = wavetrace(
        &[&["raytree", sc.to_str().unwrap(), "--pixel", &px, "--svg", svg.to_str().unwrap()], &SIZE[..]].concat(),
    );
    // The text tree: one line a ray, starting with its kind.
    let lines: Vec<&str> = text.lines().skip(1).filter(|l| !l.starts_with("sample value")).collect();
    let kind_of = |l: &str| l.split_whitespace().next().unwrap().to_string();
    let source = std::fs::read_to_string(&svg).unwrap();
    let doc = roxmltree::Document::parse(&source).expect("the SVG is well-formed XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let with_class = |prefix: &str| -> Vec<roxmltree::Node> {
        doc.descendants()
            .filter(|n| n.attribute("class").is_some_and(|c| c.split(' ').next() == Some(prefix)))
            .collect()
    };
    let (nodes, edges) = (with_class("node"), with_class("edge"));
    assert_eq!(nodes.len(), lines.len(), "a node per ray");
    assert_eq!(edges.len(), lines.len(), "an edge per ray (the eye ray's from the pixel)");
    assert!(text.starts_with(&format!(
        "ray tree of pixel ({}, {}), sample 0, wavefront engine, {} rays:",
        PIXEL.0,
        PIXEL.1,
        lines.len()
    )));
    for kind in ["primary", "reflection", "refraction", "shadow"] {
        let want = lines.iter().filter(|l| kind_of(l) == kind).count();
        assert!(want > 0, "pixel {PIXEL:?} should have {kind} rays");
        let kind_class = |n: &roxmltree::Node| n.attribute("class").unwrap().split(' ').nth(1) == Some(kind);
        assert_eq!(edges.iter().filter(|n| kind_class(n)).count(), want, "{kind} edges");
        assert_eq!(nodes.iter().filter(|n| kind_class(n)).count(), want, "{kind} nodes");
        // One colour per kind (shadow: blocked and unblocked).
        let colours: std::collections::BTreeSet<&str> =
            edges.iter().filter(|n| kind_class(n)).map(|n| n.attribute("stroke").unwrap()).collect();
        assert!(colours.len() <= if kind == "shadow" { 2 } else { 1 }, "{kind}: {colours:?}");
    }
    // Weight and contribution on each edge.
    let labels = doc.descendants().filter(|n| n.attribute("class") == Some("label")).count();
    assert_eq!(labels, 2 * lines.len());
}

fn load(name: &str) -> (Scene, RenderOptions) {
    let s = Scene::load(&scene(name)).unwrap();
    let mut o = RenderOptions::for_scene(&s);
    o.width = 200;
    o.height = 150;
    (s, o)
}

#[test]
fn the_overlay_rays_are_the_reference_tree_node_for_node() {
    for name in ["half_mirror_and_glass.toml", "whitted1980.toml", "glass_tir.toml", "cornell.toml"] {
        let (s, o) = load(name);
        for y in (3..150).step_by(29) {
            for x in (5..200).step_by(37) {
                let (tree, _) = wavetrace::reference::ray_tree(&s, &o, x, y, None);
                let segs = segments(&s, &o, x, y, 0);
                assert_eq!(segs.len(), tree.nodes.len(), "{name} ({x}, {y})");
                for (seg, node) in segs.iter().zip(&tree.nodes) {
                    assert_eq!(
                        (seg.kind, seg.prim, seg.t.to_bits()),
                        (node.kind, node.prim, node.t.to_bits()),
                        "{name} ({x}, {y})"
                    );
                }
            }
        }
    }
}

/// Distance from `p` to the segment `a`–`b` (pixel coordinates).
fn distance(p: (f32, f32), a: (f32, f32), b: (f32, f32)) -> f32 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 { (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
    ((p.0 - a.0 - t * dx).powi(2) + (p.1 - a.1 - t * dy).powi(2)).sqrt()
}

/// A point in pixel coordinates.
type Px = (f32, f32);

/// Distance from `p` to the nearest of the segments.
fn nearest(p: Px, segs: &[(Px, Px)]) -> f32 {
    segs.iter().map(|&(a, b)| distance(p, a, b)).fold(f32::INFINITY, |m, d| if d < m { d } else { m })
}

/// The camera's projection, written out here from §1 (not the library's):
/// the point `P` is seen along `D ∝ w + px·u + py·v`.
fn project(s: &Scene, o: &RenderOptions, p: Vec3) -> Option<(f32, f32)> {
    let f = s.camera.frame();
    let q = p - f.origin;
    let z = dot(q, f.w);
    if z.is_nan() || z <= 1e-3 {
        return None;
    }
    let (px, py) = (dot(q, f.u) / z, dot(q, f.v) / z);
    let (w, h) = (o.width as f32, o.height as f32);
    Some(((px / (f.h * w / h) + 1.0) * w / 2.0, (1.0 - py / f.h) * h / 2.0))
}

#[test]
fn the_overlay_changes_the_render_only_along_the_projected_rays() {
    let dir = tempfile::tempdir().unwrap();
    let (plain, over) = (dir.path().join("plain.png"), dir.path().join("over.png"));
    let sc = scene("half_mirror_and_glass.toml");
    let sc = sc.to_str().unwrap();
    let px = format!("{},{}", PIXEL.0, PIXEL.1);
    wavetrace(&[&["render", sc, "-o", plain.to_str().unwrap(), "--quiet"], &SIZE[..]].concat());
    wavetrace(&[&["raytree", sc, "--pixel", &px, "--overlay", over.to_str().unwrap()], &SIZE[..]].concat());
    let (a, b) = (image::open(&plain).unwrap().to_rgb8(), image::open(&over).unwrap().to_rgb8());
    assert_eq!(a.dimensions(), b.dimensions());
    let changed: Vec<(u32, u32)> =
        a.enumerate_pixels().filter(|(x, y, p)| b.get_pixel(*x, *y) != *p).map(|(x, y, _)| (x, y)).collect();

    let (s, o) = load("half_mirror_and_glass.toml");
    let segs = segments(&s, &o, PIXEL.0, PIXEL.1, 0);
    // Each ray as a 2-D segment, cut to the part in front of the camera.
    let near = 1e-3;
    let flat: Vec<(Px, Px)> = segs
        .iter()
        .filter_map(|g| {
            let f = s.camera.frame();
            let (za, zb) = (dot(g.a - f.origin, f.w), dot(g.b - f.origin, f.w));
            if za < near && zb < near {
                return None;
            }
            let cut = |p: Vec3, zp: f32, q: Vec3, zq: f32| {
                if zp < near {
                    p + (q - p).scale((near - zp) / (zq - zp))
                } else {
                    p
                }
            };
            Some((project(&s, &o, cut(g.a, za, g.b, zb))?, project(&s, &o, cut(g.b, zb, g.a, za))?))
        })
        .collect();
    assert!(!changed.is_empty());
    // Every changed pixel lies on a projected ray: within 2.2 pixels (a hit
    // point is a 3×3 dot: its corner pixels are 2.12 from the point).
    for &(x, y) in &changed {
        let c = (x as f32 + 0.5, y as f32 + 0.5);
        let d = nearest(c, &flat);
        assert!(d <= 2.2, "pixel ({x}, {y}) changed {d} pixels away from every ray");
    }
    // The eye ray's pixel, and each hit point in view, are drawn.
    assert!(changed.contains(&PIXEL));
    for g in segs.iter().filter(|g| g.prim.is_some()) {
        if let Some((x, y)) = project(&s, &o, g.b).filter(|&(x, y)| x >= 0.0 && y >= 0.0 && x < 200.0 && y < 150.0) {
            assert!(changed.contains(&(x as u32, y as u32)), "hit point at ({x}, {y}) not drawn");
        }
    }
    // A corner far from every ray is unchanged.
    let corners = [(0u32, 0u32), (199, 0), (0, 149), (199, 149)];
    let far = corners
        .iter()
        .copied()
        .max_by(|p, q| {
            let d = |c: &(u32, u32)| nearest((c.0 as f32, c.1 as f32), &flat);
            d(p).total_cmp(&d(q))
        })
        .unwrap();
    assert!(!changed.contains(&far), "corner {far:?}");
    // The projection the overlay uses is this one.
    let proj = Projection::new(&s, &o);
    let hit = segs[0].b;
    let (mine, theirs) = (project(&s, &o, hit).unwrap(), proj.pixel(hit));
    assert!((mine.0 - theirs.0).abs() < 1e-3 && (mine.1 - theirs.1).abs() < 1e-3);
    assert_eq!(segs[0].kind, RayKind::Primary);
}
