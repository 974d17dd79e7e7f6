//! Each subcommand accepts exactly the options it honours: what it would
//! ignore is refused (exit 2, one `error:` line); what `compare` and `bench`
//! take means something there. And the messages: directories named as such,
//! every error line starting with `error:`, HDR outputs warned that
//! `--exposure`/`--tonemap` do not apply; the library refuses invalid options.

use std::path::Path;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wavetrace")).current_dir(env!("CARGO_MANIFEST_DIR")).args(args).output().unwrap()
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

const SCENE: &str = "scenes/whitted1980.toml";
const SMALL: [&str; 5] = ["--width", "16", "--height", "12", "--quiet"];

/// Exit 2, and every line of stderr an `error:` line.
fn assert_refused(o: &Output, needle: &str, what: &str) {
    assert_eq!(o.status.code(), Some(2), "{what}: {}", err(o));
    let e = err(o);
    assert!(!e.trim().is_empty() && e.lines().all(|l| l.starts_with("error: ")), "{what}: not all error lines: {e}");
    assert!(e.contains(needle), "{what}: {e}");
}

#[test]
fn options_a_command_would_ignore_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let f = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let cases: Vec<(&str, Vec<String>)> = vec![
        ("compare", vec!["--engine".into(), "recursive".into()]),
        ("compare", vec!["--exposure".into(), "2".into()]),
        ("compare", vec!["--tonemap".into(), "aces".into()]),
        ("compare", vec!["--aov".into(), "rays".into()]),
        ("compare", vec!["--trace".into(), f("t.json")]),
        ("compare", vec!["--check-finite".into()]),
        ("bench", vec!["-o".into(), f("b.png")]),
        ("bench", vec!["--stats".into(), f("b.json")]),
        ("bench", vec!["--aov".into(), "rays".into()]),
        ("bench", vec!["--exposure".into(), "2".into()]),
        ("bench", vec!["--save-partial".into()]),
        ("raytree", vec!["-o".into(), f("r.png")]),
        ("raytree", vec!["--threads".into(), "2".into()]),
        ("info", vec!["--width".into(), "8".into()]),
    ];
    for (cmd, extra) in cases {
        let mut args = vec![cmd, SCENE];
        if cmd == "raytree" {
            args.extend(["--pixel", "1,1"]);
        }
        let flag = extra[0].clone();
        args.extend(extra.iter().map(String::as_str));
        let o = run(&args);
        assert_refused(&o, &flag, &format!("{cmd} {flag}"));
    }
    // Nothing was written by any of them.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn compare_writes_a_difference_image_and_both_engines_stats() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["png", "pfm"] {
        let out = dir.path().join(format!("diff.{ext}"));
        let stats = dir.path().join(format!("both-{ext}.json"));
        let o =
            run(&[&["compare", SCENE, "-o", out.to_str().unwrap(), "--stats", stats.to_str().unwrap()][..], &SMALL]
                .concat());
        assert_eq!(o.status.code(), Some(0), "{}", err(&o));
        let img = wavetrace::io::read_image(&out).ok();
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        assert_eq!(v["recursive"]["engine"], "recursive");
        assert_eq!(v["wavefront"]["engine"], "wavefront");
        assert_eq!(v["recursive"]["rays"], v["wavefront"]["rays"]);
        assert_eq!(v["wavefront"]["width"], 16);
        if ext == "pfm" {
            // Identical engines: the difference is zero everywhere.
            let img = img.expect("read the pfm");
            assert_eq!((img.width, img.height), (16, 12));
            assert!(img.pixels.iter().all(|p| *p == [0.0; 3]));
        } else {
            let png = image::open(&out).unwrap().to_rgb8();
            assert_eq!(png.dimensions(), (16, 12));
            // No red pixel: nothing differs.
            assert!(png.pixels().all(|p| !(p[0] == 255 && p[1] == 0 && p[2] == 0)));
        }
    }
}

#[test]
fn compare_difference_marks_differing_pixels() {
    // The library's difference images, on two renders that do differ (another seed at spp 2).
    let scene = wavetrace::Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join(SCENE).as_path()).unwrap();
    let mut o = wavetrace::RenderOptions::for_scene(&scene);
    (o.width, o.height, o.spp) = (16, 12, 2);
    let a = wavetrace::try_render(&scene, &o, wavetrace::Engine::Recursive).unwrap();
    o.seed = 1;
    let b = wavetrace::try_render(&scene, &o, wavetrace::Engine::Wavefront).unwrap();
    let c = wavetrace::Comparison::of(a, b);
    assert!(!c.identical() && !c.differing.is_empty());
    let mask = c.difference_mask();
    let d = c.difference();
    for y in 0..12 {
        for x in 0..16 {
            let differs = c.differing.contains(&(x, y));
            assert_eq!(mask.get(x, y) == [1.0, 0.0, 0.0], differs, "({x}, {y})");
            if !differs {
                assert_eq!(d.get(x, y), [0.0; 3]);
            }
        }
    }
}

