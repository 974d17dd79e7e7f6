//! What several test files share: paths into the repository, scene loading,
//! and the comparison of two images bit for bit with a diff image on
//! failure. Each test file that wants it says `mod common;` (not every file
//! uses every function, hence the `dead_code` allowance).
#![allow(dead_code)]

pub mod randscene;
pub mod targets;

use std::path::{Path, PathBuf};
use wavetrace::frame::film::Image;
use wavetrace::{render, Engine, RenderOptions, RenderResult, Scene};

/// `rel` inside the repository (an absolute `rel` is itself).
pub fn repo(rel: impl AsRef<Path>) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// `rel` inside the repository's data folder (`data/`): Haines' SPD files,
/// skies, meshes, the font.
pub fn data(rel: &str) -> PathBuf {
    repo("data").join(rel)
}

/// The scene file at `rel` (repository-relative, or absolute); panics with
/// the loader's one-line error.
pub fn load_scene(rel: impl AsRef<Path>) -> Scene {
    let p = repo(rel);
    Scene::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The files in the repository folder `rel` whose name satisfies `keep`, sorted.
pub fn files_in(rel: &str, keep: impl Fn(&str) -> bool) -> Vec<PathBuf> {
    let dir = repo(rel);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().is_some_and(|n| keep(&n.to_string_lossy())))
        .collect();
    files.sort();
    files
}

/// Demands that `got` has `want`'s bits in every channel. On failure writes
/// a diff image (white where they differ) to the temporary directory and
/// panics naming `label`, the number of differing pixels and the first one
/// with both values and their bits.
pub fn assert_same_image(want: &Image, got: &Image, label: &str) {
    assert_eq!((want.width, want.height), (got.width, got.height), "{label}: image sizes differ");
    let diffs = want.diff_pixels(got);
    let Some(&(x, y)) = diffs.first() else { return };
    let mut diff = Image::new(want.width, want.height);
    for &(dx, dy) in &diffs {
        diff.set(dx, dy, wavetrace::math::vec::Vec3::ONE);
    }
    let name = label.replace(|c: char| !c.is_ascii_alphanumeric(), "_");
    let path = std::env::temp_dir().join(format!("wavetrace-diff-{name}.pfm"));
    let _ = wavetrace::io::write_image(&diff, &path, &Default::default());
    panic!(
        "{label}: {} pixels differ; first at ({x}, {y}): want {:?} {:x?}, got {:?} {:x?}; diff image {}",
        diffs.len(),
        want.get(x, y),
        want.get(x, y).map(f32::to_bits),
        got.get(x, y),
        got.get(x, y).map(f32::to_bits),
        path.display()
    );
}

/// Renders `scene` with both engines and demands the same bits (the
/// reference's image is "want", the wavefront's "got") and the same ray
/// counts; returns the reference's result.
pub fn assert_engines_agree(scene: &Scene, opts: &RenderOptions, label: &str) -> RenderResult {
    let a = render(scene, opts, Engine::Recursive);
    let b = render(scene, opts, Engine::Wavefront);
    assert_same_image(&a.image, &b.image, label);
    assert_eq!(a.counts, b.counts, "{label}: ray counts differ");
    a
}
