//! The exact film of WHITTED.md §7: order-independent sums, one correct
//! rounding at the end, checked against an independent rational computation.

use std::cmp::Ordering;
use wavetrace::frame::film::{fixed_to_f32, to_fixed, PixelSum, FRAC_BITS};
use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{Vec3, V3};

const ONE: i128 = 1i128 << 32;

fn shuffle<T>(v: &mut [T], r: &mut Rng) {
    for i in (1..v.len()).rev() {
        let j = (r.next_u64() % (i as u64 + 1)) as usize;
        v.swap(i, j);
    }
}

/// A deposit channel value spanning many magnitudes: tiny (below the film's
/// resolution, subnormal), ordinary, large; never negative.
fn random_channel(r: &mut Rng) -> f32 {
    match r.below(8) {
        0 => 0.0,
        1 => f32::from_bits(1 + r.below(0x7F_FFFF)), // subnormal
        2 => r.f() * 1e-9,                           // around the 2^-32 resolution
        3 => r.f() * 1e-3,
        4 => r.f(),
        5 => r.f() * 100.0,
        6 => r.f() * 1e6,
        _ => r.f() * 3e9, // beyond i64 range once scaled by 2^32
    }
}

fn sum_of(deps: &[Vec3]) -> PixelSum {
    let mut s = PixelSum::default();
    for &d in deps {
        s.deposit(d);
    }
    s
}

