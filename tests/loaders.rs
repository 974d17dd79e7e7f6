//! The scene loaders: NFF (every SPD file, Haines' mapping), the TOML format
//! (every object, material and background), OBJ/MTL meshes, and a broken
//! file per kind of mistake, each refused with the file, the right line and
//! the problem.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use wavetrace::geometry::{Kind, Shape};
use wavetrace::math::optics::FresnelModel;
use wavetrace::math::vec::{Vec3, V3};
use wavetrace::scene::obj::{self, MeshMaterial, MeshTransform};
use wavetrace::scene::{format, nff, Background, Falloff, Material, Scene, SceneBuilder, UpAxis};

use common::data;

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    V3::new(x, y, z)
}

fn broken(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/broken").join(name)
}

fn counts(s: &Scene) -> BTreeMap<Kind, usize> {
    s.counts()
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a.x - b.x).abs() < 1e-5 && (a.y - b.y).abs() < 1e-5 && (a.z - b.z).abs() < 1e-5
}

const VIEW: &str = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 45\nhither 0.01\nresolution 64 48\n";

fn nff_str(body: &str) -> Scene {
    nff::parse(&format!("{VIEW}{body}"), Path::new("test.nff")).unwrap_or_else(|e| panic!("{e}"))
}

/* ---------- broken files ---------- */

/// Every broken scene: its file, the line the error must name (`None`: the
/// problem belongs to no line), and a fragment of the message.
const BROKEN: &[(&str, Option<usize>, &str)] = &[
    /* NFF */
    ("truncated_sphere.nff", Some(9), "'s' needs 4 numbers"),
    ("truncated_polygon_eof.nff", Some(10), "unexpected end of file in 'p'"),
    ("not_a_number.nff", Some(9), "expected a number in 's', found 'abc'"),
    ("nan_value.nff", Some(8), "NaN or infinite value"),
    ("infinite_value.nff", Some(10), "NaN or infinite value '1e40'"),
    ("unknown_entity.nff", Some(10), "unknown entity 'q'"),
    ("polygon_two_vertices.nff", Some(8), "polygon needs at least 3 vertices"),
    ("pp_two_vertices.nff", Some(8), "polygon needs at least 3 vertices"),
    ("negative_radius.nff", Some(9), "sphere radius must be positive"),
    ("zero_radius.nff", Some(8), "sphere radius must be positive"),
    ("zero_resolution.nff", Some(7), "resolution must be at least 2"),
    ("resolution_one.nff", Some(7), "resolution must be at least 2"),
    ("resolution_fraction.nff", Some(7), "whole non-negative number, found '64.5'"),
    ("cone_degenerate.nff", Some(8), "degenerate cone (base equals apex)"),
    ("cone_negative_radius.nff", Some(8), "cone radii must be non-negative"),
    ("cone_both_radii_zero.nff", Some(8), "cone radii are both zero"),
    ("no_view.nff", None, "no 'v' camera block"),
    ("view_lacks_resolution.nff", Some(2), "'v' camera block lacks 'resolution'"),
    ("two_views.nff", Some(8), "a second 'v' camera block"),
    ("f_too_short.nff", Some(8), "'f' needs 8 numbers"),
    ("f_glass_zero_ior.nff", Some(8), "index of refraction must be positive"),
    ("huge_vertex_count.nff", Some(11), "unexpected end of file in 'p'"),
    ("light_colour_short.nff", Some(8), "'l' needs 3 numbers (or 6, with a colour)"),
    ("extra_number.nff", Some(8), "unexpected number '5'"),
    ("angle_zero.nff", Some(5), "angle must be between 0 and 180"),
    ("up_parallel.nff", Some(1), "parallel to the view direction"),
    ("comment_eats_radius.nff", Some(8), "'s' needs 4 numbers"),
    ("negative_light_colour.nff", Some(8), "light colour must be non-negative"),
    ("keyword_outside_view.nff", Some(9), "'angle' outside a 'v' camera block"),
    /* TOML */
    ("unknown_key.toml", Some(4), "unknown field `fvo`"),
    ("unknown_material.toml", Some(16), "unknown material 'gold'"),
    ("bad_syntax.toml", Some(15), "invalid string"),
    ("missing_mesh.toml", Some(14), "no_such_mesh.obj: mesh file not found"),
    ("envmap_not_an_image.toml", Some(19), "cannot read environment map"),
    ("negative_radius.toml", Some(15), "sphere radius must be positive"),
    ("nan_center.toml", Some(14), "NaN or infinite value in 'center'"),
    ("fov_180.toml", Some(4), "'fov' must be between 0 and 180"),
    ("width_zero.toml", Some(5), "image size must be from 1 to 65536"),
    ("ior_zero.toml", Some(11), "'ior' must be positive"),
    ("polygon_two_vertices.toml", Some(14), "polygon needs at least 3 vertices"),
    ("field_not_for_type.toml", Some(16), "'normal' does not apply to a 'sphere' object"),
    ("unknown_object_type.toml", Some(13), "unknown object type 'torus'"),
    ("unknown_preset.toml", Some(9), "unknown preset 'chrome'"),
    ("vector_too_short.toml", Some(14), "expected exactly 3 numbers, found 2"),
    ("two_backgrounds.toml", Some(14), "exactly one of 'color', 'envmap' or 'sky'"),
    ("bad_face.toml", Some(14), "bad_face.obj:5: face vertex index 4 out of range"),
    ("bad_mtl.toml", Some(14), "bad.mtl:3: 'Kd' needs 1 or 3 numbers"),
    ("missing_mtl.toml", Some(14), "missing_mtl.obj:1: material library"),
    ("unknown_usemtl.toml", Some(14), "unknown_usemtl.obj:6: unknown material 'plastic'"),
    ("bad_falloff.toml", Some(14), "unknown variant `linear`"),
    ("wrong_value_type.toml", Some(15), "invalid type"),
    ("no_camera.toml", None, "no [camera] table"),
    ("missing_radius.toml", Some(13), "a 'sphere' object needs 'radius'"),
    ("cone_degenerate.toml", Some(14), "degenerate cone (base equals apex)"),
    ("glossy_without_preset.toml", Some(10), "'glossy' needs preset = \"glossy\""),
];

