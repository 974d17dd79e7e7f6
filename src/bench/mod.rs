//! Rays per second, measured so that noise is visible: warm-up renders
//! that also check the engines agree bit for bit, then timed runs that
//! interleave the engines (and the thread counts of a sweep), so that a
//! burst of machine noise falls on all of them alike. [`suite`] names the
//! standard scene sets, [`provenance`] records where a run was made,
//! [`change`] decides whether a run is faster or slower than a saved
//! baseline ([`record`]), and [`report`] writes the Markdown tables.
//!
//! ```
//! use wavetrace::bench::{measure, BenchConfig};
//! use wavetrace::{RenderOptions, Scene};
//! let scene = Scene::load("scenes/spheres_mirror.toml".as_ref()).unwrap();
//! let mut opts = RenderOptions::for_scene(&scene);
//! (opts.width, opts.height, opts.threads) = (16, 16, 1);
//! let cfg = BenchConfig { runs: 2, ..BenchConfig::default() };
//! let b = measure(&scene, &[opts], &cfg).unwrap();
//! // One configuration, both engines, two timed runs each.
//! assert_eq!(b[0].engines.len(), 2);
//! assert!(b[0].engines.iter().all(|e| e.seconds.len() == 2));
//! ```

pub mod change;
pub mod provenance;
pub mod record;
pub mod report;
pub mod suite;

use crate::frame::options::{Engine, OptionsError, RenderOptions};
use crate::render::{render, RenderResult};
use crate::scene::Scene;

/// What to measure: which engines, how many untimed warm-up renders per
/// engine (the first also checks that the engines agree), how many timed runs.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    pub engines: Vec<Engine>,
    pub warmup: u32,
    pub runs: u32,
}

impl Default for BenchConfig {
    /// Both engines, one warm-up, five timed runs.
    fn default() -> Self {
        BenchConfig { engines: vec![Engine::Recursive, Engine::Wavefront], warmup: 1, runs: 5 }
    }
}

/// Most timed runs and warm-ups.
pub const MAX_RUNS: u32 = 1000;

/// Why a benchmark did not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Options(#[from] OptionsError),
    #[error("{0}")]
    Config(String),
    /// The warm-up found an engine whose image or ray counts differ from the
    /// first engine's: its speed means nothing.
    #[error("{engine} differs from {first}; not timing it", engine = .engine.name(), first = .first.name())]
    Mismatch { engine: Engine, first: Engine },
}

impl BenchConfig {
    pub fn validate(&self) -> Result<(), BenchError> {
        if self.engines.is_empty() {
            return Err(BenchError::Config("no engine to measure".into()));
        }
        if self.runs == 0 || self.runs > MAX_RUNS {
            return Err(BenchError::Config(format!("runs {} is out of range: use 1 to {MAX_RUNS}", self.runs)));
        }
        if self.warmup == 0 || self.warmup > MAX_RUNS {
            return Err(BenchError::Config(format!(
                "warmup {} is out of range: use 1 to {MAX_RUNS} (the first warm-up checks that the engines agree)",
                self.warmup
            )));
        }
        Ok(())
    }
}

/// One engine's measurement of one configuration.
#[derive(Clone, Debug)]
pub struct EngineSamples {
    pub engine: Engine,
    /// The first warm-up render: the image, ray counts and kernel figures.
    pub warm: RenderResult,
    /// Render seconds of each timed run, in run order.
    pub seconds: Vec<f64>,
}

impl EngineSamples {
    pub fn median_seconds(&self) -> f64 {
        median(&self.seconds)
    }
    /// Mrays/s at the median time.
    pub fn mrays_per_second(&self) -> f64 {
        self.warm.counts.total() as f64 / self.median_seconds().max(1e-12) / 1e6
    }
}

/// Every engine's measurement of one configuration (one set of options).
#[derive(Clone, Debug)]
pub struct ConfigBench {
    pub opts: RenderOptions,
    pub engines: Vec<EngineSamples>,
}

/// Measure every configuration (e.g. one per thread count) with every
/// engine: `cfg.warmup` untimed renders each, the first of which must give
/// the same image bits and ray counts for every engine, then `cfg.runs`
/// timed rounds, each round rendering every configuration with every engine.
pub fn measure(scene: &Scene, configs: &[RenderOptions], cfg: &BenchConfig) -> Result<Vec<ConfigBench>, BenchError> {
    cfg.validate()?;
    for o in configs {
        o.validate()?;
    }
    let mut out = Vec::with_capacity(configs.len());
    for o in configs {
        let mut engines: Vec<EngineSamples> = Vec::new();
        for &engine in &cfg.engines {
            let warm = render(scene, o, engine);
            if let Some(first) = engines.first() {
                if !first.warm.image.bits_equal(&warm.image) || first.warm.counts != warm.counts {
                    return Err(BenchError::Mismatch { engine, first: first.engine });
                }
            }
            for _ in 1..cfg.warmup {
                render(scene, o, engine);
            }
            engines.push(EngineSamples { engine, warm, seconds: Vec::with_capacity(cfg.runs as usize) });
        }
        out.push(ConfigBench { opts: o.clone(), engines });
    }
    for _ in 0..cfg.runs {
        for c in out.iter_mut() {
            for e in c.engines.iter_mut() {
                e.seconds.push(render(scene, &c.opts, e.engine).seconds);
            }
        }
    }
    Ok(out)
}

/// The median (the mean of the middle two for an even count; 0 for none).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}
