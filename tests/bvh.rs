//! The BVH's structural invariants, and WHITTED.md §3's guarantee that every
//! traversal (the reference's single ray, the wavefront's 8-wide packets)
//! finds exactly the brute-force answer, ties included.

mod common;

use common::randscene::{random_scene, Rng};
use std::path::Path;
use wavetrace::accel::bvh::{Bvh, MAX_LEAF, STACK};
use wavetrace::accel::wide::{LeafBlock, WideBvh, WIDTH};
use wavetrace::geometry::{Aabb, Cone, Plane, Polygon, Shape, Sphere, Triangle};
use wavetrace::geometry::{Ray, RayHit1, MISS};
use wavetrace::math::lanes::{mask_first, mask_lane, F8, LANES};
use wavetrace::math::vec::{normalize, Vec3, Vec3x8, V3};
use wavetrace::reference::Traverser;
use wavetrace::scene::{Material, Scene, SceneBuilder};
use wavetrace::wavefront::traverse::{TraversalCounters, Traverser8};

// ---------------------------------------------------------------- scenes

fn scene_of(name: &str, shapes: Vec<Shape>) -> Scene {
    let mut b = SceneBuilder::new(name);
    let m = b.material(Material::default());
    for s in shapes {
        b.push(s, m);
    }
    b.build()
}

fn many_spheres(n: usize, seed: u64) -> Scene {
    let mut r = Rng::new(seed);
    let shapes = (0..n).map(|_| Shape::Sphere(Sphere::new(r.v3(-20.0, 20.0), r.range(0.05, 1.5)))).collect();
    scene_of("spheres", shapes)
}

fn triangle_soup(n: usize, seed: u64) -> Scene {
    let mut r = Rng::new(seed);
    let shapes = (0..n)
        .map(|_| {
            let c = r.v3(-10.0, 10.0);
            Shape::Triangle(Triangle::new(c + r.v3(-1.0, 1.0), c + r.v3(-1.0, 1.0), c + r.v3(-1.0, 1.0), None))
        })
        .collect();
    scene_of("triangles", shapes)
}

/// Degenerate distributions: all centroids equal (identical spheres, exact
/// ties), centroids on a line, exponentially spaced (deep SAH chains), flat
/// axis-aligned triangles (zero-thickness boxes), mixed with planes.
fn awkward_scenes() -> Vec<Scene> {
    let mut v = Vec::new();
    v.push(scene_of("identical", (0..300).map(|_| Shape::Sphere(Sphere::new(V3::new(1.0, 2.0, 3.0), 0.5))).collect()));
    v.push(scene_of(
        "line",
        (0..500).map(|i| Shape::Sphere(Sphere::new(V3::new(i as f32 * 0.3, 0.0, 0.0), 0.2))).collect(),
    ));
    v.push(scene_of(
        "exponential",
        (0..120).map(|i| Shape::Sphere(Sphere::new(V3::new(1.3f32.powi(i), 0.0, 0.0), 0.1 * 1.3f32.powi(i)))).collect(),
    ));
    let mut flat = Vec::new();
    for i in 0..20 {
        for j in 0..20 {
            let (x, y) = (i as f32, j as f32);
            flat.push(Shape::Triangle(Triangle::new(
                V3::new(x, y, 0.0),
                V3::new(x + 1.0, y, 0.0),
                V3::new(x, y + 1.0, 0.0),
                None,
            )));
            flat.push(Shape::Triangle(Triangle::new(
                V3::new(x + 1.0, y, 0.0),
                V3::new(x + 1.0, y + 1.0, 0.0),
                V3::new(x, y + 1.0, 0.0),
                None,
            )));
        }
    }
    flat.push(Shape::Plane(Plane { normal: V3::new(0.0, 0.0, 1.0), d: -1.0 }));
    flat.push(Shape::Plane(Plane { normal: normalize(V3::new(1.0, 1.0, 0.0)), d: 30.0 }));
    v.push(scene_of("flat", flat));
    let mut mixed = Vec::new();
    let mut r = Rng::new(4242);
    for i in 0..200 {
        let c = r.v3(-5.0, 5.0);
        mixed.push(match i % 5 {
            0 => Shape::Sphere(Sphere::new(c, r.range(0.1, 1.0))),
            1 => Shape::Cone(Cone::new(c, r.range(0.0, 0.5), c + r.v3(-1.0, 1.0), r.range(0.05, 0.5))),
            2 => Shape::Polygon(Polygon::new(vec![
                c,
                c + V3::new(1.0, 0.0, 0.0),
                c + V3::new(1.0, 1.0, 0.0),
                c + V3::new(0.5, 0.3, 0.0),
                c + V3::new(0.0, 1.0, 0.0),
            ])),
            3 => Shape::Triangle(Triangle::new(
                c,
                c + r.v3(-1.0, 1.0),
                c + r.v3(-1.0, 1.0),
                Some([V3::new(0.0, 0.0, 1.0); 3]),
            )),
            _ => Shape::Plane(Plane { normal: normalize(r.v3(-1.0, 1.0)), d: r.range(-8.0, -6.0) }),
        });
    }
    v.push(scene_of("mixed", mixed));
    v
}

fn nff(text: &str, name: &str) -> Scene {
    wavetrace::scene::nff::parse(text, Path::new(name)).expect("generated NFF parses")
}

// ---------------------------------------------------------------- invariants

