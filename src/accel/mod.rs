//! Acceleration: one BVH, built once per scene, traversed by each engine
//! with its own code (the reference one ray at a time, the wavefront engine
//! eight rays at a time). What they share is the node layout and the box
//! test [`slab`], written once over [`Real`](crate::lanes::Real).

pub mod bvh;
pub mod wide;

pub use bvh::{slab, slab_planes, Bvh, Node};
pub use wide::{WideBvh, WideNode};
