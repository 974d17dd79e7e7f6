//! Issue 11 as a hostile user plays it: inputs and flags that tried to
//! exhaust memory, clobber files or slip past a check. Each test runs the
//! binary (or a loader) and asserts the exit status, the message and that
//! nothing is left behind. Memory bounds are the child's peak RSS (from
//! `wait4`), never timings.
//!
//! A forked child's peak RSS starts at the parent's RSS at the fork, so no
//! test here holds much memory itself (big inputs are written streaming, or
//! by the binary): the children's peaks are then their own.

use std::ffi::OsStr;
use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/* ---------- running the binary ---------- */

/// What a run of the binary gave.
#[derive(Debug)]
struct Run {
    /// Exit status, or None when killed by a signal.
    code: Option<i32>,
    stderr: String,
    stdout: String,
    /// Peak resident set size of the child, MiB.
    peak_mib: f64,
}

/// A safety net so a regression cannot take the machine down with it:
/// address space capped at 4 GiB plus 256 MiB per core (each worker thread
/// may reserve a 64 MiB malloc arena and its stack), killed after 120 s.
fn as_limit() -> u64 {
    let cores = std::thread::available_parallelism().map(|n| n.get() as u64).unwrap_or(1);
    (4 << 30) + cores * (256 << 20)
}
const DEADLINE: Duration = Duration::from_secs(120);

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_wavetrace"));
    let limit = as_limit();
    // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        c.pre_exec(move || {
            let lim = libc::rlimit { rlim_cur: limit, rlim_max: limit };
            libc::setrlimit(libc::RLIMIT_AS, &lim);
            Ok(())
        });
    }
    c
}

/// A render of `scene` to `out` long enough (2000², 64 spp, one thread) to be
/// interrupted by `sig` 0.7 s after it starts.
fn interrupted_long_render(scene: &Path, out: &Path, extra: &[&str], sig: i32) -> Run {
    let mut c = bin();
    c.args(["render", p(scene), "-o", p(out), "--width", "2000", "--height", "2000", "--spp", "64"])
        .args(["--threads", "1", "--quiet"])
        .args(extra);
    run_cmd(c, |pid| {
        std::thread::sleep(Duration::from_millis(700));
        signal(pid, sig);
    })
}