fn padded(b: &Aabb) -> (Vec3, Vec3) {
    // pad() of bvh.rs: p = 1e-5·(extent + max(|lo|, |hi|)) + MIN_POSITIVE per
    // axis; allow 1% and one f32 rounding of slack on top.
    let f = |lo: f32, hi: f32| {
        let p = 1e-5 * ((hi - lo) as f64 + (lo.abs() as f64).max(hi.abs() as f64)) * 1.01 + f32::MIN_POSITIVE as f64;
        let slack = (lo.abs() as f64).max(hi.abs() as f64) * 2f64.powi(-23);
        (lo as f64 - p - slack, hi as f64 + p + slack)
    };
    let (x0, x1) = f(b.min.x, b.max.x);
    let (y0, y1) = f(b.min.y, b.max.y);
    let (z0, z1) = f(b.min.z, b.max.z);
    (V3::new(x0 as f32, y0 as f32, z0 as f32), V3::new(x1 as f32, y1 as f32, z1 as f32))
}

fn within(outer: (Vec3, Vec3), b: &Aabb) -> bool {
    b.min.x >= outer.0.x
        && b.min.y >= outer.0.y
        && b.min.z >= outer.0.z
        && b.max.x <= outer.1.x
        && b.max.y <= outer.1.y
        && b.max.z <= outer.1.z
}

/// Checks every structural invariant; returns (leaves, depth).
fn check_bvh(scene: &Scene, label: &str) -> (usize, usize) {
    let bvh: &Bvh = scene.bvh();
    // Unbounded: exactly the primitives without finite bounds, in order.
    let want_unbounded: Vec<u32> = (0..scene.prims.len() as u32)
        .filter(|&i| match scene.prims[i as usize].bounds() {
            None => true,
            Some(b) => b.is_empty() || !b.min.is_finite() || !b.max.is_finite(),
        })
        .collect();
    assert_eq!(bvh.unbounded, want_unbounded, "{label}: unbounded primitives");
    for &i in &bvh.unbounded {
        if let Shape::Sphere(_) | Shape::Triangle(_) | Shape::Cone(_) | Shape::Polygon(_) = scene.prims[i as usize] {
            panic!("{label}: bounded primitive {i} listed as unbounded");
        }
    }
    let n_bounded = scene.prims.len() - want_unbounded.len();
    if n_bounded == 0 {
        assert!(bvh.nodes.is_empty() && bvh.prim_ids.is_empty(), "{label}: empty tree");
        return (0, 0);
    }
    assert_eq!(bvh.prim_ids.len(), n_bounded, "{label}: prim_ids holds every bounded primitive once");
    let mut seen_in_leaf = vec![0u32; scene.prims.len()];
    let mut node_visits = vec![0u32; bvh.nodes.len()];
    let mut ids_covered = vec![0u32; bvh.prim_ids.len()];
    // Walk from the root: (node, parent box, depth).
    let mut stack = vec![(0usize, None::<Aabb>, 1usize)];
    let mut max_depth = 0;
    let mut leaves = 0;
    while let Some((ni, parent, depth)) = stack.pop() {
        max_depth = max_depth.max(depth);
        node_visits[ni] += 1;
        let node = &bvh.nodes[ni];
        let bx = node.aabb();
        assert!(!bx.is_empty(), "{label}: node {ni} has an empty box");
        if let Some(p) = parent {
            assert!(p.contains(&bx), "{label}: node {ni} box {bx:?} not inside its parent's {p:?}");
        }
        if node.is_leaf() {
            leaves += 1;
            let (f, c) = (node.first as usize, node.count() as usize);
            assert!((1..=MAX_LEAF).contains(&c), "{label}: leaf {ni} holds {c}");
            assert!(f + c <= bvh.prim_ids.len(), "{label}: leaf {ni} range {f}..{} out of bounds", f + c);
            let mut union = Aabb::EMPTY;
            for (k, &pid) in bvh.prim_ids[f..f + c].iter().enumerate() {
                ids_covered[f + k] += 1;
                seen_in_leaf[pid as usize] += 1;
                let pb = scene.prims[pid as usize].bounds().expect("leaf primitives are bounded");
                assert!(
                    bx.contains(&pb),
                    "{label}: leaf {ni} box {bx:?} does not contain primitive {pid} bounds {pb:?}"
                );
                union = union.union(&pb);
            }
            assert!(
                within(padded(&union), &bx),
                "{label}: leaf {ni} box {bx:?} bigger than the padded union {union:?} of its primitives"
            );
        } else {
            let a = node.first as usize;
            assert!(a + 1 < bvh.nodes.len(), "{label}: node {ni} children {a}, {} out of range", a + 1);
            assert!(a > ni, "{label}: node {ni} child {a} before it (cycle)");
            assert!(node.axis() < 3, "{label}: node {ni} axis {}", node.axis());
            let (l, r) = (bvh.nodes[a].aabb(), bvh.nodes[a + 1].aabb());
            let u = l.union(&r);
            assert_eq!(u, bx, "{label}: node {ni} box is not the union of its children's boxes");
            stack.push((a, Some(bx), depth + 1));
            stack.push((a + 1, Some(bx), depth + 1));
        }
    }
    assert!(node_visits.iter().all(|&v| v == 1), "{label}: every node reachable exactly once");
    assert!(ids_covered.iter().all(|&v| v == 1), "{label}: every prim_ids slot in exactly one leaf");
    for (i, p) in scene.prims.iter().enumerate() {
        let want = if want_unbounded.contains(&(i as u32)) { 0 } else { 1 };
        assert_eq!(seen_in_leaf[i], want, "{label}: primitive {i} ({:?}) in {} leaves", p.kind(), seen_in_leaf[i]);
    }
    assert_eq!(bvh.nodes.len(), 2 * leaves - 1, "{label}: binary tree");
    assert!(max_depth + 1 < STACK, "{label}: depth {max_depth} overflows the traversal stacks");
    assert_eq!(bvh.depth(), max_depth, "{label}: Bvh::depth");
    assert_eq!(bvh.leaf_count(), leaves);
    // The root box covers the scene bounds (all bounded primitives).
    assert!(bvh.nodes[0].aabb().contains(&scene.bounds), "{label}: root box covers the scene bounds");
    check_wide(scene, bvh, label, leaves, max_depth);
    (leaves, max_depth)
}

