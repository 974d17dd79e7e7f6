//! embree-compare: wavetrace's BVH traversal side by side with Embree 3, on
//! the same triangles and the same rays. See README.md beside Cargo.toml.
//!
//! Built as a stub that only says how to install Embree when build.rs does
//! not find libembree3.

#[cfg(has_embree)]
mod bench;
#[cfg(has_embree)]
mod embree;

#[cfg(has_embree)]
fn main() {
    std::process::exit(bench::main());
}

#[cfg(not(has_embree))]
fn main() {
    println!("Embree not installed: apt-get install libembree-dev");
}
