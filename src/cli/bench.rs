//! `wavetrace bench`: the library's [`wavetrace::bench`] on named scenes or
//! a suite, printed, written as JSON, Markdown and an SVG plot, saved as a
//! baseline or compared with one.

use super::args::{BenchArgs, EnginesArg, SuiteArg};
use super::commands::{
    check_memory, check_outputs, directory_output, load_scene, options_for, outln, stdout_error, write_json,
};
use super::{plot, EXIT_CHECK, EXIT_OK};
use std::path::PathBuf;
use wavetrace::bench::provenance::Provenance;
use wavetrace::bench::record::{baseline_path, compare_runs, load_run, BenchRun, Record};
use wavetrace::bench::suite::{default_root, Suite};
use wavetrace::bench::{measure, report, BenchConfig, BenchError};
use wavetrace::io as output;
use wavetrace::{Engine, Stats};

/// `1,2,4` → `[1, 2, 4]`; each 0 to 1024 (0: one per core).
fn parse_threads(s: &str) -> Result<Vec<usize>, String> {
    let v: Vec<usize> = s
        .split(',')
        .map(|p| p.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--threads '{s}': expected a count or a comma-separated list such as 1,2,4"))?;
    let mut seen = v.clone();
    seen.sort();
    seen.dedup();
    if seen.len() != v.len() {
        return Err(format!("--threads '{s}': a thread count is listed twice"));
    }
    Ok(v)
}

/// Where each report goes: the explicit option, else `--out-dir/bench.EXT`.
fn report_path(explicit: &Option<PathBuf>, dir: &Option<PathBuf>, ext: &str) -> Option<PathBuf> {
    explicit.clone().or_else(|| dir.as_ref().map(|d| d.join(format!("bench.{ext}"))))
}

pub fn bench(a: &BenchArgs) -> Result<i32, String> {
    let threads = parse_threads(&a.threads)?;
    if !(a.noise.is_finite() && (0.0..100.0).contains(&a.noise)) {
        return Err(format!("--noise {} must be a percentage from 0 to 100", a.noise));
    }
    let noise = a.noise / 100.0;
    let cfg = BenchConfig {
        engines: match a.engine {
            EnginesArg::Both => vec![Engine::Recursive, Engine::Wavefront],
            EnginesArg::Wavefront => vec![Engine::Wavefront],
            EnginesArg::Recursive => vec![Engine::Recursive],
        },
        warmup: a.warmup,
        runs: a.runs,
    };
    cfg.validate().map_err(|e| format!("--{e}"))?;
    let suite = a.suite.map(|s| match s {
        SuiteArg::Spd => Suite::Spd,
        SuiteArg::Scenes => Suite::Scenes,
    });
    let root = default_root();
    let scenes: Vec<PathBuf> = match suite {
        Some(s) => s.files(&root)?,
        None => a.scenes.clone(),
    };
    // Outputs: refused up front when they cannot be written, are directories
    // or collide; the out-dir is created.
    if let Some(d) = &a.out_dir {
        if d.exists() && !d.is_dir() {
            return Err(format!("--out-dir {} exists and is not a directory", d.display()));
        }
        std::fs::create_dir_all(d).map_err(|e| format!("--out-dir {}: {e}", d.display()))?;
    }
    let json = report_path(&a.json, &a.out_dir, "json");
    let markdown = report_path(&a.markdown, &a.out_dir, "md");
    let plot_path = report_path(&a.plot, &a.out_dir, "svg");
    let save = match &a.save {
        Some(name) => {
            let p = baseline_path(&a.baseline_dir, name)?;
            std::fs::create_dir_all(&a.baseline_dir)
                .map_err(|e| format!("--baseline-dir {}: {e}", a.baseline_dir.display()))?;
            Some(p)
        }
        None => None,
    };
    let baseline = match &a.baseline {
        Some(name) => {
            let p = baseline_path(&a.baseline_dir, name)?;
            if !p.is_file() {
                return Err(format!(
                    "--baseline {name}: {} not found (save one first with --save {name})",
                    p.display()
                ));
            }
            Some(load_run(&p)?)
        }
        None => None,
    };
    let mut outputs = Vec::new();
    for (what, p) in [("--json", &json), ("--markdown", &markdown), ("--plot", &plot_path), ("--save", &save)] {
        if let Some(p) = p {
            if p.is_dir() {
                return Err(directory_output(what, p, "json"));
            }
            outputs.push((what.to_string(), p.clone(), true));
        }
    }
    let mut results = Vec::new();
    let mut records = Vec::new();
    for path in &scenes {
        let label = path.strip_prefix(&root).unwrap_or(path).display().to_string();
        let (scene, load_s) = load_scene(path, a.trace_opts.max_memory)?;
        check_outputs(&outputs, &scene.sources)?;
        let mut frame = a.frame.clone();
        if let Some((w, h, _)) = suite.and_then(|s| s.frame()) {
            frame.width = frame.width.or(Some(w));
            frame.height = frame.height.or(Some(h));
        }
        let configs =
            threads.iter().map(|&t| options_for(&scene, &frame, &a.trace_opts, t)).collect::<Result<Vec<_>, _>>()?;
        // One warm-up image per engine and configuration is kept.
        for o in &configs {
            let win = o.window();
            let images = (cfg.engines.len() * configs.len()) as u64;
            check_memory(
                &scene,
                o,
                a.trace_opts.max_memory,
                (win.x1 - win.x0) as u64 * (win.y1 - win.y0) as u64 * 12 * images,
            )?;
        }
        let measured = match measure(&scene, &configs, &cfg) {
            Ok(m) => m,
            Err(BenchError::Mismatch { engine, first }) => {
                eprintln!("error: {label}: {} differs from {}; not timing it", engine.name(), first.name());
                return Ok(EXIT_CHECK);
            }
            Err(e) => return Err(format!("{label}: {e}")),
        };
        for c in &measured {
            for e in &c.engines {
                let rec = Record::new(&label, c, e);
                print_engine(&rec, e, cfg.runs)?;
                let mut timed = e.warm.clone();
                timed.seconds = rec.median_seconds;
                let mut v = serde_json::to_value(Stats::new(path, e.engine, &c.opts, load_s, &timed, &scene))
                    .map_err(|e| e.to_string())?;
                v["runs"] = serde_json::json!(e.seconds);
                v["seconds_min"] = serde_json::json!(e.seconds.iter().copied().fold(f64::INFINITY, f64::min));
                v["seconds_max"] = serde_json::json!(e.seconds.iter().copied().fold(f64::NEG_INFINITY, f64::max));
                results.push(v);
                records.push(rec);
            }
            if let (Some(r), Some(w)) = (
                c.engines.iter().find(|e| e.engine == Engine::Recursive),
                c.engines.iter().find(|e| e.engine == Engine::Wavefront),
            ) {
                outln!(
                    "wavefront / recursive speed-up (median): {:.2}x",
                    r.median_seconds() / w.median_seconds().max(1e-12)
                );
            }
        }
    }
    let resolved: Vec<usize> = threads.iter().map(|&t| if t == 0 { rayon::current_num_threads() } else { t }).collect();
    let run = BenchRun {
        provenance: Provenance::here(resolved),
        suite: suite.map(|s| s.name().to_string()),
        warmup: cfg.warmup,
        runs: cfg.runs,
        records,
    };
    let mut md =
        format!("# wavetrace bench{}\n\n", run.suite.as_ref().map(|s| format!(" --suite {s}")).unwrap_or_default());
    md += &provenance_lines(&run.provenance);
    md += "\n";
    md += &report::results_table(&run);
    let scaling = report::scaling_table(&run);
    if !scaling.is_empty() {
        md += "\n## Thread scaling\n\n";
        md += &scaling;
    }
    let mut comparison = None;
    if let Some(base) = &baseline {
        let (rows, missing) = compare_runs(base, &run, noise);
        md += &format!("\n## Against baseline {}\n\n", a.baseline.as_deref().unwrap_or(""));
        let diffs = base.provenance.differences(&run.provenance);
        if !diffs.is_empty() {
            md += &format!("Provenance differs from the baseline's: {}.\n\n", diffs.join("; "));
        }
        md += &report::comparison_table(&rows, noise);
        if !missing.is_empty() {
            md += &format!(
                "\nNot in the baseline (other scene, engine, threads, size, spp or depth): {}.\n",
                missing.join(", ")
            );
        }
        comparison = Some(rows);
    }
    if suite.is_some() || baseline.is_some() || threads.len() > 1 {
        outln!("\n{}", md.trim_end());
    }
    if let Some(p) = &markdown {
        output::write_bytes_atomic(p, md.as_bytes()).map_err(|e| e.to_string())?;
    }
    if let Some(p) = &json {
        let mut v = serde_json::json!({ "results": results, "provenance": run.provenance, "records": run.records });
        if let Some(rows) = &comparison {
            let base = baseline.as_ref().map(|b| &b.provenance);
            v["baseline"] = serde_json::json!({
                "name": a.baseline,
                "provenance": base,
                "provenance_differences": base.map(|b| b.differences(&run.provenance)),
                "comparison": rows,
            });
        }
        write_json(p, &v)?;
    }
    if let Some(p) = &plot_path {
        let svg = plot::bench_svg(&run).map_err(|e| format!("--plot {}: {e}", p.display()))?;
        output::write_bytes_atomic(p, svg.as_bytes()).map_err(|e| e.to_string())?;
    }
    if let Some(p) = &save {
        write_json(p, &run)?;
        if !a.trace_opts.quiet {
            eprintln!("saved this run as baseline {} ({})", a.save.as_deref().unwrap_or(""), p.display());
        }
    }
    Ok(EXIT_OK)
}

fn provenance_lines(p: &Provenance) -> String {
    let threads = p.threads.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(",");
    format!(
        "- commit {}\n- {}\n- target features: {}\n- CPU: {} ({} logical CPUs)\n- threads: {threads}\n- date: {}\n",
        p.commit,
        p.rustc,
        if p.target_features.is_empty() { "(baseline)".to_string() } else { p.target_features.join(", ") },
        p.cpu,
        p.cores,
        p.date
    )
}

/// The lines `bench` has always printed per engine.
fn print_engine(r: &Record, e: &wavetrace::bench::EngineSamples, runs: u32) -> Result<(), String> {
    let max = e.seconds.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = e.seconds.iter().copied().fold(f64::INFINITY, f64::min);
    let mr = |s: f64| r.rays.total as f64 / s.max(1e-12) / 1e6;
    outln!(
        "{:<9} {} threads: median {:.4} s (min {:.4}, max {:.4}) over {} runs; {:.2} Mrays/s [{:.2} .. {:.2}] ({})",
        r.engine,
        r.threads,
        r.median_seconds,
        min,
        max,
        runs,
        r.mrays_per_second,
        mr(max),
        mr(min),
        r.scene
    );
    if let Some(w) = &e.warm.wave {
        let st = &w.stages;
        let per = |rays: u64, secs: f64| if secs > 0.0 { rays as f64 / secs / 1e6 } else { 0.0 };
        let mode = |kernel: &str| match kernel {
            "ray" => "single rays",
            "packet64" => "64-ray packets",
            _ => "8-ray packets",
        };
        // Lane occupancy is a property of packets; single rays fill every lane of a box test.
        let occ = |by_ray: bool, o: f64| if by_ray { "-".to_string() } else { format!("{:.0}%", o * 100.0) };
        use wavetrace::tools::report::lane_occupancy;
        outln!(
            "          traversal kernels (warm-up run, stage timers): primary {:.2}, reflection {:.2}, refraction {:.2}, shadow {:.2} Mrays/s; primary in {}, secondary and shadow in {}; packet lane occupancy primary {}, secondary {}, shadow {}",
            per(w.primary.rays, st.intersect_primary),
            per(w.reflection.rays, st.intersect_reflection),
            per(w.refraction.rays, st.intersect_refraction),
            per(w.shadow.rays, st.shadow),
            mode(w.primary_kernel),
            mode(w.secondary_kernel),
            occ(w.primary_by_ray, lane_occupancy(&[&w.primary])),
            occ(w.secondary_by_ray, lane_occupancy(&[&w.reflection, &w.refraction])),
            occ(w.secondary_by_ray, lane_occupancy(&[&w.shadow])),
        );
    }
    Ok(())
}
