//! The large packets' interval cull ([`PacketBounds::cull`]), per node: for
//! more than a million targeted packet–node pairs (eight boxes each), a box
//! the cull rejects is rejected by every active ray's own slab test
//! ([`slab`], with that ray's best `t`) and by its node test
//! ([`node_planes`], with its node limit), so no traversal order of
//! `packet64` can skip a box a ray would enter.
//!
//! The packets and boxes are aimed at where a cull could go wrong: boxes
//! whose face passes exactly (or within a few ulps) through a ray's point,
//! packets straddling a box's planes, origins on a face or inside the box,
//! zero, −0, tiny and subnormal direction components, mixed direction
//! signs, far origins, huge and tiny boxes, rays with a best `t` just
//! before the box. `scripts/broken_builds.sh` shrinks the culled boxes by
//! one ulp and shows this test failing.

mod common;

use common::targets::{comp, pick, ulps, unit, with};
use wavetrace::accel::wide::{WideNode, SLOT_USED, WIDTH};
use wavetrace::geometry::slab::{box_planes, node_limit, node_planes, scale_out, slab};
use wavetrace::geometry::Ray;
use wavetrace::math::lanes::{mask_lane, Real, F8, LANES};
use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{normalize, Vec3, V3};
use wavetrace::wavefront::packet64::{PacketBounds, GROUPS};

/// One packet of scalar rays with per-ray limits, and its lane form.
struct Packet {
    o: Vec<Vec3>,
    d: Vec<Vec3>,
    t_best: Vec<f32>,
    active: Vec<bool>,
}

/// A packet: a base origin and direction, spread by a scenario.
fn packet(rng: &mut Rng) -> Packet {
    let groups = 1 + rng.below(GROUPS as u32) as usize;
    let n = groups * LANES;
    let scale = pick(rng, &[1e-3f32, 1.0, 1e3, 1e6]);
    let base_o = V3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).scale(scale);
    let base_d = unit(rng);
    // Origins: one point (primary rays), a tiny or a wide spread (shadow and reflection rays).
    let o_spread = pick(rng, &[0.0f32, 1e-6, 1e-2, 0.3]) * scale.max_cs(1.0);
    // Directions: a pixel cone, a wide one, or anything (mixed signs).
    let d_spread = pick(rng, &[0.0f32, 1e-3, 5e-2, 0.5, 2.0]);
    let mut p = Packet { o: Vec::new(), d: Vec::new(), t_best: Vec::new(), active: Vec::new() };
    for _ in 0..n {
        let o = base_o + V3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).scale(o_spread);
        let d = normalize(base_d + unit(rng).scale(d_spread * rng.f()));
        p.o.push(o);
        p.d.push(d);
        p.active.push(rng.f() < 0.9);
        p.t_best.push(f32::INFINITY);
    }
    // Zero, −0, tiny and subnormal direction components, on some or all rays.
    if rng.f() < 0.35 {
        let a = rng.below(3) as usize;
        let all = rng.f() < 0.5;
        let v = pick(rng, &[0.0f32, -0.0, 1e-30, -1e-30, 1e-40, -1e-40, f32::MIN_POSITIVE]);
        for d in p.d.iter_mut() {
            if all || rng.f() < 0.3 {
                *d = with(*d, a, v);
            }
        }
    }
    p
}

/// Eight boxes aimed at the packet.
fn node(rng: &mut Rng, p: &Packet) -> WideNode {
    let mut w = WideNode { min: [[0.0; WIDTH]; 3], max: [[0.0; WIDTH]; 3], child: [0; WIDTH], meta: [0; WIDTH] };
    for s in 0..WIDTH {
        let r = rng.below(p.o.len() as u32) as usize;
        let (o, d) = (p.o[r], p.d[r]);
        let size = pick(rng, &[1e-6f32, 1e-3, 0.1, 1.0, 10.0, 1e4, 1e30]);
        let t = pick(rng, &[0.0f32, 1e-3, 0.5, 2.0, 100.0, 1e5]) * rng.f();
        let at = o + d.scale(t);
        // A box around a point of one of the rays, moved aside by up to its size.
        let c = at + unit(rng).scale(size * pick(rng, &[0.0f32, 0.5, 1.0, 2.0]) * rng.f());
        let h = V3::new(rng.f(), rng.f(), rng.f()).scale(size);
        let (mut lo, mut hi) = (c - h, c + h);
        match rng.below(5) {
            // A face exactly through the ray's point, or a few ulps off it (grazing).
            0 | 1 => {
                let a = rng.below(3) as usize;
                let k = rng.below(7) as i32 - 3;
                if rng.f() < 0.5 {
                    lo = with(lo, a, ulps(comp(at, a), k));
                    hi = with(hi, a, comp(hi, a).max_cs(comp(lo, a)));
                } else {
                    hi = with(hi, a, ulps(comp(at, a), k));
                    lo = with(lo, a, comp(lo, a).min_cs(comp(hi, a)));
                }
            }
            // The origin on a face, or within ulps of it, inside on the other axes.
            2 => {
                let a = rng.below(3) as usize;
                let k = rng.below(5) as i32 - 2;
                lo = o - V3::new(size, size, size);
                hi = o + V3::new(size, size, size);
                if rng.f() < 0.5 {
                    lo = with(lo, a, ulps(comp(o, a), k));
                } else {
                    hi = with(hi, a, ulps(comp(o, a), k));
                }
            }
            // A plane through the packet's origins (the packet straddles it).
            3 => {
                let a = rng.below(3) as usize;
                let x = comp(p.o[rng.below(p.o.len() as u32) as usize], a);
                if rng.f() < 0.5 {
                    lo = with(lo, a, x);
                    hi = with(hi, a, comp(hi, a).max_cs(x));
                } else {
                    hi = with(hi, a, x);
                    lo = with(lo, a, comp(lo, a).min_cs(x));
                }
            }
            _ => {}
        }
        for a in 0..3 {
            w.min[a][s] = comp(lo, a);
            w.max[a][s] = comp(hi, a);
        }
        // Most slots used; an unused one must be culled whatever its box.
        w.meta[s] = if rng.f() < 0.95 { SLOT_USED } else { 0 };
    }
    w
}