#[test]
fn broken_scenes_are_refused_with_file_line_and_problem() {
    let mut failures = Vec::new();
    for &(name, line, fragment) in BROKEN {
        let path = broken(name);
        let msg = match Scene::load(&path) {
            Ok(_) => {
                failures.push(format!("{name}: loaded, expected an error"));
                continue;
            }
            Err(e) => e.to_string(),
        };
        let at = match line {
            Some(l) => format!("{name}:{l}: "),
            None => format!("{name}: "),
        };
        if !msg.contains(&at) || !msg.contains(fragment) || msg.contains('\n') {
            failures.push(format!("{name}: expected '{at}…{fragment}…' on one line, got: {msg}"));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn every_broken_scene_file_has_a_case() {
    let dir = broken("");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".nff") || name.ends_with(".toml") {
            assert!(BROKEN.iter().any(|b| b.0 == name), "tests/broken/{name} has no case in BROKEN");
        }
    }
    assert!(BROKEN.len() >= 24);
}

#[test]
fn missing_scene_file_is_an_error_naming_it() {
    let e = Scene::load(&broken("does_not_exist.nff")).unwrap_err().to_string();
    assert!(e.contains("does_not_exist.nff") && e.contains("cannot read file"), "{e}");
    let e = Scene::load(&broken("scene.obj")).unwrap_err().to_string();
    assert!(e.contains("unknown scene format '.obj'"), "{e}");
}

#[test]
fn nff_absurd_vertex_count_fails_fast_without_allocating() {
    let t = std::time::Instant::now();
    let e = nff::parse(&format!("{VIEW}pp 4000000000\n0 0 0 0 0 1\n"), Path::new("x.nff")).unwrap_err();
    assert!(e.to_string().contains("unexpected end of file in 'pp'"), "{e}");
    assert!(t.elapsed().as_secs() < 1);
}

#[test]
fn nff_light_count_limit() {
    let lights = "l 1 1 1\n".repeat(nff::MAX_LIGHTS + 1);
    let e = nff::parse(&format!("{VIEW}{lights}"), Path::new("x.nff")).unwrap_err();
    assert_eq!(e.line, Some(7 + nff::MAX_LIGHTS + 1));
    assert!(e.message.contains("light count exceeds"), "{e}");
}

#[test]
fn nff_invalid_utf8_is_an_error_with_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bin.nff");
    let mut bytes = VIEW.as_bytes().to_vec();
    bytes.extend_from_slice(b"s 0 0 0 1\ns 0 0 \xff 1\n");
    std::fs::write(&p, bytes).unwrap();
    let e = nff::load(&p).unwrap_err();
    assert_eq!(e.line, Some(9));
    assert!(e.message.contains("UTF-8"));
}

/* ---------- NFF ---------- */

/// Primitive counts read naively from the text, one entity per line start,
/// independently of the loader.
fn naive_counts(text: &str) -> (BTreeMap<Kind, usize>, usize) {
    let mut m = BTreeMap::new();
    let mut lights = 0;
    for line in text.lines() {
        let mut w = line.split_whitespace();
        let kind_n = match w.next() {
            Some("s") => Some((Kind::Sphere, 1)),
            Some("c") => Some((Kind::Cone, 1)),
            Some("p") => {
                let n: usize = w.next().unwrap().parse().unwrap();
                Some(if n == 3 { (Kind::Triangle, 1) } else { (Kind::Polygon, 1) })
            }
            Some("pp") => {
                let n: usize = w.next().unwrap().parse().unwrap();
                Some((Kind::SmoothTriangle, n - 2))
            }
            Some("l") => {
                lights += 1;
                None
            }
            _ => None,
        };
        if let Some((k, n)) = kind_n {
            *m.entry(k).or_insert(0) += n;
        }
    }
    (m, lights)
}

#[test]
fn every_spd_file_loads_with_the_primitives_it_lists() {
    let dir = data("spd");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "nff"))
        .collect();
    files.sort();
    assert!(files.len() >= 30, "expected the SPD files in {}, found {}", dir.display(), files.len());
    for f in &files {
        let scene = Scene::load(f).unwrap_or_else(|e| panic!("{e}"));
        let text = std::fs::read_to_string(f).unwrap();
        let (want, nlights) = naive_counts(&text);
        assert_eq!(counts(&scene), want, "{}", f.display());
        assert_eq!(scene.prims.len(), scene.prim_material.len());
        assert_eq!(scene.lights.len(), nlights, "{}", f.display());
        // SPD lights have no colour: Haines' grey, and the same ambient.
        let n = nlights as f64;
        let g = (n.sqrt() / (2.0 * n)) as f32;
        for l in &scene.lights {
            assert_eq!(l.color, v(g, g, g), "{}", f.display());
            assert_eq!(l.falloff, Falloff::None);
        }
        assert_eq!(scene.ambient, v(g, g, g));
        assert!(scene.camera.fov_deg > 0.0 && scene.camera.fov_deg < 180.0);
        assert!(scene.width >= 2 && scene.height >= 2);
        assert!(scene.scene_scale.is_finite() && scene.scene_scale > 0.0);
    }
}

