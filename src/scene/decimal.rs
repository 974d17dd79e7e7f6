//! The numbers of scene files as `f32`, correctly rounded, quickly.
//!
//! Scene files are mostly short plain decimals (`-0.569294`, `1.33333`,
//! `4`). For one with at most 19 digits whose digits, read as an integer
//! `m`, are at most 2^24, with `k ≤ 10` digits after the point, both `m`
//! and `10^k` are exact `f32` values (`10^10 = 5^10·2^10` and
//! `5^10 < 2^24`), so the one IEEE division `m / 10^k` is the correctly
//! rounded value of the decimal: the bits `str::parse::<f32>` gives
//! (Clinger's fast path, done in `f32` so that nothing is rounded twice).
//! Everything else (exponents, `+`, long or large numbers, `inf`, errors)
//! goes to `str::parse`.

/// `10^k` for `k ≤ 10`, each exact in `f32`.
const POW10: [f32; 11] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// `s.parse::<f32>()`, the same result for every string.
#[inline]
pub fn parse_f32(s: &str) -> Result<f32, std::num::ParseFloatError> {
    match short_decimal(s.as_bytes()) {
        Some(x) => Ok(x),
        None => s.parse(),
    }
}

/// `-?D*(.D*)?` with at least one digit, `m ≤ 2^24`, `k ≤ 10`; else `None`.
#[inline]
fn short_decimal(b: &[u8]) -> Option<f32> {
    let (negative, digits) = match b.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, b),
    };
    if digits.is_empty() || digits.len() > 20 {
        return None;
    }
    let (mut m, mut count, mut after_point, mut point) = (0u64, 0usize, 0usize, false);
    for &c in digits {
        if c.is_ascii_digit() {
            m = m * 10 + u64::from(c - b'0');
            count += 1;
            after_point += usize::from(point);
        } else if c == b'.' && !point {
            point = true;
        } else {
            return None;
        }
    }
    if count == 0 || m > 1 << 24 || after_point >= POW10.len() {
        return None;
    }
    let x = m as f32 / POW10[after_point];
    Some(if negative { -x } else { x })
}
