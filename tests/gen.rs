//! Procedural scene generators: primitive counts, NFF well-formedness (by
//! token counts, WHITTED.md §9), determinism, and the sphereflake against
//! Haines' SPD `balls` files (in `data/spd`).

use std::path::PathBuf;
use wavetrace::tools::gen::{random_spheres, sphereflake, terrain};

/// Primitive counts of an NFF text, checked token by token: every entity has
/// the right number of numeric arguments, every number is finite, and the
/// `v` block has from/at/up/angle/hither/resolution.
#[derive(Debug, Default, PartialEq)]
struct Counts {
    spheres: usize,
    polygons: usize,
    triangles: usize,
    lights: usize,
    materials: usize,
    views: usize,
    backgrounds: usize,
}

fn check_nff(text: &str) -> Counts {
    let toks: Vec<&str> = text.split_whitespace().collect();
    let mut i = 0;
    let mut c = Counts::default();
    let num = |i: usize| -> f64 {
        let t = toks.get(i).unwrap_or_else(|| panic!("missing number at token {i}"));
        let v: f64 = t.parse().unwrap_or_else(|_| panic!("token {i} {t:?} is not a number"));
        assert!(v.is_finite(), "token {i} {t:?} not finite");
        v
    };
    let is_num = |i: usize| toks.get(i).is_some_and(|t| t.parse::<f64>().is_ok());
    while i < toks.len() {
        match toks[i] {
            "b" => {
                (1..=3).for_each(|k| _ = num(i + k));
                c.backgrounds += 1;
                i += 4;
            }
            "v" => {
                i += 1;
                for (kw, n) in [("from", 3), ("at", 3), ("up", 3), ("angle", 1), ("hither", 1), ("resolution", 2)] {
                    assert_eq!(toks[i], kw, "v block: expected {kw}");
                    (1..=n).for_each(|k| _ = num(i + k));
                    i += 1 + n;
                }
                c.views += 1;
            }
            "l" => {
                (1..=3).for_each(|k| _ = num(i + k));
                i += 4;
                if is_num(i) {
                    (0..3).for_each(|k| _ = num(i + k));
                    i += 3;
                }
                c.lights += 1;
            }
            "f" => {
                (1..=8).for_each(|k| _ = num(i + k));
                c.materials += 1;
                i += 9;
            }
            "s" => {
                (1..=4).for_each(|k| _ = num(i + k));
                assert!(num(i + 4) > 0.0, "sphere radius must be positive");
                c.spheres += 1;
                i += 5;
            }
            "p" => {
                let n = num(i + 1);
                assert!(n >= 3.0 && n.fract() == 0.0, "polygon vertex count {n}");
                let n = n as usize;
                (0..3 * n).for_each(|k| _ = num(i + 2 + k));
                c.polygons += 1;
                if n == 3 {
                    c.triangles += 1;
                }
                i += 2 + 3 * n;
            }
            t => panic!("unexpected token {t:?} at {i}"),
        }
    }
    assert_eq!(c.views, 1, "one v block");
    assert!(c.lights >= 1, "at least one light");
    c
}

fn count_lines(text: &str, prefix: &str) -> usize {
    text.lines().filter(|l| l.starts_with(prefix)).count()
}

/// Haines' SPD files, in `data/spd`.
fn spd(name: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/spd").join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn spheres_of(text: &str) -> Vec<[f64; 4]> {
    text.lines()
        .filter(|l| l.starts_with("s "))
        .map(|l| {
            let v: Vec<f64> = l[2..].split_whitespace().map(|t| t.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3]]
        })
        .collect()
}

#[test]
fn sphereflake_has_sum_of_powers_of_nine_spheres() {
    for (level, n) in [(0, 1), (1, 10), (2, 91), (3, 820), (4, 7381)] {
        let text = sphereflake(level);
        let c = check_nff(&text);
        assert_eq!(c.spheres, n, "level {level}");
        assert_eq!(c.polygons, 1, "the ground");
        assert_eq!(c.lights, 3);
    }
}

#[test]
fn sphereflake_matches_the_spd_balls_files() {
    for level in 1..=5 {
        let name = format!("balls_s{level}.nff");
        let spd_text = spd(&name);
        let ours = sphereflake(level);
        assert_eq!(count_lines(&ours, "s "), count_lines(&spd_text, "s "), "{name}: sphere count");
        // The very same text: header, lights, materials, ground, and every
        // sphere in the same order, printed the same way.
        for (k, (a, b)) in ours.lines().zip(spd_text.lines()).enumerate() {
            assert_eq!(a, b, "{name} line {}", k + 1);
        }
        assert_eq!(ours, spd_text, "{name}");
    }
}

#[test]
fn sphereflake_children_touch_their_parent() {
    let s = spheres_of(&sphereflake(2));
    let (root, kids) = (s[0], &s[1..]);
    // The first child of the root and its 9 children, depth first.
    let child = kids[0];
    let d = ((child[0] - root[0]).powi(2) + (child[1] - root[1]).powi(2) + (child[2] - root[2]).powi(2)).sqrt();
    assert!((d - (root[3] + child[3])).abs() < 1e-5);
    assert!((child[3] - root[3] / 3.0).abs() < 1e-6);
    for g in &kids[1..10] {
        let d = ((g[0] - child[0]).powi(2) + (g[1] - child[1]).powi(2) + (g[2] - child[2]).powi(2)).sqrt();
        assert!((d - (child[3] + g[3])).abs() < 1e-5, "grandchild {g:?}");
    }
}

