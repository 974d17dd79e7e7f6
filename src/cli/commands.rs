//! The subcommands. Each returns its exit status, or an error message for
//! bad input (exit 2), already naming the file and line where there is one.

use super::args::{
    AccelArg, AssembleArgs, CompareArgs, EngineArg, FrameArgs, GenArgs, InfoArgs, RaytreeArgs, RenderArgs, RenderJob,
    TraceArgs, TraversalArg,
};
use super::progress::Progress;
use super::signals;
use super::{EXIT_CHECK, EXIT_OK};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::{Arc, OnceLock};
use std::time::Instant;
use wavetrace::frame::film::Image;
use wavetrace::io::{self as output, PngOptions};
use wavetrace::render::Control;
use wavetrace::scene::LoadLimits;
use wavetrace::transport::raytree::MAX_TREE_NODES;
use wavetrace::{Comparison, Crop, Engine, OptionsError, RenderOptions, RenderResult, Scene, Stats};

/// `println!` that fails the command (exit 2, one line) instead of
/// panicking when standard output cannot be written (`info > /dev/full`).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($arg)*).map_err(stdout_error)?
    }};
}

pub(super) use outln;

pub(super) fn stdout_error(e: std::io::Error) -> String {
    format!("cannot write to standard output: {e}")
}

fn engine_of(e: EngineArg) -> Engine {
    match e {
        EngineArg::Wavefront => Engine::Wavefront,
        EngineArg::Recursive => Engine::Recursive,
    }
}

/// Load a scene within the memory limit (`--max-memory` MiB, else the
/// available memory), so a small file declaring a huge environment map is
/// refused before it is decoded.
pub(super) fn load_scene(path: &Path, max_memory: Option<u64>) -> Result<(Scene, f64), String> {
    if path.is_dir() {
        return Err(format!("{} is a directory, not a scene file: give a .nff or .toml file", path.display()));
    }
    let t0 = Instant::now();
    let max_bytes = memory_limit(max_memory).map(|(bytes, _)| bytes).unwrap_or(u64::MAX);
    let scene = Scene::load_with(path, LoadLimits { max_bytes }).map_err(|e| e.to_string())?;
    Ok((scene, t0.elapsed().as_secs_f64()))
}

/// The memory limit in bytes (saturating) and in MiB as given or found:
/// `--max-memory`, else the memory the kernel says is available.
fn memory_limit(max_memory: Option<u64>) -> Option<(u64, u64)> {
    match max_memory {
        Some(mib) => Some((mib.saturating_mul(1 << 20), mib)),
        None => available_memory().map(|b| (b, b >> 20)),
    }
}

