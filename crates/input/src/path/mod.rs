//! Reference paths: segments (lines, arcs, clothoids, cubic splines through waypoints),
//! obstacles and track corridors, and the path's own evaluation in binary64.
//!
//! Conventions (docs/math.md, "Model"): heading counter-clockwise from the x axis; d > 0 to
//! the left of the direction of travel; κ > 0 on a left turn; an arc's radius is signed
//! like κ.
//!
//! A segment is evaluated at its **cuts** ([`Segment::chain`]): the points that cut it into
//! short pieces (≤ 5 cm, arcs also ≤ 2°), in binary64 with libm, whose error no standard
//! bounds. The rigorous side is not made here: the enclosures of the true poses at the
//! cuts (which measure the binary64 ones' error), and of each piece's length, curvature
//! and funnel cell, are the prover's in `clfcert-core` and the checker's own in
//! `clfcert-check`; both start from the same cuts.

// Checks are written `!(x < bound)` on purpose: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod files;
mod simple;
pub mod spline;
pub mod track;

pub use clfcert_cert::Pose;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The shape of a segment.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    Line,
    /// Constant curvature 1/radius (signed).
    Arc {
        radius: f64,
    },
    /// Curvature linear in arc length from k0 to k1.
    Clothoid {
        k0: f64,
        k1: f64,
    },
    /// A parametric cubic x(t), y(t), t ∈ [0, 1] (coefficients of 1, t, t², t³).
    Cubic {
        x: [f64; 4],
        y: [f64; 4],
    },
}

/// One segment, starting at `start` (pose) and arc length `s0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub kind: Kind,
    pub start: Pose,
    pub s0: f64,
    pub length: f64,
    /// Where it was defined (for messages): `line N` or `point N`.
    pub origin: String,
}

/// An obstacle in the world frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Obstacle {
    Circle {
        center: [f64; 2],
        radius: f64,
    },
    /// A convex polygon, vertices counter-clockwise.
    Polygon {
        vertices: Vec<[f64; 2]>,
    },
}

/// A path as the mission check uses it.
#[derive(Clone, Debug)]
pub struct Path {
    pub name: String,
    pub file: PathBuf,
    pub sha256: String,
    pub segments: Vec<Segment>,
    /// The path's start pose (the default start of the car).
    pub start: Pose,
    pub closed: bool,
    pub obstacles: Vec<Obstacle>,
    /// Track half-widths (right, left) at the start of every segment and at the end
    /// (linearly interpolated in between): a corridor the funnel must stay in.
    pub corridor: Option<Vec<(f64, f64)>>,
}

/// 16-point Gauss–Legendre nodes and weights on [−1, 1] (for clothoid positions), as
/// tabulated (16 digits; the binary64 values are their nearest).
#[allow(clippy::excessive_precision)]
pub const GL_X: [f64; 8] = [
    0.0950125098376374,
    0.2816035507792589,
    0.4580167776572274,
    0.6178762444026438,
    0.7554044083550030,
    0.8656312023878318,
    0.9445750230732326,
    0.9894009349916499,
];
pub const GL_W: [f64; 8] = [
    0.1894506104550685,
    0.1826034150449236,
    0.1691565193950025,
    0.1495959888165767,
    0.1246289712555339,
    0.0951585116824928,
    0.0622535239386479,
    0.0271524594117541,
];

/// Bound of the quadrature error of a clothoid's points, over the whole segment (the
/// rounding is not in it: the enclosures of the rule's sums carry that). On a step [m − r,
/// m + r] (r ≤ 2.5 cm) the integrand cos φ(m + rz), z ∈ [−1, 1], has φ quadratic in z,
/// φ = φ(m) + αz + βz² with |α| = r|κ(m)| ≤ 2.5 and |β| = r²|κ′|/2 ≤ 1.25 (|κ| ≤ 100 1/m,
/// the file limit, so κ changes by at most 200 over a step). It is analytic, and on the
/// Bernstein ellipse ρ = 4 (|Re z| ≤ 2.125, |Im z| ≤ 1.875) |Im φ| ≤ 2.5·1.875 +
/// 2·1.25·2.125·1.875 < 14.65, so |cos φ|, |sin φ| ≤ cosh 14.65 < 1.2e6; the 16-node
/// Gauss–Legendre error is then at most
/// (64/15)·1.2e6·ρ⁻³²/(ρ² − 1)·r < 1e-14·2r a step (Trefethen, *Approximation Theory and
/// Approximation Practice*, Thm 19.3). The tabulated nodes and weights (within 5e-17 of the
/// rule's) move a step's sum by less than 1e-15·2r more. A clothoid is at most 1 km long (the
/// file limit): below 1.1e-11 m in all, so 1e-9 leaves a wide margin.
pub const CLOTHOID_ERR: f64 = 1e-9;

