//! The one conservative box test of the project, used by every traversal
//! (to decide which nodes a ray enters) and by every bounded primitive (to
//! accept a hit only inside its own box): docs/MODEL.md §3.
//!
//! Per axis a ray `O + t·D` with `inv = 1/D` (exact division per component)
//! meets a box's near plane at `t_near = (near − O)·inv` and its far plane at
//! `t_far = (far − O)·inv`, where `near` is `min` when `inv ≥ 0` and `max`
//! otherwise. The interval is `[enter, exit]` with `enter = max t_near`,
//! `exit = min t_far`, each widened by a relative 2⁻²⁰, and a NaN plane
//! distance (a zero direction component with the origin on that plane) does
//! not limit it.
//!
//! Why one function for both uses: every operation here is monotonic in the
//! plane coordinates, so for a box `P ⊆ N` the interval through `P` lies
//! inside the interval through `N`. A primitive (box `P`, inside its leaf's
//! box `N`) that accepts a hit only at `t ∈ [enter_P, exit_P]` therefore
//! never reports a hit in a node the traversal may skip (entered beyond
//! `t_best`), whatever the order of visits, and brute force, the binary
//! tree, packets and the 8-wide tree all return the same hit.

use super::Aabb;
use crate::math::lanes::{Real, F8, I8};
use crate::math::vec::V3;

/// Relative widening of the slab interval, 2⁻²⁰.
const WIDEN: f32 = 1.0 / (1u32 << 20) as f32;

/// The ray's widened interval `(enter, exit)` through the box whose planes
/// are already chosen by the sign of `inv` (near, far), a box per lane.
#[inline(always)]
pub fn slab_interval<T: Real>(near: V3<T>, far: V3<T>, o: V3<T>, inv: V3<T>) -> (T, T) {
    let t_near = [(near.x - o.x) * inv.x, (near.y - o.y) * inv.y, (near.z - o.z) * inv.z];
    let t_far = [(far.x - o.x) * inv.x, (far.y - o.y) * inv.y, (far.z - o.z) * inv.z];
    // `t > enter ? t : enter`: a NaN distance compares false and leaves enter
    // (and likewise exit) as it is.
    let enter = t_near[2].max_cs(t_near[1].max_cs(t_near[0].max_cs(T::splat(f32::NEG_INFINITY))));
    let exit = t_far[2].min_cs(t_far[1].min_cs(t_far[0].min_cs(T::splat(f32::INFINITY))));
    let widen = T::splat(WIDEN);
    (enter - enter.abs() * widen, exit + exit.abs() * widen)
}

/// The node test of the traversals: `(hit, enter)` with `hit` when
/// `enter ≤ exit`, `exit > 0` and `enter ≤ t_best` (a node is skipped only
/// when entered strictly beyond the best hit, WHITTED.md §3).
#[inline(always)]
pub fn slab_planes<T: Real>(near: V3<T>, far: V3<T>, o: V3<T>, inv: V3<T>, t_best: T) -> (T::Mask, T) {
    let (enter, exit) = slab_interval(near, far, o, inv);
    let hit = enter.le(exit) & exit.gt(T::zero()) & enter.le(t_best);
    (hit, enter)
}

/// The node test's scale of far distances and limits, `1 + 2⁻¹⁸`
/// ([`node_planes`]).
pub const NODE_SCALE: f32 = 1.0 + 1.0 / (1u32 << 18) as f32;

/// Entry distances at or below `2⁻¹⁰⁰` pass [`node_planes`] whatever the
/// far side says (below it the relative bounds of its proof fail to
/// subnormal rounding).
pub const NODE_FLOOR: f32 = 1.0 / (1u128 << 100) as f32;

/// `x` moved away from zero by at least the factor [`NODE_SCALE`], exactly:
/// `x·NODE_SCALE` rounded, then one ulp farther out (zero becomes the
/// smallest subnormal of its sign; infinities and NaN stay as they are). For the far planes' reciprocal directions of
/// [`node_planes`].
#[inline]
pub fn scale_out(x: f32) -> f32 {
    let y = (x * NODE_SCALE).to_bits();
    // The next float away from zero (the magnitude's bits are ordered),
    // unless `y` is infinite or NaN; without a branch, as rays set it up.
    let finite = (y & 0x7fff_ffff) < 0x7f80_0000;
    f32::from_bits(y + finite as u32)
}

/// [`scale_out`] in each lane, bit for bit.
#[inline(always)]
pub fn scale_out8(x: F8) -> F8 {
    use wide::CmpLt;
    let y: I8 = bytemuck::cast(x * F8::splat(NODE_SCALE));
    // Both sides are non-negative, so the signed compare is the unsigned one.
    let finite = (y & I8::splat(0x7fff_ffff)).cmp_lt(I8::splat(0x7f80_0000));
    // `finite` is −1 where true: subtracting it adds the one ulp.
    bytemuck::cast(y - finite)
}

