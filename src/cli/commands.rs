//! The subcommands. Each returns its exit status, or an error message for
//! bad input (exit 2), already naming the file and line where there is one.

use super::progress::Progress;
use super::signals;
use super::{BenchArgs, EngineArg, GenArgs, InfoArgs, RaytreeArgs, RenderArgs, EXIT_CHECK, EXIT_OK};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::{Arc, OnceLock};
use std::time::Instant;
use wavetrace::film::Image;
use wavetrace::output::{self, PngOptions};
use wavetrace::raytree::MAX_TREE_NODES;
use wavetrace::render::Control;
use wavetrace::scene::LoadLimits;
use wavetrace::{Crop, Engine, RenderOptions, RenderResult, Scene};

/// `println!` that fails the command (exit 2, one line) instead of
/// panicking when standard output cannot be written (`info > /dev/full`).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($arg)*).map_err(stdout_error)?
    }};
}

fn stdout_error(e: std::io::Error) -> String {
    format!("cannot write to standard output: {e}")
}

/// Largest accepted image edge, samples per pixel and depth.
const MAX_EDGE: u32 = 65_536;
const MAX_SPP: u32 = 1 << 16;
const MAX_DEPTH: u32 = 64;
/// Most worker threads; 0 means one per core.
const MAX_THREADS: usize = 1024;

fn engine_of(e: EngineArg) -> Engine {
    match e {
        EngineArg::Wavefront => Engine::Wavefront,
        EngineArg::Recursive => Engine::Recursive,
    }
}