/// Spawns `cmd`, runs `during(pid)` while it runs (to send signals), then
/// reaps it with `wait4` for its own peak RSS.
fn run_cmd(mut cmd: Command, during: impl FnOnce(u32)) -> Run {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("spawn wavetrace");
    let pid = child.id();
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let out_t = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = out.read_to_end(&mut s);
        s
    });
    let err_t = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let done = Arc::new(AtomicBool::new(false));
    let d = done.clone();
    let killer = std::thread::spawn(move || {
        let t0 = Instant::now();
        while !d.load(Ordering::SeqCst) {
            if t0.elapsed() > DEADLINE {
                // SAFETY: plain syscall; the child is not reaped yet (done is false).
                unsafe { libc::kill(pid as i32, libc::SIGKILL) };
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    });
    during(pid);
    let mut status = 0;
    // SAFETY: zeroed rusage is valid; wait4 fills it for this child only.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid as i32, &mut status, 0, &mut ru) };
    done.store(true, Ordering::SeqCst);
    let _ = killer.join();
    assert_eq!(r, pid as i32, "wait4 failed");
    std::mem::forget(child); // reaped above
    let code = if libc::WIFEXITED(status) { Some(libc::WEXITSTATUS(status)) } else { None };
    Run {
        code,
        stdout: String::from_utf8_lossy(&out_t.join().unwrap()).into_owned(),
        stderr: err_t.join().unwrap(),
        peak_mib: ru.ru_maxrss as f64 / 1024.0,
    }
}

fn run<S: AsRef<OsStr>>(args: &[S]) -> Run {
    let mut c = bin();
    c.args(args);
    run_cmd(c, |_| {})
}

fn signal(pid: u32, sig: i32) {
    // SAFETY: plain syscall on our own child, not yet reaped.
    unsafe { libc::kill(pid as i32, sig) };
}

/// Waits (up to 60 s) until `cond` holds.
fn wait_for(cond: impl Fn() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < Duration::from_secs(60), "condition never came");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// A write's temporary file is there (not the writability probe made
/// before rendering, `.NAME.PID.check.tmp`).
fn has_temp(dir: &Path) -> bool {
    listing(dir).iter().any(|n| n.ends_with(".tmp") && !n.ends_with(".check.tmp"))
}

fn p(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Bad input: exit 2, one `error:` line naming `names`, no panic.
fn assert_refused(r: &Run, names: &[&str]) {
    assert_eq!(r.code, Some(2), "{r:?}");
    let line = r.stderr.lines().find(|l| l.starts_with("error:")).unwrap_or_else(|| panic!("no error line: {r:?}"));
    for n in names {
        assert!(line.contains(n), "'{n}' not in: {line}");
    }
    assert!(!r.stderr.contains("internal error") && !r.stderr.contains("panicked"), "{r:?}");
}

/* ---------- scenes ---------- */

/// A one-sphere TOML scene in `dir`, with `extra` appended.
fn toml_scene(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let text = format!(
        "[camera]\nfrom = [0.0, 0.0, 5.0]\nat = [0.0, 0.0, 0.0]\nfov = 40.0\nwidth = 32\nheight = 32\n\n\
         [[light]]\nposition = [2.0, 3.0, 4.0]\nintensity = 20.0\n\n\
         [materials.white]\nkd = [0.8, 0.8, 0.8]\n\n\
         [[object]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"white\"\n\n{extra}"
    );
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

const NFF_HEAD: &str =
    "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nresolution 16 16\nl 2 3 4\nf 0.8 0.8 0.8 1 0 0 0 1\n";

/// Spheres enough to take seconds to load and build (for signals during
/// loading), written streaming.
fn big_nff(dir: &Path) -> PathBuf {
    use std::io::Write;
    let path = dir.join("big.nff");
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    f.write_all(NFF_HEAD.as_bytes()).unwrap();
    for i in 0..1_500_000u32 {
        writeln!(f, "s {} {} -{} 0.3", i % 100, (i / 100) % 100, i / 10_000).unwrap();
    }
    f.flush().unwrap();
    path
}

/* ---------- 2. EXR decompression bomb ---------- */

/// A ZIP-compressed EXR of `w` x `h`, small on disk (a smooth image),
/// rendered by the binary so this process stays small.
fn write_exr(path: &Path, w: u32, h: u32) {
    let dir = tempfile::tempdir().unwrap();
    // No objects: a constant sky, which compresses to almost nothing.
    let scene = dir.path().join("gen.toml");
    let text =
        "[camera]\nfrom = [0.0, 0.0, 5.0]\nat = [0.0, 0.0, 0.0]\nfov = 40.0\n\n[background]\ncolor = [0.2, 0.3, 0.4]\n";
    std::fs::write(&scene, text).unwrap();
    let r =
        run(&["render", p(&scene), "-o", p(path), "--width", &w.to_string(), "--height", &h.to_string(), "--quiet"]);
    assert_eq!(r.code, Some(0), "{r:?}");
}

#[test]
fn exr_envmap_declaring_more_than_max_memory_is_refused_from_its_header() {
    let dir = tempfile::tempdir().unwrap();
    write_exr(&dir.path().join("bomb.exr"), 2400, 2400); // 66 MiB of texels, a few KB on disk
    assert!(std::fs::metadata(dir.path().join("bomb.exr")).unwrap().len() < 4 << 20);
    let scene = toml_scene(dir.path(), "s.toml", "[background]\nenvmap = \"bomb.exr\"\n");
    let out = dir.path().join("o.png");
    let r = run(&["render", p(&scene), "-o", p(&out), "--max-memory", "20", "--quiet"]);
    assert_refused(&r, &["s.toml:", "bomb.exr", "2400x2400", "20 MiB"]);
    assert!(r.peak_mib < 40.0, "decoded anyway: peak {} MiB", r.peak_mib);
    assert!(!out.exists());
}

#[test]
fn hdr_envmap_declaring_a_huge_size_is_refused_from_its_header() {
    let dir = tempfile::tempdir().unwrap();
    // A Radiance header alone: 50000 x 50000 texels, no data.
    std::fs::write(dir.path().join("bomb.hdr"), "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 50000 +X 50000\n").unwrap();
    let scene = toml_scene(dir.path(), "s.toml", "[background]\nenvmap = \"bomb.hdr\"\n");
    let r = run(&["info", p(&scene)]);
    assert_refused(&r, &["s.toml:", "bomb.hdr", "50000x50000"]);
    assert_eq!(listing(dir.path()), vec!["bomb.hdr", "s.toml"]);
}

/* ---------- 3. the estimate overflows ---------- */

#[test]
fn max_memory_near_the_u64_range_is_not_wrapped_to_zero() {
    let dir = tempfile::tempdir().unwrap();
    let scene = toml_scene(dir.path(), "s.toml", "");
    let out = dir.path().join("o.png");
    let r = run(&["render", p(&scene), "-o", p(&out), "--max-memory", "17592186044416", "--quiet"]);
    assert_eq!(r.code, Some(0), "{r:?}");
    assert!(out.exists());
}

/// The case that once wrapped the estimate (64 B × (6 + 65,530 lights) ×
/// 4096² × 65,536 spp × 4 threads is 2^64): the estimate is now of bounded
/// queues, so it is the same small number at 3 and 4 threads, and a limit
/// below it refuses the render at both (before the fix, 4 threads wrapped
/// to a tiny estimate and rendered on past 5.8 GB).
#[test]
fn estimate_with_many_lights_huge_tile_and_spp_does_not_wrap() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from(NFF_HEAD);
    for i in 1..65_530 {
        text.push_str(&format!("l {} 5 5\n", i as f32 * 1e-3));
    }
    text.push_str("s 0 0 0 1\n");
    let scene = dir.path().join("lights.nff");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("o.png");
    let mut estimates = Vec::new();
    for threads in ["3", "4"] {
        let r = run(&[
            "render",
            p(&scene),
            "-o",
            p(&out),
            "--width",
            "2",
            "--height",
            "2",
            "--tile",
            "4096",
            "--spp",
            "65536",
            "--threads",
            threads,
            "--max-memory",
            "17",
            "--quiet",
        ]);
        assert_refused(&r, &["needs about", "MiB"]);
        assert!(r.peak_mib < 200.0, "threads {threads}: peak {} MiB", r.peak_mib);
        let mib: u64 = r
            .stderr
            .split("needs about ")
            .nth(1)
            .and_then(|x| x.split(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap();
        estimates.push(mib);
    }
    assert_eq!(estimates[0], estimates[1], "the estimate depends on threads beyond the one band of tiles");
    assert!((17..1024).contains(&estimates[0]), "estimate {} MiB", estimates[0]);
    assert!(!out.exists());
}

/* ---------- 4. --trace memory ---------- */

#[test]
fn trace_memory_is_counted_so_an_accepted_trace_stays_within_max_memory() {
    let dir = tempfile::tempdir().unwrap();
    let scene = toml_scene(dir.path(), "s.toml", "");
    for limit in ["50", "400"] {
        let out = dir.path().join("o.png");
        let trace = dir.path().join("t.json");
        let r = run(&[
            "render",
            p(&scene),
            "-o",
            p(&out),
            "--width",
            "128",
            "--height",
            "128",
            "--tile",
            "1",
            "--max-memory",
            limit,
            "--trace",
            p(&trace),
            "--quiet",
        ]);
        let limit: f64 = limit.parse().unwrap();
        match r.code {
            Some(2) => assert_refused(&r, &["needs about"]),
            Some(0) => {
                assert!(r.peak_mib <= limit, "accepted under {limit} MiB, peak {} MiB", r.peak_mib);
                // Counted, not parsed: a JSON tree of it would swell this process.
                let text = std::fs::read_to_string(&trace).unwrap();
                assert!(text.starts_with("{\"traceEvents\"") && text.trim_end().ends_with('}'));
                assert!(text.matches("\"ph\":\"X\"").count() >= 128 * 128);
            }
            _ => panic!("{r:?}"),
        }
        if limit >= 400.0 {
            assert_eq!(r.code, Some(0), "a modest trace must be accepted: {r:?}");
        }
    }
}

/* ---------- 5. output encoding ---------- */

#[test]
fn accepted_renders_stay_within_max_memory_while_encoding() {
    let dir = tempfile::tempdir().unwrap();
    let scene = toml_scene(dir.path(), "s.toml", "");
    // 2048² is 48 MiB of f32 framebuffer; the encoders' buffers come on top.
    for ext in ["pfm", "png", "exr"] {
        for limit in [60.0, 95.0] {
            let out = dir.path().join(format!("o.{ext}"));
            let r = run(&[
                "render",
                p(&scene),
                "-o",
                p(&out),
                "--width",
                "2048",
                "--height",
                "2048",
                "--max-memory",
                &limit.to_string(),
                "--quiet",
            ]);
            match r.code {
                Some(2) => assert_refused(&r, &["needs about"]),
                Some(0) => assert!(r.peak_mib <= limit, ".{ext} under {limit} MiB: peak {} MiB", r.peak_mib),
                _ => panic!("{r:?}"),
            }
            if limit > 90.0 {
                assert_eq!(r.code, Some(0), ".{ext} at {limit} MiB must be accepted: {r:?}");
            }
        }
    }
}

/* ---------- 6. the scene file without bound ---------- */

#[test]
fn scene_path_to_dev_zero_or_a_fifo_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let zero = dir.path().join("zero.nff");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let r = run(&["info", p(&zero)]);
    assert_refused(&r, &["zero.nff", "not a regular file"]);
    assert!(r.peak_mib < 100.0, "peak {} MiB", r.peak_mib);
    let fifo = dir.path().join("fifo.toml");
    let c = std::ffi::CString::new(p(&fifo)).unwrap();
    // SAFETY: a valid C string; mkfifo only creates the node.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let r = run(&["render", p(&fifo), "-o", p(&dir.path().join("o.png")), "--quiet"]);
    assert_refused(&r, &["fifo.toml", "not a regular file"]);
}

#[test]
fn sigint_while_the_scene_loads_exits_130() {
    let dir = tempfile::tempdir().unwrap();
    let scene = big_nff(dir.path());
    let mut c = bin();
    c.args(["info", p(&scene)]);
    let r = run_cmd(c, |pid| {
        std::thread::sleep(Duration::from_millis(100)); // parsing 1.5M spheres takes longer
        signal(pid, libc::SIGINT);
    });
    assert_eq!(r.code, Some(130), "{r:?}");
    assert!(r.stderr.contains("interrupted"), "{r:?}");
}

/* ---------- 7. outputs that clobber inputs or each other ---------- */

#[test]
fn outputs_onto_the_scene_a_mesh_or_each_other_are_refused_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let scene = toml_scene(d, "s.toml", "[[object]]\ntype = \"mesh\"\nfile = \"tri.obj\"\nmaterial = \"white\"\n");
    std::os::unix::fs::symlink(d.join("s.toml"), d.join("link.json")).unwrap();
    std::os::unix::fs::symlink(d.join("tri.obj"), d.join("mesh.json")).unwrap();
    let before = |f: &str| std::fs::read(d.join(f)).unwrap();
    let (scene_bytes, mesh_bytes) = (before("s.toml"), before("tri.obj"));
    let o = d.join("o.png");
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (vec!["--stats".into(), p(&scene).into()], vec!["--stats", "input"]),
        (vec!["--stats".into(), p(&o).into()], vec!["--stats", "-o", "same file"]),
        (vec!["--trace".into(), p(&d.join("link.json")).into()], vec!["--trace", "link.json", "input"]),
        (vec!["--stats".into(), p(&d.join("mesh.json")).into()], vec!["--stats", "mesh.json", "input"]),
        (vec!["--trace".into(), p(&d.join("./o.png")).into()], vec!["--trace", "same file"]),
        (vec!["--stats".into(), p(&d.join("nodir/s.json")).into()], vec!["nodir"]),
        (
            vec!["--trace".into(), p(&d.join("t.json")).into(), "--stats".into(), p(&d.join("t.json")).into()],
            vec!["--stats", "--trace", "same file"],
        ),
    ];
    for (extra, names) in cases {
        let mut args: Vec<String> =
            vec!["render".into(), p(&scene).into(), "-o".into(), p(&o).into(), "--quiet".into()];
        args.extend(extra);
        let r = run(&args);
        assert_refused(&r, &names);
        assert!(!o.exists(), "{args:?} left the image");
        assert_eq!(before("s.toml"), scene_bytes);
        assert_eq!(before("tri.obj"), mesh_bytes);
    }
    // -o itself onto the scene (through a symlink, with an image name) is refused too.
    std::os::unix::fs::symlink(d.join("tri.obj"), d.join("mesh.png")).unwrap();
    let r = run(&["render", p(&scene), "-o", p(&d.join("mesh.png")), "--quiet"]);
    assert_refused(&r, &["mesh.png", "input"]);
    assert_eq!(before("tri.obj"), mesh_bytes);
    assert_eq!(listing(d), vec!["link.json", "mesh.json", "mesh.png", "s.toml", "tri.obj"]);
}

/* ---------- 8. signals at every stage ---------- */

#[test]
fn sigterm_while_the_image_is_written_exits_143_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_path_buf();
    let scene = toml_scene(&d, "s.toml", "");
    let out = d.join("out.exr");
    let mut c = bin();
    c.args(["render", p(&scene), "-o", p(&out), "--width", "3000", "--height", "3000", "--quiet"]);
    // Killed once the temporary file exists: during the write, not the render.
    let r = run_cmd(c, |pid| {
        wait_for(|| has_temp(&d));
        signal(pid, libc::SIGTERM);
    });
    assert_eq!(r.code, Some(143), "{r:?}");
    assert!(r.stderr.contains("interrupted"), "{r:?}");
    assert_eq!(listing(&d), vec!["s.toml"]);
}