/// The 8-wide collapse: every primitive slot in exactly one wide leaf (a
/// binary leaf, or a binary subtree of at most eight spheres or triangles); every slot's
/// box one of the binary nodes' boxes and inside its parent slot's; used
/// slots first; no deeper than the binary tree.
fn check_wide(scene: &Scene, bvh: &Bvh, label: &str, leaves: usize, binary_depth: usize) {
    let w: &WideBvh = &bvh.wide;
    assert!(!w.nodes.is_empty(), "{label}: wide tree exists with the binary one");
    let binary: std::collections::HashSet<[u32; 6]> = bvh
        .nodes
        .iter()
        .map(|n| {
            let b = n.aabb();
            [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z].map(f32::to_bits)
        })
        .collect();
    let mut covered = vec![0u32; bvh.prim_ids.len()];
    let mut visits = vec![0u32; w.nodes.len()];
    let (mut wide_leaves, mut depth) = (0, 0);
    let mut stack = vec![(0usize, None::<Aabb>, 1usize)];
    while let Some((ni, parent, d)) = stack.pop() {
        depth = depth.max(d);
        visits[ni] += 1;
        let node = &w.nodes[ni];
        let used = (0..WIDTH).take_while(|&k| node.used(k)).count();
        assert!(used >= 1, "{label}: wide node {ni} is empty");
        assert!((used..WIDTH).all(|k| !node.used(k)), "{label}: wide node {ni}: used slots not packed first");
        assert!(used >= 2 || ni == 0, "{label}: wide node {ni} has a single child");
        for k in 0..used {
            let b = Aabb {
                min: V3::new(node.min[0][k], node.min[1][k], node.min[2][k]),
                max: V3::new(node.max[0][k], node.max[1][k], node.max[2][k]),
            };
            let bits = [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z].map(f32::to_bits);
            assert!(binary.contains(&bits), "{label}: wide node {ni} slot {k}: box {b:?} is no binary node's");
            if let Some(p) = parent {
                assert!(p.contains(&b), "{label}: wide node {ni} slot {k} box not inside its parent slot");
            }
            let (first, n) = (node.child[k] as usize, node.leaf_count(k) as usize);
            if n > 0 {
                wide_leaves += 1;
                // A binary leaf, or a whole subtree of at most LANES spheres or triangles.
                let all =
                    |f: fn(&Shape) -> bool| bvh.prim_ids[first..first + n].iter().all(|&i| f(&scene.prims[i as usize]));
                // A leaf of spheres, triangles and cones only (in any mix) has
                // the kernels' copies, and a flag for each kind it holds.
                let lanes = n <= LANES && all(|s| matches!(s, Shape::Sphere(_) | Shape::Triangle(_) | Shape::Cone(_)));
                let any =
                    |f: fn(&Shape) -> bool| bvh.prim_ids[first..first + n].iter().any(|&i| f(&scene.prims[i as usize]));
                let spheres = lanes && any(|s| matches!(s, Shape::Sphere(_)));
                let triangles = lanes && any(|s| matches!(s, Shape::Triangle(_)));
                let cones = lanes && any(|s| matches!(s, Shape::Cone(_)));
                assert_eq!(node.sphere_leaf(k), spheres, "{label}: wide leaf {first}+{n}: sphere flag");
                assert_eq!(node.triangle_leaf(k), triangles, "{label}: wide leaf {first}+{n}: triangle flag");
                assert_eq!(node.cone_leaf(k), cones, "{label}: wide leaf {first}+{n}: cone flag");
                // Past a binary leaf's size only a merged subtree of one kind.
                let merged =
                    n <= LANES && (all(|s| matches!(s, Shape::Sphere(_))) || all(|s| matches!(s, Shape::Triangle(_))));
                assert!(n <= MAX_LEAF || merged, "{label}: wide leaf {first}+{n} too big");
                assert!(first + n <= covered.len(), "{label}: wide leaf {first}+{n} out of range");
                covered[first..first + n].iter_mut().for_each(|c| *c += 1);
                if lanes {
                    check_leaf_block(scene, bvh, label, first, n);
                }
            } else {
                assert!(first > ni && first < w.nodes.len(), "{label}: wide node {ni} child {first}");
                stack.push((first, Some(b), d + 1));
            }
        }
    }
    assert!(visits.iter().all(|&v| v == 1), "{label}: every wide node reachable exactly once");
    assert!(covered.iter().all(|&c| c == 1), "{label}: every prim_ids slot in exactly one wide leaf");
    assert!(wide_leaves <= leaves, "{label}: {wide_leaves} wide leaves, more than the binary tree's {leaves}");
    assert_eq!(w.depth, depth, "{label}: WideBvh::depth");
    assert!(depth <= binary_depth.max(1), "{label}: wide depth {depth} > binary depth {binary_depth}");
}