/// Some rays already hold a hit just before, at, or after a box's entry.
fn set_limits(rng: &mut Rng, p: &mut Packet, w: &WideNode) {
    let mode = rng.below(3);
    for i in 0..p.o.len() {
        p.t_best[i] = match mode {
            0 => f32::INFINITY,
            _ => {
                let s = rng.below(WIDTH as u32) as usize;
                let c = V3::new(w.min[0][s], w.min[1][s], w.min[2][s]);
                let dist = {
                    let v = c - p.o[i];
                    (v.x * v.x + v.y * v.y + v.z * v.z).sqrt()
                };
                if mode == 1 {
                    dist * rng.f() * 2.0
                } else {
                    ulps(dist, rng.below(5) as i32 - 2).max_cs(0.0)
                }
            }
        };
    }
}

struct Lanes {
    rays: Vec<Ray<F8>>,
    active: Vec<F8>,
    t_best: Vec<F8>,
}

fn lanes(p: &Packet) -> Lanes {
    let mut l = Lanes { rays: Vec::new(), active: Vec::new(), t_best: Vec::new() };
    for g in 0..p.o.len() / LANES {
        let r = g * LANES..(g + 1) * LANES;
        let f = |v: &[Vec3], a: usize| {
            F8::from(
                <[f32; LANES]>::try_from(&v[r.clone()].iter().map(|x| comp(*x, a)).collect::<Vec<_>>()[..]).unwrap(),
            )
        };
        let o = V3::new(f(&p.o, 0), f(&p.o, 1), f(&p.o, 2));
        let d = V3::new(f(&p.d, 0), f(&p.d, 1), f(&p.d, 2));
        l.rays.push(Ray::new(o, d));
        let mut act = [0.0f32; LANES];
        for (k, a) in act.iter_mut().enumerate() {
            if p.active[g * LANES + k] {
                *a = f32::from_bits(u32::MAX);
            }
        }
        l.active.push(F8::from(act));
        l.t_best.push(F8::from(<[f32; LANES]>::try_from(&p.t_best[r]).unwrap()));
    }
    l
}

#[derive(Default, Debug)]
struct Tally {
    pairs: u64,
    boxes: u64,
    culled: u64,
    /// Culled boxes that some active ray's interval (ignoring its best `t`)
    /// enters: the cull was decided by the rays' limits.
    culled_by_limit: u64,
    /// Kept boxes that no ray enters (the price of conservatism).
    kept_empty: u64,
}

