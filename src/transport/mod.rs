//! The light transport both engines compute, above the scene and below the
//! engines: the [`camera`]'s primary rays, [`shading`]'s `scatter` (what a
//! hit deposits and sends on, written once over `Real`) and the [`raytree`]
//! record of one pixel's rays. Each engine composes these in its own order.

pub mod camera;
pub mod raytree;
pub mod shading;
