//! The binary, run as users and scripts run it: exit codes, messages,
//! outputs, and faults (bad input, unwritable output, a full disk, Ctrl-C).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wavetrace"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scene(name: &str) -> PathBuf {
    root().join("scenes").join(name)
}

fn spd(name: &str) -> PathBuf {
    root().join("data/spd").join(name)
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run wavetrace")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn render_writes_a_png_of_the_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("w.png");
    let o =
        run(&["render", s(&scene("whitted1980.toml")), "-o", s(&out), "--width", "80", "--height", "60", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (80, 60));
    // Nothing but the image in the directory: no temporary file left.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn stats_json_has_the_interface_fields_and_consistent_counts() {
    let dir = tempfile::tempdir().unwrap();
    for engine in ["wavefront", "recursive"] {
        let js = dir.path().join(format!("{engine}.json"));
        let o = run(&[
            "render",
            s(&scene("half_mirror_and_glass.toml")),
            "-o",
            s(&dir.path().join("x.pfm")),
            "--width",
            "64",
            "--height",
            "48",
            "--engine",
            engine,
            "--stats",
            s(&js),
            "--quiet",
            "--threads",
            "2",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
        assert_eq!(v["engine"], engine);
        assert_eq!(v["width"], 64);
        assert_eq!(v["threads"], 2);
        let r = &v["rays"];
        let sum = ["primary", "shadow", "reflection", "refraction"].iter().map(|k| r[k].as_u64().unwrap()).sum::<u64>();
        assert_eq!(r["total"].as_u64().unwrap(), sum);
        assert_eq!(r["primary"], 64 * 48);
        assert!(r["refraction"].as_u64().unwrap() > 0);
        for k in ["load", "build", "render"] {
            assert!(v["seconds"][k].as_f64().unwrap() >= 0.0);
        }
        let mr = v["mrays_per_second"].as_f64().unwrap();
        let expect = sum as f64 / v["seconds"]["render"].as_f64().unwrap() / 1e6;
        assert!((mr - expect).abs() <= 1e-9 * expect.max(1.0));
    }
    let a: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("wavefront.json")).unwrap()).unwrap();
    let b: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("recursive.json")).unwrap()).unwrap();
    assert_eq!(a["rays"], b["rays"], "the engines' ray counts differ");
    assert!(a["wavefront"]["primary"]["mean_rays_per_call"].as_f64().unwrap() >= 32.0 * 32.0 * 0.5);
}

#[test]
fn compare_reports_identical_on_a_scene_and_an_spd_file() {
    for p in [scene("cornell.toml"), spd("rings_s1.nff")] {
        let o = run(&["compare", s(&p), "--width", "48", "--height", "40", "--quiet"]);
        assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
        assert!(stdout(&o).contains("identical"), "{}", stdout(&o));
        assert!(stdout(&o).contains("rays    recursive:") && stdout(&o).contains("rays    wavefront:"));
    }
}

