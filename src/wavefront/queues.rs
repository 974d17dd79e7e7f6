//! Structure-of-arrays ray queues. Each field is a [`Column`]: a vector of
//! 32-byte-aligned, `Pod` blocks of [`LANES`] values, so a kernel loads lane
//! block `b` of a field as one `f32x8` with no gather and no copy. A queue's
//! length need not be a multiple of the lane width; the last block's extra
//! lanes are padding, masked off by [`mask_first`]. A vector field is a
//! [`V3Column`] (three columns: one `load8` gives a `Vec3x8`).
//!
//! Each queue is declared once, by the `soa_queue!` macro, together with its
//! work item: a plain struct with one field per column. Stages push and read
//! whole items (`push(item)`, `get(i)`), as pbrt-v4's work queues do, or
//! append the chosen lanes of an 8-wide group (`append8`), and kernels load
//! lane blocks of single columns.

use crate::geometry::RayHit1;
use crate::math::lanes::{mask_first, F8, I8, LANES};
use crate::math::vec::{Vec3, Vec3x8, V3};
use bytemuck::{Pod, Zeroable};

/// One lane block of a column: `LANES` values, 32-byte aligned.
#[repr(C, align(32))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block<T: Copy>(pub [T; LANES]);

// SAFETY: `[T; LANES]` of a Pod `T` with `align(32)` and size 32·k has no padding
// for the 4-byte types used here (32 bytes exactly).
unsafe impl Zeroable for Block<f32> {}
unsafe impl Pod for Block<f32> {}
unsafe impl Zeroable for Block<u32> {}
unsafe impl Pod for Block<u32> {}
unsafe impl Zeroable for Block<i32> {}
unsafe impl Pod for Block<i32> {}
const _: () = assert!(std::mem::size_of::<Block<f32>>() == 32 && std::mem::align_of::<Block<f32>>() == 32);
const _: () = assert!(std::mem::size_of::<Block<u32>>() == 32);

/// One field of a queue, stored in lane blocks.
#[derive(Clone, Debug, Default)]
pub struct Column<T: Copy + Pod> {
    blocks: Vec<Block<T>>,
}

impl<T: Copy + Pod + Default> Column<T>
where
    Block<T>: Pod,
{
    /// Value `i`. The queue's stages index only below its length, and every
    /// column is resized with it, so the check is a debug assertion.
    #[inline(always)]
    pub fn get(&self, i: usize) -> T {
        debug_assert!(i / LANES < self.blocks.len());
        // SAFETY: `i` is below the queue length, and `resize` keeps
        // `blocks.len() · LANES` at or above it.
        unsafe { self.blocks.get_unchecked(i / LANES).0[i % LANES] }
    }
    #[inline(always)]
    pub fn set(&mut self, i: usize, v: T) {
        debug_assert!(i / LANES < self.blocks.len());
        // SAFETY: as in `get`.
        unsafe { self.blocks.get_unchecked_mut(i / LANES).0[i % LANES] = v }
    }
    /// Make room for `n` values (whole blocks, zero-filled padding).
    #[inline(always)]
    pub fn resize(&mut self, n: usize) {
        let blocks = n.div_ceil(LANES);
        let zero = Block([T::default(); LANES]);
        if blocks == self.blocks.len() + 1 {
            // One more block, as `push` asks for (inlined, no loop).
            self.blocks.push(zero);
        } else {
            self.blocks.resize(blocks, zero);
        }
    }
    /// Become the values of `src` at the indices `order` (each below
    /// `src`'s queue length), in that order, zero-padded to whole blocks.
    /// Block by block: eight indices, one gather, one store (AVX2's
    /// `vpgatherdd`; elsewhere eight loads). A `resize` and then a `set`
    /// per value had zero-filled every block before writing it; that
    /// gather was 4.6% of a mount_s6 frame's instructions (257²).
    pub fn gather(&mut self, src: &Self, order: &[u32]) {
        let words: &[u32] = bytemuck::cast_slice(&src.blocks);
        debug_assert!(order.iter().all(|&j| (j as usize) < words.len()));
        self.blocks.clear();
        self.blocks.reserve(order.len().div_ceil(LANES));
        let mut chunks = order.chunks_exact(LANES);
        for c in &mut chunks {
            let idx: &[u32; LANES] = c.try_into().expect("a whole chunk");
            self.blocks.push(bytemuck::cast(gather8(words, idx)));
        }
        let tail = chunks.remainder();
        if !tail.is_empty() {
            let mut b = [0u32; LANES];
            for (x, &j) in b.iter_mut().zip(tail) {
                *x = words[j as usize];
            }
            self.blocks.push(bytemuck::cast(b));
        }
    }
    /// Make room for `n` values without reallocating later: the capacity
    /// becomes exactly the blocks `n` needs, if it was less.
    pub fn reserve(&mut self, n: usize) {
        self.blocks.reserve_exact(n.div_ceil(LANES).saturating_sub(self.blocks.len()));
    }
    #[inline(always)]
    pub fn blocks(&self) -> &[Block<T>] {
        &self.blocks
    }
    pub fn as_slice(&self) -> &[T] {
        bytemuck::cast_slice(&self.blocks)
    }
    pub fn capacity_bytes(&self) -> usize {
        self.blocks.capacity() * std::mem::size_of::<Block<T>>()
    }
}