/// `X0,Y0,X1,Y1`; whether the window fits the frame is checked with the
/// other options ([`RenderOptions::validate`]).
fn parse_crop(s: &str) -> Result<Crop, String> {
    let v: Vec<u32> = s
        .split(',')
        .map(|p| p.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--crop '{s}': expected four integers X0,Y0,X1,Y1"))?;
    if v.len() != 4 {
        return Err(format!("--crop '{s}': expected four integers X0,Y0,X1,Y1"));
    }
    Ok(Crop { x0: v[0], y0: v[1], x1: v[2], y1: v[3] })
}

/// Free memory the kernel says is available, in bytes.
fn available_memory() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = s.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// What the program holds before any render: code, libraries, the
/// allocator's arenas, thread stacks (about 6 MiB measured, with room).
const PROGRAM_BYTES: u64 = 16 << 20;

/// Bytes a render will hold: the program itself, the f32 framebuffer,
/// per-worker queues and film of one tile, the scene's primitives and the
/// BVH, the environment map, and the stage timeline of `--trace`. Saturating: an absurd request estimates
/// to `u64::MAX` bytes, never wraps to a small number.
pub fn estimate_memory(scene: &Scene, opts: &RenderOptions, threads: usize) -> u64 {
    let win = opts.window();
    let (w, h) = ((win.x1 - win.x0) as u64, (win.y1 - win.y0) as u64);
    // At most 65,536² pixels: no overflow here.
    let frame = w * h * 12;
    // The wavefront engine's queues are bounded by its wave chunks, whatever
    // the depth, spp and branching (the recursive engine holds less: one
    // ray path per worker); tiles are clipped to the window.
    let per_worker = wavetrace::wavefront::QueueBounds::new(opts, scene.lights.len()).worker_bytes();
    // Workers render bands of tiles: no more of them are busy than there are bands.
    let bands = h.div_ceil(opts.tile.max(1) as u64);
    let workers = (threads as u64).min(bands).max(1);
    // Primitives (~160 B each) and their BVH (at most 2 nodes of 32 B per primitive, plus the index),
    // and its 8-wide form: the leaves' lane copies (36 B) and wide nodes (256 B per 8 or so primitives).
    let prims = scene.prims.len() as u64 * (160 + 2 * 32 + 4 + 36 + 32);
    let envmap = match &scene.background {
        wavetrace::scene::Background::EnvMap { map, .. } => map.texels.len() as u64 * 12,
        _ => 0,
    };
    PROGRAM_BYTES
        .saturating_add(frame)
        .saturating_add(per_worker.saturating_mul(workers))
        .saturating_add(prims)
        .saturating_add(envmap)
        .saturating_add(trace_bytes(opts))
}

/// `--trace`: every tile records up to [`events_per_tile`] events of 48
/// bytes, in vectors that grow by doubling and are then joined (3 copies at
/// worst). The JSON is streamed to the file.
///
/// [`events_per_tile`]: wavetrace::wavefront::profile::events_per_tile
fn trace_bytes(opts: &RenderOptions) -> u64 {
    if !opts.trace {
        return 0;
    }
    let win = opts.window();
    let t = opts.tile.max(1);
    let tiles = ((win.x1 - win.x0).div_ceil(t) as u64) * ((win.y1 - win.y0).div_ceil(t) as u64);
    let event = std::mem::size_of::<wavetrace::wavefront::profile::TraceEvent>() as u64;
    tiles.saturating_mul(wavetrace::wavefront::profile::events_per_tile(opts.max_depth)).saturating_mul(event * 3)
}

/// Refuse a render whose estimate plus `extra` bytes (what the command
/// holds beside the render: encoders, AOVs, a second image) exceeds the limit.
pub(super) fn check_memory(
    scene: &Scene,
    o: &RenderOptions,
    max_memory: Option<u64>,
    extra: u64,
) -> Result<(), String> {
    let threads = if o.threads == 0 { rayon::current_num_threads() } else { o.threads };
    let need = estimate_memory(scene, o, threads).saturating_add(extra);
    if let Some((limit, limit_mib)) = memory_limit(max_memory) {
        if need > limit {
            return Err(format!(
                "this render needs about {} MiB but only {limit_mib} MiB are allowed; lower --width/--height, --spp, --tile or --max-depth, or render in pieces with --crop",
                need >> 20
            ));
        }
    }
    Ok(())
}

/// The library's refusal of an option, in the command line's words (its flag).
pub(super) fn options_message(e: OptionsError) -> String {
    match e.field {
        Some(f) => format!("--{} {}", f.replace('_', "-"), e.problem),
        None => e.problem,
    }
}

/// Set the frame options on `o` and check them all (the library's
/// [`RenderOptions::validate`]).
fn apply_frame(f: &FrameArgs, scene: &Scene, o: &mut RenderOptions) -> Result<(), String> {
    o.width = f.width.unwrap_or(scene.width);
    o.height = f.height.unwrap_or(scene.height);
    o.spp = f.spp;
    o.max_depth = f.max_depth;
    o.seed = f.seed;
    o.validate().map_err(options_message)
}

/// Turn the arguments into checked render options for `scene`; the memory
/// check, which needs to know what else the command holds, is
/// [`check_memory`].
pub(super) fn options_for(
    scene: &Scene,
    frame: &FrameArgs,
    t: &TraceArgs,
    threads: usize,
) -> Result<RenderOptions, String> {
    let mut o = RenderOptions::for_scene(scene);
    o.threads = threads;
    o.tile = t.tile;
    o.reorder = !t.no_reorder;
    o.sort_rays = t.sort_rays;
    o.traversal = match t.traversal {
        TraversalArg::Auto => wavetrace::render::Traversal::Auto,
        TraversalArg::Packet => wavetrace::render::Traversal::Packet,
        TraversalArg::Ray => wavetrace::render::Traversal::Ray,
        TraversalArg::Packet64 => wavetrace::render::Traversal::Packet64,
    };
    o.accel = match t.accel {
        AccelArg::Bvh => wavetrace::render::Accel::Bvh,
        AccelArg::None => wavetrace::render::Accel::None,
    };
    if let Some(c) = &t.crop {
        o.crop = Some(parse_crop(c)?);
    }
    apply_frame(frame, scene, &mut o)?;
    Ok(o)
}

/// Load the scene and turn the arguments into checked render options.
fn prepare(scene: &Path, job: &RenderJob) -> Result<(Scene, RenderOptions, f64), String> {
    let (sc, load_s) = load_scene(scene, job.trace_opts.max_memory)?;
    let o = options_for(&sc, &job.frame, &job.trace_opts, job.threads.unwrap_or(0))?;
    Ok((sc, o, load_s))
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().and_then(|s| s.to_str()).unwrap_or("image");
    PathBuf::from(format!("{stem}.png"))
}

/// The render's progress counters and cancel flag; the first call installs
/// the signal handling ([`signals`]), so call it before anything else.
pub fn control() -> Arc<Control> {
    static CONTROL: OnceLock<Arc<Control>> = OnceLock::new();
    CONTROL
        .get_or_init(|| {
            let c = Arc::new(Control::default());
            signals::install(c.clone());
            c
        })
        .clone()
}

/// Render with the progress bar; the signal that interrupted it, if any.
pub(super) fn run_render(
    scene: &Scene,
    opts: &RenderOptions,
    engine: Engine,
    quiet: bool,
) -> (RenderResult, Option<i32>) {
    let ctl = control();
    ctl.pixels_done.store(0, Ordering::Relaxed);
    ctl.rays_done.store(0, Ordering::Relaxed);
    let mut o = opts.clone();
    o.control = Some(ctl.clone());
    let win = o.window();
    let total = (win.x1 - win.x0) as u64 * (win.y1 - win.y0) as u64;
    let bar = Progress::start(ctl.clone(), total, quiet, engine.name());
    let (r, sig) = signals::cooperative(|| wavetrace::render(scene, &o, engine));
    bar.finish();
    (r, sig)
}

/// Warn, without `--check-finite`, that the image holds NaN or infinite
/// pixels: how many, and the first.
fn warn_non_finite(img: &Image, opts: &RenderOptions) {
    let Some((x, y, v)) = img.first_non_finite() else {
        return;
    };
    let n = img.pixels.iter().filter(|p| p.iter().any(|c| !c.is_finite())).count();
    let win = opts.window();
    eprintln!(
        "warning: {n} pixel{} not finite (NaN or infinite), the first at ({}, {}): {v:?}; written as they are (--check-finite reports the ray tree and exits 1)",
        if n == 1 { " is" } else { "s are" },
        x + win.x0,
        y + win.y0
    );
}

pub(super) fn write_json(path: &Path, v: &impl serde::Serialize) -> Result<(), String> {
    let text = serde_json::to_string_pretty(v).map_err(|e| e.to_string())?;
    output::write_bytes_atomic(path, text.as_bytes()).map_err(|e| e.to_string())
}

/// Report the first non-finite pixel, with the ray-tree path that produced
/// it (the reference's tree of each sample, nodes with a non-finite value marked).
fn report_non_finite(img: &Image, scene: &Scene, opts: &RenderOptions) -> bool {
    let Some((x, y, v)) = img.first_non_finite() else {
        return false;
    };
    let win = opts.window();
    let (fx, fy) = (x + win.x0, y + win.y0);
    eprintln!("non-finite pixel at ({fx}, {fy}): {v:?}");
    if v.iter().all(|c| !c.is_nan()) {
        // A non-finite deposit makes the pixel NaN; ±∞ alone is the film's
        // saturation (frame/film.rs), and the ray trees below hold only finite values.
        eprintln!(
            "  saturated: the exact sum of the pixel's deposits exceeds the film's range (2^95 over all samples)"
        );
    }
    for k in 0..opts.spp {
        // Count first: a tree larger than MAX_TREE_NODES is not stored.
        let (rays, _) = wavetrace::reference::tree_size(scene, opts, fx, fy, k);
        if rays > MAX_TREE_NODES {
            eprintln!("ray tree of sample {k}: {rays} rays, more than the {MAX_TREE_NODES} printed (lower --max-depth to see it)");
            break;
        }
        let (tree, _) = wavetrace::reference::ray_tree(scene, opts, fx, fy, Some(k));
        let bad = tree.nodes.iter().any(|n| !(n.weight.is_finite() && n.contribution.is_finite() && !n.t.is_nan()));
        if bad {
            eprintln!("ray tree of sample {k}:");
            for line in tree.render_text().lines() {
                let mark = if line.contains("NaN") || line.contains("inf") { "  <-- non-finite" } else { "" };
                eprintln!("  {line}{mark}");
            }
            break;
        }
    }
    true
}

pub fn render(a: &RenderArgs) -> Result<i32, String> {
    let out = a.output.clone().unwrap_or_else(|| default_output(&a.scene));
    let aovs = a
        .aov
        .iter()
        .map(|k| k.parse::<wavetrace::tools::aov::AovKind>().map_err(|e| format!("--aov: {e}")))
        .collect::<Result<Vec<_>, _>>()?;
    if out.is_dir() {
        return Err(directory_output("-o", &out, "png"));
    }
    let format = output::format_for(&out).map_err(|e| e.to_string())?;
    if !(a.exposure.is_finite() && a.exposure >= 0.0) {
        return Err(format!("--exposure {} must be a finite number >= 0", a.exposure));
    }
    if format != output::Format::Png && (a.exposure != 1.0 || a.tonemap != output::ToneMap::None) {
        eprintln!(
            "warning: --exposure and --tonemap apply to .png only; {} is linear HDR and is written as rendered",
            out.display()
        );
    }
    let (scene, mut o, load_s) = prepare(&a.scene, &a.job)?;
    o.trace = a.trace.is_some();
    let win = o.window();
    let (w, h) = (win.x1 - win.x0, win.y1 - win.y0);
    // Beside the render: the encoder's buffers, and per AOV its values (4 B)
    // and its 8-bit heat map (3 B) per pixel.
    let extra = output::encode_bytes(format, w, h).saturating_add(aovs.len() as u64 * w as u64 * h as u64 * 7);
    check_memory(&scene, &o, a.job.trace_opts.max_memory, extra)?;
    let outputs = render_outputs(a, &out, &aovs);
    check_outputs(&outputs, &scene.sources)?;
    let engine = engine_of(a.engine);
    let (r, interrupted) = run_render(&scene, &o, engine, a.job.trace_opts.quiet);
    let png = PngOptions { exposure: a.exposure, tonemap: a.tonemap };
    if let Some(sig) = interrupted {
        eprintln!("interrupted: no image written");
        if a.save_partial {
            let partial = partial_path(&out);
            match output::write_image(&r.image, &partial, &png) {
                Ok(()) => eprintln!("partial image (unfinished tiles black) written to {}", partial.display()),
                // Still an interruption (exit 130), not bad input.
                Err(e) => eprintln!("error: partial image not saved: {e}"),
            }
        }
        return Ok(128 + sig);
    }
    if a.check_finite {
        if report_non_finite(&r.image, &scene, &o) {
            return Ok(EXIT_CHECK);
        }
    } else {
        warn_non_finite(&r.image, &o);
    }
    output::write_image(&r.image, &out, &png).map_err(|e| e.to_string())?;
    if o.crop.is_some() && format != output::Format::Png {
        let info = wavetrace::tools::assemble::CropInfo::of_render(&scene, &a.scene, &o)?;
        wavetrace::tools::assemble::write_sidecar(&out, &info).map_err(|e| e.to_string())?;
    }
    if let Some(s) = &a.stats {
        write_json(s, &Stats::new(&a.scene, engine, &o, load_s, &r, &scene))?;
    }
    for kind in aovs {
        let path = aov_path(&out, kind);
        let values = wavetrace::tools::aov::compute(&scene, &o, kind);
        wavetrace::tools::aov::write(&values, w, h, kind, &path).map_err(|e| e.to_string())?;
        if !a.job.trace_opts.quiet {
            eprintln!("{}: {}", path.display(), kind.label());
        }
    }
    if let Some(t) = &a.trace {
        if engine != Engine::Wavefront {
            eprintln!("note: --trace records the wavefront engine's stages; the recursive engine has none");
        }
        output::write_atomic_with(t, |w| {
            wavetrace::wavefront::profile::write_chrome_trace(&r.trace, w)
                .map_err(|e| output::OutputError::Write { path: t.clone(), source: e })
        })
        .map_err(|e| e.to_string())?;
    }
    if !a.job.trace_opts.quiet {
        eprintln!(
            "{}: {} in {:.3} s, {} rays, {:.2} Mrays/s ({})",
            out.display(),
            engine.name(),
            r.seconds,
            r.counts.total(),
            r.counts.total() as f64 / r.seconds.max(1e-12) / 1e6,
            scene.name
        );
    }
    Ok(EXIT_OK)
}

/// `OUTPUT-stem.partial.EXT`, where `--save-partial` writes an interrupted render.
fn partial_path(out: &Path) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("image");
    let ext = out.extension().and_then(|s| s.to_str()).unwrap_or("png");
    out.with_file_name(format!("{stem}.partial.{ext}"))
}

