//! Output (WHITTED.md §8): the 8-bit conversion, bit-exact HDR round trips,
//! and writes that fail cleanly: an error naming the file, no partial file,
//! an existing file left intact.
//!
//! Tests run as root in some environments, where directory permissions do
//! not stop writes; the permission tests then skip themselves (and say so),
//! and the "existing file survives a failed write" property is also checked
//! with failures that bite root: a directory squatting on the temporary
//! file's name, and an encoding error.

use std::fs;
use std::path::{Path, PathBuf};
use wavetrace::frame::film::Image;
use wavetrace::io::*;

fn opts() -> PngOptions {
    PngOptions::default()
}

fn with(exposure: f32, tonemap: ToneMap) -> PngOptions {
    PngOptions { exposure, tonemap }
}

/// Names in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

fn test_image() -> Image {
    let mut img = Image::new(3, 2);
    img.pixels = vec![
        [0.0, -0.0, 1.0],
        [f32::from_bits(1), -f32::from_bits(1), f32::MIN_POSITIVE],
        [1.0 / 3.0, 1e-30, -1e-38],
        [f32::MAX, -f32::MAX, 0.5],
        [123456.79, 1e-7, 7.0],
        [f32::INFINITY, f32::NEG_INFINITY, f32::from_bits(0x7fc0_1234)],
    ];
    img
}

/// Are we allowed to create files in a directory without write permission
/// (root, CAP_DAC_OVERRIDE)? Then permission tests cannot fail a write.
#[cfg(unix)]
fn permissions_do_not_bite(dir: &Path) -> bool {
    fs::write(dir.join("probe"), b"x").is_ok()
}

// --- the 8-bit conversion ---------------------------------------------------

#[test]
fn srgb8_known_values() {
    let o = opts();
    assert_eq!(to_srgb8(0.0, &o), 0);
    assert_eq!(to_srgb8(1.0, &o), 255);
    assert_eq!(to_srgb8(0.5, &o), 188);
    assert_eq!(to_srgb8(0.0031308, &o), 10); // 255 · 0.04045 = 10.3
    assert_eq!(to_srgb8(0.001, &o), 3); // linear segment: 255 · 12.92e-3 = 3.29
}

