//! A three-component vector over any lane width, with every reduction written
//! out in one fixed order (`x + y + z`, left to right), so the scalar and the
//! 8-wide engines sum in the same order. glam's `dot`/`normalize` are banned
//! in shared formulas (clippy.toml): glam normalizes by a reciprocal, and its
//! reductions need not keep this order.

use crate::math::lanes::{Real, F8};
use std::ops::{Add, Mul, Sub};

#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct V3<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

/// The scalar vector used by scenes and the reference engine.
pub type Vec3 = V3<f32>;
/// Eight vectors, one per lane.
pub type Vec3x8 = V3<F8>;

impl<T> V3<T> {
    #[inline(always)]
    pub const fn new(x: T, y: T, z: T) -> Self {
        V3 { x, y, z }
    }
}

impl<T: Real> V3<T> {
    #[inline(always)]
    pub fn splat(v: Vec3) -> Self {
        V3::new(T::splat(v.x), T::splat(v.y), T::splat(v.z))
    }
    #[inline(always)]
    pub fn scale(self, s: T) -> Self {
        V3::new(self.x * s, self.y * s, self.z * s)
    }
    /// Per-channel product `a ⊙ b`.
    #[inline(always)]
    pub fn hadamard(self, o: Self) -> Self {
        V3::new(self.x * o.x, self.y * o.y, self.z * o.z)
    }
    /// Sign flip of every component (named like [`Real::neg`], which it calls).
    #[allow(clippy::should_implement_trait)]
    #[inline(always)]
    pub fn neg(self) -> Self {
        V3::new(self.x.neg(), self.y.neg(), self.z.neg())
    }
    #[inline(always)]
    pub fn select(m: T::Mask, a: Self, b: Self) -> Self {
        V3::new(T::select(m, a.x, b.x), T::select(m, a.y, b.y), T::select(m, a.z, b.z))
    }
}

impl<T: Real> Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl<T: Real> Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl<T: Real> Mul<T> for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: T) -> Self {
        self.scale(s)
    }
}

/// `a·b = (a.x·b.x + a.y·b.y) + a.z·b.z`.
#[inline(always)]
pub fn dot<T: Real>(a: V3<T>, b: V3<T>) -> T {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// `a × b`, each component `p − q` of two products.
#[inline(always)]
pub fn cross<T: Real>(a: V3<T>, b: V3<T>) -> V3<T> {
    V3::new(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x)
}

/// `|a| = √(a·a)`.
#[inline(always)]
pub fn length<T: Real>(a: V3<T>) -> T {
    dot(a, a).sqrt()
}

/// `a / |a|`, dividing each component (no reciprocal, which would round twice).
/// The zero vector gives NaN components; callers that can see one check first.
#[inline(always)]
pub fn normalize<T: Real>(a: V3<T>) -> V3<T> {
    let l = length(a);
    V3::new(a.x / l, a.y / l, a.z / l)
}

impl Vec3 {
    pub const ZERO: Vec3 = V3::new(0.0, 0.0, 0.0);
    pub const ONE: Vec3 = V3::new(1.0, 1.0, 1.0);
    /// True when any channel is non-zero (NaN counts as non-zero).
    #[inline(always)]
    pub fn is_nonzero(self) -> bool {
        self.x != 0.0 || self.y != 0.0 || self.z != 0.0
    }
    pub fn max_abs(self) -> f32 {
        self.x.abs().max_cs(self.y.abs()).max_cs(self.z.abs())
    }
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
    pub fn to_array(self) -> [f32; 3] {
        [self.x, self.y, self.z]
    }
    pub fn from_array(a: [f32; 3]) -> Self {
        V3::new(a[0], a[1], a[2])
    }
}

impl Vec3x8 {
    /// Lane `i` as a scalar vector.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> Vec3 {
        V3::new(self.x.to_array()[i], self.y.to_array()[i], self.z.to_array()[i])
    }
    /// Every lane as a scalar vector (one store per component).
    #[inline(always)]
    pub fn lanes(&self) -> [Vec3; crate::math::lanes::LANES] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|i| V3::new(x[i], y[i], z[i]))
    }
}
