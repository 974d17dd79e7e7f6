//! The model's `exp` and `pow` (src/math/fmath.rs) against `f64` references:
//! within 1 ulp of the correctly rounded result. The exhaustive sweeps run in
//! CI (`cargo test --release --test fmath -- --ignored`, a few minutes on two
//! cores); the default run takes every 997th value of the same sweeps.

use rayon::prelude::*;
use wavetrace::math::fmath::{exp, pow};

/// Distance in ulps between two non-negative finite-or-infinite f32 values.
fn ulps(a: f32, b: f32) -> u32 {
    assert!(a >= 0.0 && b >= 0.0, "{a} {b}");
    a.to_bits().abs_diff(b.to_bits())
}

/// The f64 reference rounded to f32 (std's f64 functions are accurate to
/// well under an f64 ulp; one rounding to f32 then gives the correctly
/// rounded value, up to a double rounding that is itself within 1 ulp).
fn pow_ref(x: f32, a: f32) -> f32 {
    (x as f64).powf(a as f64) as f32
}

fn exp_ref(x: f32) -> f32 {
    (x as f64).exp() as f32
}

/// `f32` bit patterns from `lo` to `hi` (inclusive), every `step`-th.
fn sweep(lo: u32, hi: u32, step: usize) -> impl ParallelIterator<Item = f32> {
    let n = (hi - lo) / step as u32;
    (0..=n).into_par_iter().map(move |k| f32::from_bits(lo + k * step as u32))
}

const ALPHAS: [f32; 7] = [1.0, 2.0, 4.81884, 10.0, 30.0, 100.0, 1000.0];

fn check_pow(step: usize) {
    for a in ALPHAS {
        // (0, 1]: from the smallest subnormal to 1.0.
        let worst =
            sweep(1, 1.0f32.to_bits(), step).map(|x| (ulps(pow(x, a), pow_ref(x, a)), x)).max_by_key(|p| p.0).unwrap();
        assert!(
            worst.0 <= 1,
            "pow({}, {a}) = {} vs {}: {} ulps",
            worst.1,
            pow(worst.1, a),
            pow_ref(worst.1, a),
            worst.0
        );
    }
}

fn check_exp(step: usize) {
    // [−104, 0]: from −0 up to −104 in bit patterns.
    let worst = sweep((-0.0f32).to_bits(), (-104.0f32).to_bits(), step)
        .map(|x| (ulps(exp(x), exp_ref(x)), x))
        .max_by_key(|p| p.0)
        .unwrap();
    assert!(worst.0 <= 1, "exp({}) = {} vs {}: {} ulps", worst.1, exp(worst.1), exp_ref(worst.1), worst.0);
}

#[test]
fn pow_within_one_ulp_on_a_sample_of_every_f32_in_0_1() {
    check_pow(997);
}

#[test]
#[ignore = "exhaustive, minutes: run in CI with --ignored"]
fn pow_within_one_ulp_on_every_f32_in_0_1() {
    check_pow(1);
}

#[test]
fn exp_within_one_ulp_on_a_sample_of_every_f32_in_minus104_0() {
    check_exp(997);
}

#[test]
#[ignore = "exhaustive, minutes: run in CI with --ignored"]
fn exp_within_one_ulp_on_every_f32_in_minus104_0() {
    check_exp(1);
}