/// The table-driven `srgb8_of_unit` is the formula, bit for bit: on a
/// sample of every 97th f32 in [0, 1], and at each step of the output, on
/// the exact f32 where it steps and the one below it (found by bisection
/// with the formula alone).
#[test]
fn srgb8_table_equals_the_formula() {
    let one = 1.0f32.to_bits();
    let (mut prev_bits, mut prev_q) = (0u32, srgb8_of_unit_by_formula(0.0));
    let mut steps = 0;
    for b in (0..=one).step_by(97).chain([one]) {
        let x = f32::from_bits(b);
        let q = srgb8_of_unit_by_formula(x);
        assert_eq!(srgb8_of_unit(x), q, "x = {x:e}");
        if q != prev_q {
            // the step lies in (prev_bits, b]: find its first value
            let (mut lo, mut hi) = (prev_bits, b);
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if srgb8_of_unit_by_formula(f32::from_bits(mid)) == prev_q {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            for c in [lo, hi] {
                let x = f32::from_bits(c);
                assert_eq!(srgb8_of_unit(x), srgb8_of_unit_by_formula(x), "at a step, x = {x:e}");
            }
            steps += 1;
        }
        (prev_bits, prev_q) = (b, q);
    }
    assert_eq!(steps, 255, "every output value 0..=255 is reached");
}

#[test]
fn srgb8_out_of_range_and_non_finite_values_clamp() {
    let o = opts();
    assert_eq!(to_srgb8(-1.0, &o), 0);
    assert_eq!(to_srgb8(-0.0, &o), 0);
    assert_eq!(to_srgb8(7.5, &o), 255);
    assert_eq!(to_srgb8(f32::INFINITY, &o), 255);
    assert_eq!(to_srgb8(f32::NEG_INFINITY, &o), 0);
    assert_eq!(to_srgb8(f32::NAN, &o), 0);
    for t in [ToneMap::Reinhard, ToneMap::Aces] {
        assert_eq!(to_srgb8(f32::NAN, &with(1.0, t)), 0);
        assert_eq!(to_srgb8(f32::INFINITY, &with(1.0, t)), 255);
        assert_eq!(to_srgb8(-3.0, &with(1.0, t)), 0);
    }
}

#[test]
fn srgb_encode_matches_the_standard_curve() {
    assert_eq!(srgb_encode(0.0), 0.0);
    assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
    // The two pieces meet at 0.0031308 → 0.04045.
    assert!((srgb_encode(0.0031308) - 0.040450).abs() < 1e-5);
    assert!((srgb_encode(0.0031309) - 0.040451).abs() < 1e-5);
    assert!((srgb_encode(0.18) - 0.461356).abs() < 1e-5);
    let mut prev = -1.0;
    for i in 0..=1000 {
        let v = srgb_encode(i as f32 / 1000.0);
        assert!(v >= prev, "srgb_encode must be monotone");
        prev = v;
    }
}

#[test]
fn srgb8_exposure_scales_before_encoding() {
    for &l in &[0.01f32, 0.1, 0.2, 0.25, 0.4, 0.5] {
        assert_eq!(to_srgb8(l, &with(2.0, ToneMap::None)), to_srgb8(2.0 * l, &opts()), "L = {l}");
    }
    assert_eq!(to_srgb8(0.25, &with(2.0, ToneMap::None)), 188);
    assert_eq!(to_srgb8(0.6, &with(2.0, ToneMap::None)), 255);
    assert_eq!(to_srgb8(1.0, &with(0.5, ToneMap::None)), 188);
}

#[test]
fn tonemaps_are_monotone_and_in_unit_range() {
    for t in [ToneMap::Reinhard, ToneMap::Aces] {
        let mut prev = 0.0f32;
        let mut x = 1e-6f32;
        while x < 1e7 {
            let y = t.apply(x);
            assert!((0.0..=1.0).contains(&y), "{t:?}({x}) = {y}");
            assert!(y >= prev, "{t:?} not monotone at {x}: {y} < {prev}");
            prev = y;
            x *= 1.05;
        }
        assert_eq!(t.apply(0.0), 0.0);
        assert_eq!(t.apply(f32::INFINITY), 1.0);
        assert_eq!(t.apply(f32::NAN), 0.0);
        assert_eq!(t.apply(-5.0), 0.0);
    }
    assert_eq!(ToneMap::Reinhard.apply(1.0), 0.5);
    assert_eq!(ToneMap::None.apply(3.0), 3.0);
}

#[test]
fn tonemap_is_applied_to_exposed_value_before_clamp() {
    // Reinhard(1) = 0.5 → 188; with exposure 0.5, Reinhard(0.5) = 1/3.
    assert_eq!(to_srgb8(1.0, &with(1.0, ToneMap::Reinhard)), 188);
    let third = (255.0 * srgb_encode(1.0 / 3.0)).round() as u8;
    assert_eq!(to_srgb8(1.0, &with(0.5, ToneMap::Reinhard)), third);
    // Values that would clip without a tone map keep detail with one.
    assert!(to_srgb8(2.0, &with(1.0, ToneMap::Aces)) < to_srgb8(4.0, &with(1.0, ToneMap::Aces)));
    assert!(to_srgb8(2.0, &with(1.0, ToneMap::Reinhard)) < to_srgb8(4.0, &with(1.0, ToneMap::Reinhard)));
}

#[test]
fn png_options_default_is_exposure_one_without_tonemap() {
    assert_eq!(PngOptions::default(), PngOptions { exposure: 1.0, tonemap: ToneMap::None });
}

#[test]
fn tonemap_parses_as_a_clap_value() {
    use clap::ValueEnum;
    assert_eq!(ToneMap::from_str("none", true).unwrap(), ToneMap::None);
    assert_eq!(ToneMap::from_str("reinhard", true).unwrap(), ToneMap::Reinhard);
    assert_eq!(ToneMap::from_str("aces", true).unwrap(), ToneMap::Aces);
    assert!(ToneMap::from_str("filmic", true).is_err());
}

// --- formats ----------------------------------------------------------------

#[test]
fn format_for_uses_the_extension() {
    assert_eq!(format_for(Path::new("a/b.png")).unwrap(), Format::Png);
    assert_eq!(format_for(Path::new("b.PNG")).unwrap(), Format::Png);
    assert_eq!(format_for(Path::new("b.pfm")).unwrap(), Format::Pfm);
    assert_eq!(format_for(Path::new("b.exr")).unwrap(), Format::Exr);
    let e = format_for(Path::new("out/b.jpg")).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("out/b.jpg") && msg.contains(".jpg") && msg.contains(".png"), "{msg}");
    assert!(!msg.contains('\n'));
    assert!(format_for(Path::new("noext")).is_err());
}

