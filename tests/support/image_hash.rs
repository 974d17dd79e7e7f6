//! Shared by tests/golden.rs and tests/gallery.rs: the platform an image
//! hash holds for, and the hash itself.

use wavetrace::frame::film::Image;

/// The platform the hashes hold for: target, C library (std's `powf` and
/// `exp` come from it) and the instruction set the lanes are built for.
pub fn platform() -> String {
    // SAFETY: gnu_get_libc_version returns a static NUL-terminated string.
    let libc = unsafe { std::ffi::CStr::from_ptr(libc::gnu_get_libc_version()) }.to_string_lossy().into_owned();
    format!(
        "{}-{} glibc-{libc} avx2={} fma={}",
        std::env::consts::ARCH,
        std::env::consts::OS,
        cfg!(target_feature = "avx2"),
        cfg!(target_feature = "fma")
    )
}

/// FNV-1a 64 of every channel's bits, rows top first, little endian.
pub fn image_hash(img: &Image) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for p in &img.pixels {
        for c in p {
            for b in c.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x100_0000_01b3);
            }
        }
    }
    h
}
