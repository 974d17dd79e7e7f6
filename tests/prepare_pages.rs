//! Preparing a worker (`wavefront::prepare_worker`) writes its queues'
//! room once, so that a first tile does not fault their pages in inside
//! the frame. Its own binary: resident memory is the whole process's.

use wavetrace::render::RenderOptions;
use wavetrace::scene::Scene;
use wavetrace::wavefront::prepare_worker;

/// Resident bytes of this process (Linux: `/proc/self/statm`, in pages).
#[cfg(target_os = "linux")]
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("statm");
    let pages: u64 = statm.split_whitespace().nth(1).and_then(|v| v.parse().ok()).expect("resident pages");
    pages * 4096
}

/// Preparing writes the queues' room once (so that a first tile does not
/// fault their pages in inside the frame): the process's resident memory
/// grows by at least a quarter of what a worker reserves. (It writes the
/// working ray queues, hits, shadow queues, reorder buffers and film,
/// about half of the reservation at these bounds; the queues of the
/// deeper levels, reserved too, fill as a frame goes. Measured on a
/// machine whose transparent huge pages are `madvise` only: 49% with the
/// writes, 12% without them, where a bound of half failed.)
#[cfg(target_os = "linux")]
#[test]
fn preparing_maps_the_queues_pages() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/spd/balls_s1.nff");
    let scene = Scene::load(&path).expect("balls_s1 loads");
    // The default wave capacity and tile: several MiB of queues per worker.
    let opts = RenderOptions { threads: 1, ..RenderOptions::at_size(513, 513) };
    let bytes = wavetrace::wavefront::QueueBounds::new(&opts, scene.lights.len()).worker_bytes();
    assert!(bytes > 2 << 20, "a worker reserves {bytes} bytes");
    // A thread of its own: its workspace is new.
    std::thread::spawn(move || {
        let before = resident_bytes();
        prepare_worker(&scene, &opts);
        let grown = resident_bytes().saturating_sub(before);
        assert!(grown >= bytes / 4, "preparing {bytes} bytes of queues made {grown} bytes resident");
    })
    .join()
    .expect("the preparing thread");
}
