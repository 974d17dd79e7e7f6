//! The traversals' node test ([`node_planes`]) never rejects a box that the
//! widened slab test ([`slab_planes`]) enters, per ray: the wavefront
//! engine's single rays and large packets prune with the first, the
//! reference with the second, and their images agree only if every box the
//! second enters (so every primitive hit inside it, WHITTED.md §3) is one
//! the first enters too, with an entry no later than its limit.
//!
//! The ray–box pairs are aimed where the cheaper test could differ: boxes
//! that a ray grazes along an edge (its entry through one face and its
//! exit through another a few ulps apart, so that only the widening makes
//! the interval non-empty), faces through the origin, a best `t` within
//! ulps of the widened entry, zero, −0, tiny and subnormal direction
//! components, directions scaled far from unit length, far origins, and
//! whole scenes scaled down to distances near and below the smallest
//! normal float. `scripts/broken_builds.sh` sets [`NODE_SCALE`] to 1 and
//! shows this test failing.

mod common;

use common::targets::{comp, pick, ulps, unit, with};
use wavetrace::geometry::slab::{
    box_planes, node_limit, node_planes, scale_out, slab_interval, slab_planes, NODE_SCALE,
};
use wavetrace::geometry::Ray;
use wavetrace::math::lanes::{mask_lane, Real, F8, LANES};
use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{Vec3, V3};

/// One ray, one box, one best `t`.
#[derive(Clone, Copy, Debug)]
struct Case {
    o: Vec3,
    d: Vec3,
    lo: Vec3,
    hi: Vec3,
    t_best: f32,
}

/// A targeted case: a ray, a box placed on or beside it, a best `t`.
fn case(rng: &mut Rng) -> Case {
    // The scene's scale: ordinary, far from the origin, or shrunk to where
    // plane distances and entries are subnormal or near the smallest normal.
    let scale = pick(rng, &[1.0f32, 1e-3, 1e3, 1e6, 1e-30, 1e-36, 1e-38, 1e-40]);
    let o = V3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).scale(scale);
    let mut d = unit(rng);
    if rng.f() < 0.35 {
        let a = rng.below(3) as usize;
        d = with(d, a, pick(rng, &[0.0f32, -0.0, 1e-30, -1e-30, 1e-40, -1e-40, f32::MIN_POSITIVE]));
    }
    // Directions of other lengths (shadow rays to a light need not be unit).
    d = d.scale(pick(rng, &[1.0f32, 1.0, 1e-20, 1e20, 3.0e-39, 1e37]));
    let t = pick(rng, &[0.0f32, 1e-3, 0.5, 2.0, 100.0]) * rng.f() * scale / comp_len(d);
    let at = o + d.scale(t);
    let size = scale * pick(rng, &[1e-6f32, 1e-3, 0.1, 1.0, 10.0]);
    let h = V3::new(rng.f(), rng.f(), rng.f()).scale(size);
    let c = at + unit(rng).scale(size * pick(rng, &[0.0f32, 0.5, 1.0, 2.0]) * rng.f());
    let (mut lo, mut hi) = (c - h, c + h);
    let face = |rng: &mut Rng, lo: &mut Vec3, hi: &mut Vec3, a: usize, x: f32| {
        if rng.f() < 0.5 {
            *lo = with(*lo, a, x);
            *hi = with(*hi, a, comp(*hi, a).max_cs(x));
        } else {
            *hi = with(*hi, a, x);
            *lo = with(*lo, a, comp(*lo, a).min_cs(x));
        }
    };
    match rng.below(6) {
        // Two faces through the ray's point, each a few ulps off: the ray
        // grazes an edge, entering and leaving at almost the same `t`.
        0..=2 => {
            let a = rng.below(3) as usize;
            let b = (a + 1 + rng.below(2) as usize) % 3;
            let (ka, kb) = (rng.below(9) as i32 - 4, rng.below(9) as i32 - 4);
            face(rng, &mut lo, &mut hi, a, ulps(comp(at, a), ka));
            face(rng, &mut lo, &mut hi, b, ulps(comp(at, b), kb));
        }
        // One face through the ray's point.
        3 => {
            let a = rng.below(3) as usize;
            let k = rng.below(7) as i32 - 3;
            face(rng, &mut lo, &mut hi, a, ulps(comp(at, a), k));
        }
        // The origin on a face or within ulps of it.
        4 => {
            let a = rng.below(3) as usize;
            let k = rng.below(5) as i32 - 2;
            face(rng, &mut lo, &mut hi, a, ulps(comp(o, a), k));
        }
        // A flat box.
        _ => {
            let a = rng.below(3) as usize;
            hi = with(hi, a, comp(lo, a));
        }
    }
    let ray = Ray::new(o, d);
    let (near, far) = box_planes::<f32>(lo, hi, ray.inv);
    let (enter, _) = slab_interval::<f32>(near, far, ray.o, ray.inv);
    let t_best = match rng.below(4) {
        0 => f32::INFINITY,
        1 => rng.f() * 4.0 * t.abs().max_cs(scale),
        // Just at the widened entry: where the limit decides.
        _ => ulps(enter, rng.below(5) as i32 - 2),
    };
    Case { o, d, lo, hi, t_best }
}

