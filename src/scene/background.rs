//! What a ray that hits nothing sees (WHITTED.md §5 "Sky"). Evaluated per ray
//! in scalar by both engines through [`Background::eval`].

use super::EnvMap;
use crate::math::vec::{dot, Vec3, V3};
use std::sync::Arc;

/// Which world axis is "up" for a sky dome or procedural sky.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UpAxis {
    #[default]
    Y,
    Z,
}

impl UpAxis {
    /// `(right, up, forward)` components of `d` in the dome's frame.
    #[inline]
    fn frame(self, d: Vec3) -> (f32, f32, f32) {
        match self {
            UpAxis::Y => (d.x, d.y, d.z),
            UpAxis::Z => (d.x, d.z, -d.y),
        }
    }
    pub fn vector(self) -> Vec3 {
        match self {
            UpAxis::Y => V3::new(0.0, 1.0, 0.0),
            UpAxis::Z => V3::new(0.0, 0.0, 1.0),
        }
    }
}

/// A simple daylight sky with a sun disc: below the horizon `ground`; above,
/// `horizon + (zenith − horizon)·√(up·D)`, plus `sun_radiance` inside the
/// sun's disc (`D·sun_dir ≥ cos(sun_radius)`).
#[derive(Clone, Debug, PartialEq)]
pub struct ProceduralSky {
    pub zenith: Vec3,
    pub horizon: Vec3,
    pub ground: Vec3,
    /// Unit direction towards the sun.
    pub sun_dir: Vec3,
    pub sun_radiance: Vec3,
    /// cos of the sun's angular radius.
    pub sun_cos: f32,
    pub up: UpAxis,
}

impl ProceduralSky {
    pub fn eval(&self, d: Vec3) -> Vec3 {
        let up = dot(d, self.up.vector());
        let mut c = if up < 0.0 { self.ground } else { self.horizon + (self.zenith - self.horizon).scale(up.sqrt()) };
        if dot(d, self.sun_dir) >= self.sun_cos {
            c = c + self.sun_radiance;
        }
        c
    }
}

#[derive(Clone, Debug)]
pub enum Background {
    Constant(Vec3),
    /// A latitude–longitude map times `intensity`, rotated by `rotation_deg`
    /// about the up axis.
    EnvMap {
        map: Arc<EnvMap>,
        intensity: f32,
        up: UpAxis,
        rotation_deg: f32,
    },
    Sky(ProceduralSky),
}

impl Background {
    /// Radiance seen along unit direction `d`.
    #[inline]
    pub fn eval(&self, d: Vec3) -> Vec3 {
        match self {
            Background::Constant(c) => *c,
            Background::Sky(s) => s.eval(d),
            Background::EnvMap { map, intensity, up, rotation_deg } => {
                let (x, y, z) = up.frame(d);
                map.lookup(x, y, z, *rotation_deg).scale(*intensity)
            }
        }
    }
}