impl Segment {
    /// Curvature at local arc length u.
    pub fn curvature(&self, u: f64) -> f64 {
        match &self.kind {
            Kind::Line => 0.0,
            Kind::Arc { radius } => 1.0 / radius,
            Kind::Clothoid { k0, k1 } => k0 + (k1 - k0) * u / self.length,
            Kind::Cubic { .. } => {
                let t = u / self.length;
                let (d1, d2) = self.cubic_derivs(t);
                (d1[0] * d2[1] - d1[1] * d2[0]) / d1[0].hypot(d1[1]).powi(3)
            }
        }
    }

    /// The clothoid's pose at local arc length b from its pose `at` at a (b − a ≤ 5 cm):
    /// one 16-node Gauss–Legendre step of x′ = cos φ, y′ = sin φ, φ quadratic in s.
    pub fn clothoid_step(&self, at: Pose, a: f64, b: f64) -> Pose {
        let Kind::Clothoid { k0, k1 } = self.kind else {
            unreachable!()
        };
        let h0 = self.start.heading;
        let rate = (k1 - k0) / self.length;
        let heading = |s: f64| h0 + k0 * s + 0.5 * rate * s * s;
        let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
        let (mut x, mut y) = (at.x, at.y);
        for k in 0..8 {
            for sgn in [-1.0, 1.0] {
                let phi = heading(m + sgn * r * GL_X[k]);
                x += r * GL_W[k] * phi.cos();
                y += r * GL_W[k] * phi.sin();
            }
        }
        Pose {
            x,
            y,
            heading: heading(b),
        }
    }

    fn cubic_derivs(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let Kind::Cubic { x, y } = &self.kind else {
            unreachable!()
        };
        let d1 = |c: &[f64; 4]| c[1] + t * (2.0 * c[2] + 3.0 * t * c[3]);
        let d2 = |c: &[f64; 4]| 2.0 * c[2] + 6.0 * t * c[3];
        ([d1(x), d1(y)], [d2(x), d2(y)])
    }

    /// The pose at local arc length u (for a cubic, u/length is its parameter t).
    pub fn pose(&self, u: f64) -> Pose {
        let p = self.start;
        match &self.kind {
            Kind::Line => Pose {
                x: p.x + u * p.heading.cos(),
                y: p.y + u * p.heading.sin(),
                heading: p.heading,
            },
            Kind::Arc { radius } => {
                // The chord 2R sin(φ/2) at the mid-angle h + φ/2: no cancellation for a
                // large radius (R (sin(h + φ) − sin h) loses R·ulp).
                let phi = u / radius;
                let chord = 2.0 * radius * (0.5 * phi).sin();
                let (s, c) = (p.heading + 0.5 * phi).sin_cos();
                Pose {
                    x: p.x + chord * c,
                    y: p.y + chord * s,
                    heading: p.heading + phi,
                }
            }
            Kind::Clothoid { .. } => {
                let n = (u / 0.05).ceil().max(1.0) as usize;
                let h = u / n as f64;
                (0..n).fold(p, |at, i| {
                    self.clothoid_step(at, i as f64 * h, (i + 1) as f64 * h)
                })
            }
            Kind::Cubic { x, y } => {
                let t = u / self.length;
                let ev = |c: &[f64; 4]| c[0] + t * (c[1] + t * (c[2] + t * c[3]));
                let (d1, _) = self.cubic_derivs(t);
                Pose {
                    x: ev(x),
                    y: ev(y),
                    heading: d1[1].atan2(d1[0]),
                }
            }
        }
    }