fn comp_len(d: Vec3) -> f32 {
    let l = (d.x * d.x + d.y * d.y + d.z * d.z).sqrt();
    if l.is_finite() && l > 0.0 {
        l
    } else {
        1.0
    }
}

#[derive(Default, Debug)]
struct Tally {
    cases: u64,
    entered: u64,
    /// Entered by the widened test although its unwidened interval is empty.
    entered_by_widening: u64,
    /// Entered by the widened test although its unwidened entry is past `t_best`.
    entered_past_limit: u64,
    /// Entered at a distance below the smallest normal float.
    entered_subnormal: u64,
    /// Rejected with room to spare: the ray's unwidened entry (above
    /// 1e-20) is past its exit or its best `t` by more than 1e-4 of itself,
    /// or its exit is behind it; and of those, entered by the node test
    /// (which must be none: its margins are 2⁻¹⁸ of the entry).
    clearly_out: u64,
    clearly_out_entered: u64,
}

/// The widened test's verdict and the node test's, scalar.
fn verdicts(c: &Case) -> (bool, (bool, f32), f32) {
    let ray = Ray::new(c.o, c.d);
    let (near, far) = box_planes::<f32>(c.lo, c.hi, ray.inv);
    let (old, _) = slab_planes::<f32>(near, far, ray.o, ray.inv, c.t_best);
    let inv_far = V3::new(scale_out(ray.inv.x), scale_out(ray.inv.y), scale_out(ray.inv.z));
    let limit = node_limit(c.t_best);
    (old, node_planes::<f32>(near, far, ray.o, ray.inv, inv_far, limit), limit)
}

fn check(c: &Case, t: &mut Tally) {
    let (old, (new, enter), limit) = verdicts(c);
    t.cases += 1;
    let ray = Ray::new(c.o, c.d);
    let (near, far) = box_planes::<f32>(c.lo, c.hi, ray.inv);
    let tn = [(near.x - c.o.x) * ray.inv.x, (near.y - c.o.y) * ray.inv.y, (near.z - c.o.z) * ray.inv.z];
    let tf = [(far.x - c.o.x) * ray.inv.x, (far.y - c.o.y) * ray.inv.y, (far.z - c.o.z) * ray.inv.z];
    // The unwidened interval, NaN distances ignored.
    let e = tn[2].max_cs(tn[1].max_cs(tn[0].max_cs(f32::NEG_INFINITY)));
    let x = tf[2].min_cs(tf[1].min_cs(tf[0].min_cs(f32::INFINITY)));
    if old {
        t.entered += 1;
        assert!(new, "the node test rejects a box the slab test enters: {c:?}");
        assert!(enter <= limit, "entry {enter} past the node limit {limit}: {c:?}");
        t.entered_by_widening += (e > x) as u64;
        t.entered_past_limit += (e > c.t_best) as u64;
        t.entered_subnormal += (e > 0.0 && e < f32::MIN_POSITIVE) as u64;
    } else if x <= 0.0 || (e > 1e-20 && (e > x * (1.0 + 1e-4) || e > c.t_best * (1.0 + 1e-4))) {
        t.clearly_out += 1;
        t.clearly_out_entered += new as u64;
    }
}

