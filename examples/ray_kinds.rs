//! Traversal throughput per ray kind, for both engines, on the real rays of
//! a render: the wavefront engine captures every ray it traces (primary,
//! shadow, reflection, refraction, in its queue order, after reordering);
//! then the reference's single-ray traversal and the wavefront's 8-ray
//! packet traversal each trace exactly those rays — closest hit for primary
//! and secondary rays, any hit below `t_max` for shadow rays — and are timed
//! per kind (median of interleaved runs, one thread); so is the wavefront
//! engine's single-ray traversal of the 8-wide BVH (what `--traversal ray`
//! uses). Before timing, every packet lane and every wide single-ray answer
//! is checked against the reference's single ray. Coherent primary rays and
//! incoherent secondary rays are thereby reported apart.
//!
//! Run: `cargo run --release --example ray_kinds -- SCENE... [--size N] [--runs R]`

use std::path::PathBuf;
use std::time::Instant;
use wavetrace::frame::stats::RayKind;
use wavetrace::math::lanes::{mask_first, F8, LANES};
use wavetrace::math::vec::{Vec3x8, V3};
use wavetrace::reference::Traverser;
use wavetrace::wavefront::traverse::{TraversalCounters, Traverser8};
use wavetrace::wavefront::{capture_rays, CapturedRay};
use wavetrace::{RenderOptions, Scene};

fn pack(rays: &[CapturedRay]) -> Vec<(Vec3x8, Vec3x8, F8, F8)> {
    rays.chunks(LANES)
        .map(|c| {
            let lane = |i: usize| c[i.min(c.len() - 1)];
            let f = |g: &dyn Fn(&CapturedRay) -> f32| F8::from(std::array::from_fn::<f32, LANES, _>(|i| g(&lane(i))));
            (
                V3::new(f(&|r| r.o.x), f(&|r| r.o.y), f(&|r| r.o.z)),
                V3::new(f(&|r| r.d.x), f(&|r| r.d.y), f(&|r| r.d.z)),
                f(&|r| r.t_max),
                mask_first(c.len()),
            )
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let mut scenes = Vec::new();
    let (mut size, mut runs) = (513u32, 5usize);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--size" => size = args.next().and_then(|s| s.parse().ok()).expect("--size N"),
            "--runs" => runs = args.next().and_then(|s| s.parse().ok()).expect("--runs R"),
            _ => scenes.push(PathBuf::from(a)),
        }
    }
    println!(
        "| scene | kind | rays | reference Mrays/s | wavefront packets Mrays/s | speed-up | packet lane occupancy | wavefront single rays (8-wide BVH) Mrays/s | speed-up |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|");
    for path in scenes {
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut o = RenderOptions::for_scene(&scene);
        o.width = size;
        o.height = size;
        let all = capture_rays(&scene, &o);
        let t1 = Traverser::new(&scene);
        let t8 = Traverser8::new(&scene);
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        for kind in [RayKind::Primary, RayKind::Shadow, RayKind::Reflection, RayKind::Refraction] {
            let rays: Vec<CapturedRay> = all.iter().copied().filter(|r| r.kind == kind).collect();
            if rays.is_empty() {
                continue;
            }
            let packets = pack(&rays);
            let shadow = kind == RayKind::Shadow;
            // Check: every lane equals its single ray.
            let mut ctr = TraversalCounters::default();
            for (b, p) in packets.iter().enumerate() {
                if shadow {
                    let m = t8.occluded8(p.0, p.1, p.2, p.3, &mut ctr).move_mask();
                    for (l, r) in rays[b * LANES..].iter().take(LANES).enumerate() {
                        assert_eq!(m >> l & 1 == 1, t1.occluded1(r.o, r.d, r.t_max), "{name} shadow ray");
                    }
                } else {
                    let h = t8.intersect8(p.0, p.1, p.2, p.3, &mut ctr);
                    for (l, r) in rays[b * LANES..].iter().take(LANES).enumerate() {
                        let s = t1.intersect1(r.o, r.d, r.t_max);
                        assert_eq!(s.to_bits(), h.lane(l).to_bits(), "{name} {kind:?} ray");
                    }
                }
            }
            let mut stack = t8.wide_stack();
            for r in &rays {
                if shadow {
                    let b = t8.occluded1(r.o, r.d, r.t_max, &mut stack, &mut ctr);
                    assert_eq!(b, t1.occluded1(r.o, r.d, r.t_max), "{name} shadow ray, single");
                } else {
                    let h = t8.intersect1(r.o, r.d, r.t_max, &mut stack, &mut ctr);
                    let s = t1.intersect1(r.o, r.d, r.t_max);
                    assert_eq!(s.to_bits(), h.to_bits(), "{name} {kind:?} ray, single");
                }
            }
            let occupancy = ctr.active_lanes as f64 / (ctr.nodes.max(1) as f64 * LANES as f64);
            let (mut ts, mut tp, mut tw) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..runs {
                let t = Instant::now();
                let mut n = 0u32;
                for r in &rays {
                    n += if shadow {
                        t1.occluded1(r.o, r.d, r.t_max) as u32
                    } else {
                        t1.intersect1(r.o, r.d, r.t_max).hit().is_some() as u32
                    };
                }
                std::hint::black_box(n);
                ts.push(t.elapsed().as_secs_f64());
                let t = Instant::now();
                let mut ctr = TraversalCounters::default();
                let mut n = 0i32;
                for p in &packets {
                    n += if shadow {
                        t8.occluded8(p.0, p.1, p.2, p.3, &mut ctr).move_mask()
                    } else {
                        t8.intersect8(p.0, p.1, p.2, p.3, &mut ctr).prim.to_array()[0]
                    };
                }
                std::hint::black_box(n);
                tp.push(t.elapsed().as_secs_f64());
                let t = Instant::now();
                let mut n = 0i32;
                for r in &rays {
                    n += if shadow {
                        t8.occluded1(r.o, r.d, r.t_max, &mut stack, &mut ctr) as i32
                    } else {
                        t8.intersect1(r.o, r.d, r.t_max, &mut stack, &mut ctr).prim
                    };
                }
                std::hint::black_box(n);
                tw.push(t.elapsed().as_secs_f64());
            }
            let (s, p, w) = (median(ts), median(tp), median(tw));
            let m = |t: f64| rays.len() as f64 / t / 1e6;
            println!(
                "| {name} | {} | {} | {:.2} | {:.2} | {:.2}× | {:.0}% | {:.2} | {:.2}× |",
                kind.name(),
                rays.len(),
                m(s),
                m(p),
                s / p,
                occupancy * 100.0,
                m(w),
                s / w
            );
        }
    }
}