    pub fn end(&self) -> Pose {
        self.pose(self.length)
    }

    /// The cuts of this segment: the local arc lengths u₀ = 0 < u₁ < … < u_n = length that
    /// cut it into pieces of at most 5 cm (arcs also at most 2°; a line is one piece), with
    /// the pose at each, in linear time (a clothoid's poses by chained quadrature steps).
    pub fn chain(&self) -> Vec<(f64, Pose)> {
        let n = match &self.kind {
            Kind::Line => 1,
            Kind::Arc { radius } => (self.length / radius.abs() / 2f64.to_radians())
                .ceil()
                .max((self.length / 0.05).ceil())
                .max(1.0) as usize,
            Kind::Clothoid { .. } | Kind::Cubic { .. } => {
                (self.length / 0.05).ceil().max(1.0) as usize
            }
        };
        let cut = |i: usize| match self.kind {
            // A cubic's parameter t = u/length runs over i/n exactly.
            Kind::Cubic { .. } => i as f64 / n as f64 * self.length,
            _ => i as f64 * (self.length / n as f64),
        };
        let mut out = Vec::with_capacity(n + 1);
        out.push((0.0, self.start));
        for i in 1..=n {
            let (u0, u1) = (cut(i - 1), if i == n { self.length } else { cut(i) });
            let pose = match self.kind {
                Kind::Clothoid { .. } => self.clothoid_step(out[i - 1].1, u0, u1),
                _ => self.pose(u1),
            };
            out.push((u1, pose));
        }
        out
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut x = a % tau;
    if x > std::f64::consts::PI {
        x -= tau;
    } else if x <= -std::f64::consts::PI {
        x += tau;
    }
    x
}

/// The projection of a pose onto the path.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Projection {
    /// Arc length of the nearest point.
    pub s: f64,
    /// d_e (m, > 0 left) and θ_e (rad) of the pose.
    pub state: [f64; 2],
    /// Curvature at the nearest point.
    pub kappa: f64,
    pub segment: usize,
    /// True when the nearest point is an end of an open path (the pose is beyond it).
    pub at_end: bool,
    /// |(q − p(s))·t(s)|: the foot point's tangential residual (0 at an exact foot point).
    pub residual: f64,
}