/// The limit [`node_planes`] compares entries with, for a ray whose best
/// `t` so far is `t_best`: `max(scale_out(t_best), NODE_FLOOR)`.
#[inline]
pub fn node_limit(t_best: f32) -> f32 {
    scale_out(t_best).max_cs(NODE_FLOOR)
}

/// The traversals' node test, cheaper than [`slab_planes`] and never
/// stricter: `(hit, enter)` with `enter = max t_near` (not widened) and
///
/// `hit = (enter ≤ R ∨ enter ≤ NODE_FLOOR) ∧ R > 0`, where
/// `R = min(limit, min_a (far_a − O_a)·inv_far_a)`,
///
/// `inv_far = scale_out(inv)` per axis and `limit = node_limit(t_best)`.
/// Instead of widening both ends of the interval (an `abs`, a multiply and
/// an add on the path of every visit), the far distances come out scaled
/// by `inv_far` at no cost, and the limit is scaled once per best hit.
///
/// Why it passes every box [`slab_planes`] passes (so every primitive hit
/// that test allows, by its proof): let `e, x` be the unwidened ends, `u =
/// 2⁻²⁴`, `W = 2⁻²⁰`. If `e ≤ NODE_FLOOR` (and `R > 0`, below) it passes.
/// Otherwise every quantity is a normal float, `e' = round(e − |e|·W) ≥
/// e(1 − W)(1 − u)` and `x' ≤ x(1 + W)(1 + u)`. The widened test gives
/// `x' > 0`, so `x > 0`; each far distance `round(a·inv_far)` is at least
/// `a·inv·NODE_SCALE·(1 − u)` against `round(a·inv) ≤ a·inv·(1 + u)`, and
/// `NODE_SCALE(1 − u) ≥ (1 + W)(1 + u)²/((1 − W)(1 − u))`, so `R ≥ x·(1 +
/// W)(1 + u)/((1 − W)(1 − u)) ≥ e` from `e' ≤ x'`, and `R > 0`. Likewise
/// `e' ≤ t_best` gives `e ≤ t_best/((1 − W)(1 − u)) ≤ limit`. A NaN far
/// distance (`0·∞`) is NaN in both tests and limits neither; an `inv_far`
/// that overflows to `∞` can only turn a limit into no limit.
#[inline(always)]
pub fn node_planes<T: Real>(near: V3<T>, far: V3<T>, o: V3<T>, inv: V3<T>, inv_far: V3<T>, limit: T) -> (T::Mask, T) {
    let t_near = [(near.x - o.x) * inv.x, (near.y - o.y) * inv.y, (near.z - o.z) * inv.z];
    let t_far = [(far.x - o.x) * inv_far.x, (far.y - o.y) * inv_far.y, (far.z - o.z) * inv_far.z];
    let enter = t_near[2].max_cs(t_near[1].max_cs(t_near[0].max_cs(T::splat(f32::NEG_INFINITY))));
    let reach = t_far[2].min_cs(t_far[1].min_cs(t_far[0].min_cs(limit)));
    let hit = (enter.le(reach) | enter.le(T::splat(NODE_FLOOR))) & reach.gt(T::zero());
    (hit, enter)
}

/// The near and far planes of the box `[min, max]` for rays with reciprocal
/// direction `inv`, per lane (picking a plane is exact).
#[inline(always)]
pub fn box_planes<T: Real>(min: V3<T>, max: V3<T>, inv: V3<T>) -> (V3<T>, V3<T>) {
    let pick = |i: T, lo: T, hi: T| {
        let neg = i.lt(T::zero());
        (T::select(neg, hi, lo), T::select(neg, lo, hi))
    };
    let (nx, fx) = pick(inv.x, min.x, max.x);
    let (ny, fy) = pick(inv.y, min.y, max.y);
    let (nz, fz) = pick(inv.z, min.z, max.z);
    (V3::new(nx, ny, nz), V3::new(fx, fy, fz))
}

/// [`slab_planes`] for a box given by its corners.
#[inline(always)]
pub fn slab<T: Real>(min: [f32; 3], max: [f32; 3], o: V3<T>, inv: V3<T>, t_best: T) -> (T::Mask, T) {
    let (near, far) = box_planes(V3::splat(V3::from_array(min)), V3::splat(V3::from_array(max)), inv);
    slab_planes(near, far, o, inv, t_best)
}

