//! What a frame is, apart from its scene: the render [`options`] (and the
//! choices of engine, acceleration structure and traversal), the ray counts
//! both engines keep ([`stats`]) and the exact fixed-point [`film`] both
//! deposit into. A low layer, so that the engines, the scene and the
//! dispatcher all read the same types without importing each other.

pub mod film;
pub mod options;
pub mod stats;
