//! Acceleration structures (BVH) shared by both engines' own traversals.
