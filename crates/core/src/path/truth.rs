//! The true poses of a path, enclosed: where a segment really is at a local arc length u,
//! and which way it really points, from the segment's definition in outward-rounded
//! arithmetic ([`Ivl`]). The path's own evaluation ([`Segment::chain`], [`Segment::pose`]) is
//! binary64 with libm's `sin`, `cos` and `atan2`, whose accuracy no standard states; its
//! error is measured here against the enclosures ([`Offset`]), not assumed
//! (docs/soundness.md, "The path's own evaluation").
//!
//! - line: p₀ + u (cos h₀, sin h₀), tangent (cos h₀, sin h₀);
//! - arc of radius R: with y = u/(2R), p₀ + u·sinc(y)·(cos(h₀ + y), sin(h₀ + y)) (the chord
//!   2R sin y = u sinc y), tangent at heading h₀ + 2y;
//! - clothoid: heading φ(s) = h₀ + k₀ s + (k₁ − k₀) s²/(2ℓ); the position by 16-node
//!   Gauss–Legendre steps of at most 5 cm, each step's rule enclosed, plus the rule's
//!   truncation bound [`CLOTHOID_ERR`] over the whole segment;
//! - cubic: r(t) at t = u/ℓ (the same binary64 division the pieces' bounds use), tangent
//!   r′(t)/|r′(t)|.

use crate::arith::Ivl;
use clfcert_input::path::{CLOTHOID_ERR, GL_W, GL_X, Kind, Pose, Segment};

fn iv(x: f64) -> Ivl {
    Ivl::point(x)
}

/// An enclosure of a true pose: the position and the unit tangent.
#[derive(Clone, Copy, Debug)]
pub struct TruePose {
    pub p: [Ivl; 2],
    pub t: [Ivl; 2],
}

/// Bounds of how far a binary64 pose is from the true one: `pos` of the distance between
/// the positions, `dir` of |t(h) − t*| for the unit tangent t(h) = (cos h, sin h) at the
/// pose's heading (the unit normals differ by as much).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Offset {
    pub pos: f64,
    pub dir: f64,
}

impl Offset {
    /// The larger of each bound.
    pub fn max(self, o: Offset) -> Offset {
        Offset {
            pos: self.pos.max(o.pos),
            dir: self.dir.max(o.dir),
        }
    }

    /// A bound of the heading's error modulo 2π: two headings whose tangents are e apart
    /// differ by an angle Δ ∈ [0, π] with e = 2 sin(Δ/2) ≥ 2Δ/π, so Δ ≤ πe/2.
    pub fn heading(self) -> f64 {
        (iv(self.dir) * Ivl::new(std::f64::consts::PI, std::f64::consts::PI.next_up()))
            .scale(0.5)
            .hi
    }
}

/// sup |a − b| (Euclidean) over the enclosures; +∞ when it is not finite.
fn apart(a: [Ivl; 2], b: [Ivl; 2]) -> f64 {
    let d = ((a[0] - b[0]).sqr() + (a[1] - b[1]).sqr()).sqrt().hi;
    if d.is_nan() { f64::INFINITY } else { d }
}

/// The unit tangent (cos h, sin h) at a heading, enclosed.
fn tangent(h: Ivl) -> [Ivl; 2] {
    [h.cos(), h.sin()]
}

impl TruePose {
    /// How far the binary64 pose `q` is from this one.
    pub fn offset(&self, q: &Pose) -> Offset {
        Offset {
            pos: apart(self.p, [iv(q.x), iv(q.y)]),
            dir: apart(self.t, tangent(iv(q.heading))),
        }
    }

    /// The point `len` further along the tangent (a straight extension), the same tangent.
    pub fn ahead(&self, len: f64) -> TruePose {
        TruePose {
            p: [
                self.p[0] + self.t[0] * iv(len),
                self.p[1] + self.t[1] * iv(len),
            ],
            t: self.t,
        }
    }
}

/// sin(y)/y enclosed (1 at 0). For |y| ≤ 1/8 its series to y⁸/9!, whose alternating terms
/// decrease, so the sum less y¹⁰/11! bounds it below (relative width ≈ 1e-17); else sin y / y.
fn sinc(y: Ivl) -> Ivl {
    if y.mag() <= 0.125 {
        // 1 − z/3! + z²/5! − z³/7! + z⁴/9!, z = y², Horner in z; less z⁵/11! below.
        let z = y.sqr();
        let c = |k: f64| iv(1.0) / iv(k);
        let mut s = z * c(362_880.0) - c(5040.0);
        s = c(120.0) + z * s;
        s = z * s - c(6.0);
        s = iv(1.0) + z * s;
        let tail = z.sqr().sqr() * z * c(39_916_800.0);
        Ivl::new((s - tail).lo, s.hi)
    } else if y.contains_zero() {
        Ivl::new(-0.25, 1.0) // sinc's range is [−0.2173…, 1]
    } else {
        y.sin() / y
    }
}

