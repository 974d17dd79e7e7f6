//! OBJ (and MTL) loading through a TOML scene that places the input as a mesh.
//!
//! The input is split at the first 0x00 byte: before it, `x.obj`; after it,
//! `x.mtl`. Without a 0x00 byte the mesh is loaded with a `material` override
//! (MTL files not read); with one, its faces take their MTL materials (an OBJ
//! must say `mtllib x.mtl` to use it). Each input is loaded flat and smooth.
//! Never a panic; a scene that loads must build its BVH.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;
use wavetrace::scene::format;

fn dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("wavetrace-fuzz-obj-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("temp dir");
        d
    })
}

const SCENE: &str = r#"
[camera]
from = [0, 0, 5]
at = [0, 0, 0]
fov = 40
width = 8
height = 8

[[light]]
position = [5, 5, 5]

[materials.red]
preset = "diffuse"
color = [0.8, 0.1, 0.1]
"#;

fuzz_target!(|data: &[u8]| {
    let dir = dir();
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], Some(&data[i + 1..])),
        None => (data, None),
    };
    std::fs::write(dir.join("x.obj"), obj).expect("write x.obj");
    match mtl {
        Some(m) => std::fs::write(dir.join("x.mtl"), m).expect("write x.mtl"),
        None => {
            let _ = std::fs::remove_file(dir.join("x.mtl"));
        }
    }
    let material = if mtl.is_none() { "material = \"red\"\n" } else { "" };
    for smooth in [false, true] {
        let text = format!("{SCENE}\n[[object]]\ntype = \"mesh\"\nfile = \"x.obj\"\nsmooth = {smooth}\n{material}");
        if let Ok(scene) = format::parse(&text, &dir.join("scene.toml")) {
            let _ = scene.bvh();
        }
    }
});
