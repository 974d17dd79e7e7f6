//! `wavetrace assemble`: the crops of a frame, rendered apart (here as GNU
//! parallel jobs, as README's "One frame on many machines" runs them), give
//! the full render's bits; crops that do not tile one frame are refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_wavetrace")
}

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn run(args: &[&str]) -> Output {
    Command::new(bin()).args(args).output().expect("run wavetrace")
}

/// The frame of these tests: odd sizes, so crops do not align with tiles;
/// 2 samples, so the sample pattern must follow full-frame pixels.
const FRAME: [&str; 6] = ["--width", "61", "--height", "47", "--spp", "2"];

fn render(scene_file: &Path, out: &Path, crop: Option<&str>, extra: &[&str]) {
    let mut args = vec!["render", s(scene_file), "-o", s(out), "--quiet"];
    // `extra` overrides the frame's options.
    for kv in FRAME.chunks(2) {
        if !extra.contains(&kv[0]) {
            args.extend(kv);
        }
    }
    args.extend(extra);
    if let Some(c) = crop {
        args.extend(["--crop", c]);
    }
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The 3×2 grid of crops of the 61×47 frame, as `X0,Y0,X1,Y1`.
fn grid() -> Vec<String> {
    let xs = [0, 20, 41, 61];
    let ys = [0, 30, 47];
    let mut v = Vec::new();
    for y in ys.windows(2) {
        for x in xs.windows(2) {
            v.push(format!("{},{},{},{}", x[0], y[0], x[1], y[1]));
        }
    }
    v
}

fn has_parallel() -> bool {
    Command::new("parallel").arg("--version").output().is_ok_and(|o| o.status.success())
}

#[test]
fn crops_run_as_gnu_parallel_jobs_assemble_to_the_full_render_bit_for_bit() {
    if !has_parallel() {
        eprintln!("skipped: GNU parallel is not installed (apt-get install parallel)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let sc = scene("half_mirror_and_glass.toml");
    let full = dir.path().join("full.pfm");
    render(&sc, &full, None, &[]);
    // One job per crop, named by its window: what README's recipe runs.
    let mut cmd = Command::new("parallel");
    cmd.args(["--will-cite", "--halt", "now,fail=1", "-j", "2"])
        .arg(format!(
            "{} render {} {} --crop {{}} -o {}/crop-{{#}}.pfm --quiet",
            bin(),
            s(&sc),
            FRAME.join(" "),
            s(dir.path())
        ))
        .arg(":::")
        .args(grid());
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "parallel failed: {}", String::from_utf8_lossy(&o.stderr));
    let crops: Vec<PathBuf> = (1..=grid().len()).map(|i| dir.path().join(format!("crop-{i}.pfm"))).collect();
    for out in ["frame.pfm", "frame.exr"] {
        let out = dir.path().join(out);
        let mut args = vec!["assemble".to_string()];
        args.extend(crops.iter().rev().map(|p| s(p).to_string())); // any order
        args.extend(["-o".into(), s(&out).into()]);
        let o = Command::new(bin()).args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let a = wavetrace::io::read_image(&out).unwrap();
        let b = wavetrace::io::read_image(&full).unwrap();
        assert!(a.bits_equal(&b), "{}: the assembled frame differs from the full render", out.display());
    }
    assert_eq!(std::fs::read(dir.path().join("frame.pfm")).unwrap(), std::fs::read(&full).unwrap());
}

/// Crops of the frame in a fixed set of files: `a` the top half (PFM),
/// `b` the bottom left (EXR), `c` the bottom right (PFM).
struct Crops {
    dir: tempfile::TempDir,
}

impl Crops {
    fn new() -> Crops {
        let dir = tempfile::tempdir().unwrap();
        let sc = scene("half_mirror_and_glass.toml");
        render(&sc, &dir.path().join("a.pfm"), Some("0,0,61,20"), &[]);
        render(&sc, &dir.path().join("b.exr"), Some("0,20,25,47"), &[]);
        render(&sc, &dir.path().join("c.pfm"), Some("25,20,61,47"), &[]);
        Crops { dir }
    }
    fn p(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
    /// Assemble `names` into `out.pfm`: the exit status and stderr.
    fn assemble(&self, names: &[&str]) -> (Option<i32>, String) {
        let out = self.p("out.pfm");
        let mut args = vec!["assemble".to_string()];
        args.extend(names.iter().map(|n| s(&self.p(n)).to_string()));
        args.extend(["-o".into(), s(&out).into()]);
        let o = Command::new(bin()).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        if o.status.code() != Some(0) {
            assert!(!out.exists(), "a refused assemble left {}", out.display());
        }
        (o.status.code(), err)
    }
}

/// Exit 2 with one `error:` line containing `what`.
fn refused(r: (Option<i32>, String), what: &str) {
    let (code, err) = r;
    assert_eq!(code, Some(2), "{err}");
    assert!(err.starts_with("error: ") && err.trim_end().lines().count() == 1, "{err}");
    assert!(err.contains(what), "expected '{what}' in: {err}");
}

#[test]
fn pfm_and_exr_crops_assemble_and_every_bad_set_is_refused() {
    let c = Crops::new();
    assert_eq!(c.assemble(&["c.pfm", "a.pfm", "b.exr"]).0, Some(0));
    let full = c.p("full.pfm");
    render(&scene("half_mirror_and_glass.toml"), &full, None, &[]);
    assert_eq!(std::fs::read(c.p("out.pfm")).unwrap(), std::fs::read(&full).unwrap());
    std::fs::remove_file(c.p("out.pfm")).unwrap();

    // A gap, named by a pixel in it.
    refused(c.assemble(&["a.pfm", "b.exr"]), "gap");
    refused(c.assemble(&["a.pfm", "b.exr"]), "pixel (25, 20)");
    // An overlap: a crop twice, and a crop that covers part of another.
    refused(c.assemble(&["a.pfm", "b.exr", "c.pfm", "a.pfm"]), "overlap");
    let sc = scene("half_mirror_and_glass.toml");
    render(&sc, &c.p("wide.pfm"), Some("20,20,61,47"), &[]);
    refused(c.assemble(&["a.pfm", "b.exr", "wide.pfm"]), "overlap");
    // Other options: more samples, another depth, another full size.
    render(&sc, &c.p("spp.pfm"), Some("25,20,61,47"), &["--spp", "3"]);
    refused(c.assemble(&["a.pfm", "b.exr", "spp.pfm"]), "different scenes or options");
    render(&sc, &c.p("depth.pfm"), Some("25,20,61,47"), &["--max-depth", "3"]);
    refused(c.assemble(&["a.pfm", "b.exr", "depth.pfm"]), "different scenes or options");
    render(&sc, &c.p("big.pfm"), Some("25,20,61,47"), &["--width", "62"]);
    refused(c.assemble(&["a.pfm", "b.exr", "big.pfm"]), "not of one frame");
    // Another scene, same window and size.
    render(&scene("spheres_mirror.toml"), &c.p("other.pfm"), Some("25,20,61,47"), &[]);
    refused(c.assemble(&["a.pfm", "b.exr", "other.pfm"]), "different scenes or options");
    // An image that is not the size its record says.
    std::fs::copy(c.p("a.pfm"), c.p("swapped.pfm")).unwrap();
    std::fs::copy(c.p("c.pfm.json"), c.p("swapped.pfm.json")).unwrap();
    refused(c.assemble(&["a.pfm", "b.exr", "swapped.pfm"]), "too large for its crop");
    std::fs::copy(c.p("c.pfm"), c.p("small.pfm")).unwrap();
    std::fs::copy(c.p("a.pfm.json"), c.p("small.pfm.json")).unwrap();
    refused(c.assemble(&["small.pfm", "b.exr", "c.pfm"]), "the image is 36x27 but its crop 0,0,61,20 is 61x20");
    // No record; a record that is not one; a PNG crop.
    std::fs::copy(c.p("c.pfm"), c.p("bare.pfm")).unwrap();
    refused(c.assemble(&["a.pfm", "b.exr", "bare.pfm"]), "render --crop");
    std::fs::copy(c.p("c.pfm"), c.p("junk.pfm")).unwrap();
    std::fs::write(c.p("junk.pfm.json"), "{\"crop\": 3}").unwrap();
    refused(c.assemble(&["a.pfm", "b.exr", "junk.pfm"]), "not a crop record");
    // A record whose window lies outside its frame.
    let mut rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(c.p("c.pfm.json")).unwrap()).unwrap();
    rec["crop"][2] = 99.into();
    let rec = rec.to_string();
    std::fs::copy(c.p("c.pfm"), c.p("outside.pfm")).unwrap();
    std::fs::write(c.p("outside.pfm.json"), rec).unwrap();
    refused(c.assemble(&["a.pfm", "b.exr", "outside.pfm"]), "outside the 61x47 frame");
    // The output may not be one of the crops.
    let o = run(&["assemble", s(&c.p("a.pfm")), s(&c.p("b.exr")), s(&c.p("c.pfm")), "-o", s(&c.p("c.pfm"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(c.p("c.pfm").exists());
}

#[test]
fn a_crop_record_is_written_only_for_crops_in_linear_formats() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scene("whitted1980.toml");
    render(&sc, &dir.path().join("full.pfm"), None, &[]);
    render(&sc, &dir.path().join("crop.png"), Some("0,0,10,10"), &[]);
    render(&sc, &dir.path().join("crop.pfm"), Some("0,0,10,10"), &[]);
    assert!(!dir.path().join("full.pfm.json").exists());
    assert!(!dir.path().join("crop.png.json").exists());
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("crop.pfm.json")).unwrap()).unwrap();
    assert_eq!(rec["crop"], serde_json::json!([0, 0, 10, 10]));
    assert_eq!((rec["full_width"].as_u64(), rec["full_height"].as_u64()), (Some(61), Some(47)));
    assert_eq!(rec["frame_hash"].as_str().map(str::len), Some(16));
}
