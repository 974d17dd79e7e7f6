//! Command-line parsing and the subcommands. Exit status: 0 done, 1 a check
//! found a problem, 2 bad usage or input, 130 interrupted by SIGINT (143 by
//! SIGTERM).

mod commands;
mod progress;
mod signals;

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use wavetrace::output::{self, ToneMap};

pub const EXIT_OK: i32 = 0;
pub const EXIT_CHECK: i32 = 1;
pub const EXIT_INPUT: i32 = 2;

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

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render one image.
    #[command(
        after_help = "Example:\n  wavetrace render scenes/whitted1980.toml -o whitted.png --width 640 --height 480"
    )]
    Render(RenderArgs),
    /// Render with both engines and compare the f32 framebuffers bit for bit.
    #[command(
        after_help = "Example:\n  wavetrace compare data/spd/balls_s2.nff --width 128 --height 128\nExit status 1 when any pixel or ray count differs."
    )]
    Compare(RenderArgs),
    /// Rays per second, by ray kind, over repeated renders.
    #[command(
        after_help = "Example:\n  wavetrace bench scenes/spheres_mirror.toml --runs 5 --engine both --json bench.json"
    )]
    Bench(BenchArgs),
    /// Print one pixel's ray tree (a tree of more than 100,000 rays is refused, exit 2).
    #[command(
        after_help = "Example:\n  wavetrace raytree scenes/half_mirror_and_glass.toml --pixel 200,150 --engine recursive"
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
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EngineArg {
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
    /// Packets for primary rays; secondary and shadow rays one at a time
    /// through the 8-wide BVH in large trees, in packets in small ones.
    Auto,
    /// Every queue in 8-ray packets (hybrid: sparse packets finish ray by ray).
    Packet,
    /// Every queue one ray at a time through the 8-wide BVH.
    Ray,
}

/// The options that fix which rays a frame traces, shared by every command
/// that renders (render, compare, bench, raytree).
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
    pub frame: FrameArgs,
    /// Worker threads, 1 to 1024; 0 (the default) means one per core.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write statistics as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Render only the window X0,Y0,X1,Y1 of the full frame (X1, Y1 exclusive).
    #[arg(long)]
    pub crop: Option<String>,
    /// Wavefront tile edge in pixels.
    #[arg(long, default_value_t = 32)]
    pub tile: u32,
    /// PNG exposure multiplier.
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
    /// PNG tone map, applied to exposure·L before the clamp.
    #[arg(long, value_enum, default_value = "none")]
    pub tonemap: ToneMap,
    /// Report the first non-finite pixel and exit 1.
    #[arg(long = "check-finite")]
    pub check_finite: bool,
    /// On Ctrl-C, write what is done to OUTPUT-stem.partial.EXT.
    #[arg(long = "save-partial")]
    pub save_partial: bool,
    /// Acceleration: the BVH, or none (brute force over every primitive).
    #[arg(long, value_enum, default_value = "bvh")]
    pub accel: AccelArg,
    /// Also write heat maps with a legend: rays (rays per pixel), depth
    /// (ray-tree depth) or nodes (BVH nodes per primary ray); repeatable.
    /// Written next to the output as OUTPUT-stem.aov-KIND.png.
    #[arg(long, value_name = "KIND")]
    pub aov: Vec<String>,
    /// Do not sort the wavefront queues traversed in packets (for profiling
    /// studies; queues traced one ray at a time are never sorted).
    #[arg(long = "no-reorder")]
    pub no_reorder: bool,
    /// How the wavefront engine traverses the BVH: 8-ray packets, single rays
    /// through the 8-wide BVH, or auto (packets for primary rays; single rays
    /// for secondary and shadow rays from 16384 BVH nodes on). Same image.
    #[arg(long, value_enum, default_value = "auto")]
    pub traversal: TraversalArg,
    /// Write the wavefront engine's stage timeline as a Chrome trace (JSON).
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Refuse renders whose estimated memory exceeds this many MiB.
    #[arg(long = "max-memory")]
    pub max_memory: Option<u64>,
}

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    #[command(flatten)]
    pub render: RenderArgs,
    /// Timed runs after one warm-up.
    #[arg(long, default_value_t = 5)]
    pub runs: u32,
    /// Engines to measure: wavefront, recursive or both.
    #[arg(long = "engines", default_value = "both")]
    pub engines: String,
    /// Write the results as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

#[derive(Args, Debug, Clone)]
pub struct RaytreeArgs {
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
}

#[derive(Args, Debug, Clone)]
pub struct InfoArgs {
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

/// Parse the command line and run; returns the exit status. A command that
/// fails (exit 2) leaves none of its outputs behind: what it wrote before
/// the failure is removed, as on an interrupt.
pub fn run() -> i32 {
    // Ctrl-C and SIGTERM are ours from here on, loading included.
    let _ = commands::control();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_INPUT } else { EXIT_OK };
            let _ = e.print();
            return code;
        }
    };
    let r = match cli.command {
        Command::Render(a) => commands::render(&a),
        Command::Compare(a) => commands::compare(&a),
        Command::Bench(a) => commands::bench(&a),
        Command::Raytree(a) => commands::raytree(&a),
        Command::Info(a) => commands::info(&a),
        Command::Gen(a) => commands::gen(&a),
    };
    match r {
        Ok(code) => {
            if !output::seal_outputs() {
                // An interrupt came first; its exit status (130, 143) wins.
                signals::park_forever();
            }
            code
        }
        Err(e) => {
            if signals::stopping() {
                signals::park_forever();
            }
            output::abandon_outputs();
            // One form for every message: `error: ...` (the library's own
            // say `error writing FILE: ...`).
            let msg = e.strip_prefix("error: ").or_else(|| e.strip_prefix("error ")).unwrap_or(&e);
            eprintln!("error: {msg}");
            EXIT_INPUT
        }
    }
}
