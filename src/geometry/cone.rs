use super::slab::{clip, pad, ClipBox, Corners};
use super::{in_range, safe_normalize, Aabb, Candidate, Ray};
use crate::math::lanes::Real;
use crate::math::vec::{dot, length, Vec3, V3};

/// An open cone (or cylinder, `r0 = r1`) from `base` (radius `r0`) to
/// `base + h·axis` (radius `r1`), no end caps.
#[derive(Clone, Debug)]
pub struct Cone {
    pub base: Vec3,
    pub apex: Vec3,
    /// Unit axis.
    pub axis: Vec3,
    pub height: f32,
    pub r0: f32,
    pub r1: f32,
    /// `k = (r1 − r0)/h`, the radius gained per unit of height.
    pub slope: f32,
    /// The middle of the axis, where rays are re-origined.
    pub mid: Vec3,
    /// The padded box of [`Cone::bounds`], inside which every hit lies.
    pub clip: Aabb,
}

impl Cone {
    /// `base ≠ apex`, radii ≥ 0, not both 0 (the loaders check).
    pub fn new(base: Vec3, r0: f32, apex: Vec3, r1: f32) -> Self {
        let a = apex - base;
        let height = length(a);
        let axis = V3::new(a.x / height, a.y / height, a.z / height);
        let slope = (r1 - r0) / height;
        let mut c = Cone { base, apex, axis, height, r0, r1, slope, mid: (base + apex).scale(0.5), clip: Aabb::EMPTY };
        c.clip = pad(c.bounds());
        c
    }

    /// The ray is first moved to its closest approach to the axis line,
    /// `t_s = −(W₀·D⊥)/(D⊥·D⊥)` with `W₀ = O − base`, `D⊥ = D − (D·a)·a`
    /// (or, for a ray along the axis, to its point nearest the middle `M`),
    /// `O' = O + t_s·D`, so a far origin does not cancel the quadratic's
    /// precision away; then with `W = O' − base`,
    /// axial parts `da = D·a`, `wa = W·a`, radial parts `Dr = D − da·a`,
    /// `Wr = W − wa·a`, and radius `ρ(s) = r0 + k·s`:
    /// `A = Dr·Dr − k²da²`, `B = Dr·Wr − k·da·ρ(wa)`, `C = Wr·Wr − ρ(wa)²`,
    /// `A·t'² + 2B·t' + C = 0`, solved without cancellation (Ray Tracing
    /// Gems, ch. 7): `q = −(B + sign(B)·√(B² − AC))`, roots `q/A` and `C/q`.
    /// So a ray parallel to a generator line (`A = 0`, the equation is linear)
    /// still finds its root `−C/(2B)`, and a nearly parallel one (tiny `A`)
    /// keeps the near root exact while the far one goes to ±∞. Then
    /// `t = t_s + t'`, the nearer root whose axial coordinate `s = wa + t'·da`
    /// lies in `[0, h]` and whose `t` lies within the ray's interval through
    /// the cone's padded box.
    #[inline(always)]
    pub fn intersect<T: Real>(&self, ray: &Ray<T>, t_max: T) -> Candidate<T> {
        let c = ConeLanes {
            base: V3::splat(self.base),
            axis: V3::splat(self.axis),
            mid: V3::splat(self.mid),
            height: T::splat(self.height),
            r0: T::splat(self.r0),
            slope: T::splat(self.slope),
        };
        intersect_cone_lanes(&c, Corners(V3::splat(self.clip.min), V3::splat(self.clip.max)), ray, t_max)
    }

    /// Outward normal: the radial direction tilted by the slope,
    /// `normalize(R − k·ρ(s)·a)` with `R` the radial offset of `p`.
    pub fn normal(&self, p: Vec3) -> Vec3 {
        let w = p - self.base;
        let s = dot(w, self.axis);
        let r = w - self.axis.scale(s);
        let rho = self.r0 + self.slope * s;
        safe_normalize(r - self.axis.scale(self.slope * rho))
    }

