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
pub(crate) fn short_decimal(b: &[u8]) -> Option<f32> {
    short_decimal_prefix(b, |_| false).map(|(x, _)| x)
}

/// [`short_decimal`] of the bytes of `b` before the first byte `end`
/// accepts (or all of `b`), and how many bytes that is; `None` when those
/// bytes are not such a decimal. One pass over the bytes.
#[inline(always)]
pub(crate) fn short_decimal_prefix(b: &[u8], end: impl Fn(u8) -> bool) -> Option<(f32, usize)> {
    let negative = b.first() == Some(&b'-');
    let mut i = usize::from(negative);
    let (mut m, mut count, mut after_point, mut point) = (0u64, 0usize, 0usize, false);
    while let Some(&c) = b.get(i) {
        if c.is_ascii_digit() {
            if count == 19 {
                return None; // more digits than `m` holds, and far more than 2^24 needs
            }
            m = m * 10 + u64::from(c - b'0');
            count += 1;
            after_point += usize::from(point);
        } else if c == b'.' && !point {
            point = true;
        } else if end(c) {
            break;
        } else {
            return None;
        }
        i += 1;
    }
    if count == 0 || m > 1 << 24 || after_point >= POW10.len() {
        return None;
    }
    let x = m as f32 / POW10[after_point];
    Some((if negative { -x } else { x }, i))
}
