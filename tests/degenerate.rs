//! No NaN, no infinity, ever: degenerate geometry renders with no
//! non-finite pixel in either engine, and the two still agree bit for bit.
//! (The film turns a pixel that received a non-finite deposit into NaN, so
//! these checks would see one.)

use wavetrace::geometry::{Cone, Plane, Polygon, Shape, Sphere, Triangle};
use wavetrace::math::vec::{Vec3, V3};
use wavetrace::scene::{Background, Camera, Falloff, Light, Material, SceneBuilder};
use wavetrace::{render, Engine, RenderOptions, Scene};

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    V3::new(x, y, z)
}

fn check(scene: &Scene, label: &str) {
    let mut o = RenderOptions::for_scene(scene);
    o.width = 48;
    o.height = 36;
    o.max_depth = 8;
    for spp in [1, 3] {
        o.spp = spp;
        let a = render(scene, &o, Engine::Recursive);
        let b = render(scene, &o, Engine::Wavefront);
        assert!(a.image.first_non_finite().is_none(), "{label}: reference pixel {:?}", a.image.first_non_finite());
        assert!(b.image.first_non_finite().is_none(), "{label}: wavefront pixel {:?}", b.image.first_non_finite());
        assert!(a.image.bits_equal(&b.image), "{label}: engines differ");
        assert_eq!(a.counts, b.counts, "{label}");
    }
}

fn base(name: &str) -> SceneBuilder {
    let mut b = SceneBuilder::new(name);
    b.camera = Camera { from: v(0.0, 1.0, 6.0), at: v(0.0, 0.5, 0.0), up: v(0.0, 1.0, 0.0), fov_deg: 50.0 };
    b.background = Background::Constant(v(0.3, 0.4, 0.6));
    b.ambient = v(0.05, 0.05, 0.05);
    b.lights.push(Light { position: v(2.0, 4.0, 3.0), color: v(20.0, 20.0, 20.0), falloff: Falloff::InverseSquare });
    b
}

fn glass() -> Material {
    Material { kd: Vec3::ZERO, kt: Vec3::ONE, ior: 1.5, ..Material::default() }
}

fn mirror() -> Material {
    Material { kd: Vec3::ZERO, kr: Vec3::ONE, ..Material::default() }
}

#[test]
fn zero_area_triangles_and_zero_radius_spheres_render_finite() {
    let mut b = base("degenerate-prims");
    let m = b.material(Material::default());
    let g = b.material(glass());
    // Zero-area: repeated vertex, collinear vertices, a point.
    b.push(Shape::Triangle(Triangle::new(v(0.0, 0.0, 0.0), v(1.0, 1.0, 0.0), v(1.0, 1.0, 0.0), None)), m);
    b.push(Shape::Triangle(Triangle::new(v(-1.0, 0.0, 0.0), v(0.0, 0.5, 0.0), v(1.0, 1.0, 0.0), None)), g);
    b.push(Shape::Triangle(Triangle::new(v(0.2, 0.2, 0.2), v(0.2, 0.2, 0.2), v(0.2, 0.2, 0.2), None)), m);
    // Smooth triangle whose vertex normals cancel.
    b.push(
        Shape::Triangle(Triangle::new(
            v(-2.0, 0.0, -1.0),
            v(2.0, 0.0, -1.0),
            v(0.0, 2.0, -1.0),
            Some([v(0.0, 0.0, 1.0), v(0.0, 0.0, -1.0), Vec3::ZERO]),
        )),
        m,
    );
    b.push(Shape::Sphere(Sphere::new(v(0.5, 0.5, 0.5), 0.0)), g);
    b.push(Shape::Sphere(Sphere::new(v(-0.5, 0.5, 0.5), 1e-30)), m);
    // Collinear polygon.
    b.push(
        Shape::Polygon(Polygon::new(vec![v(0.0, 0.0, 1.0), v(1.0, 0.0, 1.0), v(2.0, 0.0, 1.0), v(3.0, 0.0, 1.0)])),
        m,
    );
    // A cylinder of radius zero and a cone whose apex radius is zero.
    b.push(Shape::Cone(Cone::new(v(0.0, -1.0, 0.0), 0.0, v(0.0, 2.0, 0.0), 1e-9)), m);
    b.push(Shape::Cone(Cone::new(v(1.0, 0.0, 0.0), 0.5, v(1.0, 1.0, 0.0), 0.0)), g);
    b.push(Shape::Plane(Plane { normal: v(0.0, 1.0, 0.0), d: 0.0 }), m);
    check(&b.build(), "degenerate primitives");
}