#[test]
fn raytree_is_the_same_from_both_engines() {
    let mut trees = Vec::new();
    for engine in ["recursive", "wavefront"] {
        let o = run(&["raytree", s(&scene("whitted1980.toml")), "--pixel", "400,260", "--engine", engine]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let text = stdout(&o);
        assert!(text.contains("primary depth 1"), "{text}");
        assert!(text.contains("refraction depth 2") || text.contains("reflection depth 2"), "{text}");
        trees.push(text.lines().skip(1).collect::<Vec<_>>().join("\n"));
    }
    assert_eq!(trees[0], trees[1]);
}

#[test]
fn info_reports_primitive_counts() {
    let o = run(&["info", s(&spd("balls_s1.nff"))]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let t = stdout(&o);
    assert!(t.contains("sphere") && t.contains("10"), "{t}");
    assert!(t.contains("polygon"), "{t}");
    assert!(t.contains("bvh"), "{t}");
}

#[test]
fn broken_scene_exits_2_with_file_and_line_and_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.nff");
    std::fs::write(&bad, "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 8 8\ns 0 0 0\n").unwrap();
    let out = dir.path().join("out.png");
    let o = run(&["render", s(&bad), "-o", s(&out), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("bad.nff:8:") && e.starts_with("error: "), "{e}");
    assert!(!e.contains("panicked"));
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn bad_options_and_missing_files_exit_2_with_a_clear_message() {
    let w = scene("whitted1980.toml");
    let cases: &[(&[&str], &str)] = &[
        (&["render", s(&w), "--spp", "0"], "--spp"),
        (&["render", s(&w), "--max-depth", "0"], "--max-depth"),
        (&["render", s(&w), "--max-depth", "100000"], "--max-depth"),
        (&["render", s(&w), "--width", "0"], "image size"),
        (&["render", s(&w), "--width", "1000000"], "image size"),
        (&["render", s(&w), "--crop", "10,10,5,5"], "--crop"),
        (&["render", s(&w), "--crop", "1,2,3"], "--crop"),
        (&["render", s(&w), "-o", "x.bmp"], "x.bmp"),
        (&["render", "no/such/scene.toml"], "no/such/scene.toml"),
        (&["render", s(&w), "--width", "60000", "--height", "60000", "--max-memory", "64"], "MiB"),
        (&["raytree", s(&w), "--pixel", "9999,1"], "--pixel"),
        (&["render"], "SCENE"),
        (&["frobnicate"], "frobnicate"),
    ];
    for (args, needle) in cases {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?}");
    }
}

#[test]
fn unwritable_output_fails_before_rendering() {
    let t0 = Instant::now();
    let o = run(&[
        "render",
        s(&scene("whitted1980.toml")),
        "-o",
        "/no/such/dir/x.png",
        "--width",
        "4000",
        "--height",
        "4000",
        "--spp",
        "64",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("/no/such/dir"), "{}", stderr(&o));
    // A 4000×4000×64 render would take minutes: failing fast shows it was checked first.
    assert!(t0.elapsed() < Duration::from_secs(20));
}

#[test]
fn full_disk_gives_exit_2_and_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("full.png");
    std::os::unix::fs::symlink("/dev/full", &link).unwrap();
    let o =
        run(&["render", s(&scene("whitted1980.toml")), "-o", s(&link), "--width", "16", "--height", "12", "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).to_lowercase().contains("space"), "{}", stderr(&o));
}

fn interrupt_after_start(extra: &[&str], out: &Path) -> (Option<i32>, String, Duration) {
    let mut child = bin()
        .args([
            "render",
            s(&scene("whitted1980.toml")),
            "-o",
            s(out),
            "--width",
            "2000",
            "--height",
            "2000",
            "--spp",
            "64",
            "--quiet",
            "--threads",
            "1",
        ])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(700));
    let t0 = Instant::now();
    let _ = Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    // A generous cap: the latency itself is measured in PERF.md, not here.
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            let mut e = String::new();
            use std::io::Read;
            child.stderr.take().unwrap().read_to_string(&mut e).unwrap();
            return (st.code(), e, t0.elapsed());
        }
        if t0.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("no exit within 10 s of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn sigint_stops_with_status_130_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.png");
    let (code, err, _) = interrupt_after_start(&[], &out);
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "something was left behind");
}

#[test]
fn sigint_with_save_partial_writes_a_clearly_named_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.pfm");
    let (code, err, _) = interrupt_after_start(&["--save-partial"], &out);
    assert_eq!(code, Some(130), "{err}");
    assert!(!out.exists());
    assert!(dir.path().join("big.partial.pfm").exists(), "{err}");
}

#[test]
fn crop_renders_the_window_size_and_matches_the_full_frame() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.pfm");
    let part = dir.path().join("part.pfm");
    let base = ["--width", "40", "--height", "30", "--quiet", "--spp", "2"];
    let o = bin().args(["render", s(&scene("cornell.toml")), "-o", s(&full)]).args(base).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = bin()
        .args(["render", s(&scene("cornell.toml")), "-o", s(&part), "--crop", "7,5,31,22"])
        .args(base)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let f = wavetrace::io::read_pfm(&full).unwrap();
    let p = wavetrace::io::read_pfm(&part).unwrap();
    assert_eq!((p.width, p.height), (24, 17));
    for y in 0..17 {
        for x in 0..24 {
            assert_eq!(p.get(x, y).map(f32::to_bits), f.get(x + 7, y + 5).map(f32::to_bits), "pixel ({x}, {y})");
        }
    }
}

#[test]
fn every_subcommand_has_help_with_an_example() {
    for sub in ["render", "compare", "bench", "raytree", "info", "gen"] {
        let o = run(&[sub, "--help"]);
        assert_eq!(o.status.code(), Some(0));
        assert!(stdout(&o).contains("Example"), "{sub}: {}", stdout(&o));
    }
}

