//! Profiling AOVs (`wavetrace::tools::aov`) and the chart maker
//! (`wavetrace::io::plot`): the counting traversal finds the reference's hits,
//! the ray-tree AOVs count what the reference traces, and both writers give
//! decodable PNGs of the documented size.

mod common;

use common::randscene::{random_scene, Rng};
use std::path::Path;
use wavetrace::accel::bvh::Bvh;
use wavetrace::io::heatmap_layout;
use wavetrace::io::plot::{self, Axis, BarChart, Chart, LineChart, Series};
use wavetrace::math::vec::{normalize, Vec3, V3};
use wavetrace::reference::{self, Traverser};
use wavetrace::render::{Accel, Crop, RenderOptions};
use wavetrace::scene::Scene;
use wavetrace::tools::aov::{self, intersect1_counted, AovKind};
use wavetrace::transport::camera::PrimaryRays;

fn opts(scene: &Scene, spp: u32, max_depth: u32) -> RenderOptions {
    RenderOptions { spp, max_depth, ..RenderOptions::for_scene(scene) }
}

/// A random direction; now and then with zero components (NaN slabs when
/// the origin is on a box plane) or axis-aligned.
fn direction(r: &mut Rng) -> Vec3 {
    let mut d = r.v3(-1.0, 1.0);
    match r.below(8) {
        0 => d.x = 0.0,
        1 => {
            d.y = 0.0;
            d.z = 0.0;
        }
        _ => {}
    }
    if d.x == 0.0 && d.y == 0.0 && d.z == 0.0 {
        d = V3::new(0.0, 0.0, 1.0);
    }
    normalize(d)
}

// --------------------------------------------------------- counting traversal

#[test]
fn counted_traversal_hits_equal_the_reference() {
    let (mut rays, mut hits, mut nodes) = (0u64, 0u64, 0u64);
    for seed in 0..80u64 {
        let scene = random_scene(seed, 16, 12);
        let tr = Traverser::new(&scene);
        let bvh = scene.bvh();
        let flat = Bvh::flat(&scene.prims);
        let cam = PrimaryRays::new(scene.camera.frame(), 16, 12, 1, 0);
        let mut r = Rng::new(seed ^ 0xA0F);
        let mut check = |o: Vec3, d: Vec3, t_max: f32| {
            let want = tr.intersect1(o, d, t_max);
            let got = intersect1_counted(&scene, bvh, o, d, t_max);
            assert_eq!(got.hit, want, "seed {seed}: o {o:?} d {d:?} t_max {t_max}");
            if bvh.nodes.is_empty() {
                assert_eq!(got.nodes, 0);
            } else {
                assert!(got.nodes >= 1, "seed {seed}: the root is always visited");
                assert!(got.nodes as usize <= bvh.nodes.len());
            }
            assert!(got.prim_tests as usize >= bvh.unbounded.len());
            // Brute force through the flat structure: same hit, no nodes.
            let brute = intersect1_counted(&scene, &flat, o, d, t_max);
            assert_eq!(brute.hit, want, "seed {seed}: flat");
            assert_eq!(brute.nodes, 0);
            assert_eq!(brute.prim_tests as usize, scene.prims.len());
            rays += 1;
            hits += want.hit().is_some() as u64;
            nodes += got.nodes as u64;
        };
        for y in 0..12 {
            for x in 0..16 {
                let (o, d) = cam.ray(x, y, 0);
                check(o, d, f32::INFINITY);
            }
        }
        for _ in 0..300 {
            let o = r.v3(-8.0, 8.0);
            let d = direction(&mut r);
            let t_max = if r.below(4) == 0 { r.range(0.1, 10.0) } else { f32::INFINITY };
            check(o, d, t_max);
        }
    }
    assert!(hits > rays / 10, "too few hits ({hits} of {rays}) to mean anything");
    assert!(nodes > rays, "node counts look trivial: {nodes} over {rays} rays");
}

// ------------------------------------------------------------------ the AOVs

