//! The command line, one argument struct per subcommand, each built from
//! the option groups it takes: a subcommand accepts exactly the options it
//! honours, and clap refuses every other (exit 2). Adding a subcommand is a
//! struct here, a variant of [`Command`] and a function in the dispatch of
//! `cli::run`.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use wavetrace::io::ToneMap;

#[derive(Parser, Debug)]
#[command(
    name = "wavetrace",
    version,
    about = "A data-oriented Whitted ray tracer: a recursive reference and a bit-identical 8-wide wavefront engine"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Every `Example` line of a subcommand's help is run by tests/examples.rs
/// (from the repository root, in a temporary copy where it writes files).
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render one image.
    #[command(
        after_help = "Examples:\n  wavetrace render scenes/whitted1980.toml -o whitted.png --width 64 --height 48\n  wavetrace render data/spd/balls_s2.nff -o balls.pfm --width 64 --height 64 --stats balls.json --aov rays"
    )]
    Render(RenderArgs),
    /// Render with both engines and compare the f32 framebuffers bit for bit.
    #[command(
        after_help = "Example:\n  wavetrace compare data/spd/balls_s2.nff --width 64 --height 64 -o diff.png --stats both.json\nExit status 1 when any pixel or ray count differs; -o writes where they differ (.png: red on the dimmed image; .pfm/.exr: |recursive - wavefront|)."
    )]
    Compare(CompareArgs),
    /// Rays per second, by ray kind, over repeated interleaved renders; suites, baselines, thread sweeps.
    #[command(
        after_help = "Examples:\n  wavetrace bench scenes/spheres_mirror.toml --runs 3 --engine both --width 64 --height 48 --json bench.json\n  wavetrace bench --suite spd --width 32 --height 32 --runs 2 --threads 1,2 --out-dir report --save before\n  wavetrace bench --suite spd --width 32 --height 32 --runs 2 --threads 1,2 --out-dir report --baseline before"
    )]
    Bench(BenchArgs),
    /// Print one pixel's ray tree (a tree of more than 100,000 rays is refused, exit 2).
    #[command(
        after_help = "Examples:\n  wavetrace raytree scenes/half_mirror_and_glass.toml --pixel 200,150 --engine recursive\n  wavetrace raytree scenes/whitted1980.toml --pixel 230,200 --svg tree.svg --overlay tree.png"
    )]
    Raytree(RaytreeArgs),
    /// Primitive counts, bounds, lights, materials.
    #[command(after_help = "Example:\n  wavetrace info data/spd/gears_s1.nff")]
    Info(InfoArgs),
    /// Write a procedural benchmark scene as NFF.
    #[command(
        after_help = "Examples:\n  wavetrace gen sphereflake --level 4 -o flake4.nff\n  wavetrace gen spheres --count 1000 --seed 7 -o field.nff\n  wavetrace gen terrain --level 6 -o terrain.nff"
    )]
    Gen(GenArgs),
    /// Paste the crops of one frame (`render --crop`, .pfm or .exr) into the full frame, bit for bit.
    #[command(
        after_help = "Example:\n  wavetrace render scenes/whitted1980.toml --width 64 --height 48 --crop 0,0,64,24 -o top.pfm --quiet\n  wavetrace render scenes/whitted1980.toml --width 64 --height 48 --crop 0,24,64,48 -o bottom.pfm --quiet\n  wavetrace assemble top.pfm bottom.pfm -o frame.pfm\nEach crop needs the CROP.json record render writes beside it; gaps, overlaps and crops of\ndifferent frames are refused (exit 2)."
    )]
    Assemble(AssembleArgs),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EngineArg {
    Wavefront,
    Recursive,
}