// --- PNG --------------------------------------------------------------------

#[test]
fn png_holds_srgb8_values_top_row_first() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.png");
    let mut img = Image::new(2, 2);
    img.pixels = vec![[0.0, 0.5, 1.0], [0.25, 0.75, 2.0], [-1.0, f32::NAN, 0.001], [0.1, 0.2, 0.3]];
    write_image(&img, &path, &opts()).unwrap();
    let png = image::open(&path).unwrap();
    assert_eq!(png.color(), image::ColorType::Rgb8);
    let png = png.to_rgb8();
    assert_eq!((png.width(), png.height()), (2, 2));
    for y in 0..2 {
        for x in 0..2 {
            let want = img.get(x, y).map(|c| to_srgb8(c, &opts()));
            assert_eq!(png.get_pixel(x, y).0, want, "pixel ({x}, {y})");
        }
    }
    assert_eq!(png.get_pixel(0, 0).0, [0, 188, 255]);
    assert_eq!(listing(dir.path()), vec!["x.png"]);
}

#[test]
fn png_uses_exposure_and_tonemap() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.png");
    let mut img = Image::new(1, 1);
    img.pixels = vec![[0.5, 1.0, 4.0]];
    let o = with(2.0, ToneMap::Reinhard);
    write_image(&img, &path, &o).unwrap();
    let png = image::open(&path).unwrap().to_rgb8();
    assert_eq!(png.get_pixel(0, 0).0, [188, to_srgb8(1.0, &o), to_srgb8(4.0, &o)]);
}

// --- PFM --------------------------------------------------------------------

#[test]
fn pfm_round_trip_is_bit_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.pfm");
    let img = test_image();
    write_image(&img, &path, &opts()).unwrap();
    let back = read_pfm(&path).unwrap();
    assert!(back.bits_equal(&img), "PFM round trip changed bits: {:?}", img.diff_pixels(&back));
    // Negative zero and the smallest subnormal survive.
    assert_eq!(back.get(0, 0)[1].to_bits(), (-0.0f32).to_bits());
    assert_eq!(back.get(1, 0)[0].to_bits(), 1);
    assert_eq!(back.get(1, 0)[1].to_bits(), 0x8000_0001);
    let via_read_image = read_image(&path).unwrap();
    assert!(via_read_image.bits_equal(&img));
}

#[test]
fn pfm_layout_is_little_endian_bottom_row_first() {
    let mut img = Image::new(2, 2);
    img.pixels = vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0], [10.0, 11.0, 12.0]];
    let bytes = encode_pfm(&img);
    let header = b"PF\n2 2\n-1.0\n";
    assert_eq!(&bytes[..header.len()], header);
    assert_eq!(bytes.len(), header.len() + 4 * 3 * 4);
    let floats: Vec<f32> =
        bytes[header.len()..].chunks(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    // Bottom row (7..12) first, then the top row (1..6).
    assert_eq!(floats, vec![7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
}

#[test]
fn read_pfm_accepts_big_endian_grey() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.pfm");
    let mut bytes = b"Pf\n2 1\n1.0\n".to_vec();
    bytes.extend_from_slice(&0.25f32.to_be_bytes());
    bytes.extend_from_slice(&(-2.0f32).to_be_bytes());
    fs::write(&path, bytes).unwrap();
    let img = read_pfm(&path).unwrap();
    assert_eq!((img.width, img.height), (2, 1));
    assert_eq!(img.pixels, vec![[0.25; 3], [-2.0; 3]]);
}

#[test]
fn read_pfm_rejects_truncated_files_with_the_file_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.pfm");
    let mut bytes = encode_pfm(&test_image());
    bytes.truncate(bytes.len() - 5);
    fs::write(&path, bytes).unwrap();
    let msg = read_pfm(&path).unwrap_err().to_string();
    assert!(msg.contains("short.pfm") && msg.contains("truncated"), "{msg}");
    let msg = read_pfm(&dir.path().join("missing.pfm")).unwrap_err().to_string();
    assert!(msg.contains("missing.pfm"), "{msg}");
}

