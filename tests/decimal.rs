//! `scene::decimal::parse_f32` is `str::parse::<f32>` bit for bit, Ok or Err
//! alike, on the short decimals its fast path takes and on everything near
//! its edges (2^24, ten digits after the point, signs, points, junk).

use wavetrace::math::rng::Rng;
use wavetrace::scene::decimal::parse_f32;

fn same(s: &str) {
    match (parse_f32(s), s.parse::<f32>()) {
        (Ok(a), Ok(b)) => assert_eq!(a.to_bits(), b.to_bits(), "{s:?}: {a:e} vs {b:e}"),
        (Err(_), Err(_)) => {}
        (a, b) => panic!("{s:?}: {a:?} vs {b:?}"),
    }
}

#[test]
fn edge_strings() {
    for s in [
        "",
        "-",
        ".",
        "-.",
        "..",
        "1..",
        "1.2.3",
        "+1",
        "1e5",
        "1E-3",
        "inf",
        "-inf",
        "NaN",
        " 1",
        "1 ",
        "0",
        "-0",
        "-0.0",
        "0.",
        ".5",
        "-.5",
        "5.",
        "00000000000000000001",
        "000000000000000000001",
        "16777216",
        "16777217",
        "16777215",
        "-16777217",
        "1677721.7",
        "0.0000000001",
        "0.00000000001",
        "1.0000000000",
        "9999999999",
        "0.1",
        "0.2",
        "0.3",
        "3.4028235e38",
        "340282350000000000000000000000000000000",
        "1-",
        "1a",
        "-a",
        "٣",
    ] {
        same(s);
    }
}

#[test]
fn random_short_decimals() {
    let mut rng = Rng::new(0xdec1);
    let mut s = String::new();
    for _ in 0..1_000_000 {
        s.clear();
        if rng.below(2) == 0 {
            s.push('-');
        }
        let digits = 1 + rng.below(12);
        let point = rng.below(digits + 2);
        for i in 0..digits {
            if i == point {
                s.push('.');
            }
            // Mostly small leading digits, so that many stay at or below 2^24.
            let d = if i == 0 { rng.below(3) } else { rng.below(10) };
            s.push(char::from(b'0' + d as u8));
        }
        if point == digits {
            s.push('.');
        }
        same(&s);
    }
}

#[test]
fn every_integer_near_two_to_the_24() {
    for m in (1u32 << 24) - 2000..(1 << 24) + 2000 {
        for k in 0..=11 {
            let digits = format!("{m:0>width$}", width = k + 1);
            let (int, frac) = digits.split_at(digits.len() - k);
            same(&format!("{int}.{frac}"));
            same(&format!("-{int}.{frac}"));
        }
    }
}