fn bits(v: Vec3) -> [u32; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

#[test]
fn pixelsum_shuffled_deposits_identical_bits() {
    let mut r = Rng::new(1234);
    for trial in 0..40 {
        let n = 1 + r.below(3000) as usize;
        let mut deps: Vec<Vec3> =
            (0..n).map(|_| V3::new(random_channel(&mut r), random_channel(&mut r), random_channel(&mut r))).collect();
        let base = sum_of(&deps);
        // The sum is the integer sum of the individual conversions.
        let (mut er, mut eg, mut eb) = (0i128, 0i128, 0i128);
        for d in &deps {
            er += to_fixed(d.x);
            eg += to_fixed(d.y);
            eb += to_fixed(d.z);
        }
        assert_eq!((base.r, base.g, base.b), (er, eg, eb), "trial {trial}");
        let spp = 1 + r.below(64);
        let resolved = base.resolve(spp);
        for s in 0..6 {
            shuffle(&mut deps, &mut r);
            let other = sum_of(&deps);
            assert_eq!(other, base, "trial {trial} shuffle {s}: PixelSum differs");
            assert_eq!(bits(other.resolve(spp)), bits(resolved), "trial {trial} shuffle {s}: resolve differs");
            // Split into chunks summed separately, then added (the wavefront way).
            let cut = r.below(n as u32 + 1) as usize;
            let mut a = sum_of(&deps[..cut]);
            let b = sum_of(&deps[cut..]);
            a.add(&b);
            assert_eq!(a, base, "trial {trial} shuffle {s}: chunked sum differs");
            assert_eq!(bits(a.resolve(spp)), bits(resolved));
        }
        // Reversed order too.
        deps.reverse();
        assert_eq!(sum_of(&deps), base);
    }
}

#[test]
fn pixelsum_float_order_would_differ_but_film_does_not() {
    // A set where f32 summation is order-dependent: 1e8 + 1 + … loses the ones.
    let mut deps = vec![V3::new(1.0e8, 0.0, 0.0)];
    deps.extend(std::iter::repeat_n(V3::new(1.0, 0.0, 0.0), 100));
    let fwd = sum_of(&deps);
    deps.reverse();
    let rev = sum_of(&deps);
    assert_eq!(fwd, rev);
    assert_eq!(fwd.r, (100_000_000i128 + 100) * ONE);
    assert_eq!(fwd.resolve(1).x, 100_000_100.0);
    // The naive float sums differ, so the test above is not vacuous.
    let naive_fwd = deps.iter().rev().fold(0.0f32, |a, d| a + d.x);
    let naive_rev = deps.iter().fold(0.0f32, |a, d| a + d.x);
    assert_ne!(naive_fwd.to_bits(), naive_rev.to_bits());
}

#[test]
fn to_fixed_known_values_round_half_away_from_zero() {
    let p = |e: i32| 2f32.powi(e);
    assert_eq!(FRAC_BITS, 32);
    assert_eq!(to_fixed(0.0), 0);
    assert_eq!(to_fixed(-0.0), 0);
    assert_eq!(to_fixed(f32::NAN), 0);
    assert_eq!(to_fixed(1.0), ONE);
    assert_eq!(to_fixed(-1.0), -ONE);
    assert_eq!(to_fixed(p(-32)), 1);
    assert_eq!(to_fixed(0.5 * p(-32)), 1, "0.5 ulp rounds away from zero");
    assert_eq!(to_fixed(-0.5 * p(-32)), -1, "−0.5 ulp rounds away from zero");
    assert_eq!(to_fixed(1.5 * p(-32)), 2);
    assert_eq!(to_fixed(2.5 * p(-32)), 3, "half away from zero, not to even");
    assert_eq!(to_fixed(-2.5 * p(-32)), -3);
    assert_eq!(to_fixed(0.25 * p(-32)), 0);
    assert_eq!(to_fixed(f32::from_bits((0.5 * p(-32)).to_bits() - 1)), 0, "just below half rounds down");
    assert_eq!(to_fixed(f32::from_bits((0.5 * p(-32)).to_bits() + 1)), 1);
    assert_eq!(to_fixed(f32::from_bits(1)), 0, "smallest subnormal");
    assert_eq!(to_fixed(1e-20), 0);
    // 0.1f32 = 13421773·2^-27 exactly, so 0.1·2^32 = 13421773·32.
    assert_eq!(to_fixed(0.1), 13_421_773 * 32);
    // 1 + 2^-23 is exact in fixed point.
    assert_eq!(to_fixed(1.0 + p(-23)), ONE + (1 << 9));
    // Around and beyond the i64 range of the scaled value.
    assert_eq!(to_fixed(2.0e9), 2_000_000_000i128 * ONE);
    assert_eq!(to_fixed(3.0e9), 3_000_000_000i128 * ONE);
    assert_eq!(to_fixed(-3.0e9), -3_000_000_000i128 * ONE);
    assert_eq!(to_fixed(p(31)), 1i128 << 63);
    assert_eq!(to_fixed(p(40)), 1i128 << 72);
    // Every f32 that is a multiple of 2^-32 converts exactly.
    let mut r = Rng::new(3);
    for _ in 0..100_000 {
        let k = (r.next_u64() >> 40) as i64 - (1 << 23); // 24-bit signed
        let e = r.below(60) as i32 - 32; // k·2^e with e ≥ −32
        let x = k as f32 * p(e);
        let want = (k as i128) << (e + 32);
        assert_eq!(to_fixed(x), want, "to_fixed({x:e}) = k·2^{e}");
    }
}

/// `x` (positive, normal) as `m·2^e`, `m` a 24-bit integer.
fn decompose(x: f32) -> (u128, i32) {
    let b = x.to_bits();
    let ex = ((b >> 23) & 0xFF) as i32;
    assert!(ex > 0 && ex < 255, "{x} not a positive normal");
    (((b & 0x7F_FFFF) | 0x80_0000) as u128, ex - 127 - 23)
}

/// The exact midpoint of two positive normal f32 values, as `M·2^K`.
fn midpoint(a: f32, b: f32) -> (u128, i32) {
    let (ma, ea) = decompose(a);
    let (mb, eb) = decompose(b);
    let e = ea.min(eb);
    ((ma << (ea - e)) + (mb << (eb - e)), e - 1)
}

/// Compare the rational `a/d` with `M·2^K` exactly.
fn cmp_rational(a: u128, d: u128, (m, k): (u128, i32)) -> Ordering {
    let md = m * d;
    if k >= 0 {
        assert!(md.leading_zeros() as i32 > k, "overflow");
        a.cmp(&(md << k))
    } else {
        assert!(a.leading_zeros() as i32 > -k, "overflow");
        (a << -k).cmp(&md)
    }
}

/// The f32 nearest to `n / (spp·2^32)`, ties to even, found by exact
/// comparison with the midpoints between neighbouring f32 values.
fn nearest_f32(n: i128, spp: u32) -> f32 {
    if n == 0 {
        return 0.0;
    }
    let a = n.unsigned_abs();
    let d = (spp as u128) << 32;
    let mut c = (a as f64 / d as f64) as f32; // within an ulp or so
    let even = |x: f32| x.to_bits() & 1 == 0;
    loop {
        let lo = f32::from_bits(c.to_bits() - 1);
        let hi = f32::from_bits(c.to_bits() + 1);
        match cmp_rational(a, d, midpoint(lo, c)) {
            Ordering::Less => {
                c = lo;
                continue;
            }
            Ordering::Equal => {
                c = if even(lo) { lo } else { c };
                break;
            }
            Ordering::Greater => {}
        }
        match cmp_rational(a, d, midpoint(c, hi)) {
            Ordering::Greater => {
                c = hi;
                continue;
            }
            Ordering::Equal => {
                c = if even(hi) { hi } else { c };
                break;
            }
            Ordering::Less => break,
        }
    }
    if n < 0 {
        -c
    } else {
        c
    }
}

#[test]
fn fixed_to_f32_random_equals_independent_nearest() {
    let mut r = Rng::new(77);
    for i in 0..300_000 {
        let bitsn = 1 + r.below(100);
        let raw = ((r.next_u64() as u128) << 64 | r.next_u64() as u128) >> (128 - bitsn);
        let raw = raw | 1 << (bitsn - 1); // exactly `bitsn` bits
        let n = if r.below(2) == 0 { raw as i128 } else { -(raw as i128) };
        let spp = 1 + r.below(63);
        let got = fixed_to_f32(n, spp);
        let want = nearest_f32(n, spp);
        assert_eq!(got.to_bits(), want.to_bits(), "#{i}: fixed_to_f32({n}, {spp}) = {got:e}, nearest is {want:e}");
    }
}

#[test]
fn fixed_to_f32_exact_in_f64_equals_f64_value() {
    // n = m·spp with m < 2^53: n/(spp·2^32) = m/2^32 is exact in f64, so one
    // f64 → f32 rounding gives the correctly rounded result.
    let mut r = Rng::new(78);
    for i in 0..200_000 {
        let m = (r.next_u64() >> (11 + r.below(50))) as i128;
        let m = if r.below(2) == 0 { m } else { -m };
        let spp = 1 + r.below(63);
        let n = m * spp as i128;
        let exact = m as f64 / 4294967296.0; // exact: |m| < 2^53
        assert_eq!(exact * 4294967296.0, m as f64);
        let want = exact as f32;
        let got = fixed_to_f32(n, spp);
        assert_eq!(got.to_bits(), want.to_bits(), "#{i}: m={m} spp={spp}: {got:e} vs {want:e}");
    }
}

#[test]
fn fixed_to_f32_ties_go_to_even() {
    let s = |k: i32| 1i128 << k;
    for spp in [1u32, 3, 5, 7, 63] {
        let sp = spp as i128;
        for shift in [0, 10, 32, 60] {
            // (2^24 + 1)·2^shift·spp / (spp·2^32): exactly halfway between
            // 2^24 and 2^24 + 2 (in units of 2^(shift−32)); even is 2^24.
            let unit = 2f64.powi(shift - 32);
            let n = ((s(24) + 1) << shift) * sp;
            assert_eq!(fixed_to_f32(n, spp) as f64, (s(24) as f64) * unit, "spp {spp} shift {shift}: tie down to even");
            assert_eq!(fixed_to_f32(-n, spp) as f64, -(s(24) as f64) * unit);
            let n = ((s(24) + 3) << shift) * sp;
            assert_eq!(
                fixed_to_f32(n, spp) as f64,
                ((s(24) + 4) as f64) * unit,
                "spp {spp} shift {shift}: tie up to even"
            );
            // One above or below the tie breaks it (sticky bit).
            let n = ((s(24) + 1) << shift) * sp + 1;
            assert_eq!(
                fixed_to_f32(n, spp) as f64,
                ((s(24) + 2) as f64) * unit,
                "spp {spp} shift {shift}: just above tie"
            );
            let n = ((s(24) + 3) << shift) * sp - 1;
            assert_eq!(
                fixed_to_f32(n, spp) as f64,
                ((s(24) + 2) as f64) * unit,
                "spp {spp} shift {shift}: just below tie"
            );
        }
    }
    // Rounding up across a binade boundary: (2^25 − 1)/2^32 → 2^25/2^32.
    assert_eq!(fixed_to_f32(s(25) - 1, 1), 2f32.powi(-7));
    assert_eq!(fixed_to_f32(0, 7).to_bits(), 0.0f32.to_bits());
    assert_eq!(fixed_to_f32(ONE, 1), 1.0);
    assert_eq!(fixed_to_f32(3 * ONE, 3), 1.0);
    assert_eq!(fixed_to_f32(ONE, 3), (1.0f64 / 3.0) as f32);
    assert_eq!(fixed_to_f32(1, 1), 2f32.powi(-32));
}

#[test]
fn resolve_is_fixed_to_f32_per_channel() {
    let mut r = Rng::new(9);
    for _ in 0..1000 {
        let s = PixelSum {
            r: (r.next_u64() >> r.below(64)) as i128,
            g: -((r.next_u64() >> r.below(64)) as i128),
            b: ((r.next_u64() as i128) << 30) >> r.below(64),
            ..Default::default()
        };
        let spp = 1 + r.below(64);
        let v = s.resolve(spp);
        assert_eq!(v.x.to_bits(), fixed_to_f32(s.r, spp).to_bits());
        assert_eq!(v.y.to_bits(), fixed_to_f32(s.g, spp).to_bits());
        assert_eq!(v.z.to_bits(), fixed_to_f32(s.b, spp).to_bits());
    }
}

#[test]
fn fixed_roundtrip_multiples_of_resolution_exact() {
    let mut r = Rng::new(11);
    for _ in 0..100_000 {
        let x = random_channel(&mut r);
        let q = to_fixed(x);
        let back = fixed_to_f32(q, 1);
        // `back` is the correctly rounded q·2^-32; for x ≥ 2^-8 (24 bits above
        // the 2^-32 resolution) x is itself a multiple of 2^-32 and returns.
        if x >= 2f32.powi(-8) {
            assert_eq!(back.to_bits(), x.to_bits(), "{x:e}");
        }
        assert!((back as f64 - x as f64).abs() <= 2f64.powi(-33) + 1e-300, "{x:e} → {back:e}");
    }
}

/// WHITTED.md §7: the integer must have "room for the brightest sky times
/// spp"; frame/film.rs documents that deposits are clamped to ±2^94 in fixed point
/// so that no sum can overflow an i128.
#[test]
fn to_fixed_huge_values_clamped_to_documented_2pow94() {
    let limit = 1i128 << 94;
    for x in [1e20f32, 1e28, 1e30, f32::MAX, f32::INFINITY] {
        let q = to_fixed(x);
        assert!(
            q > 0 && q <= limit,
            "to_fixed({x:e}) = {q} (2^{:.1}) exceeds the documented clamp 2^94",
            (q as f64).log2()
        );
        assert_eq!(to_fixed(-x), -q);
    }
}

#[test]
fn pixelsum_many_huge_deposits_do_not_overflow() {
    // A very bright sky (or a light at distance ~0) deposits a huge value
    // every sample; the sum over samples must stay a huge positive number.
    for x in [1e30f32, f32::MAX] {
        let spp = 64u32;
        let r = std::panic::catch_unwind(|| {
            let mut s = PixelSum::default();
            for _ in 0..spp {
                s.deposit(V3::new(x, 1.0, 0.0));
            }
            s
        });
        let s = match r {
            Ok(v) => v,
            Err(_) => panic!("summing {spp} deposits of {x:e} overflowed (panicked)"),
        };
        assert!(s.r > 0, "summing {spp} deposits of {x:e} wrapped to {}", s.r);
        let v = s.resolve(spp);
        assert!(v.x > 1e18, "pixel of {spp}×{x:e} resolved to {}", v.x);
        assert_eq!(v.y, 1.0);
    }
}

#[test]
fn a_non_finite_deposit_makes_the_pixel_nan_instead_of_vanishing() {
    let mut s = PixelSum::default();
    s.deposit(V3::new(0.5, 0.5, 0.5));
    assert!(s.resolve(1).is_finite());
    s.deposit(V3::new(f32::NAN, 0.0, 0.0));
    let v = s.resolve(1);
    assert!(v.x.is_nan() && v.y.is_nan() && v.z.is_nan());
    let mut t = PixelSum::default();
    t.deposit(V3::new(0.0, f32::INFINITY, 0.0));
    assert!(t.resolve(2).y.is_nan());
}

/// 2^33 deposits of the clamp 2^94 make 2^127, one more than `i128::MAX`.
/// The film must not wrap (a wrapped sum is a plausible, wrong pixel, the
/// same in both engines): the channel saturates to +∞, which the finite
/// checks report.
#[test]
fn a_sum_past_the_i128_range_saturates_instead_of_wrapping() {
    let huge = V3::new(1e30, 1.0, 0.0); // red clamps to 2^94
    let mut s = PixelSum::default();
    s.deposit(huge);
    assert_eq!(s.r, 1i128 << 94);
    // Doubling 32 times: the sum of 2^32 such deposits (2^126), still exact.
    for _ in 0..32 {
        let c = s;
        s.add(&c);
    }
    assert_eq!(s.r, 1i128 << 126);
    assert!(!s.saturated() && s.resolve(1).is_finite());
    // 2^33 − 1 deposits: 2^127 − 2^94, the largest sum that fits.
    // (2^32 − 1 single deposits one by one would take too long: their sum
    // goes in at once, then the deposit path is checked at the boundary.)
    let mut fits = s;
    fits.r += (1i128 << 126) - (1i128 << 94);
    assert!(!fits.saturated());
    assert!(fits.resolve(1).x.is_finite() && fits.resolve(1).x > 1e28);
    // One more deposit of 2^94 reaches 2^127: saturated, +∞ in red only.
    fits.deposit(huge);
    assert!(fits.saturated());
    let v = fits.resolve(1);
    assert_eq!(v.x, f32::INFINITY, "the red sum wrapped to {}", fits.r);
    assert!(v.y.is_finite() && v.z == 0.0);
    // The same through `add` (how sums of samples or tiles combine).
    let mut t = s;
    t.add(&s);
    assert!(t.saturated() && t.resolve(4).x == f32::INFINITY);
    // Downward: −∞.
    let mut n = PixelSum::default();
    n.deposit(V3::new(-1e30, 0.0, 0.0));
    for _ in 0..33 {
        let c = n;
        n.add(&c);
    }
    // 2^33 deposits of −2^94 make −2^127 = i128::MIN, which fits; one more does not.
    assert_eq!(n.r, i128::MIN);
    assert!(!n.saturated());
    n.deposit(V3::new(-1.0, 0.0, 0.0));
    assert_eq!(n.resolve(1).x, f32::NEG_INFINITY);
    // The image of such a pixel is reported by the finite check.
    let mut img = wavetrace::frame::film::Image::new(2, 1);
    img.set(1, 0, fits.resolve(1));
    assert_eq!(img.first_non_finite().map(|p| (p.0, p.1)), Some((1, 0)));
}

/// The carry makes the sum exact past the `i128` range, so it stays
/// independent of the order of deposits: going past the top and coming back
/// gives the same pixel as never leaving the range.
#[test]
fn a_sum_that_leaves_the_i128_range_and_returns_is_exact_in_every_order() {
    let mut big = PixelSum::default();
    big.deposit(V3::new(1e30, 1e30, 1e30));
    for _ in 0..32 {
        let c = big;
        big.add(&c); // 2^126 in every channel
    }
    let mut neg = PixelSum::default();
    neg.deposit(V3::new(-1e30, -1e30, -1e30));
    for _ in 0..32 {
        let c = neg;
        neg.add(&c); // −2^126
    }
    let mut small = PixelSum::default();
    small.deposit(V3::new(0.25, 0.5, 1.0));
    let parts = [big, big, big, neg, neg, neg, small];
    let mut r = Rng::new(5);
    let mut first: Option<PixelSum> = None;
    for _ in 0..50 {
        let mut order = parts;
        shuffle(&mut order, &mut r);
        let mut s = PixelSum::default();
        for p in &order {
            s.add(p);
        }
        assert!(!s.saturated());
        assert_eq!(s.resolve(1).to_array(), [0.25, 0.5, 1.0]);
        match first {
            None => first = Some(s),
            Some(f) => assert_eq!(f, s),
        }
    }
}

/// A channel value aimed at `deposit8`'s edges: exact halves of the film's
/// unit (`k + 1/2` after scaling, both signs), values a few ulps around the
/// 2^19 switch to the lane-by-lane path, ±0, subnormals, NaN, ±∞, huge.
fn edge_channel(r: &mut Rng) -> f32 {
    let sign = if r.below(2) == 0 { 1.0 } else { -1.0 };
    match r.below(10) {
        0 => sign * 0.0,
        1 => sign * (r.below(1 << 20) as f32 + 0.5) / 4_294_967_296.0, // k + 1/2 units
        2 => sign * (r.below(1 << 22) as f32 + 0.5) * 2f32.powi(-(r.below(40) as i32)), // halves at many scales
        3 => {
            let b = 524_288f32.to_bits() as i64 + r.below(9) as i64 - 4;
            sign * f32::from_bits(b as u32) // 2^19 ± 4 ulps
        }
        4 => sign * f32::from_bits(1 + r.below(0x7F_FFFF)),
        5 => [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, -f32::MAX][r.below(5) as usize],
        6 => sign * r.f() * 1e9,
        7 => sign * r.f() * 5e5,
        _ => sign * random_channel(r),
    }
}

/// `deposit8` is eight `deposit` calls, bit for bit: sums, carries and the
/// non-finite flag, for any lane mask, with pixels repeated across lanes.
#[test]
fn deposit8_is_eight_deposits() {
    use wavetrace::frame::film::deposit8;
    use wavetrace::math::lanes::F8;
    let mut r = Rng::new(0xf11e8);
    for trial in 0..200_000 {
        let pixels = 1 + r.below(12) as usize;
        let mut fast = vec![PixelSum::default(); pixels];
        // Start from sums near the i128 limits now and then, so that wraps happen.
        if trial % 97 == 0 {
            fast[0].r = i128::MAX - (1 << 40);
            fast[0].g = i128::MIN + (1 << 40);
        }
        let mut slow = fast.clone();
        let pixel: [u32; 8] = std::array::from_fn(|_| r.below(pixels as u32));
        let lanes = r.below(256) | if r.below(4) == 0 { 0xff } else { 0 };
        let ch = |r: &mut Rng| -> [f32; 8] {
            let mode = r.below(3);
            std::array::from_fn(|_| if mode == 0 { random_channel(r) } else { edge_channel(r) })
        };
        let (x, y, z) = (ch(&mut r), ch(&mut r), ch(&mut r));
        deposit8(&mut fast, &pixel, lanes, V3::new(F8::from(x), F8::from(y), F8::from(z)));
        for l in 0..8 {
            if lanes & (1 << l) != 0 {
                slow[pixel[l] as usize].deposit(V3::new(x[l], y[l], z[l]));
            }
        }
        assert_eq!(fast, slow, "trial {trial}: lanes {lanes:#x} pixels {pixel:?} x {x:?} y {y:?} z {z:?}");
    }
}

/// `resolve` takes its fast path only where one rounding gives the nearest
/// f32: sums just inside and outside ±2^53, and sums whose f64 rounding
/// would land on an f32 tie (`2^k + 2^(k−24) + 1`, a double rounding trap),
/// against the independent rational rounding, at several `spp`.
#[test]
fn resolve_is_exact_at_the_fast_paths_edges() {
    let mut sums: Vec<i128> = Vec::new();
    for d in -3000i128..3000 {
        sums.push((1 << 53) + d);
        sums.push(-(1 << 53) + d);
    }
    for k in 53..100 {
        let tie = (1i128 << k) + (1i128 << (k - 24));
        for d in [-1i128, 1, 2, 3] {
            sums.push(tie + d);
            sums.push(-(tie + d));
        }
    }
    for (i, &n) in sums.iter().enumerate() {
        let spp = [1u32, 2, 4, 3][i % 4];
        let s = PixelSum { r: n, g: -n, b: n / 3, ..Default::default() };
        let v = s.resolve(spp);
        assert_eq!(v.x.to_bits(), nearest_f32(n, spp).to_bits(), "r {n} spp {spp}");
        assert_eq!(v.y.to_bits(), nearest_f32(-n, spp).to_bits(), "g {} spp {spp}", -n);
        assert_eq!(v.z.to_bits(), nearest_f32(n / 3, spp).to_bits(), "b {} spp {spp}", n / 3);
    }
}