/// `OUTPUT-stem.aov-KIND.png`.
fn aov_path(out: &Path, kind: wavetrace::tools::aov::AovKind) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("image");
    out.with_file_name(format!("{stem}.aov-{}.png", kind.name()))
}

/// Every file `render` may write, with the option that names it, and
/// whether it must be writable before rendering (the partial image is
/// written only on an interrupt, and a failure then is reported, not fatal).
fn render_outputs(a: &RenderArgs, out: &Path, aovs: &[wavetrace::tools::aov::AovKind]) -> Vec<(String, PathBuf, bool)> {
    let mut v = vec![("-o".to_string(), out.to_path_buf(), true)];
    if let Some(p) = &a.stats {
        v.push(("--stats".into(), p.clone(), true));
    }
    if let Some(p) = &a.trace {
        v.push(("--trace".into(), p.clone(), true));
    }
    for &k in aovs {
        v.push((format!("--aov {}", k.name()), aov_path(out, k), true));
    }
    if a.save_partial {
        v.push(("--save-partial".into(), partial_path(out), false));
    }
    if a.job.trace_opts.crop.is_some() && output::format_for(out).is_ok_and(|f| f != output::Format::Png) {
        v.push(("the crop record of -o".into(), wavetrace::tools::assemble::sidecar_path(out), true));
    }
    v
}

