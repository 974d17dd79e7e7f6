//! A ray as the primitive tests take it: origin, direction, and the per-ray
//! constants that every test of the same ray shares, computed once.

use crate::math::lanes::{Real, F8};
use crate::math::vec::{Vec3, V3};

/// A ray `O + t·D` (one per lane) with `inv = 1/D` per component (exact
/// division, for the box test of [`super::slab`]) and the shear of the
/// watertight triangle test (Woop, Benthin and Wald 2013): the axis `kz`
/// where `|D|` is largest (x on a tie, then y), the other two `kx, ky` in
/// cyclic order after it, and `Sx = D_kx·inv_kz`, `Sy = D_ky·inv_kz`,
/// `Sz = inv_kz`.
#[derive(Clone, Copy, Debug)]
pub struct Ray<T: Real> {
    pub o: V3<T>,
    pub d: V3<T>,
    pub inv: V3<T>,
    /// `kz` is x (`kz_x`), y (`kz_y`), or z (neither).
    pub kz_x: T::Mask,
    pub kz_y: T::Mask,
    /// `kz` when every lane has the same one (0, 1, 2 for x, y, z; 3 when
    /// the lanes differ): then picking a component needs no per-lane select.
    pub k: u8,
    pub sx: T,
    pub sy: T,
    pub sz: T,
}

impl<T: Real> Ray<T> {
    #[inline(always)]
    pub fn new(o: V3<T>, d: V3<T>) -> Self {
        let one = T::one();
        let inv = V3::new(one / d.x, one / d.y, one / d.z);
        let (ax, ay, az) = (d.x.abs(), d.y.abs(), d.z.abs());
        let kz_x = ax.ge(ay) & ax.ge(az);
        let kz_y = !kz_x & ay.ge(az);
        let k = if T::mask_all(kz_x) {
            0
        } else if T::mask_all(kz_y) {
            1
        } else if !T::mask_any(kz_x | kz_y) {
            2
        } else {
            3
        };
        let mut r = Ray { o, d, inv, kz_x, kz_y, k, sx: one, sy: one, sz: one };
        let inv_kz = r.kz(inv);
        r.sx = r.kx(d) * inv_kz;
        r.sy = r.ky(d) * inv_kz;
        r.sz = inv_kz;
        r
    }

    /// Component `kz` of `v` (picking a component is exact, however it is done).
    #[inline(always)]
    pub fn kz(&self, v: V3<T>) -> T {
        match self.k {
            0 => v.x,
            1 => v.y,
            2 => v.z,
            _ => T::select(self.kz_x, v.x, T::select(self.kz_y, v.y, v.z)),
        }
    }
    /// Component `kx = (kz + 1) mod 3` of `v`.
    #[inline(always)]
    pub fn kx(&self, v: V3<T>) -> T {
        match self.k {
            0 => v.y,
            1 => v.z,
            2 => v.x,
            _ => T::select(self.kz_x, v.y, T::select(self.kz_y, v.z, v.x)),
        }
    }
    /// Component `ky = (kz + 2) mod 3` of `v`.
    #[inline(always)]
    pub fn ky(&self, v: V3<T>) -> T {
        match self.k {
            0 => v.z,
            1 => v.x,
            2 => v.y,
            _ => T::select(self.kz_x, v.z, T::select(self.kz_y, v.x, v.y)),
        }
    }
}

impl Ray<f32> {
    /// The ray in all eight lanes (one ray against eight primitives).
    #[inline(always)]
    pub fn splat8(&self) -> Ray<F8> {
        let m = |b: bool| <F8 as Real>::mask_splat(b);
        Ray {
            o: V3::splat(self.o),
            d: V3::splat(self.d),
            inv: V3::splat(self.inv),
            kz_x: m(self.kz_x),
            kz_y: m(self.kz_y),
            k: self.k,
            sx: F8::splat(self.sx),
            sy: F8::splat(self.sy),
            sz: F8::splat(self.sz),
        }
    }
}

impl Ray<F8> {
    /// Lane `i` as a scalar ray: bit for bit `Ray::<f32>::new(o_i, d_i)`.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> Ray<f32> {
        let f = |v: F8| v.to_array()[i];
        let v = |v: V3<F8>| -> Vec3 { V3::new(f(v.x), f(v.y), f(v.z)) };
        Ray {
            o: v(self.o),
            d: v(self.d),
            inv: v(self.inv),
            kz_x: crate::math::lanes::mask_lane(self.kz_x, i),
            kz_y: crate::math::lanes::mask_lane(self.kz_y, i),
            k: if crate::math::lanes::mask_lane(self.kz_x, i) {
                0
            } else if crate::math::lanes::mask_lane(self.kz_y, i) {
                1
            } else {
                2
            },
            sx: f(self.sx),
            sy: f(self.sy),
            sz: f(self.sz),
        }
    }
}
