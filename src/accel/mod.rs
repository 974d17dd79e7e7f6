//! Acceleration: one BVH, built once per scene, and its collapse into 8-wide
//! nodes ([`wide`]), traversed by each engine with its own code (the
//! reference one ray at a time with scalar box tests over the wide tree; the
//! wavefront engine in 8-ray packets over the binary tree, or one ray at a
//! time testing eight child boxes at once). What they share is the node
//! layouts and the box test [`slab`] / [`slab_planes`], written once over
//! [`Real`](crate::math::lanes::Real).

pub mod bvh;
pub mod wide;

pub use bvh::{slab, slab_planes, Bvh, Node};
pub use wide::{WideBvh, WideNode};