#[test]
fn random_spheres_has_n_spheres_and_the_ground() {
    for n in [0, 1, 2, 10, 99, 1000] {
        let text = random_spheres(n, 7);
        let c = check_nff(&text);
        assert_eq!(c.spheres, n as usize, "n = {n}");
        assert_eq!(c.polygons, 1, "the ground quad");
        assert_eq!(c.lights, 3);
        assert_eq!(c.materials, n as usize + 1);
    }
}

#[test]
fn random_spheres_do_not_overlap_and_rest_on_the_ground() {
    let s = spheres_of(&random_spheres(300, 42));
    for (i, a) in s.iter().enumerate() {
        assert!((a[2] - a[3]).abs() < 1e-5, "sphere {i} rests on z = 0");
        for b in &s[i + 1..] {
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!(d >= a[3] + b[3] - 1e-5, "{a:?} overlaps {b:?}");
        }
    }
}

#[test]
fn random_spheres_mixes_materials() {
    let text = random_spheres(500, 3);
    let f: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| l.starts_with("f "))
        .map(|l| l[2..].split_whitespace().map(|t| t.parse().unwrap()).collect())
        .collect();
    let glass = f.iter().filter(|m| m[6] > 0.0).count();
    let mirror = f.iter().filter(|m| m[6] == 0.0 && m[4] > 0.5).count();
    let matte = f.iter().filter(|m| m[4] == 0.0).count();
    assert!(glass > 25 && mirror > 50 && matte > 150, "glass {glass}, mirror {mirror}, matte {matte}");
}

#[test]
fn generators_are_deterministic_and_seeded() {
    assert_eq!(random_spheres(50, 1), random_spheres(50, 1));
    assert_ne!(random_spheres(50, 1), random_spheres(50, 2));
    assert_eq!(terrain(3, 9), terrain(3, 9));
    assert_ne!(terrain(3, 9), terrain(3, 10));
    assert_eq!(sphereflake(2), sphereflake(2));
}

#[test]
fn terrain_has_two_times_four_to_the_level_triangles() {
    for level in 0..=5u32 {
        let text = terrain(level, 1);
        let c = check_nff(&text);
        assert_eq!(c.triangles, 2 * 4usize.pow(level), "level {level}");
        assert_eq!(c.polygons, c.triangles);
        assert_eq!(c.spheres, 4, "the glass spheres");
    }
}

#[test]
fn terrain_glass_spheres_float_above_the_surface() {
    let text = terrain(5, 11);
    let spheres = spheres_of(&text);
    let verts: Vec<[f64; 3]> = text
        .lines()
        .filter(|l| !l.is_empty() && (l.as_bytes()[0].is_ascii_digit() || l.starts_with('-')))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    assert_eq!(verts.len(), 3 * 2 * 4usize.pow(5));
    for s in &spheres {
        for v in &verts {
            let d = ((v[0] - s[0]).powi(2) + (v[1] - s[1]).powi(2) + (v[2] - s[2]).powi(2)).sqrt();
            assert!(d > s[3], "terrain vertex {v:?} inside glass sphere {s:?}");
        }
    }
}

#[test]
fn generated_text_is_ascii_lines_nff_keywords() {
    for text in [sphereflake(1), random_spheres(5, 0), terrain(1, 0)] {
        assert!(text.is_ascii());
        assert!(text.ends_with('\n'));
        assert!(text.starts_with("b "));
        assert!(!text.contains("NaN") && !text.contains("inf"));
    }
}

#[test]
fn generated_scenes_load_with_the_nff_loader() {
    use std::path::Path;
    use wavetrace::geometry::Kind;
    let cases = [
        ("sphereflake(3)", sphereflake(3), 820, 0, 1, 3),
        ("random_spheres(200)", random_spheres(200, 5), 200, 0, 1, 3),
        ("random_spheres(0)", random_spheres(0, 5), 0, 0, 1, 3),
        ("terrain(4)", terrain(4, 5), 4, 2 * 4usize.pow(4), 0, 1),
    ];
    for (name, text, spheres, triangles, quads, lights) in cases {
        let scene = wavetrace::scene::nff::parse(&text, Path::new(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let counts = scene.counts();
        let n = |k: Kind| counts.get(&k).copied().unwrap_or(0);
        assert_eq!(n(Kind::Sphere), spheres, "{name}: spheres");
        assert_eq!(n(Kind::Triangle), triangles, "{name}: triangles");
        assert_eq!(n(Kind::Polygon), quads, "{name}: ground quad");
        assert_eq!(scene.prims.len(), spheres + triangles + quads, "{name}: nothing else");
        assert_eq!(scene.lights.len(), lights, "{name}: lights");
        assert_eq!((scene.width, scene.height), (512, 512), "{name}: resolution");
    }
}