#[test]
fn sigterm_during_the_render_exits_143_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_path_buf();
    let scene = toml_scene(&d, "s.toml", "");
    let r = interrupted_long_render(&scene, &d.join("o.pfm"), &[], libc::SIGTERM);
    assert_eq!(r.code, Some(143), "{r:?}");
    assert!(r.stderr.contains("interrupted"), "{r:?}");
    assert_eq!(listing(&d), vec!["s.toml"]);
}

#[test]
fn sigint_during_aov_computation_exits_130_and_removes_the_image() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_path_buf();
    let scene = toml_scene(&d, "s.toml", "");
    let out = d.join("o.png");
    let mut c = bin();
    c.args([
        "render",
        p(&scene),
        "-o",
        p(&out),
        "--width",
        "1200",
        "--height",
        "1200",
        "--spp",
        "8",
        "--aov",
        "depth",
        "--quiet",
    ]);
    let o2 = out.clone();
    let r = run_cmd(c, |pid| {
        wait_for(|| o2.exists()); // the image is written before the AOVs
        signal(pid, libc::SIGINT);
    });
    assert_eq!(r.code, Some(130), "{r:?}");
    assert_eq!(listing(&d), vec!["s.toml"], "{r:?}");
}

#[test]
fn fifo_output_is_refused_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let scene = toml_scene(dir.path(), "s.toml", "");
    let fifo = dir.path().join("f.png");
    let c = std::ffi::CString::new(p(&fifo)).unwrap();
    // SAFETY: a valid C string; mkfifo only creates the node.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    for flag in ["-o", "--stats"] {
        let mut args = vec!["render", p(&scene), "--quiet"];
        let o = dir.path().join("o.png");
        if flag == "--stats" {
            args.extend(["-o", p(&o)]);
        }
        args.extend([flag, p(&fifo)]);
        let r = run(&args);
        assert_refused(&r, &["f.png", "not a regular file"]);
        assert!(!o.exists());
    }
}

