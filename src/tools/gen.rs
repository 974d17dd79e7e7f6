//! Procedural scene generators that write NFF text (WHITTED.md §9), for
//! tests and benchmarks at any size:
//!
//! - [`sphereflake`]: Haines' SPD `balls` (sphereflake) construction, with
//!   the SPD file's camera, lights, materials and ground;
//!   `sphereflake(L)` for L = 1..5 matches `balls_s1` .. `balls_s5`.
//! - [`random_spheres`]: `n` non-overlapping spheres of mixed materials on a
//!   ground quad.
//! - [`terrain`]: a midpoint-displacement (diamond-square) height field as
//!   `2·4^level` triangles with four glass spheres, after SPD `mount`.
//!
//! Every generator is deterministic: the same arguments give the same bytes
//! on every machine (the project's SplitMix64, [`crate::math::rng`]; numbers
//! printed like C's `%g`, 6 significant digits, as the SPD programs print
//! them). The set-up geometry (the sphereflake's rotations) is glam's `f64`
//! types, with the Rodrigues matrix and the normalization written out so
//! that the arithmetic, and so the bytes, stay those of the SPD-matching
//! construction (glam's own `from_axis_angle` and `normalize` round
//! differently).

use glam::{DMat3, DVec3};
use std::f64::consts::PI;
use std::fmt::Write;

/// A point or direction as printed.
type V = [f64; 3];

use crate::math::rng::SplitMix64;

