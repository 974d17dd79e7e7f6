//! Did a run get faster or slower than its baseline, beyond noise? Modelled
//! on criterion's change detection: a bootstrap confidence interval of the
//! change, and a noise threshold inside which a change is not reported.
//!
//! The statistic is the speed ratio `r = median(baseline seconds) /
//! median(current seconds)` (above 1: faster now). Its noise band is the
//! 95% percentile interval of `r` over [`RESAMPLES`] bootstrap resamples
//! (each sample set drawn with replacement from itself, from a fixed seed,
//! so the verdict is reproducible). The verdict is
//! - *faster* when the whole band lies above `1 + noise`,
//! - *slower* when it lies below `1 − noise`,
//! - *no change* otherwise (the band reaches into `[1 − noise, 1 + noise]`,
//!   or spans both sides).
//!
//! With one run per side there is no spread to resample: the band is the
//! point `r`, and only the noise threshold guards the verdict.
//!
//! ```
//! use wavetrace::bench::change::{change, Verdict};
//! let base = [1.00, 1.01, 0.99, 1.00, 1.02];
//! let now = [0.80, 0.81, 0.79, 0.80, 0.82];
//! let c = change(&base, &now, 0.02);
//! assert_eq!(c.verdict, Verdict::Faster);
//! assert!(c.low > 1.2 && c.high < 1.3);
//! assert_eq!(change(&base, &base, 0.02).verdict, Verdict::NoChange);
//! ```

use super::median;
use crate::math::rng::SplitMix64;
use serde::{Deserialize, Serialize};

/// Bootstrap resamples per comparison.
pub const RESAMPLES: usize = 10_000;
/// Default noise threshold: changes of ±2% are not reported (criterion's
/// default is 1%; a shared machine needs more).
pub const DEFAULT_NOISE: f64 = 0.02;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Faster,
    Slower,
    NoChange,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Faster => "faster",
            Verdict::Slower => "slower",
            Verdict::NoChange => "no change",
        }
    }
}

/// The speed ratio, its 95% band and the verdict.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Change {
    /// `median(baseline) / median(current)`: above 1 is faster now.
    pub ratio: f64,
    pub low: f64,
    pub high: f64,
    pub verdict: Verdict,
}

/// Compare the timed runs (seconds) of a baseline and of the current run;
/// `noise` is the threshold as a fraction (0.02 = 2%).
pub fn change(baseline: &[f64], current: &[f64], noise: f64) -> Change {
    let ratio = median(baseline) / median(current).max(1e-12);
    let mut rng = SplitMix64(0x5EED_0FBA_5E11_AE00);
    let mut draw = |v: &[f64], buf: &mut Vec<f64>| {
        buf.clear();
        for _ in 0..v.len() {
            buf.push(v[rng.below(v.len() as u64) as usize]);
        }
        median(buf)
    };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut ratios: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            let base = draw(baseline, &mut a);
            base / draw(current, &mut b).max(1e-12)
        })
        .collect();
    ratios.sort_by(|x, y| x.total_cmp(y));
    let at = |q: f64| ratios[((q * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
    // The point estimate lies in its own band even when resampling misses it.
    let (low, high) = (at(0.025).min(ratio), at(0.975).max(ratio));
    let verdict = if low > 1.0 + noise {
        Verdict::Faster
    } else if high < 1.0 - noise {
        Verdict::Slower
    } else {
        Verdict::NoChange
    };
    Change { ratio, low, high, verdict }
}