    /// Conservative bounds: the boxes of the two end discs, grown by their radii.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for (c, r) in [(self.base, self.r0), (self.apex, self.r1)] {
            let e = V3::new(r, r, r);
            b.grow(c - e);
            b.grow(c + e);
        }
        b
    }
}

/// The values of a cone per lane, as [`intersect_cone_lanes`] takes them
/// (the fields of [`Cone`] of the same names).
#[derive(Clone, Copy, Debug)]
pub struct ConeLanes<T> {
    pub base: V3<T>,
    pub axis: V3<T>,
    pub mid: V3<T>,
    pub height: T,
    pub r0: T,
    pub slope: T,
}

/// [`Cone::intersect`] with a cone per lane: the same operations in the
/// same order, so a lane's bits are the one-cone test's. `near`, `far` are
/// the planes of each cone's padded clip box for this ray.
#[inline(always)]
pub fn intersect_cone_lanes<T: Real>(c: &ConeLanes<T>, b: impl ClipBox<T>, ray: &Ray<T>, t_max: T) -> Candidate<T> {
    let (o, d) = (ray.o, ray.d);
    let a = c.axis;
    let k = c.slope;
    let h = c.height;
    /* re-origin near the cone: at the ray's closest approach to the axis
    line (at its point nearest the middle for rays along the axis) */
    let dd = dot(d, d);
    let w0 = o - c.base;
    let dr0 = d - a.scale(dot(d, a));
    let den = dot(dr0, dr0);
    // `−(W₀·D⊥)/(D⊥·D⊥)` or `((M − O)·D)/(D·D)`: one division of the chosen
    // numerator by the chosen denominator, the chosen quotient's bits.
    let axial = den.gt(T::splat(1e-6) * dd);
    let ts = T::select(axial, dot(w0, dr0).neg(), dot(c.mid - o, d)) / T::select(axial, den, dd);
    let o2 = o + d.scale(ts);
    /* axial and radial parts */
    let w = o2 - c.base;
    let da = dot(d, a);
    let wa = dot(w, a);
    let dr = d - a.scale(da);
    let wr = w - a.scale(wa);
    let rho = c.r0 + k * wa;
    /* quadratic */
    let qa = dot(dr, dr) - k * k * (da * da);
    let qb = dot(dr, wr) - k * da * rho;
    let qc = dot(wr, wr) - rho * rho;
    let disc = qb * qb - qa * qc;
    let real = disc.ge(T::zero());
    if !T::mask_any(real) {
        // No lane has real roots: the roots' divisions and clips are skipped
        // (in the scalar test too: rings_s7's reference, -5% instructions).
        // A miss reports t = u = 0 either way, so a lane whose scalar test
        // exits here has its bits whatever the other lanes do.
        return Candidate { mask: real, t: T::zero(), u: T::zero(), v: T::zero() };
    }
    let sq = disc.sqrt();
    let q = T::select(qb.lt(T::zero()), sq - qb, (qb + sq).neg());
    let u0 = q / qa;
    let u1 = qc / q;
    // A NaN root (0/0) fails the range tests below; the other root is still tried.
    let (ulo, uhi) = (u0.min_cs(u1), u1.max_cs(u0));
    let (lo, hi) = (ts + ulo, ts + uhi);
    /* height range, nearer root first */
    let s_lo = wa + ulo * da;
    let s_hi = wa + uhi * da;
    let ok_lo = clip(in_range(lo, t_max) & s_lo.ge(T::zero()) & s_lo.le(h), b, o, ray.inv, lo);
    let ok_hi = clip(in_range(hi, t_max) & s_hi.ge(T::zero()) & s_hi.le(h), b, o, ray.inv, hi);
    let t = T::select(ok_lo, lo, hi);
    let s = T::select(ok_lo, s_lo, s_hi);
    let mask = real & (ok_lo | ok_hi);
    Candidate { mask, t: T::select(mask, t, T::zero()), u: T::select(mask, s, T::zero()), v: T::zero() }
}
