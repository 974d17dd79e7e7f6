//! The lowest layer: numbers and their formulas, knowing nothing of rays'
//! purposes. [`lanes`] is the lane abstraction (`Real` over `f32` and `F8`),
//! [`vec`](mod@vec) the three-component vector over it, [`fmath`] the model's `exp`
//! and `pow`, [`optics`] the reflection, refraction and Fresnel formulas,
//! [`rng`] the one pseudo-random source, [`cpu`] the start-up check that the
//! CPU has the instructions the lanes were compiled for.

pub mod cpu;
pub mod fmath;
pub mod lanes;
pub mod optics;
pub mod rng;
pub mod vec;