/* ---------- 9, 10, 11. loaders ---------- */

fn load_err(path: &Path) -> String {
    wavetrace::Scene::load(path).err().map(|e| e.to_string()).unwrap_or_else(|| panic!("{} loaded", path.display()))
}

#[test]
fn toml_vectors_need_exactly_three_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let body = |center: &str, extra: &str| {
        format!(
            "[camera]\nfrom = [0.0, 0.0, 5.0]\nat = [0.0, 0.0, 0.0]\nfov = 40.0\n\n\
             [materials.m]\nkd = [0.5, 0.5, 0.5]\n\n[[object]]\ntype = \"sphere\"\ncenter = {center}\nradius = 1.0\nmaterial = \"m\"\n{extra}"
        )
    };
    let cases = [
        (body("[1.0, 2.0, 3.0, 4.0]", ""), 11, "exactly 3 numbers, found 4"),
        (body("[1.0, 2.0]", ""), 11, "exactly 3 numbers, found 2"),
        (body("[1, 2, 3]", "\n[background]\ncolor = [1, 1, 1, -7]\n"), 16, "exactly 3 numbers, found 4"),
        (body("[1, 2, 3]", "\n[[object]]\ntype = \"triangle\"\nmaterial = \"m\"\nvertices = [[0, 0, 0, 1], [1, 0, 0], [0, 1, 0]]\n"), 18, "exactly 3 numbers, found 4"),
        (body("[1, 2, 3]", "").replace("at = [0.0, 0.0, 0.0]", "at = [0, 0, 0, \"junk\", true]"), 3, "junk"),
    ];
    for (i, (text, line, frag)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("v{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let e = load_err(&path);
        assert!(e.contains(&format!("v{i}.toml:{line}:")) && e.contains(frag), "case {i}: {e}");
    }
}