/// The refusal of a directory where a file is wanted.
pub(super) fn directory_output(what: &str, path: &Path, ext: &str) -> String {
    format!(
        "{what} {} is a directory: give a file name, such as {}",
        path.display(),
        path.join(format!("out.{ext}")).display()
    )
}

/// Before rendering: every output can be written, and none is the same file
/// (through symlinks and hard links too) as an input the scene was read from
/// or another output of the command, which it would overwrite.
pub(super) fn check_outputs(outputs: &[(String, PathBuf, bool)], inputs: &[PathBuf]) -> Result<(), String> {
    for (what, path, must_write) in outputs {
        // (A file written only on an interrupt is checked when it is written.)
        if *must_write && path.is_dir() {
            let ext = path.extension().and_then(|e| e.to_str()).unwrap_or(if what == "-o" { "png" } else { "json" });
            return Err(directory_output(what, path, ext));
        }
        if *must_write {
            output::check_writable(path).map_err(|e| e.to_string())?;
        }
    }
    for (i, (what, path, _)) in outputs.iter().enumerate() {
        if let Some(input) = inputs.iter().find(|p| same_file(p, path)) {
            return Err(format!(
                "{what} {} is the input file {}: writing it would destroy the input; choose another name",
                path.display(),
                input.display()
            ));
        }
        if let Some((other, opath, _)) = outputs[..i].iter().find(|(_, p, _)| same_file(p, path)) {
            return Err(format!(
                "{what} {} and {other} {} are the same file: one would overwrite the other; choose another name",
                path.display(),
                opath.display()
            ));
        }
    }
    Ok(())
}

