//! Probe for Embree 3 (libembree3). When found, link it and enable the
//! `has_embree` cfg; when not, the binary is built as a stub that says how to
//! install Embree and exits 0, so the workspace builds everywhere.
//!
//! Where it looks: `$EMBREE_DIR/lib` and `$EMBREE_DIR/lib64` (a source build),
//! the directories of `$LIBRARY_PATH`, then the usual system library
//! directories (Debian's `libembree-dev` puts `libembree3.so` in
//! `/usr/lib/x86_64-linux-gnu`). `EMBREE_COMPARE_STUB=1` forces the stub.

use std::env;
use std::path::{Path, PathBuf};

fn main() {
    println!("cargo::rustc-check-cfg=cfg(has_embree)");
    println!("cargo:rerun-if-env-changed=EMBREE_DIR");
    println!("cargo:rerun-if-env-changed=LIBRARY_PATH");
    println!("cargo:rerun-if-env-changed=EMBREE_COMPARE_STUB");

    if env::var_os("EMBREE_COMPARE_STUB").is_some_and(|v| v != "0" && !v.is_empty()) {
        println!("cargo:warning=EMBREE_COMPARE_STUB set: building the no-Embree stub");
        return;
    }

    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(d) = env::var_os("EMBREE_DIR") {
        let d = PathBuf::from(d);
        dirs.push(d.join("lib"));
        dirs.push(d.join("lib64"));
    }
    if let Some(lp) = env::var_os("LIBRARY_PATH") {
        dirs.extend(env::split_paths(&lp));
    }
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    for d in [
        format!("/usr/lib/{arch}-{os}-gnu"),
        "/usr/lib64".to_string(),
        "/usr/lib".to_string(),
        "/usr/local/lib".to_string(),
        "/usr/local/lib64".to_string(),
    ] {
        dirs.push(PathBuf::from(d));
    }

    let names = ["libembree3.so", "libembree3.dylib", "embree3.lib"];
    let found = dirs.iter().find(|d| names.iter().any(|n| Path::new(d).join(n).exists()));
    match found {
        Some(dir) => {
            println!("cargo:rustc-link-search=native={}", dir.display());
            println!("cargo:rustc-link-lib=dylib=embree3");
            println!("cargo:rustc-cfg=has_embree");
            // A non-system directory also has to be found at run time.
            let system = dir.starts_with("/usr/lib") || dir.starts_with("/usr/lib64");
            if !system && os == "linux" {
                println!("cargo:rustc-link-arg=-Wl,-rpath,{}", dir.display());
            }
        }
        None => {
            println!(
                "cargo:warning=libembree3 not found (apt-get install libembree-dev, or set EMBREE_DIR): \
                 building a stub that only says so"
            );
        }
    }
}