/// A clothoid's position after one Gauss–Legendre step from `at` (local arc length a) to b,
/// the rule on exactly [a, b] enclosed (its truncation is [`CLOTHOID_ERR`]'s).
fn clothoid_step(seg: &Segment, k: (f64, f64), at: [Ivl; 2], a: f64, b: f64) -> [Ivl; 2] {
    let (m, r) = ((iv(a) + iv(b)).scale(0.5), (iv(b) - iv(a)).scale(0.5));
    let mut p = at;
    for (x, w) in GL_X.iter().zip(GL_W) {
        for sgn in [-1.0, 1.0] {
            let t = tangent(clothoid_heading(seg, k, m + r.scale(sgn * x)));
            let rw = r.scale(w);
            p = [p[0] + rw * t[0], p[1] + rw * t[1]];
        }
    }
    p
}

/// φ(s) = h₀ + k₀ s + (k₁ − k₀) s²/(2ℓ).
fn clothoid_heading(seg: &Segment, (k0, k1): (f64, f64), s: Ivl) -> Ivl {
    let rate = (iv(k1) - iv(k0)) / iv(seg.length);
    iv(seg.start.heading) + iv(k0) * s + (rate * s.sqr()).scale(0.5)
}

/// The true pose at local arc length u of a segment other than a clothoid.
fn closed_form(seg: &Segment, u: f64) -> TruePose {
    let s = seg.start;
    let (x0, y0, h0) = (iv(s.x), iv(s.y), iv(s.heading));
    match &seg.kind {
        Kind::Line => {
            let t = tangent(h0);
            TruePose {
                p: [x0 + iv(u) * t[0], y0 + iv(u) * t[1]],
                t,
            }
        }
        Kind::Arc { radius } => {
            let y = iv(u) / iv(*radius).scale(2.0);
            let chord = iv(u) * sinc(y);
            let mid = tangent(h0 + y);
            TruePose {
                p: [x0 + chord * mid[0], y0 + chord * mid[1]],
                t: tangent(h0 + y.scale(2.0)),
            }
        }
        Kind::Cubic { x, y } => {
            let t = iv(u / seg.length);
            let ev = |c: &[f64; 4]| iv(c[0]) + t * (iv(c[1]) + t * (iv(c[2]) + t * iv(c[3])));
            let d1 = |c: &[f64; 4]| iv(c[1]) + t * (iv(c[2]).scale(2.0) + t * iv(c[3]).scale(3.0));
            let (dx, dy) = (d1(x), d1(y));
            let speed = (dx.sqr() + dy.sqr()).sqrt();
            TruePose {
                p: [ev(x), ev(y)],
                t: [dx / speed, dy / speed], // entire where the speed may be 0
            }
        }
        Kind::Clothoid { .. } => unreachable!("clothoids are stepped"),
    }
}

/// The true pose of a clothoid at the end of the steps between consecutive `cuts` (from 0).
fn clothoid_at(seg: &Segment, k: (f64, f64), cuts: impl Iterator<Item = f64>) -> Vec<TruePose> {
    let s = seg.start;
    let mut p = [iv(s.x), iv(s.y)];
    let mut a = 0.0;
    let mut out = vec![TruePose {
        p,
        t: tangent(iv(s.heading)),
    }];
    for b in cuts {
        p = clothoid_step(seg, k, p, a, b);
        let grown = p.map(|c| c + Ivl::new(-CLOTHOID_ERR, CLOTHOID_ERR));
        let t = tangent(clothoid_heading(seg, k, iv(b)));
        out.push(TruePose { p: grown, t });
        a = b;
    }
    out
}

/// The true pose at local arc length u (0 ≤ u ≤ length): a clothoid by as many steps as
/// [`Segment::pose`] takes, the last ending at u exactly.
pub fn at(seg: &Segment, u: f64) -> TruePose {
    match seg.kind {
        Kind::Clothoid { k0, k1 } => {
            let n = (u / 0.05).ceil().max(1.0) as usize;
            let h = u / n as f64;
            let cuts = (1..=n).map(|i| if i == n { u } else { i as f64 * h });
            *clothoid_at(seg, (k0, k1), cuts).last().expect("a step")
        }
        _ => closed_form(seg, u),
    }
}

/// The offsets of the binary64 poses of a chain of cuts (local arc lengths from 0, in
/// order, as [`Segment::chain`] gives them) from the true poses there.
pub fn offsets(seg: &Segment, chain: &[(f64, Pose)]) -> Vec<Offset> {
    let truth = match seg.kind {
        Kind::Clothoid { k0, k1 } => clothoid_at(seg, (k0, k1), chain.iter().skip(1).map(|c| c.0)),
        _ => chain.iter().map(|c| closed_form(seg, c.0)).collect(),
    };
    truth
        .iter()
        .zip(chain)
        .map(|(t, c)| t.offset(&c.1))
        .collect()
}

#[cfg(test)]
mod tests;