#[test]
fn spd_balls_s1_exact_contents() {
    let p = data("spd/balls_s1.nff");
    let p = p.as_path();
    let s = Scene::load(p).unwrap();
    assert_eq!(s.name, p.display().to_string());
    assert_eq!(counts(&s), BTreeMap::from([(Kind::Sphere, 10), (Kind::Polygon, 1)]));
    let g = (3f64.sqrt() / 6.0) as f32;
    assert_eq!(s.lights.len(), 3);
    assert_eq!(s.lights[1].position, v(1.0, -4.0, 4.0));
    assert_eq!(s.lights[0].color, v(g, g, g));
    assert_eq!((s.width, s.height), (512, 512));
    assert_eq!(s.camera.from, v(2.1, 1.3, 1.7));
    assert_eq!(s.camera.up, v(0.0, 0.0, 1.0));
    match s.background {
        Background::Constant(c) => assert_eq!(c, v(0.078, 0.361, 0.753)),
        _ => panic!("constant background expected"),
    }
    // The floor's material: f 1 0.75 0.33 0.8 0 100000 0 1
    let floor = s.material_of(0);
    assert!(close(floor.kd, v(0.8, 0.6, 0.264)));
    assert_eq!(floor.ks, Vec3::ZERO);
    assert_eq!(floor.shininess, 100000.0);
    assert_eq!(floor.kt, Vec3::ZERO);
    // The balls: f 1 0.9 0.7 0.5 0.5 3.0827 0 1
    let ball = s.material_of(1);
    assert!(close(ball.kd, v(0.5, 0.45, 0.35)));
    assert_eq!(ball.ks, v(0.5, 0.5, 0.5));
    assert_eq!(ball.kr, v(0.5, 0.5, 0.5));
    assert_eq!(ball.shininess, 3.0827);
    assert_eq!(ball.ior, 1.0);
}

#[test]
fn nff_fov_follows_the_pixel_centre_rule() {
    for (angle, res) in [(45.0f64, 48u32), (45.0, 2), (30.0, 512), (90.0, 3)] {
        let text = format!("v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle {angle}\nhither 1\nresolution 64 {res}\n");
        let s = nff::parse(&text, Path::new("x.nff")).unwrap();
        let t = (angle.to_radians() / 2.0).tan() * res as f64 / (res as f64 - 1.0);
        let want = (2.0 * t.atan()).to_degrees() as f32;
        assert_eq!(s.camera.fov_deg, want, "angle {angle} res {res}");
        assert!(s.camera.fov_deg > angle as f32);
        assert_eq!((s.width, s.height), (64, res));
    }
}

#[test]
fn nff_light_grey_is_sqrt_n_over_2n_counting_every_light() {
    // two lights, one coloured: n = 2 for the colourless one, ambient on
    let s = nff_str("l 1 2 3\nl 4 5 6 0.1 0.2 0.3\n");
    let g = (2f64.sqrt() / 4.0) as f32;
    assert_eq!(s.lights[0].color, v(g, g, g));
    assert_eq!(s.lights[1].color, v(0.1, 0.2, 0.3));
    assert_eq!(s.lights[1].position, v(4.0, 5.0, 6.0));
    assert_eq!(s.ambient, v(g, g, g));
    // all coloured: no ambient
    let s = nff_str("l 1 2 3 1 1 1\nl 4 5 6 0.5 0.5 0.5\n");
    assert_eq!(s.ambient, Vec3::ZERO);
    // the colour detection is by tokens: a colour on the next line still counts
    let s = nff_str("l 1 2 3\n0.25 0.5 1\ns 0 0 0 1\n");
    assert_eq!(s.lights[0].color, v(0.25, 0.5, 1.0));
    assert_eq!(counts(&s).get(&Kind::Sphere), Some(&1));
    // five colourless lights
    let s = nff_str(&"l 0 0 9\n".repeat(5));
    let g = (5f64.sqrt() / 10.0) as f32;
    assert!(s.lights.iter().all(|l| l.color == v(g, g, g)));
}

#[test]
fn nff_polygon_three_vertices_is_a_triangle_more_is_a_polygon() {
    let s = nff_str("p 3\n0 0 0\n1 0 0\n0 1 0\np 4\n0 0 0 1 0 0 1 1 0 0 1 0\n");
    assert_eq!(counts(&s), BTreeMap::from([(Kind::Triangle, 1), (Kind::Polygon, 1)]));
    match &s.prims[1] {
        Shape::Polygon(p) => assert_eq!(p.vertices.len(), 4),
        other => panic!("polygon expected, got {other:?}"),
    }
}

#[test]
fn nff_pp_is_a_smooth_triangle_or_a_fan_of_them() {
    let s = nff_str("pp 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n");
    assert_eq!(counts(&s), BTreeMap::from([(Kind::SmoothTriangle, 1)]));
    let verts: Vec<Vec3> = (0..5).map(|i| v(i as f32, (i * i) as f32, 0.0)).collect();
    let mut body = String::from("pp 5\n");
    for (i, p) in verts.iter().enumerate() {
        body += &format!("{} {} {} 0 {} 1\n", p.x, p.y, p.z, i);
    }
    let s = nff_str(&body);
    assert_eq!(counts(&s), BTreeMap::from([(Kind::SmoothTriangle, 3)]));
    for (k, prim) in s.prims.iter().enumerate() {
        let Shape::Triangle(t) = prim else { panic!("triangle expected") };
        let want = [verts[0], verts[k + 1], verts[k + 2]];
        for (a, b) in t.vertices().iter().zip(want) {
            assert!(close(*a, b), "fan triangle {k}: {:?} vs {:?}", t.vertices(), want);
        }
        let n = t.normals.unwrap();
        let unit = |y: f32| {
            let l = (y * y + 1.0).sqrt();
            v(0.0, y / l, 1.0 / l)
        };
        assert!(close(n[0], unit(0.0)) && close(n[1], unit(k as f32 + 1.0)) && close(n[2], unit(k as f32 + 2.0)));
    }
}

