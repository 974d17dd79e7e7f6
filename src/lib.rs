//! wavetrace: a data-oriented CPU Whitted ray tracer with two engines that
//! give bit-identical images — a scalar recursive reference
//! ([`reference`](mod@reference)) and an 8-wide wavefront engine ([`wavefront`]). See
//! ARCHITECTURE.md for the data flow and for why the two agree.
//!
//! # As a library
//!
//! Load a scene ([`Scene::load`]: `.nff` or `.toml`), set the options
//! ([`RenderOptions`], checked by [`RenderOptions::validate`]), render with
//! either engine ([`try_render`]), compare the engines bit for bit
//! ([`compare()`]), benchmark ([`bench::measure`]) and read what a render did
//! as structs ([`Stats`], whose serialization is the `--stats` JSON).
//! Without the default `cli` feature (`default-features = false`) the crate
//! builds without the command line's dependencies (clap, indicatif, plotters).
//!
//! ```
//! use wavetrace::{tools::report::Stats, Engine, RenderOptions, Scene};
//!
//! let path = std::path::Path::new("scenes/whitted1980.toml");
//! let scene = Scene::load(path)?;
//! let mut opts = RenderOptions::for_scene(&scene);
//! (opts.width, opts.height, opts.max_depth) = (40, 30, 5);
//!
//! let r = wavetrace::try_render(&scene, &opts, Engine::Wavefront)?;
//! assert_eq!((r.image.width, r.image.height), (40, 30));
//! let stats = Stats::new(path, Engine::Wavefront, &opts, 0.0, &r, &scene);
//! assert_eq!(stats.rays.primary, 40 * 30);
//!
//! // The recursive reference gives the same bits and ray counts.
//! let c = wavetrace::compare(&scene, &opts)?;
//! assert!(c.identical());
//! assert_eq!(c.wavefront.counts, r.counts);
//!
//! // Options the engines cannot honour are an error, not an image.
//! opts.spp = 0;
//! assert!(wavetrace::try_render(&scene, &opts, Engine::Recursive).is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// `!(x > 0.0)` is deliberate throughout: unlike `x <= 0.0` it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod bench;
pub mod frame;
pub mod geometry;
pub mod io;
pub mod math;
pub mod memory;
pub mod reference;
pub mod render;
pub mod scene;
pub mod tools;
pub mod transport;
pub mod wavefront;

pub use frame::options::OptionsError;
pub use render::{render, try_render, Crop, Engine, RenderOptions, RenderResult};
pub use scene::Scene;
pub use tools::compare::{compare, Comparison};
pub use tools::report::Stats;