/// Whether `a` and `b` name the same file: the same inode when both exist
/// (following symlinks), else the same canonical path. Character devices
/// (`/dev/null`) may take any number of outputs.
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::{FileTypeExt, MetadataExt};
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino() && !x.file_type().is_char_device(),
        (Err(_), Err(_)) => canonical_target(a) == canonical_target(b),
        _ => false,
    }
}

/// The canonical path a write to `p` (which need not exist) would create.
fn canonical_target(p: &Path) -> PathBuf {
    let dir = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match (std::fs::canonicalize(dir), p.file_name()) {
        (Ok(d), Some(name)) => d.join(name),
        _ => p.to_path_buf(),
    }
}

/// Every file `compare` may write, with the option that names it.
fn compare_outputs(a: &CompareArgs) -> Vec<(String, PathBuf, bool)> {
    let mut v = Vec::new();
    if let Some(p) = &a.output {
        v.push(("-o".to_string(), p.clone(), true));
    }
    if let Some(p) = &a.stats {
        v.push(("--stats".to_string(), p.clone(), true));
    }
    v
}

fn counts_line(engine: &str, c: &wavetrace::frame::stats::RayCounts) -> String {
    format!(
        "rays    {engine}: primary {} (hits {}), shadow {}, reflection {}, refraction {}, total {}",
        c.primary,
        c.primary_hits,
        c.shadow,
        c.reflection,
        c.refraction,
        c.total()
    )
}

