//! WHITTED.md §6: a secondary ray starts on the side of the surface it
//! travels into (`I + ε·n`, `n = ±Ng` by the sign of `dot(Ng, d)`).
//!
//! On a smooth mesh a reflected or shadow ray can head into the back of the
//! triangle it leaves. Offset to the incident side (the old rule) it then
//! hits that same triangle again at a tiny `t` (SPD teapot_s2, 192×192,
//! pixel (39, 166): "reflection depth 3: hit prim 156 at t=0.000279").
//! Offset to the side it travels into, it moves away from the triangle's
//! plane and can never hit that triangle again.

mod common;

use wavetrace::geometry::Shape;
use wavetrace::{render, Engine, RenderOptions, Scene};

fn teapot_s2() -> Scene {
    common::load_scene("data/spd/teapot_s2.nff")
}

fn opts(scene: &Scene) -> RenderOptions {
    let mut o = RenderOptions::for_scene(scene);
    o.width = 192;
    o.height = 192;
    o
}

/// Every ray of every pixel's tree (reference engine): no child of a hit on a
/// triangle hits, or is blocked by, that same triangle.
#[test]
fn secondary_rays_never_hit_the_triangle_they_leave() {
    let scene = teapot_s2();
    let o = opts(&scene);
    let smooth = scene.prims.iter().filter(|p| matches!(p, Shape::Triangle(t) if t.normals.is_some())).count();
    assert!(smooth >= 200, "teapot_s2 should be a smooth mesh, has {smooth} smooth triangles");
    let mut checked = 0u64;
    let mut bad = Vec::new();
    for y in 0..o.height {
        for x in 0..o.width {
            let (tree, _) = wavetrace::reference::ray_tree(&scene, &o, x, y, None);
            for n in &tree.nodes {
                let Some(p) = n.parent else { continue };
                let Some(parent_prim) = tree.nodes[p as usize].prim else { continue };
                if !matches!(scene.prims[parent_prim as usize], Shape::Triangle(_)) {
                    continue;
                }
                checked += 1;
                if n.prim == Some(parent_prim) {
                    bad.push(format!(
                        "({x}, {y}): {} depth {} hits prim {parent_prim} again at t={}",
                        n.kind.name(),
                        n.depth,
                        n.t
                    ));
                }
            }
        }
    }
    assert!(checked > 1000, "only {checked} secondary rays left a triangle");
    eprintln!("{checked} secondary rays left a triangle");
    assert!(
        bad.is_empty(),
        "{} of {checked} secondary rays re-hit their own triangle, e.g. {:?}",
        bad.len(),
        &bad[..bad.len().min(5)]
    );
}

/// The pixel of the issue, in both engines: the same tree, and no re-hit.
#[test]
fn issue_pixel_has_the_same_tree_in_both_engines() {
    let scene = teapot_s2();
    let o = opts(&scene);
    let (a, va) = wavetrace::reference::ray_tree(&scene, &o, 39, 166, None);
    let (b, vb) = wavetrace::wavefront::ray_tree(&scene, &o, 39, 166, None);
    assert_eq!(a.render_text(), b.render_text());
    assert_eq!(va.to_array().map(f32::to_bits), vb.to_array().map(f32::to_bits));
    assert!(!a.render_text().contains("hit prim 156 at t=0.000"), "{}", a.render_text());
}

/// The whole 192×192 frame: bit-identical in both engines, equal ray counts.
#[test]
fn teapot_s2_is_bit_identical_in_both_engines() {
    let scene = teapot_s2();
    let o = opts(&scene);
    let a = render(&scene, &o, Engine::Recursive);
    let b = render(&scene, &o, Engine::Wavefront);
    assert!(a.image.bits_equal(&b.image), "{} pixels differ", a.image.diff_pixels(&b.image).len());
    assert_eq!(a.counts, b.counts);
}