/// The leaf's [`LeafBlock`] holds, lane by lane, exactly its primitives'
/// data as their shapes hold it (a sphere's centre and r², a triangle's
/// vertices) and their clip boxes, and zeros past the leaf's count.
fn check_leaf_block(scene: &Scene, bvh: &Bvh, label: &str, first: usize, n: usize) {
    let b: &LeafBlock = bvh.wide.lanes.block(first as u32);
    for l in 0..LANES {
        let rows = b.data[..15].iter().chain(&b.clip[..6]);
        let lane: Vec<u32> = rows.map(|r| r[l].to_bits()).collect();
        let want: Vec<f32> = if l < n {
            let shape = &scene.prims[bvh.prim_ids[first + l] as usize];
            let ones = f32::from_bits(u32::MAX);
            // The kind mask rows: spheres, triangles, cones.
            let kind = |k: usize| (0..3).map(|j| if j == k { ones } else { 0.0 }).collect::<Vec<f32>>();
            let (mut v, clip, mask) = match shape {
                Shape::Sphere(sp) => (vec![sp.center.x, sp.center.y, sp.center.z, sp.radius2], sp.clip, kind(0)),
                Shape::Triangle(t) => (t.v.iter().flat_map(|p| p.to_array()).collect(), t.clip, kind(1)),
                Shape::Cone(c) => {
                    let mut v: Vec<f32> = [c.base, c.axis, c.mid].iter().flat_map(|p| p.to_array()).collect();
                    v.extend([c.height, c.r0, c.slope]);
                    (v, c.clip, kind(2))
                }
                _ => unreachable!("a lane leaf holds spheres, triangles or cones"),
            };
            assert_eq!(Some(clip), shape.clip_box(), "{label}: clip box");
            v.resize(12, 0.0);
            v.extend(mask);
            v.extend(clip.min.to_array());
            v.extend(clip.max.to_array());
            v
        } else {
            vec![0.0; 21]
        };
        assert_eq!(
            lane,
            want.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            "{label}: leaf block of {first}+{n}, lane {l}"
        );
    }
}

#[test]
fn bvh_random_scenes_structure_invariants_hold() {
    for seed in 0..400 {
        let s = random_scene(seed, 8, 8);
        check_bvh(&s, &format!("random_scene({seed})"));
    }
}

#[test]
fn bvh_large_sets_structure_invariants_hold() {
    let (_, d) = check_bvh(&many_spheres(10_000, 1), "10k spheres");
    assert!(d > 5);
    check_bvh(&many_spheres(5, 2), "5 spheres");
    check_bvh(&many_spheres(1, 3), "1 sphere");
    check_bvh(&triangle_soup(6_000, 4), "6k triangles");
    check_bvh(&nff(&wavetrace::tools::gen::sphereflake(3), "sf3.nff"), "sphereflake 3");
    check_bvh(&nff(&wavetrace::tools::gen::terrain(5, 7), "t5.nff"), "terrain 5");
    check_bvh(&nff(&wavetrace::tools::gen::random_spheres(500, 9), "rs.nff"), "random_spheres 500");
    for s in awkward_scenes() {
        let name = s.name.clone();
        check_bvh(&s, &name);
    }
    // Only planes: no tree at all.
    let planes = scene_of("planes", vec![Shape::Plane(Plane { normal: V3::new(0.0, 1.0, 0.0), d: 0.0 }); 3]);
    check_bvh(&planes, "planes only");
    assert_eq!(planes.bvh().unbounded, vec![0, 1, 2]);
}

#[test]
fn bvh_build_is_deterministic() {
    for s in [many_spheres(9_000, 11), triangle_soup(3_000, 12)] {
        let a = Bvh::build(&s.prims);
        let b = Bvh::build(&s.prims);
        assert_eq!(a.nodes, b.nodes);
        assert_eq!(a.prim_ids, b.prim_ids);
    }
}

// ---------------------------------------------------------------- rays

fn rand_dir(r: &mut Rng) -> Vec3 {
    let mut d = normalize(r.v3(-1.0, 1.0));
    match r.below(8) {
        0 => d.x = 0.0,
        1 => d.y = -0.0,
        2 => d.z = 0.0,
        3 => {
            let s = if r.below(2) == 0 { 1.0 } else { -1.0 };
            d = match r.below(3) {
                0 => V3::new(s, 0.0, 0.0),
                1 => V3::new(0.0, s, -0.0),
                _ => V3::new(0.0, 0.0, s),
            };
        }
        _ => {}
    }
    d
}

/// Rays of every awkward kind for `scene`: from the camera, from random
/// points, from inside node boxes (centres, corners, on box faces), from
/// points on surfaces (hit points of earlier rays), axis-parallel and with
/// zero direction components; each with a `t_max`.
fn rays_for(scene: &Scene, r: &mut Rng, n: usize) -> Vec<(Vec3, Vec3, f32)> {
    let bvh = scene.bvh();
    let tr = Traverser::new(scene);
    let b = if scene.bounds.is_empty() {
        Aabb { min: V3::new(-5.0, -5.0, -5.0), max: V3::new(5.0, 5.0, 5.0) }
    } else {
        scene.bounds
    };
    let ext = b.max - b.min;
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let tmax = match r.below(4) {
            0 => r.range(0.0, ext.max_abs() + 1.0),
            _ => f32::INFINITY,
        };
        let o = match r.below(6) {
            0 => scene.camera.from,
            1 if !bvh.nodes.is_empty() => {
                let node = &bvh.nodes[r.below(bvh.nodes.len() as u32) as usize];
                let bx = node.aabb();
                match r.below(3) {
                    0 => bx.center(),
                    1 => bx.min,
                    _ => V3::new(bx.max.x, bx.min.y + (bx.max.y - bx.min.y) * r.f(), bx.center().z),
                }
            }
            2 => {
                // A point on a surface: where some ray hits.
                let o = b.min + V3::new(ext.x * r.f(), ext.y * r.f(), ext.z * r.f()) + r.v3(-3.0, 3.0);
                let d = rand_dir(r);
                let h = tr.intersect1_brute(o, d, f32::INFINITY);
                match h.hit() {
                    Some(_) => wavetrace::geometry::hit_point(o, d, h.t),
                    None => o,
                }
            }
            _ => b.min - ext.scale(0.25) + V3::new(ext.x * 1.5 * r.f(), ext.y * 1.5 * r.f(), ext.z * 1.5 * r.f()),
        };
        let d = if r.below(4) == 0 {
            // Aim at a primitive's box centre (likely hit).
            let i = r.below(scene.prims.len() as u32) as usize;
            match scene.prims[i].bounds() {
                Some(pb) => {
                    let v = pb.center() - o;
                    if v == Vec3::ZERO {
                        rand_dir(r)
                    } else {
                        normalize(v)
                    }
                }
                None => rand_dir(r),
            }
        } else {
            rand_dir(r)
        };
        out.push((o, d, tmax));
    }
    out
}