/// `bench --engine`: one engine or both.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EnginesArg {
    Both,
    Wavefront,
    Recursive,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum AccelArg {
    Bvh,
    None,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TraversalArg {
    /// 64-ray packets for primary rays and their shadow rays; secondary rays one at a time
    /// through the 8-wide BVH in large trees; in small ones per 8-ray block, coherent blocks in
    /// 64-ray packets and the others one at a time.
    Auto,
    /// Every queue in 8-ray packets (hybrid: sparse packets finish ray by ray).
    Packet,
    /// Every queue one ray at a time through the 8-wide BVH.
    Ray,
    /// Every queue in 64-ray packets over the 8-wide BVH.
    Packet64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SuiteArg {
    /// Seven of Haines' SPD scenes at 513x513, depth 5.
    Spd,
    /// Every scene in scenes/.
    Scenes,
}

/// The options that fix which rays a frame traces (render, compare, bench, raytree).
#[derive(Args, Debug, Clone)]
pub struct FrameArgs {
    /// Override the scene's width.
    #[arg(long)]
    pub width: Option<u32>,
    /// Override the scene's height.
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel.
    #[arg(long, default_value_t = 1)]
    pub spp: u32,
    /// Ray tree depth, eye ray = 1.
    #[arg(long = "max-depth", default_value_t = 5)]
    pub max_depth: u32,
    /// Seed of the sample pattern (spp > 1).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// How a frame is traced, which never changes its bits (render, compare, bench).
#[derive(Args, Debug, Clone)]
pub struct TraceArgs {
    /// Render only the window X0,Y0,X1,Y1 of the full frame (X1, Y1 exclusive).
    #[arg(long)]
    pub crop: Option<String>,
    /// Wavefront tile edge in pixels.
    #[arg(long, default_value_t = 32)]
    pub tile: u32,
    /// Acceleration: the BVH, or none (brute force over every primitive).
    #[arg(long, value_enum, default_value = "bvh")]
    pub accel: AccelArg,
    /// How the wavefront engine traverses the BVH: 8-ray packets, single rays
    /// through the 8-wide BVH, 64-ray packets, or auto (64-ray packets for
    /// primary rays; for secondary and shadow rays a switch per 8-ray block
    /// between 64-ray packets and single rays, and single rays from 16384 BVH
    /// nodes on). Same image.
    #[arg(long, value_enum, default_value = "auto")]
    pub traversal: TraversalArg,
    /// Do not sort the wavefront queues traversed in packets (for profiling
    /// studies; queues traced one ray at a time are never sorted).
    #[arg(long = "no-reorder")]
    pub no_reorder: bool,
    /// Sort reflection and refraction queues by direction octant and origin
    /// Morton code before traversal, instead of grouping them by octant only
    /// (the default; the Morton sort cost more than it saved on six of the
    /// seven SPD scenes).
    #[arg(long = "sort-rays")]
    pub sort_rays: bool,
    /// Refuse renders whose estimated memory exceeds this many MiB.
    #[arg(long = "max-memory")]
    pub max_memory: Option<u64>,
    /// No progress bar or summary.
    #[arg(long)]
    pub quiet: bool,
}

/// What a command that renders one frame (render, compare) renders with.
#[derive(Args, Debug, Clone)]
pub struct RenderJob {
    #[command(flatten)]
    pub frame: FrameArgs,
    /// Worker threads, 1 to 1024; 0 (the default) means one per core.
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub trace_opts: TraceArgs,
}

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// Scene file: .nff or .toml.
    pub scene: PathBuf,
    /// Output image: .png (8-bit sRGB), .pfm or .exr (linear f32). Default: SCENE-stem.png.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    #[arg(long, value_enum, default_value = "wavefront")]
    pub engine: EngineArg,
    #[command(flatten)]
    pub job: RenderJob,
    /// Write statistics as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// PNG exposure multiplier (a .pfm/.exr output is linear and ignores it, with a warning).
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
    /// PNG tone map, applied to exposure·L before the clamp (not to .pfm/.exr).
    #[arg(long, value_enum, default_value = "none")]
    pub tonemap: ToneMap,
    /// Report the first non-finite pixel and exit 1.
    #[arg(long = "check-finite")]
    pub check_finite: bool,
    /// On Ctrl-C, write what is done to OUTPUT-stem.partial.EXT.
    #[arg(long = "save-partial")]
    pub save_partial: bool,
    /// Also write heat maps with a legend: rays (rays per pixel), depth
    /// (ray-tree depth) or nodes (BVH nodes per primary ray); repeatable.
    /// Written next to the output as OUTPUT-stem.aov-KIND.png.
    #[arg(long, value_name = "KIND")]
    pub aov: Vec<String>,
    /// Write the wavefront engine's stage timeline as a Chrome trace (JSON).
    #[arg(long)]
    pub trace: Option<PathBuf>,
}

#[derive(Args, Debug, Clone)]
pub struct CompareArgs {
    /// Scene file: .nff or .toml.
    pub scene: PathBuf,
    /// Write where the engines differ: .png (differing pixels red over the
    /// dimmed image) or .pfm/.exr (|recursive - wavefront| per channel).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub job: RenderJob,
    /// Write both engines' statistics as JSON: {"recursive": ..., "wavefront": ...}.
    #[arg(long)]
    pub stats: Option<PathBuf>,
}

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Scene file(s): .nff or .toml (or --suite).
    #[arg(required_unless_present = "suite", conflicts_with = "suite")]
    pub scenes: Vec<PathBuf>,
    /// A standard set instead of named scenes: spd (Haines' rules: 513x513, depth 5, unless
    /// --width/--height/--max-depth say otherwise) or scenes (scenes/).
    #[arg(long, value_enum)]
    pub suite: Option<SuiteArg>,
    #[command(flatten)]
    pub frame: FrameArgs,
    /// Worker threads: a count, or a comma-separated list to sweep (1,2,4);
    /// 0 means one per core (the default).
    #[arg(long, default_value = "0")]
    pub threads: String,
    #[command(flatten)]
    pub trace_opts: TraceArgs,
    /// Engines to measure.
    #[arg(long = "engine", visible_alias = "engines", value_enum, default_value = "both")]
    pub engine: EnginesArg,
    /// Timed runs per engine and thread count.
    #[arg(long, default_value_t = 5)]
    pub runs: u32,
    /// Untimed warm-up renders per engine and thread count before timing (the
    /// first checks that the engines agree bit for bit).
    #[arg(long, default_value_t = 1)]
    pub warmup: u32,
    /// Write the results as JSON (stats per engine, scene and thread count, and the provenance).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the results as a Markdown table.
    #[arg(long)]
    pub markdown: Option<PathBuf>,
    /// Write a plot (SVG) of Mrays/s per scene and engine, and per ray kind.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write bench.json, bench.md and bench.svg into this directory
    /// (created if missing); --json/--markdown/--plot override one each.
    #[arg(long = "out-dir")]
    pub out_dir: Option<PathBuf>,
    /// Store this run as baseline NAME (BASELINE_DIR/NAME.json).
    #[arg(long, value_name = "NAME")]
    pub save: Option<String>,
    /// Compare this run with the saved baseline NAME: per scene the speed
    /// ratio, its 95% bootstrap band and a verdict (faster, slower, no change).
    #[arg(long, value_name = "NAME")]
    pub baseline: Option<String>,
    /// Where baselines are stored.
    #[arg(long = "baseline-dir", default_value = "target/wavetrace-bench")]
    pub baseline_dir: PathBuf,
    /// Noise threshold for the verdict, in percent: smaller changes are "no change".
    #[arg(long, default_value_t = 2.0)]
    pub noise: f64,
}

#[derive(Args, Debug, Clone)]
pub struct RaytreeArgs {
    /// Scene file: .nff or .toml.
    pub scene: PathBuf,
    /// The pixel X,Y of the full frame.
    #[arg(long)]
    pub pixel: String,
    #[arg(long, value_enum, default_value = "wavefront")]
    pub engine: EngineArg,
    /// Which sample of the pixel (spp > 1).
    #[arg(long)]
    pub sample: Option<u32>,
    #[command(flatten)]
    pub frame: FrameArgs,
    /// Also draw the tree as an SVG diagram: a node per ray, edges coloured by kind, with weights and contributions.
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
    /// Also draw the tree's rays over the rendered image, projected by the camera (PNG).
    #[arg(long, value_name = "FILE.png")]
    pub overlay: Option<PathBuf>,
}

#[derive(Args, Debug, Clone)]
pub struct AssembleArgs {
    /// The crops (.pfm or .exr), each with its CROP.json record.
    #[arg(required = true)]
    pub crops: Vec<PathBuf>,
    /// The full frame: .pfm or .exr (bit for bit), or .png.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Refuse a frame needing more than this many MiB.
    #[arg(long = "max-memory")]
    pub max_memory: Option<u64>,
}

#[derive(Args, Debug, Clone)]
pub struct InfoArgs {
    /// Scene file: .nff or .toml.
    pub scene: PathBuf,
}

#[derive(Args, Debug, Clone)]
pub struct GenArgs {
    /// sphereflake, spheres or terrain.
    pub kind: String,
    #[arg(long, default_value_t = 3)]
    pub level: u32,
    #[arg(long, default_value_t = 1000)]
    pub count: u32,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(short, long)]
    pub output: PathBuf,
}
