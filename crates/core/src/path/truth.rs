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
use clfcert_input::path::{CLOTHOID_ERR, GL_W, GL_X, Kind, Path, Pose, Segment};

fn iv(x: f64) -> Ivl {
    Ivl::point(x)
}

/// An enclosure of a true pose: the position and the unit tangent.
#[derive(Clone, Copy, Debug)]
pub struct TruePose {
    pub p: [Ivl; 2],
    pub t: [Ivl; 2],
    /// The true heading, where it is known (not for a cubic, whose tangent is r′/|r′|).
    pub h: Option<Ivl>,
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
            // |t(h) − t(h*)| = 2|sin((h − h*)/2)| ≤ |h − h*| where the true heading is known.
            dir: match self.h {
                Some(h) => {
                    let d = (iv(q.heading) - h).mag();
                    if d.is_nan() { f64::INFINITY } else { d }
                }
                None => apart(self.t, tangent(iv(q.heading))),
            },
        }
    }

    /// The point `len` further along the tangent (a straight extension), the same tangent.
    pub fn ahead(&self, len: f64) -> TruePose {
        TruePose {
            p: [
                self.p[0] + self.t[0] * iv(len),
                self.p[1] + self.t[1] * iv(len),
            ],
            ..*self
        }
    }
}

/// sin(y)/y enclosed (1 at 0). For |y| ≤ 1/8 its series to y⁸/9!, whose alternating terms
/// decrease, so the sum less y¹⁰/11! bounds it below (a few ulps wide); else sin y / y.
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

/// The true start of a segment, enclosed: where the previous segment really ends (the
/// path's own start, a datum, for the first), and its true heading. The readers chain the
/// segments from binary64 ends (`files::chain`); the true path chains them exactly, so the
/// enclosures follow the exact chain and a segment's binary64 start is measured like any
/// other pose. (A cubic's points are its coefficients' and do not depend on its start.)
#[derive(Clone, Copy, Debug)]
pub struct Start {
    pub p: [Ivl; 2],
    pub h: Ivl,
}

impl Start {
    /// A pose taken as exact (the path's start as the file gives it).
    pub fn exact(p: Pose) -> Start {
        Start {
            p: [iv(p.x), iv(p.y)],
            h: iv(p.heading),
        }
    }
}

/// The true start of every segment of the path: the first at the path's start pose, each
/// next one at the true end of the one before, its heading the true heading there (the
/// heading's turn over a line, arc or clothoid is exact arithmetic; after a cubic it is not
/// tracked, and a segment of another kind there gets the entire line: no tight bound, never
/// a wrong one).
pub fn starts(path: &Path) -> Vec<Start> {
    let Some(first) = path.segments.first() else {
        return Vec::new();
    };
    let mut out = vec![Start::exact(first.start)];
    for seg in &path.segments[..path.segments.len() - 1] {
        let s = *out.last().expect("a start");
        let end = at(seg, &s, seg.length);
        let l = iv(seg.length);
        let turn = match seg.kind {
            Kind::Line => Some(Ivl::ZERO),
            Kind::Arc { radius } => Some(l / iv(radius)),
            Kind::Clothoid { k0, k1 } => Some((iv(k0) + iv(k1)).scale(0.5) * l),
            Kind::Cubic { .. } => None,
        };
        out.push(Start {
            p: end.p,
            h: turn.map_or(Ivl::ENTIRE, |t| s.h + t),
        });
    }
    out
}

/// A clothoid's displacement over one Gauss–Legendre step from local arc length a to b, the
/// rule on exactly [a, b] enclosed (its truncation is [`CLOTHOID_ERR`]'s). Summed apart from
/// the position, so that far from the origin one step costs one rounding of the position,
/// not sixteen.
fn clothoid_step(phi: &impl Fn(Ivl) -> Ivl, a: f64, b: f64) -> [Ivl; 2] {
    let (m, r) = ((iv(a) + iv(b)).scale(0.5), (iv(b) - iv(a)).scale(0.5));
    let mut d = [Ivl::ZERO, Ivl::ZERO];
    for (x, w) in GL_X.iter().zip(GL_W) {
        for sgn in [-1.0, 1.0] {
            let t = tangent(phi(m + r.scale(sgn * x)));
            let rw = r.scale(w);
            d = [d[0] + rw * t[0], d[1] + rw * t[1]];
        }
    }
    d
}

