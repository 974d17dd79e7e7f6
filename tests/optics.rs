// Negated float comparisons are deliberate here: they are true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
//! Textbook optics: the shared formulas of `optics` and `shading::Dielectric`
//! against values any optics book gives for glass (η = 1.5) in air.

use wavetrace::math::optics::{
    fresnel_exact, fresnel_exact_parts, fresnel_schlick, phong, reflect, refract, refract_discriminant, FresnelModel,
};
use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{cross, dot, length, normalize, Vec3, V3};
use wavetrace::scene::Material;
use wavetrace::transport::shading::Dielectric;

const ETA: f32 = 1.5;

/// The surface normal used throughout: +z, facing the incident side.
const N: Vec3 = V3::new(0.0, 0.0, 1.0);

/// A unit incident direction at angle `theta_deg` from the normal (in the
/// x–z plane, travelling towards −z so that `dot(D, N) ≤ 0`). Computed in f64.
fn incident(theta_deg: f64) -> Vec3 {
    let t = theta_deg.to_radians();
    V3::new(t.sin() as f32, 0.0, -(t.cos()) as f32)
}

fn cos_deg(theta_deg: f64) -> f32 {
    theta_deg.to_radians().cos() as f32
}

fn glass(model: FresnelModel) -> Material {
    Material { kd: Vec3::ZERO, kt: Vec3::ONE, ior: ETA, fresnel: model, ..Material::default() }
}

/// Independent f64 exact Fresnel: (F, Rs, Rp), or None on TIR.
fn fresnel_f64(n1: f64, n2: f64, theta_i_deg: f64) -> Option<(f64, f64, f64)> {
    let ti = theta_i_deg.to_radians();
    let st = n1 / n2 * ti.sin();
    if st > 1.0 {
        return None;
    }
    let ci = ti.cos();
    let ct = (1.0 - st * st).sqrt();
    let rs = ((n1 * ci - n2 * ct) / (n1 * ci + n2 * ct)).powi(2);
    let rp = ((n1 * ct - n2 * ci) / (n1 * ct + n2 * ci)).powi(2);
    Some(((rs + rp) / 2.0, rs, rp))
}

#[test]
fn schlick_normal_incidence_glass_equals_r0_004() {
    let k = refract_discriminant(1.0f32, 1.0 / ETA);
    assert_eq!(k, 1.0, "normal incidence: k = 1");
    let f = fresnel_schlick(1.0f32, ETA, 1.0, k);
    assert!((f - 0.04).abs() <= 1e-7, "R0 of glass = 0.04, got {f}");
    // Leaving glass at normal incidence: c = √k = 1, the same R0.
    let k_out = refract_discriminant(1.0f32, ETA);
    let f_out = fresnel_schlick(ETA, 1.0f32, 1.0, k_out);
    assert!((f_out - 0.04).abs() <= 1e-7, "R0 leaving glass = 0.04, got {f_out}");
}

#[test]
fn exact_fresnel_normal_incidence_equals_r0_004() {
    let k = refract_discriminant(1.0f32, 1.0 / ETA);
    let (f, rs, rp) = fresnel_exact_parts(1.0f32, ETA, 1.0, k);
    for (name, x) in [("F", f), ("Rs", rs), ("Rp", rp)] {
        assert!((x - 0.04).abs() <= 1e-7, "{name} at normal incidence = 0.04, got {x}");
    }
}

#[test]
fn exact_fresnel_45deg_air_to_glass_matches_textbook() {
    let c1 = std::f32::consts::FRAC_1_SQRT_2;
    let k = refract_discriminant(c1, 1.0 / ETA);
    let (f, rs, rp) = fresnel_exact_parts(1.0f32, ETA, c1, k);
    // Textbook values (Hecht): Rs ≈ 0.0920, Rp ≈ 0.0085, F ≈ 0.0503.
    assert!((rs - 0.0920).abs() < 2e-4, "Rs at 45° = {rs}");
    assert!((rp - 0.0085).abs() < 1e-4, "Rp at 45° = {rp}");
    assert!((f - 0.0503).abs() < 1e-4, "F at 45° = {f}");
    // And against an independent f64 evaluation, to f32 accuracy.
    let (fe, rse, rpe) = fresnel_f64(1.0, 1.5, 45.0).unwrap();
    assert!((rs as f64 - rse).abs() < 1e-6, "Rs {rs} vs f64 {rse}");
    assert!((rp as f64 - rpe).abs() < 1e-6, "Rp {rp} vs f64 {rpe}");
    assert!((f as f64 - fe).abs() < 1e-6, "F {f} vs f64 {fe}");
    assert_eq!(fresnel_exact(1.0f32, ETA, c1, k).to_bits(), f.to_bits(), "fresnel_exact is parts.0");
}