/// Load a scene within the memory limit (`--max-memory` MiB, else the
/// available memory), so a small file declaring a huge environment map is
/// refused before it is decoded.
fn load_scene(path: &Path, max_memory: Option<u64>) -> Result<(Scene, f64), String> {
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

fn parse_crop(s: &str, w: u32, h: u32) -> Result<Crop, String> {
    let v: Vec<u32> = s
        .split(',')
        .map(|p| p.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--crop '{s}': expected four integers X0,Y0,X1,Y1"))?;
    if v.len() != 4 {
        return Err(format!("--crop '{s}': expected four integers X0,Y0,X1,Y1"));
    }
    let c = Crop { x0: v[0], y0: v[1], x1: v[2], y1: v[3] };
    if c.x0 >= c.x1 || c.y0 >= c.y1 || c.x1 > w || c.y1 > h {
        return Err(format!(
            "--crop {s}: the window must be non-empty and inside the {w}x{h} frame (X1 and Y1 are exclusive)"
        ));
    }
    Ok(c)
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
fn check_memory(scene: &Scene, o: &RenderOptions, max_memory: Option<u64>, extra: u64) -> Result<(), String> {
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

/// Check the frame options and set them on `o`.
fn apply_frame(f: &super::FrameArgs, scene: &Scene, o: &mut RenderOptions) -> Result<(), String> {
    o.width = f.width.unwrap_or(scene.width);
    o.height = f.height.unwrap_or(scene.height);
    if o.width == 0 || o.height == 0 || o.width > MAX_EDGE || o.height > MAX_EDGE {
        return Err(format!("image size {}x{} is out of range: each edge must be 1 to {MAX_EDGE}", o.width, o.height));
    }
    if f.spp == 0 || f.spp > MAX_SPP {
        return Err(format!("--spp {} is out of range: use 1 to {MAX_SPP}", f.spp));
    }
    if f.max_depth == 0 || f.max_depth > MAX_DEPTH {
        return Err(format!(
            "--max-depth {} is out of range: use 1 to {MAX_DEPTH} (the eye ray is depth 1)",
            f.max_depth
        ));
    }
    o.spp = f.spp;
    o.max_depth = f.max_depth;
    o.seed = f.seed;
    Ok(())
}

/// Load the scene and turn the arguments into checked render options; the
/// memory check, which needs to know what else the command holds, is
/// [`check_memory`].
fn prepare(a: &RenderArgs) -> Result<(Scene, RenderOptions, f64), String> {
    let (scene, load_s) = load_scene(&a.scene, a.max_memory)?;
    let mut o = RenderOptions::for_scene(&scene);
    apply_frame(&a.frame, &scene, &mut o)?;
    if a.tile == 0 || a.tile > 4096 {
        return Err(format!("--tile {} is out of range: use 1 to 4096 (32 or more is normal)", a.tile));
    }
    if !(a.exposure.is_finite() && a.exposure >= 0.0) {
        return Err(format!("--exposure {} must be a finite number >= 0", a.exposure));
    }
    o.threads = a.threads.unwrap_or(0);
    o.tile = a.tile;
    o.trace = a.trace.is_some();
    o.reorder = !a.no_reorder;
    o.traversal = match a.traversal {
        super::TraversalArg::Auto => wavetrace::render::Traversal::Auto,
        super::TraversalArg::Packet => wavetrace::render::Traversal::Packet,
        super::TraversalArg::Ray => wavetrace::render::Traversal::Ray,
    };
    o.accel = match a.accel {
        super::AccelArg::Bvh => wavetrace::render::Accel::Bvh,
        super::AccelArg::None => wavetrace::render::Accel::None,
    };
    if let Some(c) = &a.crop {
        o.crop = Some(parse_crop(c, o.width, o.height)?);
    }
    if o.threads > MAX_THREADS {
        return Err(format!("--threads {} is out of range: use 1 to {MAX_THREADS}, or 0 for all cores", o.threads));
    }
    Ok((scene, o, load_s))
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
fn run_render(scene: &Scene, opts: &RenderOptions, engine: Engine, quiet: bool) -> (RenderResult, Option<i32>) {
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

pub fn stats_json(
    scene_path: &Path,
    engine: Engine,
    o: &RenderOptions,
    load: f64,
    r: &RenderResult,
    scene: &Scene,
) -> serde_json::Value {
    let render_s = r.seconds;
    let c = &r.counts;
    let threads = if o.threads == 0 { rayon::current_num_threads() } else { o.threads };
    let win = o.window();
    // The structure this render traversed (no BVH is built for --accel none).
    let bvh = scene.accel(o.accel);
    let mut v = json!({
        "engine": engine.name(),
        "scene": scene_path.display().to_string(),
        "width": win.x1 - win.x0, "height": win.y1 - win.y0,
        "spp": o.spp, "max_depth": o.max_depth, "threads": threads,
        "seconds": { "load": load, "build": r.build_seconds, "render": render_s },
        "rays": {
            "primary": c.primary, "primary_hits": c.primary_hits, "shadow": c.shadow,
            "reflection": c.reflection, "refraction": c.refraction, "total": c.total()
        },
        "mrays_per_second": c.total() as f64 / render_s.max(1e-12) / 1e6,
        "bvh": { "nodes": bvh.nodes.len(), "leaves": bvh.leaf_count(), "depth": bvh.depth(),
                 "unbounded": bvh.unbounded.len(), "build_seconds": bvh.build_seconds,
                 "wide_nodes": bvh.wide.nodes.len(), "wide_depth": bvh.wide.depth },
    });
    if let Some(w) = &r.wave {
        v["wavefront"] = wave_json(w);
    }
    v
}

/// Traversal lane occupancy: lanes entering a node per packet node visit, over the lane width.
fn occupancy(s: &wavetrace::wavefront::KernelStats) -> f64 {
    s.work.active_lanes as f64 / (s.work.nodes.max(1) as f64 * wavetrace::lanes::LANES as f64)
}

fn occupancy2(a: &wavetrace::wavefront::KernelStats, b: &wavetrace::wavefront::KernelStats) -> f64 {
    (a.work.active_lanes + b.work.active_lanes) as f64
        / ((a.work.nodes + b.work.nodes).max(1) as f64 * wavetrace::lanes::LANES as f64)
}

/// Per-kernel figures of the wavefront engine: mean rays per kernel call,
/// lane occupancy of the ray blocks and of traversal, nodes and primitive
/// tests per ray.
fn wave_json(w: &wavetrace::wavefront::WaveStats) -> serde_json::Value {
    let k = |s: &wavetrace::wavefront::KernelStats| {
        let lanes = wavetrace::lanes::LANES as f64;
        json!({
            "kernel_calls": s.calls,
            "rays": s.rays,
            "mean_rays_per_call": s.rays as f64 / (s.calls.max(1)) as f64,
            "block_occupancy": s.rays as f64 / (s.blocks.max(1) as f64 * lanes),
            "traversal_lane_occupancy": s.work.active_lanes as f64 / (s.work.nodes.max(1) as f64 * lanes),
            "node_visits_per_ray": s.work.active_lanes as f64 / s.rays.max(1) as f64,
            "packet_nodes_per_ray": s.work.nodes as f64 / s.rays.max(1) as f64,
            "packet_prim_tests_per_ray": s.work.prims as f64 / s.rays.max(1) as f64,
            "single_ray_nodes_per_ray": s.work.single_nodes as f64 / s.rays.max(1) as f64,
            "single_ray_prim_tests_per_ray": s.work.single_prims as f64 / s.rays.max(1) as f64,
        })
    };
    let st = &w.stages;
    // Per-kind throughput of the traversal kernels, from their own stage time.
    let per_kind = |rays: u64, secs: f64| if secs > 0.0 { rays as f64 / secs / 1e6 } else { 0.0 };
    json!({
        "primary": k(&w.primary), "reflection": k(&w.reflection),
        "refraction": k(&w.refraction), "shadow": k(&w.shadow),
        "waves": w.waves, "tiles": w.tiles, "queue_bytes_per_worker": w.queue_bytes,
        "traversal": {
            "primary": if w.primary_by_ray { "ray" } else { "packet" },
            "secondary": if w.secondary_by_ray { "ray" } else { "packet" },
        },
        "stage_seconds": st,
        "stage_seconds_total": st.total(),
        "kernel_mrays_per_second": {
            "primary": per_kind(w.primary.rays, st.intersect_primary),
            "reflection": per_kind(w.reflection.rays, st.intersect_reflection),
            "refraction": per_kind(w.refraction.rays, st.intersect_refraction),
            "shadow": per_kind(w.shadow.rays, st.shadow),
        },
        "rays_per_depth": w.rays_per_depth,
    })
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

fn write_json(path: &Path, v: &serde_json::Value) -> Result<(), String> {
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
        // saturation (film.rs), and the ray trees below hold only finite values.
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
        .map(|k| k.parse::<wavetrace::aov::AovKind>().map_err(|e| format!("--aov: {e}")))
        .collect::<Result<Vec<_>, _>>()?;
    let format = output::format_for(&out).map_err(|e| e.to_string())?;
    let (scene, o, load_s) = prepare(a)?;
    let win = o.window();
    let (w, h) = (win.x1 - win.x0, win.y1 - win.y0);
    // Beside the render: the encoder's buffers, and per AOV its values (4 B)
    // and its 8-bit heat map (3 B) per pixel.
    let extra = output::encode_bytes(format, w, h).saturating_add(aovs.len() as u64 * w as u64 * h as u64 * 7);
    check_memory(&scene, &o, a.max_memory, extra)?;
    let outputs = render_outputs(a, &out, &aovs);
    check_outputs(&outputs, &scene.sources)?;
    let engine = engine_of(a.engine);
    let (r, interrupted) = run_render(&scene, &o, engine, a.quiet);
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
    if let Some(s) = &a.stats {
        write_json(s, &stats_json(&a.scene, engine, &o, load_s, &r, &scene))?;
    }
    for kind in aovs {
        let path = aov_path(&out, kind);
        let values = wavetrace::aov::compute(&scene, &o, kind);
        wavetrace::aov::write(&values, w, h, kind, &path).map_err(|e| e.to_string())?;
        if !a.quiet {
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
    if !a.quiet {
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
fn aov_path(out: &Path, kind: wavetrace::aov::AovKind) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("image");
    out.with_file_name(format!("{stem}.aov-{}.png", kind.name()))
}

/// Every file `render` may write, with the option that names it, and
/// whether it must be writable before rendering (the partial image is
/// written only on an interrupt, and a failure then is reported, not fatal).
fn render_outputs(a: &RenderArgs, out: &Path, aovs: &[wavetrace::aov::AovKind]) -> Vec<(String, PathBuf, bool)> {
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
    v
}

/// Before rendering: every output can be written, and none is the same file
/// (through symlinks and hard links too) as an input the scene was read from
/// or another output of the command, which it would overwrite.
fn check_outputs(outputs: &[(String, PathBuf, bool)], inputs: &[PathBuf]) -> Result<(), String> {
    for (_, path, must_write) in outputs {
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

pub fn compare(a: &RenderArgs) -> Result<i32, String> {
    let (scene, o, _) = prepare(a)?;
    // Both images are held at once.
    let win = o.window();
    check_memory(&scene, &o, a.max_memory, (win.x1 - win.x0) as u64 * (win.y1 - win.y0) as u64 * 12)?;
    let (r, i1) = run_render(&scene, &o, Engine::Recursive, a.quiet);
    if let Some(sig) = i1 {
        eprintln!("interrupted");
        return Ok(128 + sig);
    }
    let (w, i2) = run_render(&scene, &o, Engine::Wavefront, a.quiet);
    if let Some(sig) = i2 {
        eprintln!("interrupted");
        return Ok(128 + sig);
    }
    let c = (&r.counts, &w.counts);
    outln!(
        "rays    recursive: primary {} (hits {}), shadow {}, reflection {}, refraction {}, total {}",
        c.0.primary,
        c.0.primary_hits,
        c.0.shadow,
        c.0.reflection,
        c.0.refraction,
        c.0.total()
    );
    outln!(
        "rays    wavefront: primary {} (hits {}), shadow {}, reflection {}, refraction {}, total {}",
        c.1.primary,
        c.1.primary_hits,
        c.1.shadow,
        c.1.reflection,
        c.1.refraction,
        c.1.total()
    );
    outln!(
        "time    recursive {:.3} s, wavefront {:.3} s, ratio {:.2}x",
        r.seconds,
        w.seconds,
        r.seconds / w.seconds.max(1e-12)
    );
    let diffs = r.image.diff_pixels(&w.image);
    let win = o.window();
    for &(x, y) in diffs.iter().take(10) {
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
    if diffs.is_empty() && r.counts == w.counts {
        outln!("identical: {}x{} pixels, bit for bit, and identical ray counts", r.image.width, r.image.height);
        Ok(EXIT_OK)
    } else {
        outln!(
            "DIFFERENT: {} pixels differ; ray counts {}",
            diffs.len(),
            if r.counts == w.counts { "agree" } else { "differ" }
        );
        Ok(EXIT_CHECK)
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

pub fn bench(a: &BenchArgs) -> Result<i32, String> {
    let (scene, o, load_s) = prepare(&a.render)?;
    // One warm-up image per engine is kept.
    let win = o.window();
    check_memory(&scene, &o, a.render.max_memory, (win.x1 - win.x0) as u64 * (win.y1 - win.y0) as u64 * 12)?;
    if let Some(p) = &a.json {
        output::check_writable(p).map_err(|e| e.to_string())?;
    }
    let engines: Vec<Engine> = match a.engines.as_str() {
        "both" => vec![Engine::Recursive, Engine::Wavefront],
        "wavefront" => vec![Engine::Wavefront],
        "recursive" => vec![Engine::Recursive],
        e => return Err(format!("--engines '{e}': expected wavefront, recursive or both")),
    };
    if a.runs == 0 || a.runs > 1000 {
        return Err(format!("--runs {} is out of range: use 1 to 1000", a.runs));
    }
    let threads = if o.threads == 0 { rayon::current_num_threads() } else { o.threads };
    // Warm-up, which is also the correctness check: every engine's image and
    // ray counts must equal the first one's before anything is timed.
    let mut warm: Vec<RenderResult> = Vec::new();
    for &engine in &engines {
        let r = wavetrace::render(&scene, &o, engine);
        if let Some(first) = warm.first() {
            if !first.image.bits_equal(&r.image) || first.counts != r.counts {
                eprintln!("error: {} differs from {}; not timing it", engine.name(), engines[0].name());
                return Ok(EXIT_CHECK);
            }
        }
        warm.push(r);
    }
    // Timed runs interleave the engines, so machine noise falls on both alike.
    let mut secs = vec![Vec::new(); engines.len()];
    for _ in 0..a.runs {
        for (k, &engine) in engines.iter().enumerate() {
            secs[k].push(wavetrace::render(&scene, &o, engine).seconds);
        }
    }
    let mut results = Vec::new();
    for (k, &engine) in engines.iter().enumerate() {
        let c = warm[k].counts;
        let per_run = secs[k].clone();
        let med = median(&mut secs[k]);
        let (min, max) = (secs[k][0], secs[k][secs[k].len() - 1]);
        let mr = |n: u64, s: f64| n as f64 / s.max(1e-12) / 1e6;
        outln!(
            "{:<9} {} threads: median {:.4} s (min {:.4}, max {:.4}) over {} runs; {:.2} Mrays/s [{:.2} .. {:.2}]",
            engine.name(),
            threads,
            med,
            min,
            max,
            a.runs,
            mr(c.total(), med),
            mr(c.total(), max),
            mr(c.total(), min)
        );
        if let Some(w) = &warm[k].wave {
            let st = &w.stages;
            let per = |rays: u64, secs: f64| if secs > 0.0 { rays as f64 / secs / 1e6 } else { 0.0 };
            let mode = |by_ray: bool| if by_ray { "single rays" } else { "packets" };
            // Lane occupancy is a property of packets; single rays fill every lane of a box test.
            let occ = |by_ray: bool, o: f64| if by_ray { "-".to_string() } else { format!("{:.0}%", o * 100.0) };
            outln!(
                "          traversal kernels (warm-up run, stage timers): primary {:.2}, reflection {:.2}, refraction {:.2}, shadow {:.2} Mrays/s; primary in {}, secondary and shadow in {}; packet lane occupancy primary {}, secondary {}, shadow {}",
                per(w.primary.rays, st.intersect_primary),
                per(w.reflection.rays, st.intersect_reflection),
                per(w.refraction.rays, st.intersect_refraction),
                per(w.shadow.rays, st.shadow),
                mode(w.primary_by_ray),
                mode(w.secondary_by_ray),
                occ(w.primary_by_ray, occupancy(&w.primary)),
                occ(w.secondary_by_ray, occupancy2(&w.reflection, &w.refraction)),
                occ(w.secondary_by_ray, occupancy(&w.shadow)),
            );
        }
        let mut timed = warm[k].clone();
        timed.seconds = med;
        let mut v = stats_json(&a.render.scene, engine, &o, load_s, &timed, &scene);
        v["runs"] = json!(per_run);
        v["seconds_min"] = json!(min);
        v["seconds_max"] = json!(max);
        results.push(v);
    }
    if let (Some(r), Some(w)) =
        (results.iter().find(|v| v["engine"] == "recursive"), results.iter().find(|v| v["engine"] == "wavefront"))
    {
        let ratio =
            r["seconds"]["render"].as_f64().unwrap_or(0.0) / w["seconds"]["render"].as_f64().unwrap_or(1.0).max(1e-12);
        outln!("wavefront / recursive speed-up (median): {ratio:.2}x");
    }
    if let Some(p) = &a.json {
        write_json(p, &json!({ "results": results }))?;
    }
    Ok(EXIT_OK)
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
            wavetrace::gen::sphereflake(a.level)
        }
        "spheres" => {
            if a.count == 0 || a.count > 10_000_000 {
                return Err(format!("--count {} is out of range: use 1 to 10000000", a.count));
            }
            wavetrace::gen::random_spheres(a.count, a.seed)
        }
        "terrain" => {
            if a.level > 10 {
                return Err(format!("--level {} is too deep for a terrain: use 0 to 10", a.level));
            }
            wavetrace::gen::terrain(a.level, a.seed)
        }
        k => return Err(format!("unknown generator '{k}': use sphereflake, spheres or terrain")),
    };
    output::write_bytes_atomic(&a.output, text.as_bytes()).map_err(|e| e.to_string())?;
    Ok(EXIT_OK)
}