// --- EXR --------------------------------------------------------------------

#[test]
fn exr_round_trip_is_bit_exact() {
    use exr::prelude::traits::*;
    use exr::prelude::{RgbChannels, Vec2};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.exr");
    let img = test_image();
    write_image(&img, &path, &opts()).unwrap();

    // Read back with the exr crate directly.
    let w = img.width as usize;
    let read = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |res: Vec2<usize>, _: &RgbChannels| vec![[0f32; 3]; res.width() * res.height()],
            move |px: &mut Vec<[f32; 3]>, pos: Vec2<usize>, (r, g, b): (f32, f32, f32)| {
                px[pos.y() * w + pos.x()] = [r, g, b]
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(&path)
        .unwrap();
    assert_eq!(read.layer_data.size, Vec2(3, 2));
    let mut back = Image::new(3, 2);
    back.pixels = read.layer_data.channel_data.pixels.clone();
    assert!(back.bits_equal(&img), "EXR round trip changed bits: {:?}", img.diff_pixels(&back));

    // And through our own reader.
    assert!(read_exr(&path).unwrap().bits_equal(&img));
    assert!(read_image(&path).unwrap().bits_equal(&img));
}

#[test]
fn exr_channels_are_32_bit_float() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("f.exr");
    write_image(&test_image(), &path, &opts()).unwrap();
    let meta = exr::meta::MetaData::read_from_file(&path, false).unwrap();
    let header = &meta.headers[0];
    let names: Vec<String> = header.channels.list.iter().map(|c| c.name.to_string()).collect();
    assert_eq!(names, vec!["B", "G", "R"]); // stored in alphabetical order
    for c in &header.channels.list {
        assert_eq!(c.sample_type, exr::meta::attribute::SampleType::F32);
    }
}

// --- failures ---------------------------------------------------------------

#[test]
fn missing_directory_errors_clearly_and_creates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nope").join("x.png");
    for e in [check_writable(&path).unwrap_err(), write_image(&Image::new(1, 1), &path, &opts()).unwrap_err()] {
        let msg = e.to_string();
        assert!(msg.contains("x.png") && msg.contains("does not exist") && msg.contains("mkdir"), "{msg}");
        assert!(matches!(e, OutputError::NoDirectory { .. }), "{e:?}");
        assert!(!msg.contains('\n'));
        assert_eq!(e.path(), path);
    }
    assert!(listing(dir.path()).is_empty());
}

#[test]
fn a_file_in_place_of_the_directory_errors() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("file"), b"x").unwrap();
    let path = dir.path().join("file").join("x.pfm");
    let e = write_image(&Image::new(1, 1), &path, &opts()).unwrap_err();
    assert!(matches!(e, OutputError::NotADirectory { .. }), "{e:?}");
    assert!(e.to_string().contains("is not a directory"), "{e}");
    assert!(check_writable(&path).is_err());
    assert_eq!(listing(dir.path()), vec!["file"]);
}

#[test]
fn a_directory_as_the_target_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.png");
    fs::create_dir(&path).unwrap();
    let e = write_image(&Image::new(1, 1), &path, &opts()).unwrap_err();
    assert!(matches!(e, OutputError::IsDirectory { .. }), "{e:?}");
    assert!(check_writable(&path).is_err());
}