#[test]
fn exact_fresnel_brewster_angle_rp_vanishes() {
    let theta_b = 1.5f64.atan().to_degrees();
    assert!((theta_b - 56.31).abs() < 0.01, "Brewster's angle {theta_b}");
    let c1 = cos_deg(theta_b);
    let k = refract_discriminant(c1, 1.0 / ETA);
    let (f, rs, rp) = fresnel_exact_parts(1.0f32, ETA, c1, k);
    assert!(rp <= 1e-6, "Rp at Brewster = {rp}");
    assert!(rs > 0.1 && rs < 0.2, "Rs at Brewster ≈ 0.148, got {rs}");
    assert!((f - rs / 2.0).abs() < 1e-6, "F = Rs/2 at Brewster");
    // Away from Brewster's angle Rp is clearly positive.
    for off in [-10.0, 10.0] {
        let c = cos_deg(theta_b + off);
        let k = refract_discriminant(c, 1.0 / ETA);
        let (_, _, rp) = fresnel_exact_parts(1.0f32, ETA, c, k);
        assert!(rp > 1e-4, "Rp at Brewster{off:+}° = {rp}");
    }
}

#[test]
fn critical_angle_inside_glass_below_refracts_beyond_tir() {
    let theta_c = (1.0f64 / 1.5).asin().to_degrees();
    assert!((theta_c - 41.81).abs() < 0.01, "critical angle {theta_c}");
    let e = ETA / 1.0;
    for delta in [0.05, 0.5, 5.0] {
        // Just below: refraction exists.
        let d = incident(theta_c - delta);
        let c1 = -dot(d, N);
        let k = refract_discriminant(c1, e);
        assert!(k >= 0.0, "θc−{delta}°: k = {k} must be ≥ 0");
        let (t, k2) = refract(d, N, e);
        assert_eq!(k.to_bits(), k2.to_bits(), "refract's k is refract_discriminant");
        assert!(t.is_finite(), "θc−{delta}°: refracted direction {t:?}");
        assert!(dot(t, N) < 0.0, "refracted ray continues through the surface");
        for model in [FresnelModel::Schlick, FresnelModel::Exact] {
            let de = Dielectric::of(&glass(model), N, d, false);
            assert!(!de.tir(), "θc−{delta}° {model:?}: no TIR");
            assert!(de.fresnel < 1.0, "θc−{delta}° {model:?}: F = {} < 1", de.fresnel);
            assert_eq!(de.e, ETA, "leaving: e = n1/n2 = η");
        }
        // Just beyond: total internal reflection.
        let d = incident(theta_c + delta);
        let c1 = -dot(d, N);
        let k = refract_discriminant(c1, e);
        assert!(k < 0.0, "θc+{delta}°: k = {k} must be < 0");
        assert_eq!(fresnel_schlick(ETA, 1.0, c1, k), 1.0, "Schlick F = 1 on TIR");
        assert_eq!(fresnel_exact(ETA, 1.0, c1, k), 1.0, "exact F = 1 on TIR");
        let (_, rs, rp) = fresnel_exact_parts(ETA, 1.0, c1, k);
        assert_eq!((rs, rp), (1.0, 1.0), "Rs = Rp = 1 on TIR");
        for model in [FresnelModel::Schlick, FresnelModel::Exact] {
            let de = Dielectric::of(&glass(model), N, d, false);
            assert!(de.tir(), "θc+{delta}° {model:?}: TIR");
            assert_eq!(de.fresnel, 1.0, "θc+{delta}° {model:?}: F = 1");
        }
    }
}

#[test]
fn refract_entering_glass_never_tir() {
    // From air into glass there is no critical angle, up to grazing.
    let mut th = 0.0;
    while th < 90.0 {
        let d = incident(th);
        let de = Dielectric::of(&glass(FresnelModel::Exact), N, d, true);
        assert!(!de.tir(), "entering at {th}°: k = {}", de.k);
        assert!(de.fresnel >= 0.0 && de.fresnel <= 1.0);
        th += 0.5;
    }
}

/// Checks Snell's law for one refraction, returning the worst residual.
fn check_snell(d: Vec3, n: Vec3, n1: f32, n2: f32, label: &str) {
    let e = n1 / n2;
    let (t, k) = refract(d, n, e);
    assert!(k >= 0.0, "{label}: unexpected TIR");
    let len = length(t);
    assert!((len - 1.0).abs() <= 1e-5, "{label}: |T| = {len}");
    let sin1 = length(cross(d, n));
    let sin2 = length(cross(t, n)) / len;
    assert!((n1 * sin1 - n2 * sin2).abs() <= 1e-5, "{label}: n1 sinθ1 = {} vs n2 sinθ2 = {}", n1 * sin1, n2 * sin2);
    // Coplanar with D and N.
    let plane = cross(d, n);
    if length(plane) > 1e-3 {
        let pn = normalize(plane);
        assert!(dot(t, pn).abs() <= 1e-5, "{label}: T leaves the plane of incidence by {}", dot(t, pn));
        // Same tangential direction as D.
        let dt = d - n.scale(dot(d, n));
        let tt = t - n.scale(dot(t, n));
        assert!(dot(dt, tt) >= 0.0, "{label}: tangential part flips");
    }
    assert!(dot(t, n) < 0.0, "{label}: T is on the far side of the surface");
}