impl Column<f32> {
    /// Lane block `b` as an `f32x8`.
    #[inline(always)]
    pub fn load8(&self, b: usize) -> F8 {
        bytemuck::cast(self.blocks[b])
    }
    #[inline(always)]
    pub fn store8(&mut self, b: usize, v: F8) {
        self.blocks[b] = bytemuck::cast(v);
    }
}

impl Column<i32> {
    #[inline(always)]
    pub fn load8(&self, b: usize) -> I8 {
        bytemuck::cast(self.blocks[b])
    }
    #[inline(always)]
    pub fn store8(&mut self, b: usize, v: I8) {
        self.blocks[b] = bytemuck::cast(v);
    }
}

/// Where the set lanes of an 8-lane group go when they are appended to a
/// queue at position `at`: the `n` set lanes of `bits`, in lane order, to
/// positions `at .. at + n` (so a stage that made eight rays at once queues
/// the ones it spawned without writing them lane by lane).
#[derive(Clone, Copy, Debug)]
pub struct Append {
    pub at: usize,
    pub n: usize,
    /// For output lane `j` of the rotated block (`j = (at + k) mod 8` for the
    /// `k`-th set lane): the source lane.
    perm: [u32; LANES],
}

impl Append {
    #[inline(always)]
    pub fn new(bits: u32, at: usize) -> Self {
        let bits = bits & ((1 << LANES) - 1);
        if bits == (1 << LANES) - 1 && at.is_multiple_of(LANES) {
            // A whole block in place: every lane to itself.
            return Append { at, n: LANES, perm: std::array::from_fn(|j| j as u32) };
        }
        // Byte `k` of the table's entry is the `k`-th set lane; rotating the
        // word by `r` bytes puts it at output lane `(r + k) mod 8`.
        let c = COMPRESS[bits as usize].rotate_left(8 * (at % LANES) as u32);
        let perm = std::array::from_fn(|j| (c >> (8 * j)) as u8 as u32);
        Append { at, n: bits.count_ones() as usize, perm }
    }
}

/// Per 8-lane mask: its set lanes in order, one per byte (the rest zero).
static COMPRESS: [u64; 1 << LANES] = {
    let mut t = [0u64; 1 << LANES];
    let mut bits = 0;
    while bits < 1 << LANES {
        let (mut rest, mut k, mut w) = (bits as u32, 0, 0u64);
        while rest != 0 {
            w |= (rest.trailing_zeros() as u64) << (8 * k);
            rest &= rest - 1;
            k += 1;
        }
        t[bits] = w;
        bits += 1;
    }
    t
};