fn same_hit(a: RayHit1, b: RayHit1) -> bool {
    a.to_bits() == b.to_bits()
}

fn pack(v: &[Vec3; LANES]) -> Vec3x8 {
    V3::new(F8::from(v.map(|p| p.x)), F8::from(v.map(|p| p.y)), F8::from(v.map(|p| p.z)))
}

/// Reference traversal == brute force; 8-wide packets == scalar per lane;
/// occluded1 and occluded8 == "brute force finds something below t_max".
fn check_traversal(scene: &Scene, label: &str, n: usize, seed: u64) -> (usize, usize) {
    let mut r = Rng::new(seed);
    let tr = Traverser::new(scene);
    let t8 = Traverser8::new(scene);
    let rays = rays_for(scene, &mut r, n);
    let mut hits = 0;
    let mut blocked_count = 0;
    let mut ctr = TraversalCounters::default();
    for (bi, block) in rays.chunks(LANES).enumerate() {
        let get = |i: usize| block.get(i).copied().unwrap_or(block[0]);
        let os: [Vec3; LANES] = std::array::from_fn(|i| get(i).0);
        let ds: [Vec3; LANES] = std::array::from_fn(|i| get(i).1);
        let ts: [f32; LANES] = std::array::from_fn(|i| get(i).2);
        let mut brute = Vec::new();
        for i in 0..LANES {
            let (o, d, t) = (os[i], ds[i], ts[i]);
            let want = tr.intersect1_brute(o, d, t);
            let got = tr.intersect1(o, d, t);
            assert!(
                same_hit(got, want),
                "{label} ray {}: o={o:?} d={d:?} t_max={t}: intersect1 {got:?} != brute {want:?}",
                bi * LANES + i
            );
            // occluded1: blocked iff brute force finds a hit below t_max.
            let any = tr.occluded1(o, d, t);
            assert_eq!(
                any,
                want.hit().is_some(),
                "{label} ray {}: o={o:?} d={d:?} t_max={t}: occluded1 {any:?} vs brute {want:?}",
                bi * LANES + i
            );
            hits += want.hit().is_some() as usize;
            brute.push(want);
        }
        // Random active subsets, sometimes all, sometimes a prefix.
        let active = match r.below(3) {
            0 => mask_first(LANES),
            1 => mask_first(block.len()),
            _ => {
                let bits: [f32; LANES] =
                    std::array::from_fn(|_| f32::from_bits(if r.below(3) == 0 { 0 } else { u32::MAX }));
                F8::from(bits)
            }
        };
        // The wavefront's single-ray traversal of the 8-wide tree, every lane.
        let mut stack = t8.wide_stack();
        for i in 0..LANES {
            let what = format!("{label} ray {}: o={:?} d={:?} t_max={}", bi * LANES + i, os[i], ds[i], ts[i]);
            let h = t8.intersect1(os[i], ds[i], ts[i], &mut stack, &mut ctr);
            assert_eq!(h.to_bits(), brute[i].to_bits(), "{what}: intersect1 {h:?} vs brute {:?}", brute[i]);
            let blocked = t8.occluded1(os[i], ds[i], ts[i], &mut stack, &mut ctr);
            assert_eq!(blocked, brute[i].hit().is_some(), "{what}: occluded1 vs brute force {:?}", brute[i]);
            // The shadow-ray form that tests a remembered blocker first: the
            // same answer whatever it remembers, and it remembers a real blocker.
            let mut last = if r.below(2) == 0 { MISS } else { r.below(scene.prims.len() as u32) as i32 };
            let cached = t8.occluded1_cached(os[i], ds[i], ts[i], &mut last, &mut stack, &mut ctr);
            assert_eq!(cached, brute[i].hit().is_some(), "{what}: occluded1_cached vs brute force {:?}", brute[i]);
            if cached {
                assert!(last != MISS, "{what}: blocked, but occluded1_cached remembers no blocker");
                let h = scene.prims[last as usize].intersect(&Ray::<f32>::new(os[i], ds[i]), ts[i]);
                assert!(h.mask, "{what}: occluded1_cached remembers {last}, which does not block the ray");
            } else {
                assert_eq!(last, MISS, "{what}: unblocked, but occluded1_cached remembers a blocker");
            }
        }
        let h8 = t8.intersect8(pack(&os), pack(&ds), F8::from(ts), active, &mut ctr);
        let occ = t8.occluded8(pack(&os), pack(&ds), F8::from(ts), active, &mut ctr);
        let (prim, t, u, v) = (h8.prim.to_array(), h8.t.to_array(), h8.u.to_array(), h8.v.to_array());
        for i in 0..LANES {
            let what = format!("{label} packet {bi} lane {i}: o={:?} d={:?} t_max={}", os[i], ds[i], ts[i]);
            if !mask_lane(active, i) {
                assert_eq!(prim[i], MISS, "{what}: inactive lane got a hit");
                assert!(!mask_lane(occ, i), "{what}: inactive lane reported blocked");
                continue;
            }
            let h = brute[i];
            match h.hit() {
                None => {
                    assert_eq!(prim[i], MISS, "{what}: 8-wide hit {} at {} where brute force misses", prim[i], t[i]);
                    assert_eq!(t[i].to_bits(), ts[i].to_bits(), "{what}: a miss keeps t_max");
                }
                Some(_) => {
                    assert_eq!(
                        prim[i], h.prim,
                        "{what}: 8-wide prim {} (t {}) vs scalar {} (t {})",
                        prim[i], t[i], h.prim, h.t
                    );
                    assert_eq!(t[i].to_bits(), h.t.to_bits(), "{what}: t {} vs {}", t[i], h.t);
                    assert_eq!(u[i].to_bits(), h.u.to_bits(), "{what}: u");
                    assert_eq!(v[i].to_bits(), h.v.to_bits(), "{what}: v");
                }
            }
            assert_eq!(mask_lane(occ, i), brute[i].hit().is_some(), "{what}: occluded8 vs brute force {:?}", brute[i]);
            blocked_count += mask_lane(occ, i) as usize;
        }
    }
    (hits, blocked_count)
}

