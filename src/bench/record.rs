//! A benchmark run as data: one [`Record`] per scene, engine and thread
//! count, with the run's [`Provenance`]. `--save NAME` writes it as JSON
//! (`BASELINE_DIR/NAME.json`), `--baseline NAME` reads it back and compares
//! ([`compare_runs`]).

use super::change::{change, Change};
use super::provenance::Provenance;
use super::{ConfigBench, EngineSamples};
use crate::tools::report::{KindRates, RayTotals};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One engine on one scene at one thread count.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    pub scene: String,
    pub engine: String,
    pub threads: usize,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub max_depth: u32,
    pub rays: RayTotals,
    /// Render seconds of each timed run.
    pub seconds: Vec<f64>,
    pub median_seconds: f64,
    /// `rays.total / median_seconds / 1e6`.
    pub mrays_per_second: f64,
    /// Per ray kind, from the wavefront engine's kernel stage timers (warm-up run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kernel_mrays_per_second: Option<KindRates>,
}

impl Record {
    pub fn new(scene: &str, c: &ConfigBench, e: &EngineSamples) -> Self {
        let win = c.opts.window();
        let threads = if c.opts.threads == 0 { rayon::current_num_threads() } else { c.opts.threads };
        Record {
            scene: scene.to_string(),
            engine: e.engine.name().to_string(),
            threads,
            width: win.x1 - win.x0,
            height: win.y1 - win.y0,
            spp: c.opts.spp,
            max_depth: c.opts.max_depth,
            rays: e.warm.counts.into(),
            seconds: e.seconds.clone(),
            median_seconds: e.median_seconds(),
            mrays_per_second: e.mrays_per_second(),
            kernel_mrays_per_second: e
                .warm
                .wave
                .as_ref()
                .map(|w| crate::tools::report::WaveSummary::new(w).kernel_mrays_per_second),
        }
    }

    /// What must match for two records to measure the same work.
    pub fn key(&self) -> (String, String, usize, u32, u32, u32, u32) {
        (self.scene.clone(), self.engine.clone(), self.threads, self.width, self.height, self.spp, self.max_depth)
    }
}

/// A whole benchmark run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchRun {
    pub provenance: Provenance,
    /// `spd`, `scenes`, or absent for a run on named scenes.
    #[serde(default)]
    pub suite: Option<String>,
    pub warmup: u32,
    pub runs: u32,
    pub records: Vec<Record>,
}

/// A saved run's file: `dir/NAME.json`. Names are plain (letters, digits,
/// `-`, `_`, `.`), so a name cannot point elsewhere.
pub fn baseline_path(dir: &Path, name: &str) -> Result<PathBuf, String> {
    let ok = !name.is_empty()
        && !name.starts_with('.')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if !ok {
        return Err(format!("baseline name '{name}': use letters, digits, '-', '_' and '.' only"));
    }
    Ok(dir.join(format!("{name}.json")))
}

pub fn load_run(path: &Path) -> Result<BenchRun, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read baseline: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}:{}: not a saved benchmark run: {e}", path.display(), e.line()))
}

/// One record of the current run against its baseline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub scene: String,
    pub engine: String,
    pub threads: usize,
    pub baseline_mrays_per_second: f64,
    pub mrays_per_second: f64,
    pub change: Change,
}

/// Every record of `current` that `baseline` also has (same scene, engine,
/// threads, size, spp and depth), compared; and the keys found only in
/// `current`, by scene name.
pub fn compare_runs(baseline: &BenchRun, current: &BenchRun, noise: f64) -> (Vec<Comparison>, Vec<String>) {
    let mut out = Vec::new();
    let mut missing = Vec::new();
    for r in &current.records {
        match baseline.records.iter().find(|b| b.key() == r.key()) {
            Some(b) => out.push(Comparison {
                scene: r.scene.clone(),
                engine: r.engine.clone(),
                threads: r.threads,
                baseline_mrays_per_second: b.mrays_per_second,
                mrays_per_second: r.mrays_per_second,
                change: change(&b.seconds, &r.seconds, noise),
            }),
            None => missing.push(format!("{} ({}, {} threads)", r.scene, r.engine, r.threads)),
        }
    }
    (out, missing)
}