#[test]
fn check_writable_accepts_a_writable_directory_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    check_writable(&dir.path().join("new.png")).unwrap();
    assert!(listing(dir.path()).is_empty());
    fs::write(dir.path().join("old.exr"), b"keep").unwrap();
    check_writable(&dir.path().join("old.exr")).unwrap();
    assert_eq!(fs::read(dir.path().join("old.exr")).unwrap(), b"keep");
    assert_eq!(listing(dir.path()), vec!["old.exr"]);
    assert_eq!(check_output(&dir.path().join("a.pfm")).unwrap(), Format::Pfm);
    assert!(check_output(&dir.path().join("a.tga")).is_err());
}

#[cfg(unix)]
#[test]
fn read_only_directory_errors_and_leaves_no_file() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let ro = dir.path().join("ro");
    fs::create_dir(&ro).unwrap();
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
    if permissions_do_not_bite(&ro) {
        eprintln!("skipped: running with permission override (root); see the other failure tests");
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
        return;
    }
    let path = ro.join("x.png");
    let e = check_writable(&path).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("x.png") && msg.contains("Permission denied"), "{msg}");
    let e = write_image(&Image::new(1, 1), &path, &opts()).unwrap_err();
    assert!(e.to_string().contains("x.png"), "{e}");
    assert!(listing(&ro).is_empty());
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
}

#[cfg(unix)]
#[test]
fn existing_file_survives_a_write_into_a_directory_made_read_only() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("sub");
    fs::create_dir(&sub).unwrap();
    let path = sub.join("x.pfm");
    fs::write(&path, b"previous").unwrap();
    fs::set_permissions(&sub, fs::Permissions::from_mode(0o555)).unwrap();
    if permissions_do_not_bite(&sub) {
        eprintln!("skipped: running with permission override (root); see existing_file_survives_*");
        fs::set_permissions(&sub, fs::Permissions::from_mode(0o755)).unwrap();
        return;
    }
    assert!(write_image(&test_image(), &path, &opts()).is_err());
    fs::set_permissions(&sub, fs::Permissions::from_mode(0o755)).unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"previous");
    assert_eq!(listing(&sub), vec!["x.pfm"]);
}

#[test]
fn existing_file_survives_when_the_temporary_file_cannot_be_created() {
    // Works as root too: a directory (with content) squats on the temporary
    // name, so the write fails after the target has been checked.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.exr");
    fs::write(&path, b"previous").unwrap();
    let temp = temp_path_for(&path);
    assert_eq!(temp.parent().unwrap(), dir.path());
    let tname = temp.file_name().unwrap().to_string_lossy().into_owned();
    assert!(tname.starts_with(".x.exr.") && tname.ends_with(".tmp"), "{tname}");
    fs::create_dir(&temp).unwrap();
    fs::write(temp.join("inner"), b"").unwrap();
    let e = write_image(&test_image(), &path, &opts()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("x.exr") && !msg.contains('\n'), "{msg}");
    assert_eq!(fs::read(&path).unwrap(), b"previous");
    fs::remove_dir_all(&temp).unwrap();
    assert_eq!(listing(dir.path()), vec!["x.exr"]);
}

#[test]
fn existing_file_survives_an_encoding_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.png");
    fs::write(&path, b"previous").unwrap();
    let mut bad = Image::new(4, 4);
    bad.pixels.truncate(3); // pixel count does not match the size
    for p in ["x.png", "x.pfm", "x.exr"] {
        let target = dir.path().join(p);
        let e = write_image(&bad, &target, &opts()).unwrap_err();
        assert!(matches!(e, OutputError::Encode { .. }), "{e:?}");
        assert!(e.to_string().contains(p), "{e}");
    }
    let e = write_image(&Image::new(0, 0), &path, &opts()).unwrap_err();
    assert!(e.to_string().contains("empty"), "{e}");
    assert_eq!(fs::read(&path).unwrap(), b"previous");
    assert_eq!(listing(dir.path()), vec!["x.png"]);
}

#[test]
fn overwriting_replaces_the_file_and_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.pfm");
    fs::write(&path, b"previous").unwrap();
    let img = test_image();
    write_image(&img, &path, &opts()).unwrap();
    assert!(read_pfm(&path).unwrap().bits_equal(&img));
    write_image(&img, &path, &opts()).unwrap();
    assert_eq!(listing(dir.path()), vec!["x.pfm"]);
}