#[test]
fn rays_aov_is_the_ray_tree_node_count() {
    for seed in 0..12u64 {
        let scene = random_scene(seed, 12, 9);
        let o = opts(&scene, 2, 5);
        let rays = aov::compute(&scene, &o, AovKind::Rays);
        assert_eq!(rays.len(), 12 * 9);
        for y in 0..9 {
            for x in 0..12 {
                let n: usize = (0..2).map(|k| reference::ray_tree(&scene, &o, x, y, Some(k)).0.nodes.len()).sum();
                assert_eq!(rays[(y * 12 + x) as usize], n as f32, "seed {seed} pixel ({x}, {y})");
                assert!(n >= 2, "one primary ray per sample at least");
            }
        }
        // And the frame's sum is the reference render's ray count.
        let (_, counts) = reference::render(&scene, &o);
        let sum: f64 = rays.iter().map(|&v| v as f64).sum();
        assert_eq!(sum as u64, counts.total(), "seed {seed}");
    }
}

#[test]
fn depth_aov_is_within_one_and_max_depth() {
    let mut deeper = false;
    for seed in 0..12u64 {
        let scene = random_scene(seed, 12, 9);
        for max_depth in [1, 3, 6] {
            let o = opts(&scene, 2, max_depth);
            let depth = aov::compute(&scene, &o, AovKind::Depth);
            for (i, &d) in depth.iter().enumerate() {
                assert!(d >= 1.0 && d <= max_depth as f32, "seed {seed} max_depth {max_depth} pixel {i}: {d}");
                assert_eq!(d.fract(), 0.0);
                deeper |= d > 1.0;
            }
            if max_depth == 1 {
                assert!(depth.iter().all(|&d| d == 1.0));
            }
            // The deepest node of sample 0's tree never exceeds the pixel's value.
            let (tree, _) = reference::ray_tree(&scene, &o, 5, 4, Some(0));
            let d0 = tree.nodes.iter().map(|n| n.depth).max().unwrap();
            assert!(depth[4 * 12 + 5] >= d0 as f32);
        }
    }
    assert!(deeper, "no secondary rays in any scene");
}

#[test]
fn nodes_aov_counts_the_primary_ray_traversal() {
    let mut some = 0;
    for seed in 0..20u64 {
        let scene = random_scene(seed, 12, 9);
        let o = opts(&scene, 3, 5);
        let nodes = aov::compute(&scene, &o, AovKind::Nodes);
        let bvh = scene.bvh();
        let cam = PrimaryRays::new(scene.camera.frame(), 12, 9, 3, 0);
        for y in 0..9 {
            for x in 0..12 {
                let v = nodes[(y * 12 + x) as usize];
                if !bvh.nodes.is_empty() {
                    assert!(v >= 1.0, "seed {seed} pixel ({x}, {y}): {v}");
                    some += 1;
                }
                let (ro, rd) = cam.ray(x, y, 0);
                assert_eq!(v, intersect1_counted(&scene, bvh, ro, rd, f32::INFINITY).nodes as f32);
            }
        }
        // Without a hierarchy no node is visited.
        let flat = RenderOptions { accel: Accel::None, ..o.clone() };
        assert!(aov::compute(&scene, &flat, AovKind::Nodes).iter().all(|&v| v == 0.0));
    }
    assert!(some > 0, "no scene had a non-empty BVH");
}

#[test]
fn a_crop_is_the_window_of_the_full_frame() {
    let scene = random_scene(7, 20, 14);
    let full_opts = opts(&scene, 2, 4);
    let crop = Crop { x0: 3, y0: 2, x1: 17, y1: 9 };
    let crop_opts = RenderOptions { crop: Some(crop), ..full_opts.clone() };
    for kind in AovKind::ALL {
        let full = aov::compute(&scene, &full_opts, kind);
        let part = aov::compute(&scene, &crop_opts, kind);
        assert_eq!(part.len(), 14 * 7);
        for y in crop.y0..crop.y1 {
            for x in crop.x0..crop.x1 {
                let a = full[(y * 20 + x) as usize];
                let b = part[((y - crop.y0) * 14 + (x - crop.x0)) as usize];
                assert_eq!(a, b, "{kind} at ({x}, {y})");
            }
        }
    }
}

