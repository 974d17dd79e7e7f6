//! `wavetrace bench` as a suite with saved baselines: `--save` stores the run
//! with its provenance, `--baseline` compares per scene with a verdict and
//! says when the provenance differs, `--threads 1,2` sweeps; and the
//! verdict itself (criterion-style change detection) on synthetic samples.

use std::path::Path;
use std::process::{Command, Output};
use wavetrace::bench::change::{change, Verdict};
use wavetrace::bench::provenance::Provenance;
use wavetrace::bench::record::{compare_runs, BenchRun};

fn run(dir: &Path, args: &[&str]) -> Output {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    Command::new(env!("CARGO_BIN_EXE_wavetrace"))
        .current_dir(root)
        .args(args)
        .arg("--baseline-dir")
        .arg(dir)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

const TINY: [&str; 8] = ["--width", "16", "--height", "16", "--runs", "2", "--quiet", "--warmup"];

#[test]
fn save_then_baseline_reports_a_verdict_per_scene_and_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = "data/spd/balls_s1.nff";
    let mut args = vec!["bench", scene];
    args.extend(TINY);
    args.extend(["2", "--threads", "1,2", "--save", "tiny"]);
    let o = run(d, &args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let saved: BenchRun = serde_json::from_str(&std::fs::read_to_string(d.join("tiny.json")).unwrap()).unwrap();
    // 2 engines x 2 thread counts, each with 2 timed runs.
    assert_eq!(saved.records.len(), 4);
    assert!(saved.records.iter().all(|r| r.seconds.len() == 2 && r.rays.total == saved.records[0].rays.total));
    assert_eq!(saved.warmup, 2);
    let p = &saved.provenance;
    assert_eq!(p.threads, vec![1, 2]);
    assert!(p.rustc.starts_with("rustc "), "{p:?}");
    assert!(!p.cpu.is_empty() && !p.commit.is_empty() && p.date.starts_with("20"), "{p:?}");
    assert_eq!(p.target_features, wavetrace::math::cpu::compiled_features());
    // The sweep reports scaling.
    assert!(text(&o).contains("Thread scaling"), "{}", text(&o));

    // Rerun against it: one verdict per scene, engine and thread count.
    let mut args = vec!["bench", scene];
    args.extend(TINY);
    args.extend(["1", "--threads", "1,2", "--baseline", "tiny"]);
    let o = run(d, &args);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| {
            l.starts_with("| data/spd/balls_s1.nff |")
                && (l.ends_with("| faster |") || l.ends_with("| slower |") || l.ends_with("| no change |"))
        })
        .collect();
    assert_eq!(rows.len(), 4, "{out}");
    assert!(!out.contains("Provenance differs"), "{out}");

    // A baseline from another machine: the comparison says so.
    let mut other = saved.clone();
    other.provenance.cpu = "Some Other CPU".into();
    other.provenance.rustc = "rustc 0.0.1".into();
    std::fs::write(d.join("other.json"), serde_json::to_string(&other).unwrap()).unwrap();
    let mut args = vec!["bench", scene];
    args.extend(TINY);
    args.extend(["1", "--threads", "1,2", "--baseline", "other"]);
    let o = run(d, &args);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("Provenance differs") && out.contains("Some Other CPU") && out.contains("rustc 0.0.1"),
        "{out}"
    );
    let js = d.join("cmp.json");
    let mut args = vec!["bench", scene];
    args.extend(TINY);
    args.extend(["1", "--baseline", "other", "--threads", "1,2", "--json", js.to_str().unwrap()]);
    assert_eq!(run(d, &args).status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    let diffs = v["baseline"]["provenance_differences"].as_array().unwrap();
    assert_eq!(diffs.len(), 2, "{diffs:?}");
    assert_eq!(v["baseline"]["comparison"].as_array().unwrap().len(), 4);

    // A missing baseline and a bad name are refused before anything runs.
    let o = run(d, &["bench", scene, "--baseline", "nope"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).starts_with("error: ") && text(&o).contains("--save nope"), "{}", text(&o));
    let o = run(d, &["bench", scene, "--save", "../escape"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn suite_writes_markdown_json_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let rep = dir.path().join("report");
    let o = run(
        dir.path(),
        &[
            "bench",
            "--suite",
            "spd",
            "--width",
            "8",
            "--height",
            "8",
            "--runs",
            "1",
            "--engine",
            "wavefront",
            "--quiet",
            "--out-dir",
            rep.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let md = std::fs::read_to_string(rep.join("bench.md")).unwrap();
    for s in wavetrace::bench::suite::SPD {
        assert!(md.contains(&format!("| data/spd/{s}.nff | wavefront |")), "{s}: {md}");
    }
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(rep.join("bench.json")).unwrap()).unwrap();
    assert_eq!(v["results"].as_array().unwrap().len(), 7);
    assert_eq!(v["records"].as_array().unwrap().len(), 7);
    assert!(v["provenance"]["commit"].is_string());
    let svg = std::fs::read_to_string(rep.join("bench.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("teapot_s12") && svg.contains("shadow"), "{svg}");
}

#[test]
fn suite_spd_defaults_to_haines_rules() {
    // 513x513 eye rays at depth 5, shown cheaply: a crop of the last 4x4
    // pixels of a 513x513 frame is accepted, one pixel further is not.
    let dir = tempfile::tempdir().unwrap();
    let js = dir.path().join("b.json");
    let md = dir.path().join("b.md");
    let (js, md) = (js.to_str().unwrap(), md.to_str().unwrap());
    let args = [
        "bench",
        "--suite",
        "spd",
        "--runs",
        "1",
        "--engine",
        "wavefront",
        "--quiet",
        "--json",
        js,
        "--markdown",
        md,
        "--crop",
    ];
    let o = run(dir.path(), &[&args[..], &["509,509,513,513"]].concat());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(js).unwrap()).unwrap();
    let res = v["results"].as_array().unwrap();
    assert_eq!(res.len(), 7);
    for r in res {
        assert_eq!((r["width"].as_u64(), r["height"].as_u64(), r["max_depth"].as_u64()), (Some(4), Some(4), Some(5)));
        assert_eq!(r["rays"]["primary"], 16);
    }
    let o = run(dir.path(), &[&args[..], &["509,509,514,513"]].concat());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("513x513 frame"), "{}", text(&o));
}

/// Seconds around `centre` with a deterministic ±`spread` wobble.
fn samples(centre: f64, spread: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| centre * (1.0 + spread * (((i * 7919) % 13) as f64 / 6.0 - 1.0))).collect()
}

#[test]
fn verdict_respects_the_noise_band() {
    let base = samples(1.0, 0.01, 15);
    // 20% less time: faster; 20% more: slower; the same: no change.
    assert_eq!(change(&base, &samples(0.8, 0.01, 15), 0.02).verdict, Verdict::Faster);
    assert_eq!(change(&base, &samples(1.25, 0.01, 15), 0.02).verdict, Verdict::Slower);
    assert_eq!(change(&base, &samples(1.0, 0.01, 15), 0.02).verdict, Verdict::NoChange);
    // 1% faster is inside the 2% noise threshold.
    assert_eq!(change(&base, &samples(0.99, 0.001, 15), 0.02).verdict, Verdict::NoChange);
    // 10% faster but with ±50% noise: the band spans 1, so no change.
    let wild = samples(0.9, 0.5, 15);
    let c = change(&samples(1.0, 0.5, 15), &wild, 0.02);
    assert_eq!(c.verdict, Verdict::NoChange, "{c:?}");
    assert!(c.low < 1.0 && c.high > 1.0, "{c:?}");
    // The band contains the point ratio and is ordered.
    let c = change(&base, &samples(0.8, 0.01, 15), 0.02);
    assert!(c.low <= c.ratio && c.ratio <= c.high, "{c:?}");
    assert!((c.ratio - 1.25).abs() < 0.02, "{c:?}");
    // Deterministic: the same samples give the same band.
    assert_eq!(c, change(&base, &samples(0.8, 0.01, 15), 0.02));
}

#[test]
fn provenance_differences_name_each_field_but_not_the_date() {
    let a = Provenance::here(vec![1, 2]);
    let mut b = a.clone();
    b.date = "1999-01-01T00:00:00Z".into();
    assert!(a.differences(&b).is_empty());
    b.cpu = "other".into();
    b.threads = vec![4];
    let d = a.differences(&b);
    assert_eq!(d.len(), 2, "{d:?}");
    assert!(d[0].starts_with("cpu ") && d[1].starts_with("threads 1,2 vs 4"), "{d:?}");
    // compare_runs matches records by scene, engine, threads, size, spp and depth.
    let run = BenchRun { provenance: a, suite: None, warmup: 1, runs: 1, records: vec![] };
    assert!(compare_runs(&run, &run, 0.02).0.is_empty());
}