/// A number as C's `%g` prints it: 6 significant digits, trailing zeros
/// dropped, exponent form below 1e-4 and from 1e6.
fn g(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let sci = format!("{:.5e}", x);
    let (mant, exp) = sci.split_once('e').expect("`{:e}` has an exponent");
    let exp: i32 = exp.parse().expect("`{:e}` exponent is an integer");
    if !(-4..6).contains(&exp) {
        let m = mant.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{}{:02}", if exp < 0 { '-' } else { '+' }, exp.abs())
    } else {
        let s = format!("{:.*}", (5 - exp) as usize, x);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

fn v3(out: &mut String, p: V) {
    let _ = writeln!(out, "{} {} {}", g(p[0]), g(p[1]), g(p[2]));
}

/// The NFF header: background, the `v` block, and lights without colour.
fn header(out: &mut String, back: V, from: V, at: V, angle: f64, lights: &[V]) {
    let _ = writeln!(out, "b {} {} {}", g(back[0]), g(back[1]), g(back[2]));
    out.push_str("v\n");
    let _ = writeln!(out, "from {} {} {}", g(from[0]), g(from[1]), g(from[2]));
    let _ = writeln!(out, "at {} {} {}", g(at[0]), g(at[1]), g(at[2]));
    out.push_str("up 0 0 1\n");
    let _ = writeln!(out, "angle {}", g(angle));
    out.push_str("hither 0.01\nresolution 512 512\n");
    for l in lights {
        let _ = writeln!(out, "l {} {} {}", g(l[0]), g(l[1]), g(l[2]));
    }
}

/// `f r g b Kd Ks Shine T ior`.
fn material(out: &mut String, rgb: V, kd: f64, ks: f64, shine: f64, t: f64, ior: f64) {
    let _ = writeln!(
        out,
        "f {} {} {} {} {} {} {} {}",
        g(rgb[0]),
        g(rgb[1]),
        g(rgb[2]),
        g(kd),
        g(ks),
        g(shine),
        g(t),
        g(ior)
    );
}

fn sphere(out: &mut String, c: V, r: f64) {
    let _ = writeln!(out, "s {} {} {} {}", g(c[0]), g(c[1]), g(c[2]), g(r));
}

fn polygon(out: &mut String, pts: &[V]) {
    let _ = writeln!(out, "p {}", pts.len());
    for &p in pts {
        v3(out, p);
    }
}

// --- set-up math on glam (generation only; not the renderer's math) ---

/// `v / |v|`, dividing each coordinate (glam's `normalize` multiplies by a
/// reciprocal, which rounds differently).
fn normalize(v: DVec3) -> DVec3 {
    v / v.length()
}

/// Rotation by `angle` (right-handed) about the unit `axis` (Rodrigues):
/// `R = c·I + (1 − c)·a·aᵀ + s·[a]×`, each entry as written below.
fn axis_rotation(axis: DVec3, angle: f64) -> DMat3 {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let DVec3 { x, y, z } = axis;
    DMat3::from_cols(
        DVec3::new(t * x * x + c, t * x * y + s * z, t * x * z - s * y),
        DVec3::new(t * x * y - s * z, t * y * y + c, t * y * z + s * x),
        DVec3::new(t * x * z + s * y, t * y * z - s * x, t * z * z + c),
    )
}

// ---------------------------------------------------------------------------
// Sphereflake
// ---------------------------------------------------------------------------

/// The 9 unit child directions of a sphere whose own direction is +Z (SPD
/// `balls.c`, `create_objset`): a trio tilted by asin(2/√6) about (1,−1,0),
/// repeated at 120° steps about Z. Six sit on the equator, three above it.
fn flake_directions() -> [DVec3; 9] {
    let d = 1.0 / 2f64.sqrt();
    let trio = [DVec3::new(d, d, 0.0), DVec3::new(d, 0.0, -d), DVec3::new(0.0, d, -d)];
    let tilt = axis_rotation(normalize(DVec3::new(1.0, -1.0, 0.0)), (2.0 / 6f64.sqrt()).asin());
    let mut set = [DVec3::ZERO; 9];
    for (k, t) in trio.iter().enumerate() {
        set[k] = tilt * *t;
    }
    for s in 1..3 {
        let rz = axis_rotation(DVec3::Z, s as f64 * 2.0 * PI / 3.0);
        for k in 0..3 {
            set[s * 3 + k] = rz * set[k];
        }
    }
    set
}

fn flake(out: &mut String, dirs: &[DVec3; 9], depth: u32, centre: DVec3, radius: f64, dir: DVec3) {
    sphere(out, centre.to_array(), radius);
    if depth == 0 {
        return;
    }
    // The rotation taking +Z to `dir`. Near ±Z the axis Z × dir is rounding
    // noise, so those cases are exact (SPD's arithmetic lands on exactly ±1
    // there; ours may be an ulp off).
    const NEAR: f64 = 1e-9;
    let m = if dir.z >= 1.0 - NEAR {
        DMat3::IDENTITY
    } else if dir.z <= -1.0 + NEAR {
        axis_rotation(DVec3::Y, PI)
    } else {
        axis_rotation(normalize(DVec3::new(-dir.y, dir.x, 0.0)), dir.z.acos()) // about Z × dir
    };
    let child_r = radius / 3.0;
    let dist = radius + child_r;
    for d in dirs {
        let cd = m * *d;
        flake(out, dirs, depth - 1, centre + cd * dist, child_r, cd);
    }
}

/// Haines' sphereflake (SPD `balls -s level`): a sphere of radius 0.5 at the
/// origin with 9 children of a third its radius touching it, recursively,
/// `level` generations deep: `Σ 9^i` (i = 0..=level) spheres (1, 10, 91,
/// 820, 7381, 66430). Camera, 3 lights, the ground quad at z = −0.5 and the
/// materials are those of the SPD files, so `sphereflake(1)` is
/// `balls_s1.nff` to printing precision.
pub fn sphereflake(level: u32) -> String {
    let mut out = String::new();
    header(
        &mut out,
        [0.078, 0.361, 0.753],
        [2.1, 1.3, 1.7],
        [0.0, 0.0, 0.0],
        45.0,
        &[[4.0, 3.0, 2.0], [1.0, -4.0, 4.0], [-3.0, 1.0, 5.0]],
    );
    material(&mut out, [1.0, 0.75, 0.33], 0.8, 0.0, 100000.0, 0.0, 1.0);
    polygon(&mut out, &[[12.0, 12.0, -0.5], [-12.0, 12.0, -0.5], [-12.0, -12.0, -0.5], [12.0, -12.0, -0.5]]);
    material(&mut out, [1.0, 0.9, 0.7], 0.5, 0.5, 3.0827, 0.0, 1.0);
    let dirs = flake_directions();
    flake(&mut out, &dirs, level, DVec3::ZERO, 0.5, DVec3::Z);
    out
}

// ---------------------------------------------------------------------------
// Random spheres
// ---------------------------------------------------------------------------

/// `n` spheres on a ground quad (z = 0), deterministic from `seed`. The
/// spheres lie in distinct unit cells of a ⌈√n⌉² grid centred on the origin
/// (so they never overlap), rest on the ground, have radii in [0.15, 0.42)
/// and mixed materials: ~55% matte, ~30% mirror-like, ~15% glass. Three
/// lights without colour; the camera looks down at the field from the
/// south-east. Output: the ground polygon and exactly `n` `s` lines, each
/// sphere preceded by its `f`.
pub fn random_spheres(n: u32, seed: u64) -> String {
    let mut rng = SplitMix64(seed ^ 0x5EED_0F5F_E7E5);
    let side = ((n as f64).sqrt().ceil() as u64).max(1);
    let gs = side as f64;
    let half = gs / 2.0;
    let dir = normalize(DVec3::new(0.35, -1.0, 0.6));
    let dist = 1.5 * gs + 4.0;
    let mut out = String::new();
    header(
        &mut out,
        [0.078, 0.361, 0.753],
        (dir * dist).to_array(),
        [0.0, 0.0, 0.0],
        45.0,
        &[
            [gs + 1.0, -gs - 1.0, 1.5 * gs + 3.0],
            [-1.2 * gs - 1.0, -0.3 * gs, gs + 2.0],
            [0.3 * gs, 1.2 * gs + 1.0, 2.0 * gs + 3.0],
        ],
    );
    let ground = gs + 2.0;
    material(&mut out, [0.8, 0.8, 0.8], 0.75, 0.2, 50.0, 0.0, 1.0);
    polygon(
        &mut out,
        &[[ground, ground, 0.0], [-ground, ground, 0.0], [-ground, -ground, 0.0], [ground, -ground, 0.0]],
    );
    // Pick n distinct cells: a partial Fisher-Yates shuffle of the grid.
    let cells = side * side;
    let mut order: Vec<u64> = (0..cells).collect();
    for i in 0..n as u64 {
        let j = i + rng.below(cells - i);
        order.swap(i as usize, j as usize);
    }
    for &cell in &order[..n as usize] {
        let (cx, cy) = ((cell % side) as f64 - half, (cell / side) as f64 - half);
        let r = rng.range(0.15, 0.42);
        let x = cx + r + rng.unit() * (1.0 - 2.0 * r);
        let y = cy + r + rng.unit() * (1.0 - 2.0 * r);
        let rgb = [0; 3].map(|_| 0.2 + 0.8 * rng.unit());
        let kind = rng.unit();
        if kind < 0.55 {
            material(&mut out, rgb, 0.9, 0.0, 1.0, 0.0, 1.0);
        } else if kind < 0.85 {
            material(&mut out, rgb, 0.3, 0.7, 150.0, 0.0, 1.0);
        } else {
            material(&mut out, [1.0, 1.0, 1.0], 0.05, 0.1, 200.0, 0.85, 1.5);
        }
        sphere(&mut out, [x, y, r], r);
    }
    out
}

// ---------------------------------------------------------------------------
// Terrain
// ---------------------------------------------------------------------------

/// A fractal height field over [−1, 1]², after SPD `mount`: a
/// (2^level + 1)² grid of heights by midpoint displacement (diamond-square;
/// corners at 0, displacement ±0.6 halving by 2^−0.8 per level, i.e.
/// fractal dimension 2.2), written as `2·4^level` triangles (`p 3`), plus
/// four glass spheres of radius 0.17 at SPD mount's positions, raised when
/// needed to float clear of the terrain. Camera, light, background and
/// materials are mount's. Deterministic from `seed`.
pub fn terrain(level: u32, seed: u64) -> String {
    assert!(level <= 14, "terrain level {level} is too large (2·4^level triangles)");
    let mut rng = SplitMix64(seed ^ 0x007E_44A1_5EED);
    let n = 1usize << level;
    let w = n + 1;
    let mut h = vec![0.0f64; w * w];
    let idx = |x: usize, y: usize| y * w + x;
    let mut step = n;
    let mut amp = 0.6;
    let falloff = 2f64.powf(-0.8);
    while step > 1 {
        let half = step / 2;
        // Diamond step: the centre of each square.
        for y in (half..n).step_by(step) {
            for x in (half..n).step_by(step) {
                let avg = (h[idx(x - half, y - half)]
                    + h[idx(x + half, y - half)]
                    + h[idx(x - half, y + half)]
                    + h[idx(x + half, y + half)])
                    / 4.0;
                h[idx(x, y)] = avg + amp * rng.range(-1.0, 1.0);
            }
        }
        // Square step: the midpoint of each edge, from its 3 or 4 neighbours.
        for y in (0..=n).step_by(half) {
            let x0 = if (y / half).is_multiple_of(2) { half } else { 0 };
            for x in (x0..=n).step_by(step) {
                let mut sum = 0.0;
                let mut cnt = 0.0;
                if x >= half {
                    sum += h[idx(x - half, y)];
                    cnt += 1.0;
                }
                if x + half <= n {
                    sum += h[idx(x + half, y)];
                    cnt += 1.0;
                }
                if y >= half {
                    sum += h[idx(x, y - half)];
                    cnt += 1.0;
                }
                if y + half <= n {
                    sum += h[idx(x, y + half)];
                    cnt += 1.0;
                }
                h[idx(x, y)] = sum / cnt + amp * rng.range(-1.0, 1.0);
            }
        }
        amp *= falloff;
        step = half;
    }
    let pos = |x: usize, y: usize| -> V {
        [-1.0 + 2.0 * x as f64 / n as f64, -1.0 + 2.0 * y as f64 / n as f64, h[idx(x, y)]]
    };

    let mut out = String::new();
    header(&mut out, [0.078, 0.361, 0.753], [-1.6, 1.6, 1.7], [0.0, 0.0, 0.0], 45.0, &[[-100.0, -100.0, 100.0]]);
    // Glass spheres: SPD mount's, lifted above the highest grid point within
    // reach of each.
    material(&mut out, [1.0, 1.0, 1.0], 0.1, 0.1, 101.148, 0.9, 1.5);
    let r = 0.17;
    for c in [
        [-0.8, 0.8, 1.20821],
        [-0.661196, 0.661196, 0.930598],
        [-0.749194, 0.98961, 0.930598],
        [-0.98961, 0.749194, 0.930598],
    ] {
        let reach = r + 2.0 / n as f64;
        let mut top = f64::NEG_INFINITY;
        for y in 0..w {
            for x in 0..w {
                let p = pos(x, y);
                if (p[0] - c[0]).abs() <= reach && (p[1] - c[1]).abs() <= reach {
                    top = top.max(p[2]);
                }
            }
        }
        sphere(&mut out, [c[0], c[1], c[2].max(top + r + 0.05)], r);
    }
    material(&mut out, [0.5, 0.45, 0.35], 1.0, 0.0, 100000.0, 0.0, 0.0);
    for y in 0..n {
        for x in 0..n {
            let (a, b, c, d) = (pos(x, y), pos(x + 1, y), pos(x + 1, y + 1), pos(x, y + 1));
            // Alternate the diagonal so the mesh has no preferred direction.
            if (x + y) % 2 == 0 {
                polygon(&mut out, &[a, b, c]);
                polygon(&mut out, &[c, d, a]);
            } else {
                polygon(&mut out, &[a, b, d]);
                polygon(&mut out, &[b, c, d]);
            }
        }
    }
    out
}