#[test]
fn nff_degenerate_geometry_loads() {
    // zero-area triangle, collinear polygon, zero normals in pp: all accepted
    let s = nff_str(
        "p 3\n0 0 0\n1 1 1\n2 2 2\np 4\n0 0 0 1 0 0 2 0 0 3 0 0\npp 3\n0 0 0 0 0 0\n1 0 0 0 0 0\n0 1 0 0 0 0\n",
    );
    assert_eq!(counts(&s), BTreeMap::from([(Kind::Triangle, 1), (Kind::Polygon, 1), (Kind::SmoothTriangle, 1)]));
}

#[test]
fn nff_parses_by_tokens_with_comments_anywhere() {
    let text = "# header comment\nv from 0 0 5 at 0 0 0 up 0 1 0 angle 45 hither 0.01 resolution 64 48\n\
                b 0.1 0.2 0.3 # sky\ns 0 0 0\n1 s 2 0 0 0.5#tight comment\nc 0 0 0 0.15 0 0 1 0.1005\n\
                c\n0 0 0 0.5\n0 0 2 0.5\nc 0 0 0 0 0 0 1 1\n";
    let s = nff::parse(text, Path::new("tokens.nff")).unwrap();
    assert_eq!(counts(&s), BTreeMap::from([(Kind::Sphere, 2), (Kind::Cone, 3)]));
    let Shape::Sphere(sp) = &s.prims[0] else { panic!() };
    assert_eq!((sp.center, sp.radius), (Vec3::ZERO, 1.0));
    let Shape::Cone(c) = &s.prims[3] else { panic!() };
    assert_eq!((c.r0, c.r1, c.height), (0.5, 0.5, 2.0)); // a cylinder
    let Shape::Cone(c) = &s.prims[4] else { panic!() };
    assert_eq!((c.r0, c.r1), (0.0, 1.0)); // a cone with its point at the base
    assert_eq!(s.name, "tokens.nff");
    // no hither is fine; hither is ignored
    let s = nff::parse("v from 0 0 5 at 0 0 0 up 0 1 0 angle 45 resolution 8 8", Path::new("x.nff")).unwrap();
    assert_eq!(s.prims.len(), 0);
    assert_eq!(s.lights.len(), 0);
    assert_eq!(s.ambient, Vec3::ZERO);
}

#[test]
fn nff_f_maps_to_the_material_model() {
    let s = nff_str("s 0 0 0 1\nf 1 0.5 0.25 0.8 0.3 20 0.6 1.33\ns 0 0 3 1\nf 1 1 1 1 0 1 0 0\ns 0 0 6 1\n");
    assert_eq!(s.material_of(0), &Material::default());
    let m = s.material_of(1);
    assert!(close(m.kd, v(0.8, 0.4, 0.2)));
    assert_eq!((m.ks, m.kr), (v(0.3, 0.3, 0.3), v(0.3, 0.3, 0.3)));
    assert_eq!(m.shininess, 20.0);
    assert_eq!(m.kt, v(0.6, 0.6, 0.6));
    assert_eq!(m.ior, 1.33);
    assert_eq!(m.sigma, Vec3::ZERO);
    assert_eq!(m.fresnel, FresnelModel::Schlick);
    // ior 0 on an opaque surface is read as nothing
    assert_eq!(s.material_of(2).ior, 1.0);
    assert_eq!(s.material_of(2), s.material_of(0)); // identical materials are shared
    assert_eq!(s.prim_material[2], s.prim_material[0]);
    assert_eq!(s.materials.len(), 2);
    // a material no primitive uses is not stored
    let s = nff_str("f 1 0 0 1 0 1 0 0\nf 0 1 0 1 0 1 0 0\ns 0 0 0 1\n");
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.materials[0].kd, v(0.0, 1.0, 0.0));
}

/* ---------- TOML ---------- */

const TOML_SCENE: &str = r#"
ambient = [0.05, 0.05, 0.05]

[camera]
from = [0, 2, 8]
at = [0, 1, 0]
up = [0, 1, 0]
fov = 40
width = 320
height = 200

[[light]]
position = [5, 5, 5]
color = [1, 0.5, 0.25]
intensity = 40

[[light]]
position = [-5, 5, 5]
falloff = "none"

[materials.red]
preset = "diffuse"
color = [0.8, 0.1, 0.1]

[materials.chrome]
preset = "mirror"

[materials.half]
preset = "half_mirror"
color = [1, 0.5, 0]

[materials.plastic]
preset = "glossy"
color = [0, 0, 1]
glossy = 0.25
shininess = 64

[materials.glass]
preset = "glass"
ior = 1.6
sigma = [0.1, 0.2, 0.3]
fresnel = "exact"

[materials.floor]
kd = [1, 1, 1]
checker = { a = [1, 1, 1], b = [0.1, 0.1, 0.1], scale = 0.5 }

[materials.custom]
kd = [0.1, 0.2, 0.3]
ks = [0.4, 0.4, 0.4]
kr = [0.2, 0.2, 0.2]
kt = [0.3, 0.3, 0.3]
shininess = 12
ior = 1.2