#[test]
fn pow_within_one_ulp_on_a_million_random_pairs() {
    let mut rng = wavetrace::math::rng::SplitMix64(0x5eed_f00d);
    for _ in 0..1_000_000 {
        // x uniform over the bit patterns of (0, 1]; α uniform in [0.5, 10⁴].
        let x = f32::from_bits(1 + (rng.next_u64() % 1.0f32.to_bits() as u64) as u32);
        let a = 0.5 + (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32 * (1e4 - 0.5);
        let (got, want) = (pow(x, a), pow_ref(x, a));
        assert!(ulps(got, want) <= 1, "pow({x:e}, {a}) = {got:e} vs {want:e}");
    }
}

#[test]
fn edge_cases_follow_ieee_where_the_model_meets_them() {
    assert_eq!(pow(0.3, 0.0), 1.0);
    assert_eq!(pow(1.0, 1e30), 1.0);
    assert_eq!(pow(f32::NAN, 0.0), 1.0);
    assert!(pow(f32::NAN, 2.0).is_nan() && pow(0.5, f32::NAN).is_nan() && pow(-0.5, 2.0).is_nan());
    assert_eq!(pow(0.0, 3.0), 0.0);
    assert_eq!(pow(0.0, -3.0), f32::INFINITY);
    assert_eq!(pow(0.5, f32::INFINITY), 0.0);
    assert_eq!(pow(2.0, f32::INFINITY), f32::INFINITY);
    assert_eq!(pow(f32::INFINITY, 2.0), f32::INFINITY);
    assert_eq!(pow(1e-30, 1e4), 0.0);
    assert_eq!(pow(0.5, 2.0), 0.25);
    assert_eq!(exp(0.0), 1.0);
    assert_eq!(exp(-0.0), 1.0);
    assert_eq!(exp(89.5), f32::INFINITY);
    assert_eq!(exp(-200.0), 0.0);
    assert!(exp(f32::NAN).is_nan());
    // The smallest subnormal region: e^−103.5 is about 1.0e-45.
    assert!(exp(-103.2) > 0.0);
}

/// Values that reach every branch of `pow` and `exp`: the special cases,
/// both sides of the `f64` exponent limits, subnormals, and ordinary ones.
const SPECIAL: [f32; 22] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    1e-30,
    1e-45,
    f32::MIN_POSITIVE,
    0.999_999_94,
    30.0,
    1000.0,
    1e4,
    -104.5,
    -103.2,
    88.7,
    89.5,
    -3.0,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::NAN,
    f32::MAX,
];

/// The 8-wide `pow` and `exp` (`Real` for `F8`: src/math/fmath.rs's `pow8`
/// and `exp8`, and `pow_where` on either of its paths) give, lane by lane,
/// the bits of the scalar calls: on random pairs in and around the model's
/// range, and on every pair of special values in every lane position.
#[test]
fn eight_lane_pow_and_exp_give_the_scalar_bits() {
    use wavetrace::math::lanes::{Real, F8, LANES};
    let mut rng = wavetrace::math::rng::SplitMix64(0xfeed_beef);
    let check = |x: [f32; LANES], a: [f32; LANES], m: u32| {
        let (xv, av) = (F8::from(x), F8::from(a));
        // Through `Real` by name: `wide`'s own (approximate) `exp` is an
        // inherent method of `F8`, which method syntax would pick.
        let (p, e) = (Real::pow(xv, av).to_array(), Real::exp(xv).to_array());
        let mask =
            F8::from(std::array::from_fn::<f32, LANES, _>(|l| f32::from_bits(if m >> l & 1 != 0 { !0 } else { 0 })));
        let w = Real::pow_where(xv, av, mask).to_array();
        for l in 0..LANES {
            assert_eq!(p[l].to_bits(), pow(x[l], a[l]).to_bits(), "pow({:e}, {:e}), lane {l}", x[l], a[l]);
            assert_eq!(e[l].to_bits(), exp(x[l]).to_bits(), "exp({:e}), lane {l}", x[l]);
            let want = if m >> l & 1 != 0 { pow(x[l], a[l]) } else { 0.0 };
            assert_eq!(w[l].to_bits(), want.to_bits(), "pow_where({:e}, {:e}), lane {l}, mask {m:#x}", x[l], a[l]);
        }
    };
    for _ in 0..200_000 {
        let x = std::array::from_fn(|_| match rng.next_u64() % 3 {
            0 => f32::from_bits(1 + (rng.next_u64() % 1.0f32.to_bits() as u64) as u32),
            1 => (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32 * 200.0 - 110.0,
            _ => f32::from_bits(rng.next_u64() as u32),
        });
        let a = std::array::from_fn(|_| 0.5 + (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32 * (1e4 - 0.5));
        check(x, a, rng.next_u64() as u32 & 0xFF);
    }
    for (i, &x) in SPECIAL.iter().enumerate() {
        for (j, &a) in SPECIAL.iter().enumerate() {
            let l = (i + j) % LANES;
            let mut xs = [0.5f32; LANES];
            let mut av = [2.0f32; LANES];
            (xs[l], av[l]) = (x, a);
            check(xs, av, 0xFF);
            check(xs, av, 1 << l);
        }
    }
}
