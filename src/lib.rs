//! wavetrace: a data-oriented CPU Whitted ray tracer with two engines that
//! give bit-identical images — a scalar recursive reference
//! ([`reference`](mod@reference)) and an 8-wide wavefront engine ([`wavefront`]). See
//! ARCHITECTURE.md for the data flow and for why the two agree.

// `!(x > 0.0)` is deliberate throughout: unlike `x <= 0.0` it is true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod aov;
pub mod camera;
pub mod cpu;
pub mod film;
pub mod gen;
pub mod geometry;
pub mod lanes;
pub mod optics;
pub mod options;
pub mod output;
pub mod plot;
pub mod randscene;
pub mod raytree;
pub mod reference;
pub mod render;
pub mod rng;
pub mod scene;
pub mod shading;
pub mod stats;
pub mod vec;
pub mod wavefront;

pub use render::{render, Crop, Engine, RenderOptions, RenderResult};
pub use scene::Scene;
