//! Small helpers of the targeted ray–box tests (`tests/frustum.rs`,
//! `tests/node_test.rs`): a random pick, a value moved by ulps, a vector's
//! component read and replaced, a random unit vector.

use wavetrace::math::rng::Rng;
use wavetrace::math::vec::{normalize, Vec3, V3};

pub fn pick<T: Copy>(rng: &mut Rng, xs: &[T]) -> T {
    xs[rng.below(xs.len() as u32) as usize]
}

/// `v` moved by `k` ulps (towards +∞ for k > 0).
pub fn ulps(v: f32, k: i32) -> f32 {
    let mut x = v;
    for _ in 0..k.abs() {
        x = if k > 0 { x.next_up() } else { x.next_down() };
    }
    x
}

pub fn comp(v: Vec3, a: usize) -> f32 {
    v.to_array()[a]
}

pub fn with(v: Vec3, a: usize, x: f32) -> Vec3 {
    let mut c = v.to_array();
    c[a] = x;
    V3::new(c[0], c[1], c[2])
}

/// A random direction, uniform on the sphere.
pub fn unit(rng: &mut Rng) -> Vec3 {
    loop {
        let v = V3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let l2 = v.x * v.x + v.y * v.y + v.z * v.z;
        if l2 > 1e-4 && l2 <= 1.0 {
            return normalize(v);
        }
    }
}