[[object]]
type = "sphere"
center = [0, 1, 0]
radius = 1
material = "red"

[[object]]
type = "plane"
normal = [0, 2, 0]
point = [0, -1, 0]
material = "floor"

[[object]]
type = "plane"
normal = [1, 0, 0]
offset = 3
material = "chrome"

[[object]]
type = "triangle"
vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
material = "half"

[[object]]
type = "triangle"
vertices = [[0, 0, 1], [1, 0, 1], [0, 1, 1]]
normals = [[0, 0, 1], [0, 0, 2], [0, 1, 1]]
material = "plastic"

[[object]]
type = "polygon"
vertices = [[0, 0, 0], [2, 0, 0], [2, 2, 0], [1, 1, 0], [0, 2, 0]]
material = "glass"

[[object]]
type = "polygon"
vertices = [[0, 0, 3], [1, 0, 3], [0, 1, 3]]
material = "custom"

[[object]]
type = "cone"
base = [0, 0, 0]
apex = [0, 2, 0]
base_radius = 1
apex_radius = 0
material = "red"

[[object]]
type = "cylinder"
base = [3, 0, 0]
apex = [3, 0, 4]
radius = 0.5
material = "red"
"#;

fn toml_in(dir: &Path, name: &str, text: &str) -> Result<Scene, wavetrace::scene::SceneError> {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    Scene::load(&p)
}