#[test]
fn bench_engine_both_and_the_old_spelling_work() {
    for flag in ["--engine", "--engines"] {
        let o = run(&[&["bench", SCENE, flag, "both", "--runs", "1"][..], &SMALL].concat());
        assert_eq!(o.status.code(), Some(0), "{flag}: {}", err(&o));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("recursive") && out.contains("wavefront"), "{out}");
    }
    let o = run(&[&["bench", SCENE, "--engine", "wavefront", "--runs", "1"][..], &SMALL].concat());
    assert!(!String::from_utf8_lossy(&o.stdout).contains("recursive"));
    assert_refused(&run(&["bench", SCENE, "--warmup", "0"]), "--warmup", "warmup 0");
    assert_refused(&run(&["bench", SCENE, "--threads", "1,x"]), "--threads", "threads list");
}

#[test]
fn directories_are_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    assert_refused(&run(&["render", "scenes"]), "scenes is a directory", "scene dir");
    assert_refused(&run(&["info", "scenes"]), "is a directory", "info dir");
    assert_refused(&run(&["compare", "data"]), "is a directory", "compare dir");
    assert_refused(&run(&[&["render", SCENE, "-o", d][..], &SMALL].concat()), "is a directory", "-o dir");
    assert_refused(&run(&[&["compare", SCENE, "-o", d][..], &SMALL].concat()), "is a directory", "compare -o dir");
    let out = dir.path().join("x.png");
    assert_refused(
        &run(&[&["render", SCENE, "-o", out.to_str().unwrap(), "--stats", d][..], &SMALL].concat()),
        "--stats",
        "--stats dir",
    );
    assert_refused(&run(&[&["bench", SCENE, "--json", d][..], &SMALL].concat()), "is a directory", "--json dir");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn usage_errors_are_one_error_line() {
    for args in
        [&["render"][..], &["frobnicate"], &["render", SCENE, "--bogus"], &["bench", SCENE, "--engine", "neither"]]
    {
        let o = run(args);
        assert_refused(&o, "", &format!("{args:?}"));
        assert_eq!(err(&o).lines().count(), 1, "{args:?}: {}", err(&o));
    }
    assert!(err(&run(&["bench", SCENE, "--engine", "neither"])).contains("possible values"));
}

#[test]
fn exposure_and_tonemap_warn_on_hdr_outputs() {
    let dir = tempfile::tempdir().unwrap();
    for (ext, opt, warns) in [
        ("pfm", ["--exposure", "2"], true),
        ("exr", ["--tonemap", "aces"], true),
        ("png", ["--exposure", "2"], false),
        ("pfm", ["--exposure", "1"], false),
    ] {
        let out = dir.path().join(format!("x.{ext}"));
        let o = run(&[&["render", SCENE, "-o", out.to_str().unwrap()][..], &opt, &SMALL].concat());
        assert_eq!(o.status.code(), Some(0), "{}", err(&o));
        let e = err(&o);
        assert_eq!(e.contains("warning: --exposure and --tonemap apply to .png only"), warns, "{ext} {opt:?}: {e}");
    }
}

#[test]
fn the_library_refuses_options_the_engines_cannot_honour() {
    let scene = wavetrace::Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join(SCENE).as_path()).unwrap();
    let good = wavetrace::RenderOptions::for_scene(&scene);
    type Break = Box<dyn Fn(&mut wavetrace::RenderOptions)>;
    let bad: Vec<(&str, Break)> = vec![
        ("spp", Box::new(|o| o.spp = 0)),
        ("max_depth", Box::new(|o| o.max_depth = 0)),
        ("max_depth", Box::new(|o| o.max_depth = 65)),
        ("threads", Box::new(|o| o.threads = 5000)),
        ("tile", Box::new(|o| o.tile = 0)),
        ("crop", Box::new(|o| o.crop = Some(wavetrace::Crop { x0: 5, y0: 0, x1: 5, y1: 1 }))),
        ("size", Box::new(|o| o.width = 0)),
    ];
    for (field, f) in bad {
        let mut o = good.clone();
        f(&mut o);
        let e = o.validate().unwrap_err();
        assert_eq!(e.field.unwrap_or("size"), field, "{e}");
        for engine in [wavetrace::Engine::Wavefront, wavetrace::Engine::Recursive] {
            assert!(wavetrace::try_render(&scene, &o, engine).is_err(), "{field}");
            assert!(wavetrace::compare(&scene, &o).is_err());
        }
        // The unchecked-looking entry point refuses too, by panicking, rather than render.
        let o2 = o.clone();
        let s2 = &scene;
        assert!(std::panic::catch_unwind(move || wavetrace::render(s2, &o2, wavetrace::Engine::Wavefront)).is_err());
    }
}