#[test]
fn traversal_random_scenes_equal_brute_force_exactly() {
    let mut hits = 0;
    let mut total = 0;
    for seed in 0..300 {
        let s = random_scene(seed, 8, 8);
        let (h, _) = check_traversal(&s, &format!("random_scene({seed})"), 400, seed ^ 0xABCD);
        hits += h;
        total += 400;
    }
    assert!(hits > total / 5, "rays must hit often: {hits} of {total}");
}

#[test]
fn traversal_large_sets_equal_brute_force_exactly() {
    let scenes = [
        (many_spheres(3_000, 21), 3000),
        (triangle_soup(2_000, 22), 3000),
        (nff(&wavetrace::tools::gen::sphereflake(2), "sf2.nff"), 3000),
        (nff(&wavetrace::tools::gen::terrain(4, 3), "t4.nff"), 3000),
    ];
    for (i, (s, n)) in scenes.iter().enumerate() {
        let (h, _) = check_traversal(s, &format!("large set {i} ({})", s.name), *n, 77 + i as u64);
        assert!(h > n / 20, "large set {i}: {h} hits of {n}");
    }
    for (i, s) in awkward_scenes().iter().enumerate() {
        if s.name == "exponential" {
            // Spheres of radius ~1.3^i seen from ~1.3^119 away: the sphere
            // kernel's false hits (traversal_distant_origin_small_sphere_…).
            continue;
        }
        check_traversal(s, &format!("awkward {}", s.name), 3000, 99 + i as u64);
    }
}

/// Exact ties: identical primitives at the same place; the lowest index
/// must win in every traversal, whatever the tree order.
#[test]
fn traversal_exact_ties_lowest_index_wins() {
    let mut shapes = Vec::new();
    let mut r = Rng::new(5);
    while shapes.len() < 50 {
        let c = r.v3(-10.0, 10.0);
        // Keep the z axis clear, so the rays below meet only the duplicates.
        if c.x * c.x + c.y * c.y > 9.0 {
            shapes.push(Shape::Sphere(Sphere::new(c, 0.7)));
        }
    }
    let dup = Shape::Sphere(Sphere::new(V3::new(0.0, 0.0, 0.0), 1.0));
    for _ in 0..9 {
        shapes.push(dup.clone());
    }
    let tri =
        Shape::Triangle(Triangle::new(V3::new(-3.0, -3.0, 5.0), V3::new(3.0, -3.0, 5.0), V3::new(0.0, 3.0, 5.0), None));
    shapes.push(tri.clone());
    shapes.push(tri.clone());
    let s = scene_of("ties", shapes);
    let tr = Traverser::new(&s);
    let t8 = Traverser8::new(&s);
    let mut ctr = TraversalCounters::default();
    let o = V3::new(0.0, 0.0, -10.0);
    let d = V3::new(0.0, 0.0, 1.0);
    let h = tr.intersect1(o, d, f32::INFINITY);
    assert_eq!(h.prim, 50, "the first duplicate sphere wins");
    let h8 = t8.intersect8(Vec3x8::splat(o), Vec3x8::splat(d), F8::splat(f32::INFINITY), mask_first(LANES), &mut ctr);
    assert!(h8.prim.to_array().iter().all(|&p| p == 50));
    // Nine identical spheres fit one 8-wide sphere leaf or two: the lowest index still wins.
    let mut stack = t8.wide_stack();
    assert_eq!(t8.intersect1(o, d, f32::INFINITY, &mut stack, &mut ctr).prim, 50);
    // From inside the duplicate spheres, beyond them: the triangle pair.
    let o2 = V3::new(0.1, 0.1, 2.0);
    let h = tr.intersect1(o2, d, f32::INFINITY);
    assert_eq!(h.prim, 59, "first of the duplicate triangles");
    check_traversal(&s, "ties", 4000, 6);
}