#[test]
fn toml_scene_round_trip_of_every_object_and_material() {
    let s = format::parse(TOML_SCENE, Path::new("scenes/all.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.name, "scenes/all.toml");
    assert_eq!((s.width, s.height), (320, 200));
    assert_eq!(s.camera.fov_deg, 40.0);
    assert_eq!((s.camera.from, s.camera.at), (v(0.0, 2.0, 8.0), v(0.0, 1.0, 0.0)));
    assert_eq!(s.ambient, v(0.05, 0.05, 0.05));
    assert_eq!(s.lights.len(), 2);
    assert_eq!(s.lights[0].color, v(40.0, 20.0, 10.0));
    assert_eq!(s.lights[0].falloff, Falloff::InverseSquare);
    assert_eq!(s.lights[1].color, Vec3::ONE);
    assert_eq!(s.lights[1].falloff, Falloff::None);
    assert!(matches!(s.background, Background::Constant(c) if c == Vec3::ZERO));
    assert_eq!(
        counts(&s),
        BTreeMap::from([
            (Kind::Sphere, 1),
            (Kind::Plane, 2),
            (Kind::Triangle, 2),
            (Kind::SmoothTriangle, 1),
            (Kind::Polygon, 1),
            (Kind::Cone, 2),
        ])
    );
    /* shapes */
    let Shape::Plane(p) = &s.prims[1] else { panic!() };
    assert_eq!((p.normal, p.d), (v(0.0, 1.0, 0.0), -1.0));
    let Shape::Plane(p) = &s.prims[2] else { panic!() };
    assert_eq!((p.normal, p.d), (v(1.0, 0.0, 0.0), 3.0));
    let Shape::Polygon(p) = &s.prims[5] else { panic!() };
    assert_eq!(p.vertices.len(), 5);
    assert!(matches!(&s.prims[6], Shape::Triangle(t) if t.normals.is_none()));
    let Shape::Cone(c) = &s.prims[7] else { panic!() };
    assert_eq!((c.r0, c.r1, c.height), (1.0, 0.0, 2.0));
    let Shape::Cone(c) = &s.prims[8] else { panic!() };
    assert_eq!((c.r0, c.r1, c.height), (0.5, 0.5, 4.0));
    /* materials, WHITTED.md §4 */
    let red = s.material_of(0);
    assert_eq!((red.kd, red.ks, red.kr, red.kt), (v(0.8, 0.1, 0.1), Vec3::ZERO, Vec3::ZERO, Vec3::ZERO));
    let floor = s.material_of(1);
    let ch = floor.checker.unwrap();
    assert_eq!((ch.a, ch.b, ch.scale), (Vec3::ONE, v(0.1, 0.1, 0.1), 0.5));
    let chrome = s.material_of(2);
    assert_eq!((chrome.kd, chrome.kr), (Vec3::ZERO, Vec3::ONE));
    let half = s.material_of(3);
    assert_eq!((half.kd, half.kr), (v(0.5, 0.25, 0.0), v(0.5, 0.25, 0.0)));
    let plastic = s.material_of(4);
    assert_eq!((plastic.kd, plastic.ks, plastic.shininess), (v(0.0, 0.0, 0.75), v(0.0, 0.0, 0.25), 64.0));
    let glass = s.material_of(5);
    assert_eq!((glass.kd, glass.kt, glass.ior), (Vec3::ZERO, Vec3::ONE, 1.6));
    assert_eq!((glass.sigma, glass.fresnel), (v(0.1, 0.2, 0.3), FresnelModel::Exact));
    let custom = s.material_of(6);
    assert_eq!(
        (custom.kd, custom.ks, custom.kr, custom.kt, custom.shininess, custom.ior),
        (v(0.1, 0.2, 0.3), v(0.4, 0.4, 0.4), v(0.2, 0.2, 0.2), v(0.3, 0.3, 0.3), 12.0, 1.2)
    );
    assert_eq!(s.prim_material[7], s.prim_material[0]); // "red" is one material
}

#[test]
fn toml_backgrounds_color_envmap_and_sky() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("sky")).unwrap();
    exr::prelude::write_rgb_file(dir.path().join("sky/tiny.exr"), 4, 2, |x, y| (x as f32, y as f32, 0.5)).unwrap();
    let cam = "[camera]\nfrom = [0, 0, 5]\nat = [0, 0, 0]\nfov = 45\n";
    let s = toml_in(dir.path(), "c.toml", &format!("{cam}[background]\ncolor = [0.1, 0.2, 0.3]\n")).unwrap();
    assert!(matches!(s.background, Background::Constant(c) if c == v(0.1, 0.2, 0.3)));
    let s = toml_in(
        dir.path(),
        "e.toml",
        &format!("{cam}[background]\nenvmap = \"sky/tiny.exr\"\nintensity = 2\nup = \"z\"\nrotation = 90\n"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    match &s.background {
        Background::EnvMap { map, intensity, up, rotation_deg } => {
            assert_eq!((map.width, map.height), (4, 2));
            assert_eq!((*intensity, *up, *rotation_deg), (2.0, UpAxis::Z, 90.0));
        }
        other => panic!("envmap expected, got {other:?}"),
    }
    let s = toml_in(
        dir.path(),
        "s.toml",
        &format!(
            "{cam}[background.sky]\nzenith = [0.1, 0.2, 0.8]\nhorizon = [0.8, 0.8, 0.9]\nground = [0.2, 0.2, 0.2]\n\
             sun_dir = [0, 0, 3]\nsun_radiance = [100, 90, 80]\nsun_radius_deg = 1\nup = \"z\"\n"
        ),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    match &s.background {
        Background::Sky(k) => {
            assert_eq!(
                (k.zenith, k.ground, k.sun_dir, k.up),
                (v(0.1, 0.2, 0.8), v(0.2, 0.2, 0.2), v(0.0, 0.0, 1.0), UpAxis::Z)
            );
            assert_eq!(k.sun_radiance, v(100.0, 90.0, 80.0));
            assert!((k.sun_cos - 1f32.to_radians().cos()).abs() < 1e-7);
        }
        other => panic!("sky expected, got {other:?}"),
    }
    // a missing env map names the file at the background's line
    let e = toml_in(dir.path(), "m.toml", &format!("{cam}[background]\nenvmap = \"sky/none.exr\"\n")).unwrap_err();
    assert_eq!(e.line, Some(6));
    assert!(e.message.contains("none.exr") && e.message.contains("not found"), "{e}");
}

#[test]
fn toml_defaults() {
    let s = format::parse("[camera]\nfrom = [0, 0, 5]\nat = [0, 0, 0]\nfov = 45\n", Path::new("d.toml")).unwrap();
    assert_eq!(s.camera.up, v(0.0, 1.0, 0.0));
    assert_eq!((s.width, s.height), (640, 480));
    assert_eq!(s.ambient, Vec3::ZERO);
    assert!(s.prims.is_empty() && s.lights.is_empty());
}

#[test]
fn every_scene_in_the_scenes_folder_loads() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    for e in entries {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml" || x == "nff") {
            let s = Scene::load(&p).unwrap_or_else(|e| panic!("{e}"));
            assert!(!s.prims.is_empty(), "{}", p.display());
        }
    }
}

/* ---------- OBJ / MTL ---------- */

const MTL: &str = "# materials\nnewmtl red\nKd 1 0 0\nKs 0.2 0.2 0.2\nNs 30\nillum 2\n\n\
                   newmtl mirror\nKd 0 0 0\nKs 0.9 0.9 0.9\nillum 3\n\n\
                   newmtl glass\nKd 0.5 0.5 0.5\nNi 1.33\nTf 0.9 1 0.9\nillum 7\n\n\
                   newmtl ghost\nKd 0.5 0.5 0.5\nd 0.25\n\n\
                   newmtl matte\nKd 0.3\nKs 1 1 1\nillum 1\n";

const OBJ: &str = "mtllib mats.mtl\n\
                   v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 2 0\nv 1 4 0\n\
                   vn 0 0 1\nvn 0 1 1\n\
                   f 1 2 3\n\
                   usemtl red\nf 1 2 3 4\n\
                   usemtl mirror\nf 1 2 3 5 4\n\
                   g smooth\nusemtl glass\nf 1//1 2//1 3//2\n\
                   g rest\nusemtl ghost\nf 1 5 6\n\
                   usemtl matte\nf -3 -2 -1\n";

fn write_mesh(dir: &Path) -> PathBuf {
    std::fs::write(dir.join("mats.mtl"), MTL).unwrap();
    let p = dir.join("thing.obj");
    std::fs::write(&p, OBJ).unwrap();
    p
}

#[test]
fn obj_with_mtl_loads_triangles_and_materials() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_mesh(dir.path());
    let mut b = SceneBuilder::new("mesh");
    let fallback = Material { kd: v(0.0, 1.0, 0.0), ..Material::default() };
    let st =
        obj::load_mesh(&p, &MeshTransform::default(), false, &MeshMaterial::Mtl { fallback: fallback.clone() }, &mut b)
            .unwrap_or_else(|e| panic!("{e}"));
    // 1 + 2 (quad) + 3 (pentagon) + 1 + 1 (zero-area, kept) + 1
    assert_eq!((st.triangles, st.smooth_triangles, st.mtl_materials), (9, 0, 5));
    let s = b.build();
    assert_eq!(counts(&s), BTreeMap::from([(Kind::Triangle, 9)]));
    assert_eq!(s.material_of(0), &fallback);
    let red = s.material_of(1);
    assert_eq!((red.kd, red.ks, red.shininess, red.kr), (v(1.0, 0.0, 0.0), v(0.2, 0.2, 0.2), 30.0, Vec3::ZERO));
    let mirror = s.material_of(3);
    assert_eq!((mirror.kd, mirror.kr, mirror.ks), (Vec3::ZERO, v(0.9, 0.9, 0.9), v(0.9, 0.9, 0.9)));
    let glass = s.material_of(6);
    assert_eq!((glass.kd, glass.kt, glass.ior), (Vec3::ZERO, v(0.9, 1.0, 0.9), 1.33));
    let ghost = s.material_of(7);
    assert_eq!((ghost.kd, ghost.kt, ghost.ior), (v(0.125, 0.125, 0.125), v(0.75, 0.75, 0.75), 1.0));
    let matte = s.material_of(8);
    assert_eq!((matte.kd, matte.ks), (v(0.3, 0.3, 0.3), Vec3::ZERO));
    // the relative face indices -3 -2 -1 name vertices 4, 5, 6
    let Shape::Triangle(t) = &s.prims[8] else { panic!() };
    assert_eq!(t.vertices(), [v(0.0, 1.0, 0.0), v(0.5, 2.0, 0.0), v(1.0, 4.0, 0.0)]);
}