/// φ(s) = h₀ + k₀ s + (k₁ − k₀) s²/(2ℓ) from the enclosed start heading h₀.
fn clothoid_heading(seg: &Segment, (k0, k1): (f64, f64), h0: Ivl) -> impl Fn(Ivl) -> Ivl {
    let half_rate = ((iv(k1) - iv(k0)) / iv(seg.length)).scale(0.5);
    move |s: Ivl| h0 + iv(k0) * s + half_rate * s.sqr()
}

/// The true pose at local arc length u of a segment other than a clothoid, from its start.
fn closed_form(seg: &Segment, start: &Start, u: f64) -> TruePose {
    let ([x0, y0], h0) = (start.p, start.h);
    match &seg.kind {
        Kind::Line => {
            let t = tangent(h0);
            TruePose {
                p: [x0 + iv(u) * t[0], y0 + iv(u) * t[1]],
                t,
                h: Some(h0),
            }
        }
        Kind::Arc { radius } => {
            let y = iv(u) / iv(*radius).scale(2.0);
            let chord = iv(u) * sinc(y);
            let (mid, h) = (tangent(h0 + y), h0 + y.scale(2.0));
            TruePose {
                p: [x0 + chord * mid[0], y0 + chord * mid[1]],
                t: tangent(h),
                h: Some(h),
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
                h: None,
            }
        }
        Kind::Clothoid { .. } => unreachable!("clothoids are stepped"),
    }
}

/// The true poses of a clothoid at its start and at the end of the steps between
/// consecutive `cuts` (from 0).
fn clothoid_at(
    seg: &Segment,
    k: (f64, f64),
    start: &Start,
    cuts: impl Iterator<Item = f64>,
) -> Vec<TruePose> {
    let phi = clothoid_heading(seg, k, start.h);
    let mut d = [Ivl::ZERO, Ivl::ZERO]; // the displacement from the start
    let mut a = 0.0;
    let mut out = vec![TruePose {
        p: start.p,
        t: tangent(start.h),
        h: Some(start.h),
    }];
    let e = Ivl::new(-CLOTHOID_ERR, CLOTHOID_ERR);
    for b in cuts {
        let step = clothoid_step(&phi, a, b);
        d = [d[0] + step[0], d[1] + step[1]];
        let h = phi(iv(b));
        out.push(TruePose {
            p: [start.p[0] + d[0] + e, start.p[1] + d[1] + e],
            t: tangent(h),
            h: Some(h),
        });
        a = b;
    }
    out
}

/// The true pose at local arc length u (0 ≤ u ≤ length) of a segment starting at `start`
/// ([`starts`]): a clothoid by as many steps as [`Segment::pose`] takes, the last ending at
/// u exactly.
pub fn at(seg: &Segment, start: &Start, u: f64) -> TruePose {
    match seg.kind {
        Kind::Clothoid { k0, k1 } => {
            let n = (u / 0.05).ceil().max(1.0) as usize;
            let h = u / n as f64;
            let cuts = (1..=n).map(|i| if i == n { u } else { i as f64 * h });
            *clothoid_at(seg, (k0, k1), start, cuts)
                .last()
                .expect("a step")
        }
        _ => closed_form(seg, start, u),
    }
}

/// The offsets of the binary64 poses of a chain of cuts (local arc lengths from 0, in
/// order, as [`Segment::chain`] gives them) from the true poses there, the segment starting
/// at `start` ([`starts`]).
pub fn offsets(seg: &Segment, start: &Start, chain: &[(f64, Pose)]) -> Vec<Offset> {
    let truth = match seg.kind {
        Kind::Clothoid { k0, k1 } => {
            clothoid_at(seg, (k0, k1), start, chain.iter().skip(1).map(|c| c.0))
        }
        _ => chain.iter().map(|c| closed_form(seg, start, c.0)).collect(),
    };
    truth
        .iter()
        .zip(chain)
        .map(|(t, c)| t.offset(&c.1))
        .collect()
}

#[cfg(test)]
mod tests;