#[cfg(unix)]
#[test]
fn overwriting_keeps_the_permission_bits() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.png");
    fs::write(&path, b"previous").unwrap();
    fs::set_permissions(&path, fs::Permissions::from_mode(0o640)).unwrap();
    write_image(&Image::new(1, 1), &path, &opts()).unwrap();
    assert_eq!(fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o640);
}

#[cfg(unix)]
#[test]
fn writing_through_a_symlink_replaces_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real.pfm");
    fs::write(&real, b"previous").unwrap();
    let link = dir.path().join("link.pfm");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    write_image(&test_image(), &link, &opts()).unwrap();
    assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert!(read_pfm(&real).unwrap().bits_equal(&test_image()));
}

#[test]
fn writing_to_dev_full_errors() {
    let full = Path::new("/dev/full");
    if !full.exists() {
        eprintln!("skipped: no /dev/full here");
        return;
    }
    let e = write_bytes_atomic(full, &[0u8; 4096]).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("/dev/full") && msg.contains("No space left"), "{msg}");
    // /dev/full has no image extension: an error either way, never a panic.
    assert!(write_image(&test_image(), full, &opts()).is_err());
}

#[cfg(unix)]
#[test]
fn writing_a_png_through_a_symlink_to_dev_full_errors() {
    let full = Path::new("/dev/full");
    if !full.exists() {
        eprintln!("skipped: no /dev/full here");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("x.png");
    std::os::unix::fs::symlink(full, &link).unwrap();
    check_writable(&link).unwrap(); // the device opens; the write fails
    let e = write_image(&test_image(), &link, &opts()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("x.png") && msg.contains("No space left"), "{msg}");
    assert_eq!(listing(dir.path()), vec!["x.png"]);
}

#[test]
fn error_messages_are_one_line_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let errs: Vec<(OutputError, PathBuf)> = vec![
        (format_for(Path::new("a.bmp")).unwrap_err(), "a.bmp".into()),
        (check_writable(&dir.path().join("m/x.png")).unwrap_err(), dir.path().join("m/x.png")),
        (read_exr(&dir.path().join("none.exr")).unwrap_err(), dir.path().join("none.exr")),
    ];
    for (e, p) in errs {
        let msg = e.to_string();
        assert!(!msg.contains('\n'), "{msg}");
        assert!(msg.starts_with("error "), "{msg}");
        assert!(msg.contains(&p.display().to_string()), "{msg}");
    }
}

// --- heat maps --------------------------------------------------------------

fn px(img: &image::RgbImage, x: u32, y: u32) -> [u8; 3] {
    img.get_pixel(x, y).0
}

fn luma(c: [u8; 3]) -> f32 {
    0.2126 * c[0] as f32 + 0.7152 * c[1] as f32 + 0.0722 * c[2] as f32
}

#[test]
fn viridis_runs_dark_to_light() {
    assert_eq!(viridis(0.0), [0x44, 0x01, 0x54]);
    assert_eq!(viridis(1.0), [0xFD, 0xE7, 0x25]);
    assert_eq!(viridis(-1.0), viridis(0.0));
    assert_eq!(viridis(2.0), viridis(1.0));
    assert_eq!(viridis(f32::NAN), viridis(0.0));
    let mut prev = -1.0;
    for i in 0..=256 {
        let l = luma(viridis(i as f32 / 256.0));
        assert!(l >= prev - 0.5, "lightness must not fall (t = {})", i as f32 / 256.0);
        prev = l;
    }
}

#[test]
fn legend_numbers_are_short() {
    assert_eq!(legend_number(0.0), "0");
    assert_eq!(legend_number(1.0), "1");
    assert_eq!(legend_number(0.5), "0.5");
    assert_eq!(legend_number(12.5), "12.5");
    assert_eq!(legend_number(-3.25), "-3.25");
    assert_eq!(legend_number(1234.0), "1234");
    assert_eq!(legend_number(1.5e-5), "1.5e-5");
    assert_eq!(legend_number(2.0e6), "2e6");
    for v in [0.0f32, 1.0, 0.123456, 99999.0, 1e-9, -7e12] {
        assert!(legend_number(v).len() <= 10, "{v} → {}", legend_number(v));
    }
}

