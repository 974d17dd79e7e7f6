//! embree-compare: wavetrace's BVH traversal side by side with Embree 3, on
//! the same triangles and the same rays. See README.md beside Cargo.toml.
//!
//! Built as a stub when build.rs does not find libembree3: it says how to
//! install Embree and exits 2, or 0 when told to skip (`--skip-if-missing`
//! or `EMBREE_COMPARE_SKIP=1`), so a script cannot mistake a missing
//! comparison for a passed one.

#[cfg(has_embree)]
mod bench;
#[cfg(has_embree)]
mod embree;
#[cfg(has_embree)]
mod shadow;

mod missing;

#[cfg(has_embree)]
fn main() {
    // Test hook: act as the stub (tests/missing.rs runs where Embree is installed).
    if std::env::var_os("EMBREE_COMPARE_PRETEND_MISSING").is_some_and(|v| v == "1") {
        std::process::exit(missing::report());
    }
    std::process::exit(bench::main());
}

#[cfg(not(has_embree))]
fn main() {
    std::process::exit(missing::report());
}
