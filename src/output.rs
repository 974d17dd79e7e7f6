//! Image output (stub).
