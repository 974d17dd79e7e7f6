//! Property tests of the scene parsers (NFF and TOML): whatever the text,
//! loading returns `Ok` or an `Err` — never a panic — and an error's line
//! names a line of the file that holds a token.
//!
//! The fuzz targets in `fuzz/` explore the same ground without a budget;
//! these run on every `cargo test` (256 cases each, a few seconds).

use proptest::prelude::*;
use std::path::Path;
use wavetrace::scene::{format, nff, SceneError};

fn config() -> ProptestConfig {
    ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() }
}

/// Lines of `text` as its parser counts them (1-based, split at `\n`).
fn line_count(text: &str) -> usize {
    text.bytes().filter(|&b| b == b'\n').count() + 1
}

/// `line` (1-based) of `text`, with its `#` comment removed, holds a token.
fn nff_line_has_token(text: &str, line: usize) -> bool {
    text.split('\n').nth(line - 1).map(|l| l.split('#').next().unwrap_or("").trim().is_empty()) == Some(false)
}

/// An error's line, when it has one, lies within the file.
fn line_in_file(e: &SceneError, text: &str) -> Result<(), TestCaseError> {
    if let Some(l) = e.line {
        prop_assert!((1..=line_count(text)).contains(&l), "error line {} outside 1..={}: {}", l, line_count(text), e);
    }
    Ok(())
}

/* ---------- arbitrary text ---------- */

proptest! {
    #![proptest_config(config())]

    #[test]
    fn nff_arbitrary_text_never_panics(text in any::<String>()) {
        if let Err(e) = nff::parse(&text, Path::new("prop.nff")) {
            line_in_file(&e, &text)?;
        }
    }

    #[test]
    fn nff_arbitrary_bytes_lossy_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = nff::parse(&text, Path::new("prop.nff")) {
            line_in_file(&e, &text)?;
        }
    }

    #[test]
    fn toml_arbitrary_text_never_panics(text in any::<String>()) {
        if let Err(e) = format::parse(&text, Path::new("prop.toml")) {
            line_in_file(&e, &text)?;
        }
    }

    #[test]
    fn toml_arbitrary_bytes_lossy_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = format::parse(&text, Path::new("prop.toml")) {
            line_in_file(&e, &text)?;
        }
    }
}

/* ---------- NFF token soups ---------- */

const NFF_WORDS: &[&str] =
    &["v", "b", "l", "f", "s", "p", "pp", "c", "from", "at", "up", "angle", "hither", "resolution"];

/// A number as NFF files write them, and some that they should not.
fn nff_number() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (0u32..20).prop_map(|n| n.to_string()),
        4 => (-10.0f32..10.0).prop_map(|x| format!("{x}")),
        1 => Just("0".to_string()),
        1 => Just("-0".to_string()),
        1 => Just("1e40".to_string()),
        1 => Just("-1e38".to_string()),
        1 => Just("1e-45".to_string()),
        1 => Just("nan".to_string()),
        1 => Just("inf".to_string()),
        1 => Just("4294967296".to_string()),
        1 => Just("18446744073709551616".to_string()),
        1 => Just("1000000000".to_string()),
        1 => Just("+3".to_string()),
        1 => Just(".5".to_string()),
        1 => Just("1.5e3".to_string()),
        1 => any::<f32>().prop_map(|x| format!("{x:e}")),
    ]
}

fn nff_token() -> impl Strategy<Value = String> {
    prop_oneof![
        5 => proptest::sample::select(NFF_WORDS).prop_map(str::to_string),
        8 => nff_number(),
        1 => Just("#".to_string()),
        1 => Just("# comment v s 1 2".to_string()),
        1 => "[a-z]{1,3}",
        1 => Just("é".to_string()),
    ]
}

fn separator() -> impl Strategy<Value = &'static str> {
    proptest::sample::select(&[" ", " ", " ", "\n", "\n", "\t", "\r\n", "  \n\n", "\u{b}"][..])
}

const VIEW: &str = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 45\nhither 0.01\nresolution 8 8\n";