#[test]
fn refract_snell_law_holds_unit_and_coplanar() {
    // Fixed angles in the x–z plane, entering and leaving (below critical).
    let theta_c = (1.0f64 / 1.5).asin().to_degrees();
    let mut th = 0.0;
    while th < 89.9 {
        check_snell(incident(th), N, 1.0, ETA, &format!("entering {th}°"));
        if th < theta_c - 0.05 {
            check_snell(incident(th), N, ETA, 1.0, &format!("leaving {th}°"));
        }
        th += 0.25;
    }
    // Random normals and directions, several indices.
    let mut r = Rng::new(17);
    for i in 0..20000 {
        let n = normalize(r.v3(-1.0, 1.0));
        let mut d = normalize(r.v3(-1.0, 1.0));
        if dot(d, n) > 0.0 {
            d = d.neg();
        }
        if !(dot(d, n) < -1e-3) {
            continue;
        }
        let eta = r.range(1.05, 2.5);
        check_snell(d, n, 1.0, eta, &format!("random #{i} entering η={eta}"));
        let k = refract_discriminant(-dot(d, n), eta);
        if k > 1e-4 {
            check_snell(d, n, eta, 1.0, &format!("random #{i} leaving η={eta}"));
        }
    }
}

#[test]
fn reflect_preserves_angle_unit_and_coplanar() {
    let mut r = Rng::new(99);
    for i in 0..20000 {
        let n = normalize(r.v3(-1.0, 1.0));
        let d = normalize(r.v3(-1.0, 1.0));
        let rr = reflect(d, n);
        let label = format!("#{i} d={d:?} n={n:?}");
        assert!((length(rr) - 1.0).abs() <= 1e-5, "{label}: |R| = {}", length(rr));
        assert!((dot(rr, n) + dot(d, n)).abs() <= 1e-5, "{label}: R·N = {} but D·N = {}", dot(rr, n), dot(d, n));
        // Tangential part kept.
        let dt = d - n.scale(dot(d, n));
        let rt = rr - n.scale(dot(rr, n));
        assert!(length(dt - rt) <= 1e-5, "{label}: tangential part changed");
        let plane = cross(d, n);
        if length(plane) > 1e-3 {
            assert!(dot(rr, normalize(plane)).abs() <= 1e-5, "{label}: R leaves the plane");
        }
    }
    // Normal incidence reverses exactly; grazing keeps exactly.
    let rr = reflect(V3::new(0.0, 0.0, -1.0), N);
    assert_eq!(rr, V3::new(0.0, 0.0, 1.0));
    let rr = reflect(V3::new(1.0, 0.0, 0.0), N);
    assert_eq!(rr, V3::new(1.0, 0.0, 0.0));
}

#[test]
fn schlick_with_sqrt_k_leaving_within_004_of_exact_both_ways() {
    let mut worst = (0.0f32, 0.0, false);
    for step in 0..=900 {
        let th = step as f64 * 0.1;
        let d = incident(th);
        let c1 = -dot(d, N);
        for entering in [true, false] {
            let (n1, n2) = if entering { (1.0f32, ETA) } else { (ETA, 1.0f32) };
            let k = refract_discriminant(c1, n1 / n2);
            let s = fresnel_schlick(n1, n2, c1, k);
            let x = fresnel_exact(n1, n2, c1, k);
            assert!((0.0..=1.0).contains(&s), "Schlick {s} at {th}° entering={entering}");
            assert!((0.0..=1.0).contains(&x), "exact {x} at {th}° entering={entering}");
            let diff = (s - x).abs();
            if diff > worst.0 {
                worst = (diff, th as f32, entering);
            }
            assert!(diff <= 0.04, "|Schlick − exact| = {diff} at {th}° entering={entering} (S={s}, F={x})");
            // The shared Dielectric event uses the same formulas.
            for (model, want) in [(FresnelModel::Schlick, s), (FresnelModel::Exact, x)] {
                let de = Dielectric::of(&glass(model), N, d, entering);
                assert_eq!(de.fresnel.to_bits(), want.to_bits(), "Dielectric::at {model:?} at {th}°");
            }
            // The exact f32 formula tracks f64 (away from the critical angle's cusp).
            if let Some((fe, _, _)) = fresnel_f64(n1 as f64, n2 as f64, th) {
                if k > 1e-3 {
                    assert!((x as f64 - fe).abs() < 1e-4, "exact {x} vs f64 {fe} at {th}° entering={entering}");
                }
            } else {
                assert_eq!(x, 1.0, "TIR per f64 at {th}° leaving");
            }
        }
    }
    assert!(worst.0 > 0.0, "the two models do differ somewhere");
}