pub fn compare(a: &CompareArgs) -> Result<i32, String> {
    let format = match &a.output {
        Some(p) if p.is_dir() => return Err(directory_output("-o", p, "png")),
        Some(p) => Some(output::format_for(p).map_err(|e| e.to_string())?),
        None => None,
    };
    let (scene, o, load_s) = prepare(&a.scene, &a.job)?;
    // Both images are held at once, and the difference image is a third.
    let win = o.window();
    let image_bytes = (win.x1 - win.x0) as u64 * (win.y1 - win.y0) as u64 * 12;
    let encoder = format.map_or(0, |f| output::encode_bytes(f, win.x1 - win.x0, win.y1 - win.y0));
    check_memory(&scene, &o, a.job.trace_opts.max_memory, image_bytes.saturating_mul(2).saturating_add(encoder))?;
    check_outputs(&compare_outputs(a), &scene.sources)?;
    let quiet = a.job.trace_opts.quiet;
    let (r, i1) = run_render(&scene, &o, Engine::Recursive, quiet);
    if let Some(sig) = i1 {
        eprintln!("interrupted");
        return Ok(128 + sig);
    }
    let (w, i2) = run_render(&scene, &o, Engine::Wavefront, quiet);
    if let Some(sig) = i2 {
        eprintln!("interrupted");
        return Ok(128 + sig);
    }
    let cmp = Comparison::of(r, w);
    let (r, w) = (&cmp.recursive, &cmp.wavefront);
    outln!("{}", counts_line("recursive", &r.counts));
    outln!("{}", counts_line("wavefront", &w.counts));
    outln!(
        "time    recursive {:.3} s, wavefront {:.3} s, ratio {:.2}x",
        r.seconds,
        w.seconds,
        r.seconds / w.seconds.max(1e-12)
    );
    for &(x, y) in cmp.differing.iter().take(10) {
        let (p, q) = (r.image.get(x, y), w.image.get(x, y));
        outln!(
            "differ  pixel ({}, {}): recursive {:?} bits {:08x?}, wavefront {:?} bits {:08x?}",
            x + win.x0,
            y + win.y0,
            p,
            p.map(f32::to_bits),
            q,
            q.map(f32::to_bits)
        );
    }
    if let (Some(out), Some(format)) = (&a.output, format) {
        let img = if format == output::Format::Png { cmp.difference_mask() } else { cmp.difference() };
        output::write_image(&img, out, &PngOptions::default()).map_err(|e| e.to_string())?;
    }
    if let Some(p) = &a.stats {
        let both = serde_json::json!({
            "recursive": Stats::new(&a.scene, Engine::Recursive, &o, load_s, r, &scene),
            "wavefront": Stats::new(&a.scene, Engine::Wavefront, &o, load_s, w, &scene),
        });
        write_json(p, &both)?;
    }
    if cmp.identical() {
        outln!("identical: {}x{} pixels, bit for bit, and identical ray counts", r.image.width, r.image.height);
        Ok(EXIT_OK)
    } else {
        outln!(
            "DIFFERENT: {} pixels differ; ray counts {}",
            cmp.differing.len(),
            if cmp.counts_agree() { "agree" } else { "differ" }
        );
        Ok(EXIT_CHECK)
    }
}