#[test]
fn kinds_parse_and_name() {
    for k in AovKind::ALL {
        assert_eq!(k.name().parse::<AovKind>().unwrap(), k);
        assert_eq!(k.to_string(), k.name());
        assert_eq!(k.name().to_uppercase().parse::<AovKind>().unwrap(), k);
    }
    assert_eq!(AovKind::Rays.name(), "rays");
    assert_eq!(AovKind::Depth.name(), "depth");
    assert_eq!(AovKind::Nodes.name(), "nodes");
    assert_eq!(AovKind::Rays.label(), "rays per pixel");
    assert_eq!(AovKind::Depth.label(), "ray-tree depth");
    assert_eq!(AovKind::Nodes.label(), "BVH nodes per primary ray");
    let e = "normals".parse::<AovKind>().unwrap_err();
    assert!(e.to_string().contains("normals") && e.to_string().contains("rays"));
}

fn png_size(path: &Path) -> (u32, u32) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (img.width(), img.height())
}

#[test]
fn write_gives_a_heat_map_png_with_its_legend() {
    let dir = tempfile::tempdir().unwrap();
    for (w, h) in [(12u32, 9u32), (450, 20)] {
        let scene = random_scene(3, w, h);
        let o = opts(&scene, 1, 4);
        for kind in AovKind::ALL {
            let values = aov::compute(&scene, &o, kind);
            let path = dir.path().join(format!("{}-{w}.png", kind.name()));
            aov::write(&values, w, h, kind, &path).unwrap();
            let lay = heatmap_layout(w, h);
            assert_eq!(png_size(&path), (lay.width, lay.height), "{kind} {w}x{h}");
            assert!(lay.height > h, "the legend adds rows");
        }
    }
    // Wrong value count: an error naming the file, no file.
    let path = dir.path().join("bad.png");
    let err = aov::write(&[1.0; 5], 2, 2, AovKind::Rays, &path).unwrap_err();
    assert_eq!(err.path(), path.as_path());
    assert!(!path.exists());
}

// ------------------------------------------------------------------- plots

fn perf_series() -> Vec<Series> {
    vec![
        Series::new("wavefront", vec![(1.0, 10.0), (10.0, 55.0), (100.0, 80.5), (1000.0, 92.0)]),
        Series::new("recursive", vec![(1.0, 8.0), (10.0, 30.0), (100.0, 41.0), (1000.0, 44.0)]),
        Series::new("embree", vec![(2.0, 12.0), (20.0, f64::NAN), (200.0, 100.0), (0.0, 50.0)]),
    ]
}

fn line_chart(log_x: bool, size: (u32, u32)) -> LineChart {
    LineChart {
        title: "rays per second".into(),
        x: if log_x { Axis::log("rays per packet") } else { Axis::linear("rays per packet") },
        y: Axis::linear("Mrays/s"),
        series: perf_series(),
        size,
    }
}

#[test]
fn axis_ranges_cover_the_data_in_whole_decades_on_a_log_axis() {
    assert_eq!(plot::axis_range([3.0, 450.0].into_iter(), true), (1.0, 1000.0));
    assert_eq!(plot::axis_range([0.01, 0.01].into_iter(), true), (0.01, 0.1));
    // Non-positive values have no place on a log axis, non-finite ones nowhere.
    assert_eq!(plot::axis_range([-5.0, 0.0, 20.0, f64::NAN].into_iter(), true), (10.0, 100.0));
    let (lo, hi) = plot::axis_range([8.0, 100.0, f64::INFINITY].into_iter(), false);
    assert!(lo < 8.0 && hi > 100.0 && hi < 110.0, "{lo} {hi}");
    let (lo, hi) = plot::axis_range([5.0].into_iter(), false);
    assert!(lo < 5.0 && hi > 5.0);
    assert_eq!(plot::axis_range(std::iter::empty(), false), (0.0, 1.0));
}