impl<T: Copy + Pod + Default> Column<T>
where
    Block<T>: Pod,
{
    /// Write the lanes `a` selects of `v` at `a.at ..`, where the column's
    /// blocks end at the block holding `a.at − 1` (exactly what its length
    /// `a.at` needs), and grow it by the blocks they start: with AVX2 one
    /// lane permute and at most two block blends, a new block pushed
    /// whole (not zero-filled first); elsewhere [`Column::resize`] and lane
    /// by lane. Either moves the same bits; padding lanes past the end are
    /// zero.
    #[inline(always)]
    pub fn append(&mut self, a: &Append, v: [T; LANES]) {
        debug_assert_eq!(self.blocks.len(), a.at.div_ceil(LANES));
        #[cfg(target_feature = "avx2")]
        {
            use core::arch::x86_64::{__m256, __m256i, _mm256_blendv_ps, _mm256_permutevar8x32_ps, _mm256_setzero_ps};
            if a.n == 0 {
                return;
            }
            let (b, r) = (a.at / LANES, a.at % LANES);
            if a.n == LANES && r == 0 {
                // A whole new block (`perm` is then the identity).
                self.blocks.push(Block(v));
                return;
            }
            // Lane masks: `r ≤ j < r + n` in this block, `j < r + n − 8` in the next.
            let lanes = |lo: usize, hi: usize| -> __m256 {
                bytemuck::cast(std::array::from_fn::<u32, LANES, _>(|j| if j >= lo && j < hi { u32::MAX } else { 0 }))
            };
            let src: __m256 = bytemuck::cast(v);
            let perm: __m256i = bytemuck::cast(a.perm);
            // SAFETY: the crate is built with AVX2 here; register operations only.
            let rotated = unsafe { _mm256_permutevar8x32_ps(src, perm) };
            if r == 0 {
                // The lanes start a new block, zero past them.
                // SAFETY: as above.
                let first = unsafe { _mm256_blendv_ps(_mm256_setzero_ps(), rotated, lanes(0, a.n)) };
                self.blocks.push(bytemuck::cast(first));
                return;
            }
            let here: __m256 = bytemuck::cast(self.blocks[b]);
            // SAFETY: as above.
            self.blocks[b] = bytemuck::cast(unsafe { _mm256_blendv_ps(here, rotated, lanes(r, r + a.n)) });
            if r + a.n > LANES {
                // SAFETY: as above.
                let next = unsafe { _mm256_blendv_ps(_mm256_setzero_ps(), rotated, lanes(0, r + a.n - LANES)) };
                self.blocks.push(bytemuck::cast(next));
            }
        }
        #[cfg(not(target_feature = "avx2"))]
        {
            self.resize(a.at + a.n);
            for k in 0..a.n {
                let j = (a.at + k) % LANES;
                self.set(a.at + k, v[a.perm[j] as usize]);
            }
        }
    }
}

impl V3Column {
    /// [`Column::append`] of each component.
    #[inline(always)]
    pub fn append(&mut self, a: &Append, v: Vec3x8) {
        self.x.append(a, v.x.to_array());
        self.y.append(a, v.y.to_array());
        self.z.append(a, v.z.to_array());
    }
}

/// A vector field: one [`Column`] per component.
#[derive(Clone, Debug, Default)]
pub struct V3Column {
    pub x: Column<f32>,
    pub y: Column<f32>,
    pub z: Column<f32>,
}

impl V3Column {
    /// Vector `i`.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Vec3 {
        V3::new(self.x.get(i), self.y.get(i), self.z.get(i))
    }
    /// Lane block `b` as eight vectors.
    #[inline(always)]
    pub fn load8(&self, b: usize) -> Vec3x8 {
        V3::new(self.x.load8(b), self.y.load8(b), self.z.load8(b))
    }
}

/// `words[idx[l]]` for each lane `l`; every index is below `words.len()`
/// (a debug assertion of [`Column::gather`]; checked by the indexing where
/// no gather instruction is used).
#[inline(always)]
fn gather8(words: &[u32], idx: &[u32; LANES]) -> [u32; LANES] {
    #[cfg(target_feature = "avx2")]
    {
        use core::arch::x86_64::*;
        // SAFETY: AVX2 is enabled at compile time here; the callers pass
        // indices below `words.len()` (a reorder's permutation of a queue's
        // positions, below its length, which its columns cover), so each
        // lane reads a `u32` inside `words`; the offsets fit an `i32`
        // (queues hold far fewer than 2^31 values).
        unsafe {
            let vi = _mm256_loadu_si256(idx.as_ptr() as *const __m256i);
            bytemuck::cast(_mm256_i32gather_epi32::<4>(words.as_ptr() as *const i32, vi))
        }
    }
    #[cfg(not(target_feature = "avx2"))]
    {
        idx.map(|j| words[j as usize])
    }
}

