//! Boxes, sets and poses as the certificate states them.

use crate::params::Range;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// An axis-aligned box [d.lo, d.hi] × [t.lo, t.hi] in the (d_e, θ_e) plane (θ is `t`);
/// written `[d_lo, d_hi, θ_lo, θ_hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Box2 {
    pub d: Range,
    pub t: Range,
}

impl Serialize for Box2 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        [self.d.lo, self.d.hi, self.t.lo, self.t.hi].serialize(s)
    }
}

impl<'de> Deserialize<'de> for Box2 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let [a, b, c, e] = <[f64; 4]>::deserialize(d)?;
        if !(a <= b && c <= e) {
            return Err(serde::de::Error::custom(format!(
                "box [{a}, {b}] x [{c}, {e}] has lo > hi"
            )));
        }
        Ok(Box2::new(a, b, c, e))
    }
}

impl Box2 {
    pub const fn new(d_lo: f64, d_hi: f64, t_lo: f64, t_hi: f64) -> Box2 {
        Box2 {
            d: Range { lo: d_lo, hi: d_hi },
            t: Range { lo: t_lo, hi: t_hi },
        }
    }
    /// The square [−r, r]².
    pub const fn square(r: f64) -> Box2 {
        Box2::new(-r, r, -r, r)
    }
    pub const fn point(x: [f64; 2]) -> Box2 {
        Box2::new(x[0], x[0], x[1], x[1])
    }
}

/// A set in the (d_e, θ_e) plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "set", rename_all = "snake_case")]
pub enum Shape {
    /// r_in ≤ ‖x‖ ≤ r_out.
    Annulus { r_in: f64, r_out: f64 },
    /// ‖x‖ ≤ r.
    Disc { r: f64 },
    /// ‖x‖ = r.
    Circle { r: f64 },
}

impl Shape {
    /// The radii (inner, outer) of the set: ‖x‖ ∈ [inner, outer].
    pub fn radii(&self) -> (f64, f64) {
        match *self {
            Shape::Annulus { r_in, r_out } => (r_in, r_out),
            Shape::Disc { r } => (0.0, r),
            Shape::Circle { r } => (r, r),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Shape::Annulus { .. } => "annulus",
            Shape::Disc { .. } => "disc",
            Shape::Circle { .. } => "circle",
        }
    }
}

/// A pose in the world frame: position (m) and heading (rad, counter-clockwise from x).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
}

impl Pose {
    pub fn pos(&self) -> [f64; 2] {
        [self.x, self.y]
    }
}