#[test]
fn schlick_leaving_equals_schlick_entering_at_transmitted_angle() {
    // With c = √k leaving, Schlick is symmetric: F(out, θ) = F(in, θt).
    for step in 1..400 {
        let th = step as f64 * 0.1;
        let d = incident(th);
        let c1 = -dot(d, N);
        let k = refract_discriminant(c1, ETA);
        if k < 0.0 {
            break;
        }
        let out = fresnel_schlick(ETA, 1.0, c1, k);
        let ct = k.sqrt();
        let kin = refract_discriminant(ct, 1.0 / ETA);
        let inn = fresnel_schlick(1.0, ETA, ct, kin);
        assert_eq!(out.to_bits(), inn.to_bits(), "at {th}°: leaving {out} vs entering at θt {inn}");
    }
}

#[test]
fn phong_nonpositive_is_zero_positive_is_the_models_pow() {
    for x in [0.0f32, -0.0, -1e-30, -0.5, -1.0, f32::NEG_INFINITY] {
        for a in [0.5f32, 1.0, 10.0, 200.0] {
            let p = phong(x, a);
            assert_eq!(p.to_bits(), 0.0f32.to_bits(), "phong({x}, {a}) = {p} must be +0");
        }
    }
    let mut r = Rng::new(5);
    for _ in 0..50000 {
        let x = r.f();
        let a = r.range(0.1, 500.0);
        if x <= 0.0 {
            continue;
        }
        assert_eq!(phong(x, a).to_bits(), wavetrace::math::fmath::pow(x, a).to_bits(), "phong({x}, {a})");
    }
    assert_eq!(phong(1.0, 37.0), 1.0);
    assert_eq!(phong(0.5, 2.0), 0.25);
}

#[test]
fn phong_of_a_dot_rounded_above_one_stays_finite_for_huge_exponents() {
    let x = f32::from_bits(1.0f32.to_bits() + 1);
    assert_eq!(wavetrace::math::optics::phong(x, 1e6), 1.0);
    assert_eq!(wavetrace::math::optics::phong(0.5, 2.0), 0.25);
}

#[test]
fn fresnel_stays_in_unit_range_for_huge_ior_and_rounded_cosines() {
    use wavetrace::math::vec::V3;
    use wavetrace::scene::Material;
    use wavetrace::transport::shading::Dielectric;
    for fresnel in [wavetrace::math::optics::FresnelModel::Schlick, wavetrace::math::optics::FresnelModel::Exact] {
        let m = Material {
            kd: V3::new(0.0, 0.0, 0.0),
            kt: V3::new(1.0, 1.0, 1.0),
            ior: 7666.0,
            fresnel,
            ..Material::default()
        };
        // D = −N, but with components whose dot product rounds above 1.
        let n = wavetrace::math::vec::normalize(V3::new(0.3f32, 0.4, 0.866));
        let d = n.neg();
        for entering in [true, false] {
            let de = Dielectric::of(&m, n, d, entering);
            assert!(de.c1 <= 1.0);
            assert!((0.0..=1.0).contains(&de.fresnel), "{fresnel:?} entering {entering}: F = {}", de.fresnel);
        }
    }
}

#[test]
fn phong_where_is_phong_in_its_lanes_and_zero_elsewhere_at_both_widths() {
    use wavetrace::math::lanes::{F8, LANES};
    use wavetrace::math::optics::phong_where;
    let mut r = Rng::new(77);
    for _ in 0..20_000 {
        let x: [f32; LANES] = std::array::from_fn(|_| r.range(-1.2, 1.2));
        let a: [f32; LANES] = std::array::from_fn(|_| r.range(0.5, 200.0));
        let m: [bool; LANES] = std::array::from_fn(|_| r.range(0.0, 1.0) < 0.5);
        let mask = F8::from(m.map(|b| if b { f32::from_bits(u32::MAX) } else { 0.0 }));
        let got = phong_where(F8::from(x), F8::from(a), mask).to_array();
        for l in 0..LANES {
            let want = if m[l] { phong(x[l], a[l]) } else { 0.0 };
            assert_eq!(got[l].to_bits(), want.to_bits(), "lane {l}: x {} a {} m {}", x[l], a[l], m[l]);
            assert_eq!(phong_where(x[l], a[l], m[l]).to_bits(), want.to_bits());
        }
    }
}