/// A type a queue field can hold, and the column that stores it.
pub trait Field: Copy {
    type Column: Clone + std::fmt::Debug + Default;
    fn get(c: &Self::Column, i: usize) -> Self;
    fn set(c: &mut Self::Column, i: usize, v: Self);
    fn resize(c: &mut Self::Column, n: usize);
    /// [`Column::gather`].
    fn gather(c: &mut Self::Column, src: &Self::Column, order: &[u32]);
    fn reserve(c: &mut Self::Column, n: usize);
    fn capacity_bytes(c: &Self::Column) -> usize;
    /// Eight values side by side, as an 8-wide stage holds them.
    type Lanes: Copy;
    /// Write the lanes `a` selects at `a.at ..` ([`Column::append`]).
    fn append(c: &mut Self::Column, a: &Append, v: Self::Lanes);
}

/// The column of a field of type `T`.
pub type ColumnOf<T> = <T as Field>::Column;

macro_rules! lane_field {
    ($($t:ty),*) => {$(
        impl Field for $t {
            type Column = Column<$t>;
            #[inline(always)]
            fn get(c: &Column<$t>, i: usize) -> $t {
                c.get(i)
            }
            #[inline(always)]
            fn set(c: &mut Column<$t>, i: usize, v: $t) {
                c.set(i, v)
            }
            #[inline(always)]
            fn resize(c: &mut Column<$t>, n: usize) {
                c.resize(n)
            }
            fn gather(c: &mut Column<$t>, src: &Column<$t>, order: &[u32]) {
                c.gather(src, order)
            }
            fn reserve(c: &mut Column<$t>, n: usize) {
                c.reserve(n)
            }
            fn capacity_bytes(c: &Column<$t>) -> usize {
                c.capacity_bytes()
            }
            type Lanes = [$t; LANES];
            #[inline(always)]
            fn append(c: &mut Column<$t>, a: &Append, v: [$t; LANES]) {
                c.append(a, v)
            }
        }
    )*};
}
lane_field!(f32, u32, i32);

impl Field for Vec3 {
    type Column = V3Column;
    #[inline(always)]
    fn get(c: &V3Column, i: usize) -> Vec3 {
        c.get(i)
    }
    #[inline(always)]
    fn set(c: &mut V3Column, i: usize, v: Vec3) {
        c.x.set(i, v.x);
        c.y.set(i, v.y);
        c.z.set(i, v.z);
    }
    #[inline(always)]
    fn resize(c: &mut V3Column, n: usize) {
        c.x.resize(n);
        c.y.resize(n);
        c.z.resize(n);
    }
    fn gather(c: &mut V3Column, src: &V3Column, order: &[u32]) {
        c.x.gather(&src.x, order);
        c.y.gather(&src.y, order);
        c.z.gather(&src.z, order);
    }
    fn reserve(c: &mut V3Column, n: usize) {
        c.x.reserve(n);
        c.y.reserve(n);
        c.z.reserve(n);
    }
    fn capacity_bytes(c: &V3Column) -> usize {
        c.x.capacity_bytes() + c.y.capacity_bytes() + c.z.capacity_bytes()
    }
    type Lanes = Vec3x8;
    #[inline(always)]
    fn append(c: &mut V3Column, a: &Append, v: Vec3x8) {
        c.append(a, v)
    }
}

/// The mask of active lanes of block `b` in a queue of `len` values.
#[inline(always)]
pub fn active(len: usize, b: usize) -> F8 {
    mask_first(len.saturating_sub(b * LANES).min(LANES))
}