#[test]
fn heatmap_maps_min_to_dark_and_max_to_light_with_a_legend() {
    let (w, h) = (64u32, 16u32);
    let values: Vec<f32> = (0..w * h).map(|i| (i % w) as f32).collect();
    let img = heatmap_image(&values, w, h, "depth");
    let lay = heatmap_layout(w, h);
    assert_eq!(img.dimensions(), (lay.width, lay.height));
    assert!(img.width() >= w && img.height() > h);
    assert_eq!(px(&img, lay.map_x, 0), viridis(0.0));
    assert_eq!(px(&img, lay.map_x + w - 1, h - 1), viridis(1.0));
    // The colour bar runs from the low end to the high end.
    let (bx, by, bw, bh) = lay.bar;
    assert_eq!(px(&img, bx, by + bh / 2), viridis(0.0));
    assert_eq!(px(&img, bx + bw - 1, by + bh / 2), viridis(1.0));
    // Text: white (anti-aliased: light grey or white) pixels in the label
    // row, on both sides (min and max); nothing else there is light grey.
    let light = |c: [u8; 3]| c.iter().all(|&v| v > 160);
    let white =
        |x0: u32, x1: u32| (lay.text_y..lay.text_y + lay.text_px).any(|y| (x0..x1).any(|x| light(px(&img, x, y))));
    assert!(white(0, img.width() / 4), "no min label");
    assert!(white(3 * img.width() / 4, img.width()), "no max label");
    // A wide map has room for the label between them; a narrow one does not.
    let wide = heatmap_image(&vec![0.0; 500 * 4], 500, 4, "rays per pixel");
    let lay = heatmap_layout(500, 4);
    let middle = |img: &image::RgbImage| {
        (lay.text_y..lay.text_y + lay.text_px).any(|y| (200..300).any(|x| light(px(img, x, y))))
    };
    assert!(middle(&wide), "no label");
    assert!(!middle(&heatmap_image(&vec![0.0; 500 * 4], 500, 4, "")), "text where no label was asked for");
}

#[test]
fn heatmap_marks_non_finite_values_and_ignores_them_for_the_range() {
    let values = vec![1.0, f32::NAN, 3.0, f32::INFINITY];
    let img = heatmap_image(&values, 2, 2, "x");
    let x0 = heatmap_layout(2, 2).map_x;
    assert_eq!(px(&img, x0, 0), viridis(0.0));
    assert_eq!(px(&img, x0 + 1, 0), HEATMAP_NONFINITE);
    assert_eq!(px(&img, x0, 1), viridis(1.0));
    assert_eq!(px(&img, x0 + 1, 1), HEATMAP_NONFINITE);
    // A constant map is drawn at mid-scale.
    let flat = heatmap_image(&[5.0; 4], 2, 2, "");
    assert_eq!(px(&flat, x0, 0), viridis(0.5));
}

#[test]
fn write_heatmap_writes_a_png_of_the_layout_size() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("heat.png");
    let (w, h) = (500u32, 40u32);
    let values: Vec<f32> = (0..w * h).map(|i| ((i % w) as f32 * 0.01).sin()).collect();
    write_heatmap(&values, w, h, &path, "rays per pixel (bvh: 7%)").unwrap();
    let png = image::open(&path).unwrap().to_rgb8();
    let lay = heatmap_layout(w, h);
    assert_eq!((png.width(), png.height()), (lay.width, lay.height));
    assert_eq!(png.into_raw(), heatmap_image(&values, w, h, "rays per pixel (bvh: 7%)").into_raw());
    assert_eq!(listing(dir.path()), vec!["heat.png"]);
}

#[test]
fn write_heatmap_rejects_a_size_mismatch() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("heat.png");
    let e = write_heatmap(&[1.0; 5], 2, 2, &path, "x").unwrap_err();
    assert!(e.to_string().contains("heat.png") && e.to_string().contains("5 values"), "{e}");
    assert!(write_heatmap(&[], 0, 0, &path, "x").is_err());
    assert!(listing(dir.path()).is_empty());
}