#[test]
fn obj_smooth_uses_file_normals_or_computes_them() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_mesh(dir.path());
    let mut b = SceneBuilder::new("mesh");
    let st = obj::load_mesh(&p, &MeshTransform::default(), true, &MeshMaterial::Override(Material::default()), &mut b)
        .unwrap();
    // every triangle but the zero-area one gets vertex normals
    assert_eq!((st.triangles, st.smooth_triangles, st.mtl_materials), (9, 8, 0));
    let s = b.build();
    assert_eq!(s.materials.len(), 1);
    let Shape::Triangle(t) = &s.prims[6] else { panic!() };
    let n = t.normals.expect("the file's normals");
    let r = 0.5f32.sqrt();
    assert!(close(n[0], v(0.0, 0.0, 1.0)) && close(n[2], v(0.0, r, r)), "{n:?}");
    let Shape::Triangle(t) = &s.prims[0] else { panic!() };
    let n = t.normals.expect("computed normals");
    assert!(n.iter().all(|n| close(*n, v(0.0, 0.0, 1.0))), "{n:?}");
}

/// Smooth normals are averaged per vertex of a group, a vertex being one
/// (position, texture coordinate, normal) index triple, as `tobj`'s
/// single-index mode did (the images of meshes depend on it): a position
/// shared across `g` groups, across a material change, or spelt with
/// another texture coordinate is a separate vertex with its own normal.
#[test]
fn obj_smooth_normals_are_averaged_per_group_and_index_triple() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.mtl"), "newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\n").unwrap();
    let verts = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\n";
    // Triangle 0 lies in z = 0; triangle 1 (in x = 0) shares its vertices 1 and 3.
    let normal_at_1 = |between: &str, corner: &str, mtl: bool| {
        let p = dir.path().join("g.obj");
        let head = if mtl { "mtllib m.mtl\nusemtl a\n" } else { "" };
        std::fs::write(&p, format!("{head}{verts}f 1 2 3\n{between}f {corner} 3 4\n")).unwrap();
        let mut b = SceneBuilder::new("mesh");
        let m = if mtl {
            MeshMaterial::Mtl { fallback: Material::default() }
        } else {
            MeshMaterial::Override(Material::default())
        };
        obj::load_mesh(&p, &MeshTransform::default(), true, &m, &mut b).unwrap();
        let Shape::Triangle(t) = &b.prims[0] else { panic!() };
        t.normals.expect("smooth")[0]
    };
    let z = v(0.0, 0.0, 1.0);
    assert!(!close(normal_at_1("", "1", false), z), "one group, one vertex: the two faces' normals averaged");
    assert!(close(normal_at_1("g second\n", "1", false), z), "a new group");
    assert!(close(normal_at_1("o second\n", "1", false), z), "a new object");
    assert!(close(normal_at_1("usemtl b\n", "1", true), z), "a material change");
    assert!(!close(normal_at_1("usemtl a\n", "1", true), z), "the same material again does not cut");
    assert!(!close(normal_at_1("usemtl b\n", "1", false), z), "with an override material usemtl does not cut");
    assert!(close(normal_at_1("", "1/1", false), z), "another texture coordinate: another vertex");
    assert!(!close(normal_at_1("", "-4", false), z), "a relative index naming the same position");
}

#[test]
fn toml_mesh_object_transforms_and_overrides() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("meshes")).unwrap();
    write_mesh(&dir.path().join("meshes"));
    let cam = "[camera]\nfrom = [0, 0, 5]\nat = [0, 0, 0]\nfov = 45\n\n[materials.gold]\npreset = \"mirror\"\ncolor = [1, 0.8, 0.3]\n";
    let s = toml_in(
        dir.path(),
        "m.toml",
        &format!(
            "{cam}\n[[object]]\ntype = \"mesh\"\nfile = \"meshes/thing.obj\"\ntranslate = [10, 0, 0]\n\
             rotate = [0, 0, 90]\nscale = 2\nsmooth = true\n\n\
             [[object]]\ntype = \"mesh\"\nfile = \"meshes/thing.obj\"\nmaterial = \"gold\"\n"
        ),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.prims.len(), 18);
    // p' = Rz(90°)·(2·p) + (10, 0, 0): (1, 0, 0) → (10, 2, 0)
    let Shape::Triangle(t) = &s.prims[0] else { panic!() };
    let [a, b, c] = t.vertices();
    assert!(
        close(a, v(10.0, 0.0, 0.0)) && close(b, v(10.0, 2.0, 0.0)) && close(c, v(8.0, 2.0, 0.0)),
        "{a:?} {b:?} {c:?}"
    );
    // rotated file normal (0, 1, 1)/√2 → (−1, 0, 1)/√2
    let Shape::Triangle(t) = &s.prims[6] else { panic!() };
    let r = 0.5f32.sqrt();
    assert!(close(t.normals.unwrap()[2], v(-r, 0.0, r)));
    // the first mesh keeps its MTL materials, the second is all gold
    assert_eq!(s.material_of(1).kd, v(1.0, 0.0, 0.0));
    let gold = s.material_of(9);
    assert_eq!((gold.kd, gold.kr), (Vec3::ZERO, v(1.0, 0.8, 0.3)));
    assert!((9..18).all(|i| s.material_of(i) == gold));
}