/// A token soup, after a valid camera half of the time (so that more of it is
/// read past the camera).
fn nff_soup() -> impl Strategy<Value = String> {
    (any::<bool>(), proptest::collection::vec((nff_token(), separator()), 0..80)).prop_map(|(view, toks)| {
        let mut s = if view { VIEW.to_string() } else { String::new() };
        for (t, sep) in toks {
            s.push_str(&t);
            s.push_str(sep);
        }
        s
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn nff_token_soup_errors_name_a_line(text in nff_soup()) {
        match nff::parse(&text, Path::new("soup.nff")) {
            Ok(scene) => {
                prop_assert!(scene.width >= 1 && scene.height >= 1);
            }
            Err(e) => {
                // The one error that belongs to no line.
                if e.line.is_none() {
                    prop_assert!(e.message.contains("camera"), "no line: {}", e);
                } else {
                    line_in_file(&e, &text)?;
                    let l = e.line.unwrap();
                    prop_assert!(nff_line_has_token(&text, l), "line {} holds no token: {}", l, e);
                }
                prop_assert!(e.to_string().starts_with("soup.nff"));
                prop_assert!(!e.message.contains('\n'), "multi-line message: {:?}", e.message);
            }
        }
    }
}

/* ---------- TOML with random keys and values ---------- */

const TOML_KEYS: &[&str] = &[
    "ambient",
    "from",
    "at",
    "up",
    "fov",
    "width",
    "height",
    "position",
    "color",
    "intensity",
    "falloff",
    "preset",
    "ior",
    "sigma",
    "fresnel",
    "kd",
    "ks",
    "kr",
    "kt",
    "shininess",
    "glossy",
    "checker",
    "type",
    "center",
    "radius",
    "material",
    "normal",
    "point",
    "offset",
    "vertices",
    "normals",
    "base",
    "apex",
    "base_radius",
    "apex_radius",
    "file",
    "translate",
    "rotate",
    "scale",
    "smooth",
    "envmap",
    "rotation",
    "zenith",
    "horizon",
    "ground",
    "sun_dir",
    "sun_radiance",
    "sun_radius_deg",
    "a",
    "b",
    "bogus",
];

const TOML_HEADERS: &[&str] = &[
    "[camera]",
    "[[light]]",
    "[materials.m]",
    "[materials.red]",
    "[[object]]",
    "[background]",
    "[background.sky]",
    "[camera.x]",
    "[[materials]]",
    "[other]",
];

const TOML_STRINGS: &[&str] = &[
    "sphere",
    "plane",
    "triangle",
    "polygon",
    "cone",
    "cylinder",
    "mesh",
    "diffuse",
    "mirror",
    "half_mirror",
    "glossy",
    "glass",
    "schlick",
    "exact",
    "inverse_square",
    "none",
    "y",
    "z",
    "m",
    "red",
    "",
    "x.obj",
    "missing/none.exr",
    "é",
];

fn toml_number() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (-3i64..70000).prop_map(|n| n.to_string()),
        3 => (-10.0f64..10.0).prop_map(|x| format!("{x:?}")),
        1 => Just("0".to_string()),
        1 => Just("-0.0".to_string()),
        1 => Just("nan".to_string()),
        1 => Just("inf".to_string()),
        1 => Just("-inf".to_string()),
        1 => Just("1e39".to_string()),
        1 => Just("1e-46".to_string()),
        1 => Just("9223372036854775807".to_string()),
        1 => Just("-9223372036854775808".to_string()),
        1 => Just("4294967297".to_string()),
        1 => any::<f64>().prop_map(|x| format!("{x:?}")),
    ]
}

fn toml_value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        4 => toml_number(),
        2 => proptest::sample::select(TOML_STRINGS).prop_map(|s| format!("{s:?}")),
        1 => any::<bool>().prop_map(|b| b.to_string()),
    ];
    leaf.prop_recursive(3, 24, 5, |inner| {
        prop_oneof![
            3 => proptest::collection::vec(inner.clone(), 0..5)
                .prop_map(|v| format!("[{}]", v.join(", "))),
            1 => proptest::collection::vec(
                (proptest::sample::select(TOML_KEYS), inner), 0..4)
                .prop_map(|kv| {
                    let body: Vec<String> = kv.iter().map(|(k, v)| format!("{k} = {v}")).collect();
                    format!("{{ {} }}", body.join(", "))
                }),
        ]
    })
}

/// One line of a TOML document: a header, a `key = value`, or noise.
fn toml_line() -> impl Strategy<Value = String> {
    prop_oneof![
        2 => proptest::sample::select(TOML_HEADERS).prop_map(str::to_string),
        8 => (proptest::sample::select(TOML_KEYS), toml_value())
            .prop_map(|(k, v)| format!("{k} = {v}")),
        1 => Just(String::new()),
        1 => Just("# comment".to_string()),
        1 => "[a-z =\\[\\]\"0-9.,]{0,12}",
    ]
}

const TOML_BASE: &str = "[camera]\nfrom = [0, 0, 5]\nat = [0, 0, 0]\nfov = 40\nwidth = 8\nheight = 8\n";

fn toml_doc() -> impl Strategy<Value = String> {
    (any::<bool>(), proptest::collection::vec(toml_line(), 0..30)).prop_map(|(base, lines)| {
        let mut s = if base { TOML_BASE.to_string() } else { String::new() };
        for l in lines {
            s.push_str(&l);
            s.push('\n');
        }
        s
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn toml_random_keys_and_values_never_panic(text in toml_doc()) {
        match format::parse(&text, Path::new("prop.toml")) {
            Ok(scene) => {
                prop_assert!(scene.width >= 1 && scene.height >= 1);
            }
            Err(e) => {
                line_in_file(&e, &text)?;
                prop_assert!(e.to_string().starts_with("prop.toml"));
            }
        }
    }
}