/// The primitive-side rule: `t` lies in the ray's widened interval through
/// the primitive's own padded box (planes chosen as for [`slab_planes`]).
#[inline(always)]
pub fn within_box<T: Real>(near: V3<T>, far: V3<T>, o: V3<T>, inv: V3<T>, t: T) -> T::Mask {
    let (enter, exit) = slab_interval(near, far, o, inv);
    t.ge(enter) & t.le(exit)
}

/// A primitive's padded box, as the clip of its hits takes it: its planes
/// already chosen by the ray's direction signs ([`Planes`]), or its corners
/// ([`Corners`]), from which [`box_planes`] chooses them only when some lane
/// has a hit to clip. (Choosing a plane is exact: both give the same bits.)
pub trait ClipBox<T: Real>: Copy {
    /// The near and far planes for rays with reciprocal direction `inv`.
    fn planes(self, inv: V3<T>) -> (V3<T>, V3<T>);
}

/// A box's near and far planes, chosen by the ray.
#[derive(Clone, Copy, Debug)]
pub struct Planes<T>(pub V3<T>, pub V3<T>);

/// A box's `min` and `max` corners.
#[derive(Clone, Copy, Debug)]
pub struct Corners<T>(pub V3<T>, pub V3<T>);

impl<T: Real> ClipBox<T> for Planes<T> {
    #[inline(always)]
    fn planes(self, _inv: V3<T>) -> (V3<T>, V3<T>) {
        (self.0, self.1)
    }
}

impl<T: Real> ClipBox<T> for Corners<T> {
    #[inline(always)]
    fn planes(self, inv: V3<T>) -> (V3<T>, V3<T>) {
        box_planes(self.0, self.1, inv)
    }
}

/// `mask & within_box(..)`, the rule every bounded primitive applies to its
/// candidate hit; the box's planes and the interval are only computed when
/// some lane is still a hit (most tests miss, and the answer is the same
/// either way).
#[inline(always)]
pub fn clip<T: Real>(mask: T::Mask, b: impl ClipBox<T>, o: V3<T>, inv: V3<T>, t: T) -> T::Mask {
    if T::mask_any(mask) {
        let (near, far) = b.planes(inv);
        mask & within_box(near, far, o, inv, t)
    } else {
        mask
    }
}

/// Pad a box by a small relative margin, `1e-5·(extent + max |coordinate|)`
/// per axis plus the smallest normal float, so that rounding in a primitive
/// test near the box's faces still lands inside it. A box that is not finite
/// becomes all of space (the BVH keeps such primitives aside, tested by
/// every ray, so their clip must not reject anything).
pub fn pad(b: Aabb) -> Aabb {
    if b.is_empty() || !b.min.is_finite() || !b.max.is_finite() {
        return Aabb::EVERYTHING;
    }
    let e = b.max - b.min;
    let m = |lo: f32, hi: f32, ext: f32| {
        let p = 1e-5 * (ext + lo.abs().max_cs(hi.abs())) + f32::MIN_POSITIVE;
        (lo - p, hi + p)
    };
    let (x0, x1) = m(b.min.x, b.max.x, e.x);
    let (y0, y1) = m(b.min.y, b.max.y, e.y);
    let (z0, z1) = m(b.min.z, b.max.z, e.z);
    Aabb { min: V3::new(x0, y0, z0), max: V3::new(x1, y1, z1) }
}

#[cfg(test)]
mod scale_out_tests {
    use super::*;
    use crate::math::lanes::LANES;

    /// [`scale_out8`] is [`scale_out`] in every lane: the edges (zeros,
    /// subnormals, the largest finite values, infinities, NaN) and every
    /// 4099th bit pattern.
    #[test]
    fn scale_out8_is_scale_out_per_lane() {
        let mut xs: Vec<f32> = vec![0.0, -0.0, 1.0e-45, -1.0e-45, f32::MIN_POSITIVE, f32::MAX, -f32::MAX];
        xs.extend([f32::INFINITY, f32::NEG_INFINITY, f32::NAN, f32::MAX / NODE_SCALE, -f32::MAX / NODE_SCALE]);
        xs.extend((0..=u32::MAX).step_by(4099).map(f32::from_bits));
        for c in xs.chunks(LANES) {
            let mut lanes = [0.0f32; LANES];
            lanes[..c.len()].copy_from_slice(c);
            let got = scale_out8(F8::from(lanes)).to_array();
            for (x, g) in lanes.iter().zip(got) {
                let want = scale_out(*x);
                // NaN payloads pass through both as they are.
                assert_eq!(want.to_bits(), g.to_bits(), "x = {x:e} ({:#x})", x.to_bits());
            }
        }
    }
}