#[test]
fn the_node_test_enters_every_box_the_slab_test_enters() {
    let mut rng = Rng::new(0xbb67ae8584caa73b);
    let mut t = Tally::default();
    while t.cases < 2_000_000 {
        check(&case(&mut rng), &mut t);
    }
    eprintln!("{t:?}");
    // The cases must reach the margins the node test replaces, or they prove nothing.
    assert!(t.entered_by_widening > 10_000, "only {} entries decided by the widening", t.entered_by_widening);
    assert!(t.entered_past_limit > 10_000, "only {} entries decided by the limit's widening", t.entered_past_limit);
    assert!(t.entered_subnormal > 1_000, "only {} subnormal entries", t.entered_subnormal);
    // And it must stay a test: a box clearly out of reach is rejected.
    assert!(t.clearly_out > 100_000, "only {} boxes clearly out of reach", t.clearly_out);
    assert_eq!(t.clearly_out_entered, 0, "the node test entered boxes clearly out of reach");
}

/// The eight-lane form answers as the scalar one, lane by lane.
#[test]
fn the_node_test_is_the_same_on_eight_lanes() {
    let mut rng = Rng::new(0x3c6ef372fe94f82b);
    for _ in 0..20_000 {
        let cs: Vec<Case> = (0..LANES).map(|_| case(&mut rng)).collect();
        let f = |g: &dyn Fn(&Case) -> f32| F8::from(std::array::from_fn::<f32, LANES, _>(|i| g(&cs[i])));
        let v = |g: &dyn Fn(&Case) -> Vec3| V3::new(f(&|c| g(c).x), f(&|c| g(c).y), f(&|c| g(c).z));
        let ray = Ray::new(v(&|c| c.o), v(&|c| c.d));
        let (near, far) = box_planes::<F8>(v(&|c| c.lo), v(&|c| c.hi), ray.inv);
        let inv_far = v(&|c| {
            let r = Ray::new(c.o, c.d);
            V3::new(scale_out(r.inv.x), scale_out(r.inv.y), scale_out(r.inv.z))
        });
        let (hit, enter) = node_planes::<F8>(near, far, ray.o, ray.inv, inv_far, f(&|c| node_limit(c.t_best)));
        for (l, c) in cs.iter().enumerate() {
            let (_, (h1, e1), _) = verdicts(c);
            assert_eq!(mask_lane(hit, l), h1, "{c:?}");
            assert_eq!(enter.to_array()[l].to_bits(), e1.to_bits(), "{c:?}");
        }
    }
}

/// `scale_out` moves every float away from zero by at least the factor
/// [`NODE_SCALE`], exactly (checked in `f64`, where the product is exact),
/// keeping its sign; infinities and NaN stay.
#[test]
fn scale_out_moves_every_float_out_by_the_factor() {
    let mut rng = Rng::new(0xa54ff53a5f1d36f1);
    let k = NODE_SCALE as f64;
    let special = [0.0f32, -0.0, f32::MIN_POSITIVE, -f32::MIN_POSITIVE, 1e-45, -1e-45, f32::MAX, -f32::MAX, 1.0, -1.0];
    let randoms = (0..2_000_000).map(|_| f32::from_bits(rng.next_u64() as u32));
    for x in special.into_iter().chain(randoms) {
        let y = scale_out(x);
        if x.is_nan() {
            assert!(y.is_nan());
            continue;
        }
        if x.is_infinite() {
            assert_eq!(y, x);
            continue;
        }
        assert_eq!(y.is_sign_negative(), x.is_sign_negative(), "{x:e}");
        assert!((y as f64).abs() >= (x as f64).abs() * k, "scale_out({x:e}) = {y:e}");
    }
    // The margin the proof of `node_planes` needs: NODE_SCALE·(1 − u) ≥
    // (1 + W)(1 + u)²/((1 − W)(1 − u)), u = 2⁻²⁴, W = 2⁻²⁰ (in f64, whose
    // rounding is far below the margin).
    let (u, w) = (2f64.powi(-24), 2f64.powi(-20));
    let k = std::hint::black_box(NODE_SCALE) as f64;
    assert!(k * (1.0 - u) >= (1.0 + w) * (1.0 + u) * (1.0 + u) / ((1.0 - w) * (1.0 - u)), "NODE_SCALE {k} too small");
}
