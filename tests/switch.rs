//! The per-block switch of `--traversal auto` (`Kernel::Switch`): a block
//! of secondary or shadow rays joins a large packet over the 8-wide BVH when
//! its directions are coherent and goes ray by ray otherwise. Which way a block goes must never
//! change a bit (the equivalence and golden tests render with `auto`); here:
//! the coherence test itself on targeted blocks, and that both ways are
//! taken on a scene of curved and flat mirrors.

mod common;

use wavetrace::math::lanes::{F8, LANES};
use wavetrace::math::vec::V3;
use wavetrace::wavefront::intersect::{coherent, near_origins, shadow_packet, PACKET_SPREAD};
use wavetrace::wavefront::traverse::{Traverser8, PACKET_ORIGIN_LEAVES};
use wavetrace::{Engine, RenderOptions};

fn block(d: [[f32; 3]; LANES]) -> V3<F8> {
    V3::new(F8::from(d.map(|v| v[0])), F8::from(d.map(|v| v[1])), F8::from(d.map(|v| v[2])))
}

fn lanes(n: usize) -> F8 {
    F8::from(std::array::from_fn::<f32, LANES, _>(|i| if i < n { f32::from_bits(u32::MAX) } else { 0.0 }))
}

#[test]
fn coherence_is_one_octant_and_a_bounded_spread_over_the_active_lanes() {
    let same = [[0.3, -0.5, 0.81]; LANES];
    assert!(coherent(&block(same), lanes(LANES)));
    // One lane with another sign on one axis, however small.
    let mut flip = same;
    flip[5][0] = -1e-30;
    assert!(!coherent(&block(flip), lanes(LANES)));
    // ...unless that lane is inactive (the padding of a queue's last block).
    assert!(coherent(&block(flip), lanes(5)));
    // -0.0 counts as negative: a heuristic only, but a deterministic one.
    let mut zero = same;
    zero[2][0] = -0.0;
    assert!(!coherent(&block(zero), lanes(LANES)));
    // The spread: exactly PACKET_SPREAD is still coherent, past it not.
    let mut wide = same;
    wide[7][2] = 0.81 - PACKET_SPREAD;
    wide[0][2] = 0.81;
    assert!(coherent(&block(wide), lanes(LANES)), "{}", 0.81 - (0.81 - PACKET_SPREAD));
    wide[7][2] = (0.81 - PACKET_SPREAD) - 0.01;
    assert!(!coherent(&block(wide), lanes(LANES)));
    assert!(coherent(&block(wide), lanes(7)));
}

#[test]
fn shadow_blocks_go_as_packets_only_from_origins_within_the_limit() {
    let at = [[1.0, -2.0, 3.0]; LANES];
    assert!(near_origins(&block(at), lanes(LANES), 0.0));
    // The limit on each axis, inclusive; one lane past it on one axis is enough.
    for axis in 0..3 {
        let mut far = at;
        far[6][axis] += 0.5;
        assert!(near_origins(&block(far), lanes(LANES), 0.5), "axis {axis}");
        assert!(!near_origins(&block(far), lanes(LANES), 0.49), "axis {axis}");
        // ...unless that lane is inactive.
        assert!(near_origins(&block(far), lanes(6), 0.0), "axis {axis}");
    }
    // The limit is PACKET_ORIGIN_LEAVES typical leaves of the scene's tree.
    let scene = common::load_scene("data/spd/balls_s2.nff");
    let leaf = scene.bvh().wide.median_leaf_extent;
    assert!(leaf.is_finite() && leaf > 0.0);
    let tr = Traverser8::new(&scene);
    assert_eq!(tr.packet_origin_spread(), PACKET_ORIGIN_LEAVES * leaf);
    let diag = scene.bounds.max - scene.bounds.min;
    assert!(leaf < diag.x && leaf < diag.y, "a leaf is smaller than the scene");
    // The switch's decision for a shadow block takes both tests: parallel
    // rays from one point go as a packet; the same rays with one origin
    // moved past the limit, or one direction turned, go ray by ray.
    let (d, limit) = (block([[0.3, -0.5, 0.81]; LANES]), tr.packet_origin_spread());
    assert!(shadow_packet(&tr, &block(at), &d, lanes(LANES)));
    let mut spread = at;
    spread[3][1] += 2.0 * limit;
    assert!(!shadow_packet(&tr, &block(spread), &d, lanes(LANES)));
    let mut turned = [[0.3, -0.5, 0.81]; LANES];
    turned[1][0] = -0.3;
    assert!(!shadow_packet(&tr, &block(at), &block(turned), lanes(LANES)));
}

#[test]
fn auto_switches_both_ways_on_curved_and_flat_mirrors_with_the_same_image() {
    // balls_s2: mirror spheres on a mirror-free floor; reflections off the
    // spheres part ways, shadow rays towards a light stay together.
    let scene = common::load_scene("data/spd/balls_s2.nff");
    let mut opts = RenderOptions::for_scene(&scene);
    (opts.width, opts.height, opts.max_depth) = (96, 96, 5);
    let (img, counts, stats, _) = wavetrace::wavefront::render_with_stats(&scene, &opts);
    assert_eq!(stats.secondary_kernel, "switch");
    let refl = stats.reflection;
    assert!(refl.switched_blocks > 0 && refl.switched_blocks < refl.blocks, "{refl:?}");
    let shadow = stats.shadow;
    assert!(shadow.switched_blocks > 0 && shadow.switched_blocks < shadow.blocks, "{shadow:?}");
    assert!(refl.work.nodes > 0, "some reflection blocks went as packets: {refl:?}");
    let reference = wavetrace::render(&scene, &opts, Engine::Recursive);
    common::assert_same_image(&reference.image, &img, "balls_s2 auto vs recursive");
    assert_eq!(reference.counts, counts);
}