#[test]
fn gen_writes_a_scene_that_loads_and_bench_writes_json() {
    let dir = tempfile::tempdir().unwrap();
    let flake = dir.path().join("flake.nff");
    let o = run(&["gen", "sphereflake", "--level", "2", "-o", s(&flake)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = run(&["info", s(&flake)]);
    assert!(stdout(&o).contains("91"), "{}", stdout(&o));
    let js = dir.path().join("b.json");
    let o = run(&["bench", s(&flake), "--width", "32", "--height", "32", "--runs", "2", "--json", s(&js), "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    let res = v["results"].as_array().unwrap();
    assert_eq!(res.len(), 2);
    assert_eq!(res[0]["rays"], res[1]["rays"]);
    assert_eq!(res[0]["runs"].as_array().unwrap().len(), 2);
}

#[test]
fn aov_and_trace_flags_write_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.png");
    let tr = dir.path().join("trace.json");
    let o = run(&[
        "render",
        s(&spd("balls_s2.nff")),
        "-o",
        s(&out),
        "--width",
        "40",
        "--height",
        "30",
        "--quiet",
        "--aov",
        "rays",
        "--aov",
        "nodes",
        "--trace",
        s(&tr),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for k in ["rays", "nodes"] {
        let img = image::open(dir.path().join(format!("b.aov-{k}.png"))).unwrap();
        let l = wavetrace::io::heatmap_layout(40, 30);
        assert_eq!((img.width(), img.height()), (l.width, l.height), "the legend is below the map");
        assert!(img.height() > 30);
    }
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&tr).unwrap()).unwrap();
    let ev = v["traceEvents"].as_array().unwrap();
    for stage in ["generate", "intersect/primary", "shade", "shadow", "film"] {
        assert!(ev.iter().any(|e| e["name"] == stage && e["ph"] == "X"), "no {stage} event");
    }
    let o = run(&["render", s(&spd("balls_s2.nff")), "-o", s(&out), "--aov", "bogus"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn killing_a_render_leaves_the_previous_file_intact() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("keep.png");
    let o = run(&["render", s(&scene("cornell.toml")), "-o", s(&out), "--width", "32", "--height", "24", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let before = std::fs::read(&out).unwrap();
    let mut child = bin()
        .args([
            "render",
            s(&scene("cornell.toml")),
            "-o",
            s(&out),
            "--width",
            "3000",
            "--height",
            "3000",
            "--spp",
            "16",
            "--quiet",
        ])
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    child.kill().unwrap(); // SIGKILL: no handler runs
    let _ = child.wait();
    assert_eq!(std::fs::read(&out).unwrap(), before, "the previous image changed");
}

#[test]
fn reflectances_above_one_are_refused_with_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let nff = dir.path().join("hot.nff");
    std::fs::write(
        &nff,
        "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 8 8\nf 1 1 1 0.5 0.5 3 2 1.5\ns 0 0 0 1\n",
    )
    .unwrap();
    let o = run(&["render", s(&nff), "-o", s(&dir.path().join("x.png")), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("hot.nff:8:") && stderr(&o).contains("at most 1"), "{}", stderr(&o));
    let toml = dir.path().join("hot.toml");
    std::fs::write(&toml, "[camera]\nfrom = [0, 0, 5]\nat = [0, 0, 0]\nfov = 40\n\n[materials.m]\nkr = [1.5, 0, 0]\n\n[[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n").unwrap();
    let o = run(&["render", s(&toml), "-o", s(&dir.path().join("y.png")), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("hot.toml:7:") && stderr(&o).contains("at most 1"), "{}", stderr(&o));
}

#[test]
fn traversal_modes_write_identical_images_and_report_the_mode() {
    let dir = tempfile::tempdir().unwrap();
    let mut images = Vec::new();
    for mode in ["packet", "ray", "packet64", "auto"] {
        let (out, js) = (dir.path().join(format!("{mode}.pfm")), dir.path().join(format!("{mode}.json")));
        let o = run(&[
            "render",
            s(&scene("half_mirror_and_glass.toml")),
            "-o",
            s(&out),
            "--width",
            "64",
            "--height",
            "48",
            "--traversal",
            mode,
            "--stats",
            s(&js),
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(0), "{mode}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
        let t = &v["wavefront"]["traversal"];
        // A handful of spheres: auto traces primary rays in 64-ray packets
        // and secondary rays by the per-block switch (packets or single rays).
        let want = match mode {
            "ray" => ("ray", "ray"),
            "packet64" => ("packet64", "packet64"),
            "auto" => ("packet64", "switch"),
            _ => ("packet", "packet"),
        };
        assert_eq!((t["primary"].as_str().unwrap(), t["secondary"].as_str().unwrap()), want, "{mode}: {t}");
        if mode == "ray" {
            let w = &v["wavefront"];
            assert_eq!(w["shadow"]["packet_nodes_per_ray"].as_f64(), Some(0.0), "ray mode uses no packets");
            assert!(w["shadow"]["single_ray_nodes_per_ray"].as_f64().unwrap() > 0.0);
        }
        images.push(std::fs::read(&out).unwrap());
    }
    assert!(images.windows(2).all(|w| w[0] == w[1]), "traversal modes gave different images");
    let o = run(&["render", s(&scene("cornell.toml")), "--traversal", "sideways", "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn a_cpu_without_the_compiled_instruction_set_gets_one_error_line_and_exit_2() {
    // WAVETRACE_PRETEND_NO_AVX2=1 (src/math/cpu.rs) makes the start-up check act
    // as if this CPU lacked AVX2; only a binary compiled to use AVX2 (the
    // default build, .cargo/config.toml) refuses. The check runs before
    // `main`, so even `--version` is refused.
    let o = bin().args(["--version"]).env("WAVETRACE_PRETEND_NO_AVX2", "1").output().unwrap();
    if cfg!(target_feature = "avx2") {
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with("error: this CPU lacks avx2,"), "{err}");
        assert!(err.contains("RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release"), "{err}");
        assert!(stdout(&o).is_empty());
    } else {
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    // Only "1" pretends; the real CPU has what the binary was compiled for.
    for v in ["0", "", "yes"] {
        let o = bin().args(["--version"]).env("WAVETRACE_PRETEND_NO_AVX2", v).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{v:?}: {}", stderr(&o));
    }
}