/// Check one packet against one node; panics on a culled box that a ray enters.
fn check(p: &Packet, l: &Lanes, w: &WideNode, tally: &mut Tally) {
    let b = PacketBounds::new(&l.rays, &l.active);
    let t_hi =
        p.t_best.iter().zip(&p.active).filter(|(_, &a)| a).map(|(&t, _)| t).fold(f32::NEG_INFINITY, |m, t| t.max_cs(m));
    let (bits, _) = b.cull(w, node_limit(t_hi));
    tally.pairs += 1;
    for s in 0..WIDTH {
        let lo = [w.min[0][s], w.min[1][s], w.min[2][s]];
        let hi = [w.max[0][s], w.max[1][s], w.max[2][s]];
        let used = w.meta[s] & SLOT_USED != 0;
        let kept = bits & (1 << s) != 0;
        assert!(used || !kept, "an unused slot was kept");
        if !used {
            continue;
        }
        tally.boxes += 1;
        let mut entered = false;
        let mut entered_unlimited = false;
        for (g, r) in l.rays.iter().enumerate() {
            let m = slab::<F8>(lo, hi, r.o, r.inv, l.t_best[g]).0 & l.active[g];
            // The node test the single rays use, per ray, with its own limit:
            // the cull claims to reject only what it rejects too.
            let (near, far) =
                box_planes(V3::splat(V3::new(lo[0], lo[1], lo[2])), V3::splat(V3::new(hi[0], hi[1], hi[2])), r.inv);
            let out = |v: F8| F8::from(v.to_array().map(scale_out));
            let inv_far = V3::new(out(r.inv.x), out(r.inv.y), out(r.inv.z));
            let limit = F8::from(l.t_best[g].to_array().map(node_limit));
            let mn = node_planes::<F8>(near, far, r.o, r.inv, inv_far, limit).0 & l.active[g];
            if !kept && mn.move_mask() != 0 {
                panic!("culled box [{lo:?}, {hi:?}] passes the node test of a ray of group {g} (bounds {b:?})");
            }
            let mu = slab::<F8>(lo, hi, r.o, r.inv, F8::splat(f32::INFINITY)).0 & l.active[g];
            entered |= m.move_mask() != 0;
            entered_unlimited |= mu.move_mask() != 0;
            if !kept && m.move_mask() != 0 {
                let k = (0..LANES).find(|&k| mask_lane(m, k)).unwrap();
                let i = g * LANES + k;
                panic!(
                    "culled box [{lo:?}, {hi:?}] is entered by ray {i}: o = {:?}, d = {:?}, t_best = {} \
                     (packet of {} rays, t_hi = {t_hi}, bounds {b:?})",
                    p.o[i],
                    p.d[i],
                    p.t_best[i],
                    p.o.len()
                );
            }
        }
        if !kept {
            tally.culled += 1;
            if entered_unlimited {
                tally.culled_by_limit += 1;
            }
        } else if !entered {
            tally.kept_empty += 1;
        }
    }
}

#[test]
fn culled_boxes_are_rejected_by_every_active_ray() {
    let mut rng = Rng::new(0x6a09e667f3bcc908);
    let mut tally = Tally::default();
    const NODES_PER_PACKET: usize = 8;
    while tally.pairs < 1_050_000 {
        let mut p = packet(&mut rng);
        for _ in 0..NODES_PER_PACKET {
            let w = node(&mut rng, &p);
            set_limits(&mut rng, &mut p, &w);
            let l = lanes(&p);
            check(&p, &l, &w, &mut tally);
        }
    }
    eprintln!("{tally:?}");
    assert!(tally.pairs >= 1_000_000);
    // The cull must actually cull, also by the rays' limits, or the test proves nothing.
    assert!(tally.culled * 10 > tally.boxes, "the cull rejected only {} of {} boxes", tally.culled, tally.boxes);
    assert!(tally.culled_by_limit > 10_000, "only {} boxes culled by the rays' best t", tally.culled_by_limit);
}

/// A packet of one point and a pixel cone culls a box beside it, and keeps
/// a box it grazes by one ulp; inactive lanes do not widen the bounds.
#[test]
fn a_primary_packet_culls_beside_and_keeps_a_grazed_box() {
    let o = V3::new(0.0f32, 0.0, 0.0);
    let mut d = Vec::new();
    for y in 0..LANES {
        for x in 0..LANES {
            d.push(normalize(V3::new(0.01 * x as f32 + 0.1, 0.01 * y as f32 + 0.1, 1.0)));
        }
    }
    let p =
        Packet { o: vec![o; d.len()], d: d.clone(), t_best: vec![f32::INFINITY; d.len()], active: vec![true; d.len()] };
    let l = lanes(&p);
    let mut w = WideNode { min: [[0.0; WIDTH]; 3], max: [[0.0; WIDTH]; 3], child: [0; WIDTH], meta: [0; WIDTH] };
    // Slot 0: beside the packet (x < 0); slot 1: its face 1 ulp past the last ray's x at z = 10.
    let last = d[d.len() - 1];
    let x_at = last.x * (10.0 / last.z);
    let boxes = [([-2.0f32, -2.0, 9.0], [-1.0f32, 2.0, 11.0]), ([x_at.next_down(), 0.0, 9.0], [5.0, 5.0, 11.0])];
    for (s, (lo, hi)) in boxes.iter().enumerate() {
        for a in 0..3 {
            w.min[a][s] = lo[a];
            w.max[a][s] = hi[a];
        }
        w.meta[s] = SLOT_USED;
    }
    let b = PacketBounds::new(&l.rays, &l.active);
    let (bits, _) = b.cull(&w, f32::INFINITY);
    assert_eq!(bits & 0b11, 0b10, "beside: culled; grazed: kept");
    let mut tally = Tally::default();
    check(&p, &l, &w, &mut tally);
    // With only the first ray active, an inactive lane's garbage must not matter.
    let mut q = Packet { active: vec![false; d.len()], ..p };
    q.active[0] = true;
    q.d[5] = V3::new(f32::NAN, 0.0, 0.0);
    let l = lanes(&q);
    let b = PacketBounds::new(&l.rays, &l.active);
    assert_eq!(b.cull(&w, f32::INFINITY).0 & 1, 0);
}
