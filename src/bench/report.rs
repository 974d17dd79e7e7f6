//! Markdown tables of a benchmark run: the results, the thread scaling of a
//! sweep, and the comparison with a baseline.

use super::record::{BenchRun, Comparison, Record};
use std::fmt::Write as _;

fn kinds(r: &Record) -> String {
    match &r.kernel_mrays_per_second {
        Some(k) => format!("{:.2} | {:.2} | {:.2} | {:.2}", k.primary, k.reflection, k.refraction, k.shadow),
        None => "- | - | - | -".to_string(),
    }
}

/// One row per record: rays, median time, Mrays/s with the range of the
/// runs, and (wavefront) the traversal kernels' Mrays/s per ray kind.
pub fn results_table(run: &BenchRun) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| scene | engine | threads | size | rays | median s | Mrays/s | range | primary | reflection | refraction | shadow |"
    );
    let _ = writeln!(s, "|---|---|---:|---|---:|---:|---:|---|---:|---:|---:|---:|");
    for r in &run.records {
        let max = r.seconds.iter().copied().fold(f64::NAN, f64::max);
        let min = r.seconds.iter().copied().fold(f64::NAN, f64::min);
        let mr = |secs: f64| r.rays.total as f64 / secs.max(1e-12) / 1e6;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {}x{} | {} | {:.4} | {:.2} | {:.2} .. {:.2} | {} |",
            r.scene,
            r.engine,
            r.threads,
            r.width,
            r.height,
            r.rays.total,
            r.median_seconds,
            r.mrays_per_second,
            mr(max),
            mr(min),
            kinds(r)
        );
    }
    let _ = writeln!(s, "\nPer ray kind: the wavefront traversal kernels' own stage time (warm-up run), Mrays/s.");
    s
}

/// Speed-up and parallel efficiency over the smallest thread count, per
/// scene and engine; empty when only one thread count was measured.
pub fn scaling_table(run: &BenchRun) -> String {
    let mut threads: Vec<usize> = run.records.iter().map(|r| r.threads).collect();
    threads.sort();
    threads.dedup();
    if threads.len() < 2 {
        return String::new();
    }
    let mut s = String::new();
    let _ = writeln!(s, "| scene | engine | threads | Mrays/s | speed-up | efficiency |");
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|");
    for r in &run.records {
        let base = run
            .records
            .iter()
            .filter(|b| b.scene == r.scene && b.engine == r.engine)
            .min_by_key(|b| b.threads)
            .unwrap_or(r);
        let speedup = r.mrays_per_second / base.mrays_per_second.max(1e-12);
        let eff = speedup * base.threads as f64 / r.threads.max(1) as f64;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {:.2}x | {:.0}% |",
            r.scene,
            r.engine,
            r.threads,
            r.mrays_per_second,
            speedup,
            eff * 100.0
        );
    }
    s
}

/// Per record: baseline and current Mrays/s, the speed ratio with its 95%
/// band and the verdict ([`super::change`]).
pub fn comparison_table(rows: &[Comparison], noise: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| scene | engine | threads | baseline Mrays/s | now Mrays/s | ratio | 95% band | verdict |");
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---|---|");
    for c in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {:.2} | {:.3} | {:.3} .. {:.3} | {} |",
            c.scene,
            c.engine,
            c.threads,
            c.baseline_mrays_per_second,
            c.mrays_per_second,
            c.change.ratio,
            c.change.low,
            c.change.high,
            c.change.verdict.name()
        );
    }
    let _ = writeln!(
        s,
        "\nratio = baseline median time / current median time (above 1: faster now); the band is a bootstrap 95% interval; changes within ±{:.0}% are \"no change\".",
        noise * 100.0
    );
    s
}