/// Rays from far away (|O − C| ≫ radius) against small primitives. The
/// sphere kernel computes `Δ = b² − a·c` with `c = oc·oc − r²`; once
/// `|oc|/r` exceeds about 2^12, the rounding of `b²` and `oc·oc`
/// (≈ |oc|²·2^-24) swamps `r²`, and the kernel accepts rays that pass up to
/// ≈ |oc|·2^-12 from the sphere: "hits" far outside its padded box. WHITTED.md §3
/// requires that the box test never reject a box holding a hit the primitive
/// test accepts; brute force and the BVH then disagree (and, depending on the
/// order boxes are visited, so could the two engines).
#[test]
fn traversal_distant_origin_small_sphere_equals_brute_force() {
    let mut failures = Vec::new();
    for (dist, radius) in [
        (1.0e5f32, 1.0f32),
        (3.0e3, 0.1),
        (20.0, 0.0007),
        (10.0, 0.001),
        (10.0, 0.002),
        (10.0, 0.005),
        (10.0, 0.01),
        (10.0, 0.02),
    ] {
        let mut shapes = vec![Shape::Sphere(Sphere::new(V3::new(0.0, 0.0, 0.0), radius))];
        // A second primitive so the tree has more than a root leaf.
        shapes.push(Shape::Sphere(Sphere::new(V3::new(0.0, 10.0 * radius, 0.0), radius)));
        let s = scene_of("far", shapes);
        let tr = Traverser::new(&s);
        let mut r = Rng::new(1);
        for _ in 0..20000 {
            let o = normalize(r.v3(-1.0, 1.0)).scale(dist);
            // Aim at a point a few radii to dist/4096 away from the centre.
            let off = r.v3(-1.0, 1.0).scale(radius * 1.0 + dist / 4096.0 * 2.0 * r.f());
            let d = normalize(off - o);
            let want = tr.intersect1_brute(o, d, f32::INFINITY);
            let got = tr.intersect1(o, d, f32::INFINITY);
            if !same_hit(got, want) {
                failures
                    .push(format!("dist {dist} radius {radius}: o={o:?} d={d:?}: intersect1 {got:?} brute {want:?}"));
            }
        }
    }
    let per_case: Vec<String> = [
        "dist 100000 radius 1:",
        "dist 3000 radius 0.1:",
        "dist 20 radius 0.0007:",
        "dist 10 radius 0.001:",
        "dist 10 radius 0.002:",
        "dist 10 radius 0.005:",
        "dist 10 radius 0.01:",
        "dist 10 radius 0.02:",
    ]
    .iter()
    .map(|c| format!("{c} {}", failures.iter().filter(|f| f.starts_with(c)).count()))
    .collect();
    assert!(
        failures.is_empty(),
        "{per_case:?} of 20000 each; {} rays differ, e.g.\n{}",
        failures.len(),
        failures.iter().take(5).cloned().collect::<Vec<_>>().join("\n")
    );
}