/// A mesh scene over `obj` (and `mtl`, when given) in `dir`.
fn mesh_scene(dir: &Path, obj: &str, mtl: Option<&str>, extra: &str) -> PathBuf {
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    if let Some(m) = mtl {
        std::fs::write(dir.join("m.mtl"), m).unwrap();
    }
    let path = dir.join("mesh.toml");
    std::fs::write(
        &path,
        format!(
            "[camera]\nfrom = [0.0, 0.0, 5.0]\nat = [0.0, 0.0, 0.0]\nfov = 40.0\n\n\
             [[object]]\ntype = \"mesh\"\nfile = \"m.obj\"\n{extra}"
        ),
    )
    .unwrap();
    path
}

#[test]
fn mtl_reflectance_above_one_is_refused_like_nff_and_toml() {
    let dir = tempfile::tempdir().unwrap();
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl hot\nf 1 2 3\n";
    for (mtl, line) in [("newmtl hot\nKs 5 5 5\nillum 3\n", 1), ("# x\nnewmtl hot\nKd 2 0 0\n", 2)] {
        let scene = mesh_scene(dir.path(), obj, Some(mtl), "");
        let e = load_err(&scene);
        assert!(e.contains(&format!("m.mtl:{line}:")) && e.contains("at most 1"), "{e}");
    }
}