#[test]
fn line_charts_render_as_svg_naming_every_series_and_axis() {
    let svg = line_chart(true, (640, 400)).svg().unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{}", &svg[..80.min(svg.len())]);
    for text in ["wavefront", "recursive", "embree", "rays per packet", "Mrays/s", "rays per second"] {
        assert!(svg.contains(text), "{text} missing from the SVG");
    }
    // Each series' colour is used for its line.
    for i in 0..3 {
        let c = plot::series_color(i);
        let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
        assert!(svg.contains(&hex), "series {i} colour {hex} missing");
    }
    // The log axis labels decades.
    assert!(svg.contains("\n1000\n") && svg.contains("\n100\n"), "no decade labels");
    assert_eq!(plot::tick_label(&0.30000000000000004), "0.3");
    assert_eq!(plot::tick_label(&1e5), "1e5");
}

#[test]
fn charts_write_decodable_pngs_and_svgs_of_their_size() {
    let dir = tempfile::tempdir().unwrap();
    for (log_x, size) in [(true, (640u32, 400u32)), (false, (900, 560)), (true, (64, 48))] {
        let chart = line_chart(log_x, size);
        let path = dir.path().join(format!("plot-{}.png", size.0));
        chart.write(&path).unwrap();
        assert_eq!(png_size(&path), size);
        let img = chart.png().unwrap();
        assert_eq!(image::open(&path).unwrap().to_rgb8(), img, "the file holds the chart's raster");
        if size.0 >= 640 {
            for i in 0..3 {
                let c = plot::series_color(i);
                let n = img.pixels().filter(|p| p.0 == [c.0, c.1, c.2]).count();
                assert!(n > 50, "series {i}: {n} pixels of its colour");
            }
            // Text is drawn: dark pixels outside the plot's lines (labels, ticks).
            assert!(img.pixels().filter(|p| p.0 == [0, 0, 0]).count() > 100);
        }
        let svg = dir.path().join(format!("plot-{}.svg", size.0));
        chart.write(&svg).unwrap();
        assert_eq!(std::fs::read_to_string(&svg).unwrap(), chart.svg().unwrap());
    }
    let bars = BarChart {
        title: "frame time".into(),
        y_label: "ms".into(),
        categories: vec!["balls".into(), "gears".into(), "tetra".into()],
        series: vec![
            Series::new("before", vec![(0.0, 12.0), (1.0, 30.0), (2.0, 7.5)]),
            Series::new("after", vec![(0.0, 6.0), (1.0, 14.0), (2.0, 4.0)]),
        ],
        size: (640, 400),
    };
    let svg = bars.svg().unwrap();
    for text in ["balls", "gears", "tetra", "before", "after", "ms", "frame time"] {
        assert!(svg.contains(text), "{text} missing from the bar chart");
    }
    let path = dir.path().join("bars.png");
    bars.write(&path).unwrap();
    assert_eq!(png_size(&path), (640, 400));
    let img = bars.png().unwrap();
    let c = plot::series_color(1);
    assert!(img.pixels().filter(|p| p.0 == [c.0, c.1, c.2]).count() > 500, "the 'after' bars are drawn");
    // Empty input still draws axes.
    let empty = LineChart { series: Vec::new(), ..line_chart(true, (200, 150)) };
    assert_eq!(empty.png().unwrap().dimensions(), (200, 150));
    // Too small, or an unknown extension: an error naming the file, no file.
    for (chart, name) in [(line_chart(false, (10, 10)), "tiny.png"), (line_chart(false, (640, 400)), "plot.pdf")] {
        let path = dir.path().join(name);
        let err = chart.write(&path).unwrap_err();
        assert_eq!(err.path(), path.as_path(), "{err}");
        assert!(!path.exists());
    }
}