fn parse_pixel(s: &str) -> Result<(u32, u32), String> {
    let v: Vec<&str> = s.split(',').collect();
    if v.len() != 2 {
        return Err(format!("--pixel '{s}': expected X,Y"));
    }
    let p = |t: &str| t.trim().parse::<u32>().map_err(|_| format!("--pixel '{s}': expected two integers X,Y"));
    Ok((p(v[0])?, p(v[1])?))
}

pub fn raytree(a: &RaytreeArgs) -> Result<i32, String> {
    let (scene, _) = load_scene(&a.scene, None)?;
    let mut o = RenderOptions::for_scene(&scene);
    apply_frame(&a.frame, &scene, &mut o)?;
    let (x, y) = parse_pixel(&a.pixel)?;
    if x >= o.width || y >= o.height {
        return Err(format!("--pixel {x},{y} is outside the {}x{} frame", o.width, o.height));
    }
    if let Some(k) = a.sample {
        if k >= o.spp {
            return Err(format!("--sample {k} must be below --spp {}", o.spp));
        }
    }
    if let Some(p) = &a.overlay {
        if output::format_for(p).ok() != Some(output::Format::Png) {
            return Err(format!("--overlay {}: the overlay is a PNG image; give a .png file name", p.display()));
        }
    }
    for p in a.svg.iter().chain(&a.overlay) {
        output::check_writable(p).map_err(|e| e.to_string())?;
    }
    // Count first (no memory), so a deep tree is refused before it is stored.
    let (rays, _) = wavetrace::reference::tree_size(&scene, &o, x, y, a.sample.unwrap_or(0));
    if rays > MAX_TREE_NODES {
        return Err(format!(
            "the ray tree of pixel ({x}, {y}) has {rays} rays, more than the {MAX_TREE_NODES} that raytree prints; lower --max-depth"
        ));
    }
    let (tree, v) = match engine_of(a.engine) {
        Engine::Recursive => wavetrace::reference::ray_tree(&scene, &o, x, y, a.sample),
        Engine::Wavefront => wavetrace::wavefront::ray_tree(&scene, &o, x, y, a.sample),
    };
    outln!(
        "ray tree of pixel ({x}, {y}), sample {}, {} engine, {} rays:",
        a.sample.unwrap_or(0),
        engine_of(a.engine).name(),
        tree.nodes.len()
    );
    outln!("{}", tree.render_text().trim_end_matches('\n'));
    outln!("sample value: ({:e}, {:e}, {:e})", v.x, v.y, v.z);
    if let Some(p) = &a.svg {
        let title = format!(
            "{}: pixel ({x}, {y}), sample {}, {} rays",
            a.scene.display(),
            a.sample.unwrap_or(0),
            tree.nodes.len()
        );
        output::write_bytes_atomic(p, tree.render_svg((x, y), &title).as_bytes()).map_err(|e| e.to_string())?;
    }
    if let Some(p) = &a.overlay {
        let img = wavetrace::tools::overlay::overlay_image(&scene, &o, x, y, a.sample.unwrap_or(0));
        wavetrace::tools::overlay::write_png(&img, p).map_err(|e| e.to_string())?;
    }
    Ok(EXIT_OK)
}