impl Path {
    pub fn length(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.s0 + s.length)
    }

    /// The corridor's half-widths (right, left) over segment `i`: the least of its two ends
    /// (the widths are linear in between).
    pub fn corridor_over(&self, i: usize) -> Option<(f64, f64)> {
        let c = self.corridor.as_ref()?;
        let (a, b) = (c[i], c[(i + 1).min(c.len() - 1)]);
        Some((a.0.min(b.0), a.1.min(b.1)))
    }

    /// The nearest point of the path to `q` with heading `heading` (numerical, refined
    /// per segment; the mission check widens the state by [`PROJECTION_ERR`]).
    pub fn project(&self, q: [f64; 2], heading: f64) -> Projection {
        let mut best: Option<(f64, Projection)> = None;
        for (i, seg) in self.segments.iter().enumerate() {
            // Coarse samples, then golden-section refinement of the squared distance.
            let n = ((seg.length / 0.05).ceil() as usize).clamp(8, 20_000);
            let h = seg.length / n as f64;
            // The samples' poses (a clothoid's by chained steps: linear cost).
            let samples: Vec<Pose> = match seg.kind {
                Kind::Clothoid { .. } => {
                    let mut v = Vec::with_capacity(n + 1);
                    v.push(seg.start);
                    for k in 0..n {
                        let next = seg.clothoid_step(v[k], k as f64 * h, (k + 1) as f64 * h);
                        v.push(next);
                    }
                    v
                }
                _ => (0..=n)
                    .map(|k| seg.pose(seg.length * k as f64 / n as f64))
                    .collect(),
            };
            let mut best_k = 0;
            let mut bd = f64::INFINITY;
            for (k, p) in samples.iter().enumerate() {
                let d = (p.x - q[0]).powi(2) + (p.y - q[1]).powi(2);
                if d < bd {
                    (best_k, bd) = (k, d);
                }
            }
            let bu = best_k as f64 * h;
            // Poses near the best sample: from the sample before it, in steps of ≤ 5 cm.
            let anchor = best_k.saturating_sub(1);
            let (au, ap) = (anchor as f64 * h, samples[anchor]);
            let pose_at = |u: f64| match seg.kind {
                Kind::Clothoid { .. } => {
                    let m = ((u - au).abs() / 0.05).ceil().max(1.0) as usize;
                    let st = (u - au) / m as f64;
                    (0..m).fold(ap, |p, j| {
                        seg.clothoid_step(p, au + j as f64 * st, au + (j + 1) as f64 * st)
                    })
                }
                _ => seg.pose(u),
            };
            let dist2 = |u: f64| {
                let p = pose_at(u);
                (p.x - q[0]).powi(2) + (p.y - q[1]).powi(2)
            };
            let (mut lo, mut hi) = ((bu - h).max(0.0), (bu + h).min(seg.length));
            let g = 0.5 * (5f64.sqrt() - 1.0);
            for _ in 0..100 {
                let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                if dist2(m1) < dist2(m2) {
                    hi = m2
                } else {
                    lo = m1
                }
            }
            let mut u = 0.5 * (lo + hi);
            // The golden section finds u to about sqrt(ε) (the distance is flat at its
            // minimum); Newton on the tangential offset (q − p(u))·t(u), whose zero is the
            // foot point, takes it to rounding level.
            let tang = |u: f64| {
                let p = pose_at(u);
                (q[0] - p.x) * p.heading.cos() + (q[1] - p.y) * p.heading.sin()
            };
            for _ in 0..4 {
                let f = tang(u);
                let h = 1e-6 * (1.0 + seg.length);
                let df = (tang((u + h).min(seg.length)) - tang((u - h).max(0.0)))
                    / ((u + h).min(seg.length) - (u - h).max(0.0));
                if !(df.abs() > 1e-12) {
                    break;
                }
                let next = (u - f / df).clamp(0.0, seg.length);
                if !(tang(next).abs() < f.abs()) {
                    break;
                }
                u = next;
            }
            let d = dist2(u);
            if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                let p = pose_at(u);
                let n = [-p.heading.sin(), p.heading.cos()];
                let dl = (q[0] - p.x) * n[0] + (q[1] - p.y) * n[1];
                let last = i + 1 == self.segments.len();
                // Beyond an end: the foot point is the end and the pose lies past the normal
                // line through it (along the end tangent, by more than rounding).
                let t = [p.heading.cos(), p.heading.sin()];
                let along = (q[0] - p.x) * t[0] + (q[1] - p.y) * t[1];
                let tol = 1e-9 * (1.0 + q[0].abs() + q[1].abs());
                let at_end = !self.closed
                    && ((i == 0 && u <= 1e-9 && along < -tol)
                        || (last && u >= seg.length - 1e-9 && along > tol));
                best = Some((
                    d,
                    Projection {
                        s: seg.s0 + u,
                        state: [dl, wrap(heading - p.heading)],
                        kappa: seg.curvature(u),
                        segment: i,
                        at_end,
                        residual: if at_end { 0.0 } else { along.abs() },
                    },
                ));
            }
        }
        best.expect("a path has segments").1
    }
}

/// The error bound used around a projected state.
///
/// The projection is numerical; a certified mission accepts it only when the tangential
/// residual r = |(q − p(s))·t(s)| is ≤ [`PROJECTION_RESIDUAL`] and the start lies inside
/// the funnel, which is narrower than the path's reach (so the foot point s* is unique and
/// κ|d| < 1/2 along the way). The tangential offset has derivative −(1 − κd) along the
/// path, so |s − s*| ≤ 2r; the heading error then moves by ≤ κ_max·2r, and d (whose
/// derivative along the path is −κ times the tangential offset) by ≤ κ_max·2r·r, plus the
/// float error of the pose (≤ 1e-9 m). The mission widens d by this constant and θ by
/// max(this constant, 4 r κ_max).
pub const PROJECTION_ERR: f64 = 1e-7;

/// The largest tangential residual of an accepted projection (m).
pub const PROJECTION_RESIDUAL: f64 = 1e-9;
