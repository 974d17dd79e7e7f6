//! Structure-of-arrays ray queues. Each field is a [`Column`]: a vector of
//! 32-byte-aligned, `Pod` blocks of [`LANES`] values, so a kernel loads lane
//! block `b` of a field as one `f32x8` with no gather and no copy. A queue's
//! length need not be a multiple of the lane width; the last block's extra
//! lanes are padding, masked off by [`mask_first`]. Queues are declared
//! once each, by the `soa_queue!` macro.

use crate::lanes::{mask_first, F8, LANES};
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
    #[inline]
    pub fn resize(&mut self, n: usize) {
        self.blocks.resize(n.div_ceil(LANES), Block([T::default(); LANES]));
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

impl Column<u32> {
    #[inline(always)]
    pub fn load8(&self, b: usize) -> wide::i32x8 {
        bytemuck::cast(self.blocks[b])
    }
    #[inline(always)]
    pub fn store8(&mut self, b: usize, v: wide::i32x8) {
        self.blocks[b] = bytemuck::cast(v);
    }
}

/// The mask of active lanes of block `b` in a queue of `len` values.
#[inline(always)]
pub fn active(len: usize, b: usize) -> F8 {
    mask_first(len.saturating_sub(b * LANES).min(LANES))
}

/// Declares a structure-of-arrays queue: one [`Column`] per field, a length,
/// `push` taking every field, `clear` and `blocks`.
#[macro_export]
macro_rules! soa_queue {
    ($(#[$meta:meta])* $name:ident { $($(#[$fmeta:meta])* $field:ident : $ty:ty),* $(,)? }) => {
        $(#[$meta])*
        #[derive(Clone, Debug, Default)]
        pub struct $name {
            pub len: usize,
            $($(#[$fmeta])* pub $field: $crate::wavefront::queues::Column<$ty>,)*
        }

        impl $name {
            #[allow(clippy::too_many_arguments)]
            #[inline(always)]
            pub fn push(&mut self, $($field: $ty),*) {
                let i = self.len;
                if i % $crate::lanes::LANES == 0 {
                    $(self.$field.resize(i + 1);)*
                }
                $(self.$field.set(i, $field);)*
                self.len = i + 1;
            }
            /// Empty the queue, keeping its memory.
            #[inline]
            pub fn clear(&mut self) {
                self.len = 0;
            }
            /// Lane blocks in use.
            #[inline(always)]
            pub fn blocks(&self) -> usize {
                self.len.div_ceil($crate::lanes::LANES)
            }
            pub fn is_empty(&self) -> bool {
                self.len == 0
            }
            /// Make every column hold `n` values (for outputs written by index).
            pub fn resize(&mut self, n: usize) {
                $(self.$field.resize(n);)*
                self.len = n;
            }
            /// Room for `n` entries in every column, reserved exactly once.
            pub fn reserve(&mut self, n: usize) {
                $(self.$field.reserve(n);)*
            }
            /// Fill `self` with `src`'s entries in the order `order` (indices into `src`).
            pub fn gather_from(&mut self, src: &Self, order: &[u32]) {
                self.resize(order.len());
                for (i, &j) in order.iter().enumerate() {
                    $(self.$field.set(i, src.$field.get(j as usize));)*
                }
            }
            pub fn memory_bytes(&self) -> usize {
                0 $(+ self.$field.capacity_bytes())*
            }
        }
    };
}

soa_queue! {
    /// Rays to intersect: primary rays, or one bounce's reflection or refraction rays.
    RayQueue {
        ox: f32, oy: f32, oz: f32,
        dx: f32, dy: f32, dz: f32,
        /// Throughput `T`.
        tr: f32, tg: f32, tb: f32,
        /// Absorption `σ` of the medium the ray travels in.
        sr: f32, sg: f32, sb: f32,
        /// Pixel index within the tile.
        pixel: u32,
        /// Ray-tree depth (eye ray = 1).
        depth: u32,
        /// Ray-tree node of the hit that spawned this ray, when a tree is
        /// recorded; `u32::MAX` otherwise and for eye rays.
        parent: u32,
    }
}

soa_queue! {
    /// Closest hits of a [`RayQueue`], by index: `prim = u32::MAX` on a miss.
    HitQueue {
        t: f32, u: f32, v: f32,
        prim: u32,
    }
}

soa_queue! {
    /// Shadow rays, each carrying the contribution it adds if unblocked.
    ShadowQueue {
        ox: f32, oy: f32, oz: f32,
        dx: f32, dy: f32, dz: f32,
        /// Blocked by a hit with `t < t_max = dℓ − ε`.
        tmax: f32,
        /// `T ⊙ Eℓ ⊙ (kd·(N·L) + ks·phong)`.
        cr: f32, cg: f32, cb: f32,
        pixel: u32,
        /// Ray-tree node of the hit that cast it (when recording), else `u32::MAX`.
        parent: u32,
        /// Which light (for the ray tree).
        light: u32,
    }
}

soa_queue! {
    /// Any-hit results of a [`ShadowQueue`], by index: 1 when blocked.
    OcclusionQueue {
        blocked: u32,
    }
}