#[test]
fn obj_vertex_colours_on_some_vertices_and_weights_are_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1\nf 1 2 3\n",
        "v 0 0 0 2\nv 1 0 0 4\nv 0 1 0 0.5\nf 1 2 3\n",
        "v 0 0 0 1e-45\nv 1 0 0 1e-45\nv 0 1 0 1e-45\nf 1 2 3\n",
        "v 0 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    ];
    for obj in cases {
        let scene = mesh_scene(dir.path(), obj, None, "material = \"m\"\n[materials.m]\nkd = [0.5, 0.5, 0.5]\n");
        let s = wavetrace::Scene::load(&scene).unwrap_or_else(|e| panic!("{obj:?}: {e}"));
        assert_eq!(s.prims.len(), 1, "{obj:?}");
        // x y z as written: w neither divides nor moves them.
        assert_eq!((s.bounds.max.x, s.bounds.max.y, s.bounds.min.z), (1.0, 1.0, 0.0), "{obj:?}");
    }
}

#[test]
fn every_obj_error_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let mat = "material = \"m\"\nscale = 1e30\n[materials.m]\nkd = [0.5, 0.5, 0.5]\n";
    let scene = mesh_scene(dir.path(), "v 0 0 0\nv 1 0 0\nv 0 1e10 0\nf 1 2 3\n", None, mat);
    let e = load_err(&scene);
    assert!(e.contains("m.obj:3:") && e.contains("not finite"), "{e}");
}

/* ---------- 12. the smaller ones ---------- */

#[test]
fn nff_with_a_utf8_bom_loads() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bom.nff");
    std::fs::write(&path, format!("\u{feff}{NFF_HEAD}s 0 0 0 1\n")).unwrap();
    let s = wavetrace::Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.prims.len(), 1);
}

#[test]
fn long_and_binary_tokens_are_cut_and_escaped_in_messages() {
    let dir = tempfile::tempdir().unwrap();
    let long = "x".repeat(1 << 20);
    let cases = [
        ("long.nff", format!("{NFF_HEAD}{long}\n")),
        ("nul.nff", format!("{NFF_HEAD}s 0 0 0 1\x00\n")),
        ("long.obj", format!("v 0 0 0\nv 1 0 0\nv 0 1 {long}\nf 1 2 3\n")),
        ("long.toml", format!("[camera]\nfrom = [0.0, 0.0, 5.0]\nat = [0.0, 0.0, 0.0]\nfov = 40.0\n{long} = 1\n")),
    ];
    for (name, text) in cases {
        std::fs::write(dir.path().join(name), text).unwrap();
        let scene = if name.ends_with(".obj") {
            let obj = std::fs::read_to_string(dir.path().join(name)).unwrap();
            mesh_scene(dir.path(), &obj, None, "material = \"m\"\n[materials.m]\nkd = [0.5, 0.5, 0.5]\n")
        } else {
            dir.path().join(name)
        };
        let r = run(&["info", p(&scene)]);
        assert_refused(&r, &[":"]);
        assert!(r.stderr.len() < 1000, "{name}: {} bytes of message", r.stderr.len());
        assert!(!r.stderr.contains('\0'), "{name}: raw NUL in {:?}", r.stderr);
        assert_eq!(r.stderr.lines().count(), 1, "{name}: {:?}", r.stderr);
    }
}