/// Declares a structure-of-arrays queue `$name` of work items `$item`: the
/// item struct (one field per column), the queue (one [`Field::Column`] per
/// field and a length), `push(item)`, `get(i)`, `set(i, item)`, `clear`,
/// `blocks`, `resize`, `reserve` and `gather_from`.
#[macro_export]
macro_rules! soa_queue {
    ($(#[$meta:meta])* $name:ident of $(#[$imeta:meta])* $item:ident { $($(#[$fmeta:meta])* $field:ident : $ty:ty),* $(,)? }) => {
        $(#[$imeta])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $item {
            $($(#[$fmeta])* pub $field: $ty,)*
        }
        $crate::soa_queue!($(#[$meta])* $name of use $item { $($(#[$fmeta])* $field: $ty),* });
    };
    // A queue of an item type declared elsewhere (with exactly these public fields).
    ($(#[$meta:meta])* $name:ident of use $item:ident { $($(#[$fmeta:meta])* $field:ident : $ty:ty),* $(,)? }) => {
        $(#[$meta])*
        #[derive(Clone, Debug, Default)]
        pub struct $name {
            pub len: usize,
            $($(#[$fmeta])* pub $field: $crate::wavefront::queues::ColumnOf<$ty>,)*
        }

        impl $name {
            /// Append `item`.
            #[inline(always)]
            pub fn push(&mut self, item: $item) {
                let i = self.len;
                if i % $crate::math::lanes::LANES == 0 {
                    $(<$ty as $crate::wavefront::queues::Field>::resize(&mut self.$field, i + 1);)*
                }
                self.set(i, item);
                self.len = i + 1;
            }
            /// Append the items of an 8-lane group (one argument of eight
            /// values per field) in the lanes of `bits`, in lane order, as
            /// `push` of each would ([`$crate::wavefront::queues::Append`]).
            #[allow(clippy::too_many_arguments)]
            #[inline(always)]
            pub fn append8(&mut self, bits: u32, $($field: <$ty as $crate::wavefront::queues::Field>::Lanes),*) {
                let a = $crate::wavefront::queues::Append::new(bits, self.len);
                // Each column grows by the blocks the new lanes start (every
                // column keeps exactly the blocks its length needs).
                $(<$ty as $crate::wavefront::queues::Field>::append(&mut self.$field, &a, $field);)*
                self.len += a.n;
            }
            /// Item `i` (below the length).
            #[inline(always)]
            pub fn get(&self, i: usize) -> $item {
                $item { $($field: <$ty as $crate::wavefront::queues::Field>::get(&self.$field, i),)* }
            }
            /// Overwrite item `i` (below the length, or below a `resize`).
            #[inline(always)]
            pub fn set(&mut self, i: usize, item: $item) {
                $(<$ty as $crate::wavefront::queues::Field>::set(&mut self.$field, i, item.$field);)*
            }
            /// Empty the queue, keeping its memory (its columns hold no
            /// blocks, as its length needs).
            #[inline]
            pub fn clear(&mut self) {
                self.resize(0);
            }
            /// Lane blocks in use.
            #[inline(always)]
            pub fn blocks(&self) -> usize {
                self.len.div_ceil($crate::math::lanes::LANES)
            }
            pub fn is_empty(&self) -> bool {
                self.len == 0
            }
            /// Make every column hold `n` values (for outputs written by index).
            pub fn resize(&mut self, n: usize) {
                $(<$ty as $crate::wavefront::queues::Field>::resize(&mut self.$field, n);)*
                self.len = n;
            }
            /// Room for `n` entries in every column, reserved exactly once.
            pub fn reserve(&mut self, n: usize) {
                $(<$ty as $crate::wavefront::queues::Field>::reserve(&mut self.$field, n);)*
            }
            /// Fill `self` with `src`'s entries in the order `order` (indices into `src`).
            pub fn gather_from(&mut self, src: &Self, order: &[u32]) {
                $(<$ty as $crate::wavefront::queues::Field>::gather(&mut self.$field, &src.$field, order);)*
                self.len = order.len();
            }
            pub fn memory_bytes(&self) -> usize {
                0 $(+ <$ty as $crate::wavefront::queues::Field>::capacity_bytes(&self.$field))*
            }
        }
    };
}

/// The `parent` of a ray or shadow ray that has no ray-tree node to point
/// at: an eye ray, or any ray when no tree is recorded.
pub const NO_PARENT: u32 = u32::MAX;

soa_queue! {
    /// Rays to intersect: primary rays, or one bounce's reflection or refraction rays.
    RayQueue of
    /// A ray waiting to be traced.
    RayItem {
        o: Vec3,
        d: Vec3,
        /// Throughput `T`.
        weight: Vec3,
        /// Absorption `σ` of the medium the ray travels in.
        sigma: Vec3,
        /// Pixel index within the tile.
        pixel: u32,
        /// Ray-tree depth (eye ray = 1).
        depth: u32,
        /// Ray-tree node of the hit that spawned this ray, when a tree is
        /// recorded; [`NO_PARENT`] otherwise and for eye rays.
        parent: u32,
    }
}

impl RayItem {
    /// An eye ray for the tile's pixel `pixel`: throughput 1, in air, depth 1.
    #[inline(always)]
    pub fn eye(o: Vec3, d: Vec3, pixel: u32) -> Self {
        RayItem { o, d, weight: Vec3::ONE, sigma: Vec3::ZERO, pixel, depth: 1, parent: NO_PARENT }
    }
}

soa_queue! {
    /// Closest hits of a [`RayQueue`], by index (`prim =` [`crate::geometry::MISS`] on a miss).
    HitQueue of use RayHit1 {
        t: f32, u: f32, v: f32,
        prim: i32,
    }
}

soa_queue! {
    /// Shadow rays, each carrying the contribution it adds if unblocked.
    ShadowQueue of
    /// A shadow ray towards one light.
    ShadowItem {
        o: Vec3,
        d: Vec3,
        /// Blocked by a hit with `t < t_max = dℓ − ε`.
        t_max: f32,
        /// `T ⊙ Eℓ ⊙ (kd·(N·L) + ks·phong)`.
        contribution: Vec3,
        pixel: u32,
        /// Ray-tree node of the hit that cast it (when recording), else [`NO_PARENT`].
        parent: u32,
        /// Which light (for the ray tree).
        light: u32,
    }
}

soa_queue! {
    /// Any-hit results of a [`ShadowQueue`], by index: 1 when blocked.
    OcclusionQueue of
    /// A shadow ray's any-hit result.
    Occlusion {
        blocked: u32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `append8` of random lane masks at every queue offset leaves both
    /// queues exactly as `push` of the same items in lane order does, the
    /// padding lanes included.
    #[test]
    fn append8_equals_pushing_each_set_lane() {
        let mut r = crate::math::rng::Rng::new(0x2545_F491);
        let mut rnd = move || r.next_u64() as u32;
        let (mut ra, mut rp, mut sa, mut sp) =
            (RayQueue::default(), RayQueue::default(), ShadowQueue::default(), ShadowQueue::default());
        for step in 0..3000 {
            if step % 500 == 0 {
                ra.clear();
                rp.clear();
                sa.clear();
                sp.clear();
            }
            let bits = if step % 7 == 0 { 0xFF } else { rnd() & 0xFF };
            let mut f = || f32::from_bits(rnd() >> 2);
            let v3 = |f: &mut dyn FnMut() -> f32| {
                V3::new(
                    F8::from([(); LANES].map(|_| f())),
                    F8::from([(); LANES].map(|_| f())),
                    F8::from([(); LANES].map(|_| f())),
                )
            };
            let (o, d, w, s) = (v3(&mut f), v3(&mut f), v3(&mut f), v3(&mut f));
            let t = F8::from([(); LANES].map(|_| f()));
            let u = |r: &mut dyn FnMut() -> u32| [(); LANES].map(|_| r());
            let (p, dp, pa) = (u(&mut rnd), u(&mut rnd), u(&mut rnd));
            ra.append8(bits, o, d, w, s, p, dp, pa);
            sa.append8(bits, o, d, t.to_array(), w, p, dp, pa);
            let lane = |v: Vec3x8, l: usize| V3::new(v.x.to_array()[l], v.y.to_array()[l], v.z.to_array()[l]);
            for l in (0..LANES).filter(|l| bits & (1 << l) != 0) {
                rp.push(RayItem {
                    o: lane(o, l),
                    d: lane(d, l),
                    weight: lane(w, l),
                    sigma: lane(s, l),
                    pixel: p[l],
                    depth: dp[l],
                    parent: pa[l],
                });
                sp.push(ShadowItem {
                    o: lane(o, l),
                    d: lane(d, l),
                    t_max: t.to_array()[l],
                    contribution: lane(w, l),
                    pixel: p[l],
                    parent: dp[l],
                    light: pa[l],
                });
            }
            assert_eq!(ra.len, rp.len);
            let bits_of = |c: &Column<f32>| c.as_slice().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for (a, b) in [(&ra.o, &rp.o), (&ra.d, &rp.d), (&ra.weight, &rp.weight), (&ra.sigma, &rp.sigma)] {
                for (ca, cb) in [(&a.x, &b.x), (&a.y, &b.y), (&a.z, &b.z)] {
                    assert_eq!(bits_of(ca), bits_of(cb), "step {step}, bits {bits:#x}");
                }
            }
            assert_eq!(ra.pixel.as_slice(), rp.pixel.as_slice());
            assert_eq!(ra.depth.as_slice(), rp.depth.as_slice());
            assert_eq!(ra.parent.as_slice(), rp.parent.as_slice());
            assert_eq!(bits_of(&sa.t_max), bits_of(&sp.t_max));
            assert_eq!(bits_of(&sa.contribution.x), bits_of(&sp.contribution.x));
            assert_eq!(sa.light.as_slice(), sp.light.as_slice());
            assert_eq!(sa.parent.as_slice(), sp.parent.as_slice());
        }
    }

    /// `gather_from` leaves the queue as reading each item of `src` at
    /// `order` and pushing it would, padding lanes zero and blocks exactly
    /// as many as its length needs, whatever the queue held before: random
    /// orders with repeats, lengths of whole and partial blocks, empty ones.
    #[test]
    fn gather_from_equals_pushing_each_gathered_item() {
        let mut r = crate::math::rng::Rng::new(0x9E37_79B9);
        let mut rnd = move || r.next_u64() as u32;
        let bits = |r: &RayItem| {
            let v = |v: Vec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
            (v(r.o), v(r.d), v(r.weight), v(r.sigma), r.pixel, r.depth, r.parent)
        };
        let mut dst = RayQueue::default();
        for trial in 0..400 {
            let n = (rnd() % 150) as usize;
            let mut src = RayQueue::default();
            for _ in 0..n {
                let mut f = || f32::from_bits(rnd() >> 1);
                let mut v = || V3::new(f(), f(), f());
                let (o, d, weight, sigma) = (v(), v(), v(), v());
                src.push(RayItem { o, d, weight, sigma, pixel: rnd(), depth: rnd(), parent: rnd() });
            }
            let m = if n == 0 { 0 } else { (rnd() % 170) as usize };
            let order: Vec<u32> = (0..m).map(|_| rnd() % n as u32).collect();
            let mut want = RayQueue::default();
            for &j in &order {
                want.push(src.get(j as usize));
            }
            dst.gather_from(&src, &order);
            assert_eq!(dst.len, m, "trial {trial}");
            for i in 0..m {
                assert_eq!(bits(&dst.get(i)), bits(&want.get(i)), "trial {trial}, item {i}");
            }
            let f = |c: &Column<f32>| c.as_slice().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for (a, b) in [(&dst.o, &want.o), (&dst.d, &want.d), (&dst.weight, &want.weight), (&dst.sigma, &want.sigma)]
            {
                for (ca, cb) in [(&a.x, &b.x), (&a.y, &b.y), (&a.z, &b.z)] {
                    assert_eq!(f(ca), f(cb), "trial {trial}: blocks and padding");
                }
            }
            assert_eq!(dst.pixel.as_slice(), want.pixel.as_slice(), "trial {trial}");
            assert_eq!(dst.depth.as_slice(), want.depth.as_slice(), "trial {trial}");
            assert_eq!(dst.parent.as_slice(), want.parent.as_slice(), "trial {trial}");
        }
    }
}