/// `assemble`: the full frame from its crops ([`wavetrace::tools::assemble`]).
pub fn assemble(a: &AssembleArgs) -> Result<i32, String> {
    output::check_output(&a.output).map_err(|e| e.to_string())?;
    if let Some(c) = a.crops.iter().find(|c| same_file(c, &a.output)) {
        return Err(format!(
            "-o {} is the crop {}: writing it would destroy the input",
            a.output.display(),
            c.display()
        ));
    }
    let max_bytes = memory_limit(a.max_memory).map(|(b, _)| b).unwrap_or(u64::MAX);
    let img = wavetrace::tools::assemble::assemble(&a.crops, max_bytes)?;
    output::write_image(&img, &a.output, &PngOptions::default()).map_err(|e| e.to_string())?;
    Ok(EXIT_OK)
}

pub fn info(a: &InfoArgs) -> Result<i32, String> {
    let (scene, load_s) = load_scene(&a.scene, None)?;
    outln!("scene       {}", a.scene.display());
    outln!("resolution  {}x{}", scene.width, scene.height);
    outln!("primitives  {}", scene.prims.len());
    for (k, n) in scene.counts() {
        outln!("  {:<16}{}", k.name(), n);
    }
    let b = scene.bounds;
    if b.is_empty() {
        outln!("bounds      (no bounded primitives)");
    } else {
        outln!(
            "bounds      ({:.4}, {:.4}, {:.4}) .. ({:.4}, {:.4}, {:.4}), diagonal {:.4}",
            b.min.x,
            b.min.y,
            b.min.z,
            b.max.x,
            b.max.y,
            b.max.z,
            scene.scene_scale
        );
    }
    outln!("lights      {}", scene.lights.len());
    outln!("materials   {}", scene.materials.len());
    outln!("load        {load_s:.4} s");
    let bvh = scene.bvh();
    outln!(
        "bvh         {} nodes, {} leaves, depth {}, {} unbounded primitives, built in {:.4} s (binned SAH)",
        bvh.nodes.len(),
        bvh.leaf_count(),
        bvh.depth(),
        bvh.unbounded.len(),
        bvh.build_seconds
    );
    outln!("            collapsed to {} 8-wide nodes, depth {}", bvh.wide.nodes.len(), bvh.wide.depth);
    Ok(EXIT_OK)
}

pub fn gen(a: &GenArgs) -> Result<i32, String> {
    let text = match a.kind.as_str() {
        "sphereflake" => {
            if a.level > 7 {
                return Err(format!("--level {} is too deep for a sphereflake: use 0 to 7", a.level));
            }
            wavetrace::tools::gen::sphereflake(a.level)
        }
        "spheres" => {
            if a.count == 0 || a.count > 10_000_000 {
                return Err(format!("--count {} is out of range: use 1 to 10000000", a.count));
            }
            wavetrace::tools::gen::random_spheres(a.count, a.seed)
        }
        "terrain" => {
            if a.level > 10 {
                return Err(format!("--level {} is too deep for a terrain: use 0 to 10", a.level));
            }
            wavetrace::tools::gen::terrain(a.level, a.seed)
        }
        k => return Err(format!("unknown generator '{k}': use sphereflake, spheres or terrain")),
    };
    output::write_bytes_atomic(&a.output, text.as_bytes()).map_err(|e| e.to_string())?;
    Ok(EXIT_OK)
}