#[test]
fn threads_zero_means_all_cores_in_words_and_deeds() {
    let dir = tempfile::tempdir().unwrap();
    let scene = toml_scene(dir.path(), "s.toml", "");
    let stats = dir.path().join("s.json");
    let r = run(&[
        "render",
        p(&scene),
        "-o",
        p(&dir.path().join("o.png")),
        "--threads",
        "0",
        "--stats",
        p(&stats),
        "--quiet",
    ]);
    assert_eq!(r.code, Some(0), "{r:?}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    let cores = std::thread::available_parallelism().unwrap().get() as u64;
    assert_eq!(v["threads"].as_u64(), Some(cores));
    let r = run(&["render", p(&scene), "--threads", "1025", "--quiet"]);
    assert_refused(&r, &["--threads 1025", "0 for all cores"]);
    let r = run(&["render", "--help"]);
    assert!(r.stdout.contains("0 (the default) means one per core"), "{}", r.stdout);
}

#[test]
fn info_to_a_full_stdout_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let scene = toml_scene(dir.path(), "s.toml", "");
    for args in [vec!["info", p(&scene)], vec!["raytree", p(&scene), "--pixel", "16,16"]] {
        let mut c = bin();
        c.args(&args);
        c.stdout(std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap());
        let out = c.stderr(Stdio::piped()).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with("error:") && err.contains("standard output") && !err.contains("internal"), "{err}");
    }
}

#[test]
fn small_crop_with_a_large_tile_is_not_refused_as_if_the_tile_were_full() {
    let dir = tempfile::tempdir().unwrap();
    let scene = toml_scene(dir.path(), "s.toml", "");
    let out = dir.path().join("o.pfm");
    let r = run(&[
        "render",
        p(&scene),
        "-o",
        p(&out),
        "--width",
        "4096",
        "--height",
        "4096",
        "--crop",
        "2040,2040,2048,2048",
        "--tile",
        "4096",
        "--spp",
        "16",
        "--max-memory",
        "300",
        "--quiet",
    ]);
    assert_eq!(r.code, Some(0), "{r:?}");
    assert_eq!(wavetrace::io::read_pfm(&out).unwrap().width, 8);
}

#[test]
fn save_partial_onto_a_directory_still_exits_130() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_path_buf();
    let scene = toml_scene(&d, "s.toml", "");
    std::fs::create_dir(d.join("o.partial.png")).unwrap();
    let r = interrupted_long_render(&scene, &d.join("o.png"), &["--save-partial"], libc::SIGINT);
    assert_eq!(r.code, Some(130), "{r:?}");
    assert!(r.stderr.contains("interrupted") && r.stderr.contains("o.partial.png"), "{r:?}");
    assert_eq!(listing(&d), vec!["o.partial.png", "s.toml"]);
}

/* ---------- 13. non-finite pixels without --check-finite ---------- */

#[test]
fn non_finite_pixels_without_check_finite_are_written_with_one_warning() {
    let dir = tempfile::tempdir().unwrap();
    // A light of 3e38 half a unit from the sphere: 3e38 / d² overflows f32.
    let lights = "[[light]]\nposition = [0.0, 0.0, 1.5]\ncolor = [3e38, 3e38, 3e38]\n";
    let scene = toml_scene(dir.path(), "hot.toml", lights);
    let out = dir.path().join("o.pfm");
    let r = run(&["render", p(&scene), "-o", p(&out), "--quiet"]);
    assert_eq!(r.code, Some(0), "{r:?}");
    let img = wavetrace::io::read_pfm(&out).unwrap();
    let bad = img.pixels.iter().filter(|px| px.iter().any(|c| !c.is_finite())).count();
    assert!(bad > 0, "the scene did not overflow");
    let (x, y, _) = img.first_non_finite().unwrap();
    let warnings: Vec<&str> = r.stderr.lines().filter(|l| l.starts_with("warning:")).collect();
    assert_eq!(warnings.len(), 1, "{r:?}");
    assert!(warnings[0].contains(&format!("{bad} pixels")) && warnings[0].contains(&format!("({x}, {y})")), "{r:?}");
}