/// The same false hits in a scene the project generates: `gen::random_spheres`
/// (radii 0.15–0.42 on a ⌈√n⌉² grid, camera ≈ 1.5·√n + 4 away). Primary rays
/// through a grid of pixels, traversal against brute force.
#[test]
fn traversal_random_spheres_field_primary_rays_equal_brute_force() {
    let s = nff(&wavetrace::tools::gen::random_spheres(40_000, 3), "field.nff");
    let tr = Traverser::new(&s);
    let t8 = Traverser8::new(&s);
    let (w, h) = (320u32, 240u32);
    let cam = wavetrace::transport::camera::PrimaryRays::new(s.camera.frame(), w, h, 1, 0);
    let mut ctr = TraversalCounters::default();
    let mut failures = Vec::new();
    let mut rays = 0;
    for y in (0..h).step_by(6) {
        for x0 in (0..w).step_by(6 * LANES) {
            let rs: [(Vec3, Vec3); LANES] = std::array::from_fn(|i| cam.ray((x0 + 6 * i as u32).min(w - 1), y, 0));
            let h8 = t8.intersect8(
                pack(&rs.map(|r| r.0)),
                pack(&rs.map(|r| r.1)),
                F8::splat(f32::INFINITY),
                mask_first(LANES),
                &mut ctr,
            );
            for (i, &(o, d)) in rs.iter().enumerate() {
                rays += 1;
                let want = tr.intersect1_brute(o, d, f32::INFINITY);
                let got = tr.intersect1(o, d, f32::INFINITY);
                let p8 = h8.prim.to_array()[i];
                if !same_hit(got, want) || p8 != got.prim {
                    // How far the ray really passes from the sphere brute force reports (f64).
                    let miss = want.hit().and_then(|w| match &s.prims[w as usize] {
                        Shape::Sphere(sp) => {
                            let oc =
                                [(o.x - sp.center.x) as f64, (o.y - sp.center.y) as f64, (o.z - sp.center.z) as f64];
                            let dd = [d.x as f64, d.y as f64, d.z as f64];
                            let dn = (dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]).sqrt();
                            let b = (oc[0] * dd[0] + oc[1] * dd[1] + oc[2] * dd[2]) / dn;
                            let perp = ((oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2]) - b * b).max(0.0).sqrt();
                            Some(format!("radius {} but the ray passes {perp:.4} from its centre", sp.radius))
                        }
                        _ => None,
                    });
                    failures.push(format!("o={o:?} d={d:?}: intersect1 {got:?}, intersect8 prim {p8}, brute {want:?}; brute's sphere: {miss:?}"));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {rays} primary rays differ, e.g.\n{}",
        failures.len(),
        failures.iter().take(5).cloned().collect::<Vec<_>>().join("\n")
    );
}

/// The consequence for the engines: a false sphere hit outside its box is
/// found or not depending on the order the boxes are visited, which differs
/// between the reference's single-ray traversal (near child by the ray's own
/// direction) and the 8-wide packet (near child by the first active lane).
/// Lane `i` of `intersect8` must equal `intersect1` of ray `i` (WHITTED.md §3,
/// §10) — here with small spheres seen from ~10⁴ radii away, packets of
/// rays that pass close to them from both directions.
#[test]
fn traversal_small_spheres_far_packets_equal_single_ray() {
    let mut r = Rng::new(31);
    let mut shapes = Vec::new();
    let mut centres = Vec::new();
    for _ in 0..400 {
        let c = r.v3(-1.0, 1.0);
        centres.push(c);
        shapes.push(Shape::Sphere(Sphere::new(c, 0.001)));
    }
    for _ in 0..40 {
        shapes.push(Shape::Sphere(Sphere::new(r.v3(-1.0, 1.0), r.range(0.02, 0.2))));
    }
    let s = scene_of("small far", shapes);
    let tr = Traverser::new(&s);
    let t8 = Traverser8::new(&s);
    let mut ctr = TraversalCounters::default();
    let (mut diff8, mut diff_brute, mut rays) = (0, 0, 0);
    let mut example = None;
    for _ in 0..20000 {
        // Half the packets incoherent (random sides), half coherent: one
        // origin ~10 units away on an axis, targets in a small cluster
        // straddling the other axes' zero, so direction signs are mixed
        // while the packet stays together.
        let coherent = r.below(2) == 0;
        let axis_o = match r.below(3) {
            0 => V3::new(10.0, 0.0, 0.0),
            1 => V3::new(0.0, -10.0, 0.0),
            _ => V3::new(0.0, 0.0, 10.0),
        };
        let rs: [(Vec3, Vec3); LANES] = std::array::from_fn(|_| {
            // Aim just beside a small sphere.
            let c = if coherent {
                let mut best = centres[0];
                let probe = r.v3(-0.3, 0.3);
                for &k in &centres {
                    if wavetrace::math::vec::length(k - probe) < wavetrace::math::vec::length(best - probe) {
                        best = k;
                    }
                }
                best
            } else {
                centres[r.below(centres.len() as u32) as usize]
            };
            let target = c + normalize(r.v3(-1.0, 1.0)).scale(0.001 + 0.0015 * r.f());
            let o = if coherent { axis_o } else { target + normalize(r.v3(-1.0, 1.0)).scale(10.0) };
            (o, normalize(target - o))
        });
        let h8 = t8.intersect8(
            pack(&rs.map(|x| x.0)),
            pack(&rs.map(|x| x.1)),
            F8::splat(f32::INFINITY),
            mask_first(LANES),
            &mut ctr,
        );
        for (i, &(o, d)) in rs.iter().enumerate() {
            rays += 1;
            let one = tr.intersect1(o, d, f32::INFINITY);
            let brute = tr.intersect1_brute(o, d, f32::INFINITY);
            let (p8, t8v) = (h8.prim.to_array()[i], h8.t.to_array()[i]);
            let same8 = p8 == one.prim && t8v.to_bits() == one.t.to_bits();
            if !same8 {
                diff8 += 1;
                example.get_or_insert(format!(
                    "o={o:?} d={d:?}: intersect1 {one:?}, intersect8 prim {p8} t {t8v}, brute {brute:?}"
                ));
            }
            diff_brute += !same_hit(one, brute) as usize;
        }
    }
    eprintln!(
        "small far: {diff_brute} of {rays} single-ray answers differ from brute force; {diff8} packet lanes differ"
    );
    assert_eq!(diff8, 0, "{diff8} of {rays} rays: packet lane differs from the single-ray traversal ({diff_brute} differ from brute force), e.g. {}", example.unwrap_or_default());
}

/// The binned SAH sees splits across empty bins: two clusters far apart on
/// x (10 spheres and 30), so every bin between them is empty. The root must
/// split between the clusters (an object-median split would cut the larger
/// one: that is what the builder did while uniting an empty bin's box made
/// every such split cost ∞).
#[test]
fn sah_splits_across_empty_bins() {
    let mut r = Rng::new(0x5a4);
    let mut shapes = Vec::new();
    for (n, x) in [(10, 0.0), (30, 100.0)] {
        for _ in 0..n {
            let c = V3::new(x + r.range(0.0, 1.0), r.range(0.0, 1.0), r.range(0.0, 1.0));
            shapes.push(Shape::Sphere(Sphere::new(c, 0.1)));
        }
    }
    let scene = scene_of("two clusters", shapes);
    let bvh = Bvh::build(&scene.prims);
    let root = &bvh.nodes[0];
    assert!(!root.is_leaf());
    let (a, b) = (&bvh.nodes[root.first as usize], &bvh.nodes[root.first as usize + 1]);
    let (lo, hi) = if a.min[0] < b.min[0] { (a, b) } else { (b, a) };
    assert!(
        lo.max[0] < 50.0 && hi.min[0] > 50.0,
        "the root's children overlap the gap: x {:?}..{:?} and {:?}..{:?}",
        lo.min[0],
        lo.max[0],
        hi.min[0],
        hi.max[0]
    );
    // And in every interior node with an empty middle bin, the same holds: no
    // node's children both reach into the gap.
    for n in bvh.nodes.iter().filter(|n| !n.is_leaf()) {
        let (a, b) = (&bvh.nodes[n.first as usize], &bvh.nodes[n.first as usize + 1]);
        let spans_gap = |m: &wavetrace::accel::bvh::Node| m.min[0] < 50.0 && m.max[0] > 50.0;
        assert!(!(spans_gap(a) || spans_gap(b)), "a node below the root spans the gap");
    }
}