#[test]
fn obj_override_ignores_missing_mtl() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.obj");
    std::fs::write(&p, "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl nothing\nf 1 2 3\n").unwrap();
    let mut b = SceneBuilder::new("x");
    let st = obj::load_mesh(&p, &MeshTransform::default(), false, &MeshMaterial::Override(Material::default()), &mut b);
    assert_eq!(st.unwrap().triangles, 1);
    let e = obj::load_mesh(
        &p,
        &MeshTransform::default(),
        false,
        &MeshMaterial::Mtl { fallback: Material::default() },
        &mut SceneBuilder::new("x"),
    )
    .unwrap_err();
    assert_eq!(e.line, Some(1));
    assert!(e.to_string().contains("gone.mtl' not found"), "{e}");
}

#[test]
fn broken_obj_and_mtl_files_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, usize, &str)] = &[
        ("v 0 0 0\nv 1 0\nf 1 2 3\n", "", 2, "'v' needs 3 numbers"),
        ("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "", 2, "NaN or infinite value 'nan' in 'v'"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "", 4, "face needs at least 3 vertices"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "", 4, "face vertex index 0 out of range"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", "", 4, "face vertex index -4 out of range"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", "", 4, "face normal index 1 out of range"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/2 2/1 3/1\n", "", 5, "face texture coordinate index 2"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/a 2 3\n", "", 4, "bad face vertex '1/a'"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\n", "", 4, "polyline elements ('l') are not supported"),
        ("v 0 0 0\nvn 1 x 0\n", "", 2, "expected a number in 'vn', found 'x'"),
        (
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
            "newmtl a\nNi 0\n",
            2,
            "'Ni' (index of refraction) must be positive",
        ),
        ("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n", "Kd 1 1 1\n", 1, "'Kd' before any 'newmtl'"),
        (
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
            "newmtl a\nd 1.5\n",
            2,
            "'d' must be between 0 and 1",
        ),
        (
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
            "newmtl a\nillum x\n",
            2,
            "'illum' needs one whole number",
        ),
        (
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
            "newmtl a\nKs -1 0 0\n",
            2,
            "'Ks' must be non-negative",
        ),
    ];
    for (i, &(obj_text, mtl_text, line, fragment)) in cases.iter().enumerate() {
        let sub = dir.path().join(format!("case{i}"));
        std::fs::create_dir(&sub).unwrap();
        let p = sub.join("m.obj");
        std::fs::write(&p, obj_text).unwrap();
        let file = if mtl_text.is_empty() { "m.obj" } else { "m.mtl" };
        if !mtl_text.is_empty() {
            std::fs::write(sub.join("m.mtl"), mtl_text).unwrap();
        }
        let e = obj::load_mesh(
            &p,
            &MeshTransform::default(),
            false,
            &MeshMaterial::Mtl { fallback: Material::default() },
            &mut SceneBuilder::new("x"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(&format!("{file}:{line}: ")) && e.contains(fragment), "case {i}: {e}");
    }
    // missing file, and a file without faces
    let e = obj::load_mesh(
        &dir.path().join("none.obj"),
        &MeshTransform::default(),
        false,
        &MeshMaterial::Override(Material::default()),
        &mut SceneBuilder::new("x"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("none.obj: mesh file not found"), "{e}");
    let p = dir.path().join("empty.obj");
    std::fs::write(&p, "# nothing\nv 0 0 0\n").unwrap();
    let e = obj::load_mesh(
        &p,
        &MeshTransform::default(),
        false,
        &MeshMaterial::Override(Material::default()),
        &mut SceneBuilder::new("x"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("mesh has no faces"), "{e}");
}

#[test]
fn data_meshes_load_with_their_documented_counts() {
    let dir = data("mesh");
    // The last two are not committed: scripts/fetch_data.sh fetches them.
    let fetched = ["dragon_203k.obj", "dragon_871k.obj"];
    for (name, tris) in [
        ("bunny.obj", 3674),
        ("teapot.obj", 992),
        ("dragon_11k.obj", 11102),
        ("dragon_48k.obj", 47794),
        ("dragon_203k.obj", 202520),
        ("dragon_871k.obj", 871414),
    ] {
        let p = dir.join(name);
        if fetched.contains(&name) && !p.exists() {
            eprintln!("skipped: {} not found (run scripts/fetch_data.sh)", p.display());
            continue;
        }
        let mut b = SceneBuilder::new(name);
        let st = obj::load_mesh(
            &p,
            &MeshTransform::default(),
            true,
            &MeshMaterial::Mtl { fallback: Material::default() },
            &mut b,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(st.triangles, tris, "{name}");
        assert_eq!(b.prims.len(), tris);
        if name == "bunny.obj" {
            // closed and clean: every triangle gets computed vertex normals
            assert_eq!(st.smooth_triangles, tris);
        }
    }
}