#[test]
fn rays_along_edges_and_grazing_planes_render_finite() {
    let mut b = base("grazing");
    // Camera exactly in the floor plane, looking along it and along polygon edges.
    b.camera = Camera { from: v(0.0, 0.0, 5.0), at: v(0.0, 0.0, 0.0), up: v(0.0, 1.0, 0.0), fov_deg: 60.0 };
    let m = b.material(Material { kr: v(0.5, 0.5, 0.5), ..Material::default() });
    let g = b.material(glass());
    b.push(Shape::Plane(Plane { normal: v(0.0, 1.0, 0.0), d: 0.0 }), m);
    b.push(
        Shape::Polygon(Polygon::new(vec![v(-1.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(1.0, 1.0, 0.0), v(-1.0, 1.0, 0.0)])),
        g,
    );
    b.push(Shape::Triangle(Triangle::new(v(-1.0, 0.0, -1.0), v(1.0, 0.0, -1.0), v(0.0, 0.0, -2.0), None)), g);
    b.push(Shape::Sphere(Sphere::new(v(0.0, 1.0, 0.0), 1.0)), g);
    check(&b.build(), "grazing");
}

#[test]
fn lights_inside_and_on_objects_and_cameras_inside_glass_render_finite() {
    let mut b = base("lights-inside");
    let g = b.material(Material { sigma: v(0.3, 0.1, 0.0), ..glass() });
    let m = b.material(Material { ks: v(0.5, 0.5, 0.5), shininess: 30.0, ..Material::default() });
    let mi = b.material(mirror());
    b.push(Shape::Sphere(Sphere::new(v(0.0, 0.5, 0.0), 1.0)), g);
    b.push(Shape::Sphere(Sphere::new(v(0.0, 0.5, 0.0), 0.5)), g);
    b.push(Shape::Plane(Plane { normal: v(0.0, 1.0, 0.0), d: -0.5 }), m);
    b.push(Shape::Sphere(Sphere::new(v(2.0, 0.5, 0.0), 0.5)), mi);
    // A light inside the glass, one exactly on the floor, one at the mirror's surface, one huge and near.
    b.lights.push(Light { position: v(0.0, 0.5, 0.0), color: v(5.0, 5.0, 5.0), falloff: Falloff::InverseSquare });
    b.lights.push(Light { position: v(1.0, -0.5, 1.0), color: v(5.0, 5.0, 5.0), falloff: Falloff::InverseSquare });
    b.lights.push(Light { position: v(2.0, 1.0, 0.0), color: v(1.0, 1.0, 1.0), falloff: Falloff::None });
    b.lights.push(Light { position: v(0.0, -0.499_999, 0.3), color: v(1e30, 1e30, 1e30), falloff: Falloff::None });
    // Camera inside the inner glass sphere, then on the outer sphere's surface.
    for from in [v(0.1, 0.6, 0.1), v(0.0, 0.5, 1.0)] {
        let mut s = b.build_clone();
        s.camera.from = from;
        check(&s, "camera inside glass");
    }
}

/// `SceneBuilder::build` consumes the builder; this rebuilds a copy.
trait BuildClone {
    fn build_clone(&self) -> Scene;
}

impl BuildClone for SceneBuilder {
    fn build_clone(&self) -> Scene {
        let mut b = SceneBuilder::new(self.name.clone());
        b.camera = self.camera.clone();
        b.width = self.width;
        b.height = self.height;
        b.lights = self.lights.clone();
        b.ambient = self.ambient;
        b.materials = self.materials.clone();
        b.prims = self.prims.clone();
        b.prim_material = self.prim_material.clone();
        b.background = self.background.clone();
        b.build()
    }
}

#[test]
fn facing_mirrors_reach_the_depth_cap_without_overflowing_the_stack() {
    let mut b = base("hall-of-mirrors");
    b.camera = Camera { from: v(0.0, 0.0, 0.0), at: v(0.0, 0.05, -1.0), up: v(0.0, 1.0, 0.0), fov_deg: 20.0 };
    let mi = b.material(Material { kd: v(0.01, 0.01, 0.01), kr: v(0.99, 0.99, 0.99), ..Material::default() });
    b.push(Shape::Plane(Plane { normal: v(0.0, 0.0, 1.0), d: -1.0 }), mi);
    b.push(Shape::Plane(Plane { normal: v(0.0, 0.0, -1.0), d: -1.0 }), mi);
    let scene = b.build();
    let mut o = RenderOptions::for_scene(&scene);
    o.width = 8;
    o.height = 8;
    o.max_depth = 64; // the CLI's largest allowed depth
    let a = render(&scene, &o, Engine::Recursive);
    let w = render(&scene, &o, Engine::Wavefront);
    assert_eq!(a.counts.reflection, 64 * 63, "every eye ray bounces to the cap");
    assert!(a.image.bits_equal(&w.image));
    assert!(a.image.first_non_finite().is_none());
}
