//! The pieces of a path with rigorous bounds: each piece between two cuts of a segment
//! ([`Segment::chain`]) gets its chord endpoints and headings (with the bounds of their
//! distance from the true ones, [`truth`]), an upper bound of its arc length and an
//! enclosure of κ on it.
//!
//! A curve of length ℓ and curvature ≤ κ stays within κℓ²/8 of its chord, and its tangent
//! turns by at most κℓ, so a funnel of half-width w around the piece lies in the chord's
//! rectangle grown by σ = κℓ²/8 + w·κℓ + (endpoint error): the mission's obstacle and
//! corridor checks run on those rectangles ([`super::geometry`]), exactly for lines and
//! conservatively by σ (≈ 1e-4 m) for curves.

// Checks are written `!(x > bound)` on purpose: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::truth;
use crate::arith::Ivl;
use clfcert_input::path::{Kind, Path, Segment};

/// A short piece of a segment with rigorous bounds.
#[derive(Clone, Copy, Debug)]
pub struct Piece {
    pub a: [f64; 2],
    pub b: [f64; 2],
    /// The path's heading at a and at b.
    pub ha: f64,
    pub hb: f64,
    /// Upper bound of the piece's arc length.
    pub len: f64,
    /// Upper bound of |κ| on the piece, and an enclosure of κ.
    pub kappa_mag: f64,
    pub kappa: Ivl,
    /// Bound of the distance of `a` and `b` from the true points ([`truth`]).
    pub err: f64,
    /// Bound of |t(h) − t*| at `a` and `b`: how far the unit tangents (and normals) at the
    /// headings `ha`, `hb` are from the true ones ([`truth::Offset`]).
    pub dir_err: f64,
    /// Arc-length range (approximate for splines) and the segment index.
    pub s: [f64; 2],
    pub segment: usize,
    /// Track half-widths (right, left) lower bounds on the piece, if a corridor is given.
    pub corridor: Option<(f64, f64)>,
}

impl Piece {
    /// The distance within which every path point of the piece lies from its chord.
    pub fn sagitta(&self) -> f64 {
        (Ivl::point(self.kappa_mag) * Ivl::point(self.len).sqr())
            .scale(0.125)
            .hi
            + self.err
    }
    /// The tangent's turn over the piece.
    pub fn turn(&self) -> f64 {
        (Ivl::point(self.kappa_mag) * Ivl::point(self.len)).hi
    }
}

/// All pieces of the path, with the corridor's widths attached.
pub fn pieces(path: &Path) -> Vec<Piece> {
    let mut out = Vec::new();
    for (i, (seg, start)) in path.segments.iter().zip(truth::starts(path)).enumerate() {
        let corridor = path.corridor_over(i);
        out.extend(segment_pieces(seg, &start, i).into_iter().map(|mut p| {
            p.corridor = corridor;
            p
        }));
    }
    out
}

/// The pieces of one segment (index `idx` in the path) whose true start is `start`
/// ([`truth::starts`]).
pub fn segment_pieces(seg: &Segment, start: &truth::Start, idx: usize) -> Vec<Piece> {
    let chain = seg.chain();
    let offsets = truth::offsets(seg, start, &chain);
    (chain.windows(2).zip(offsets.windows(2)))
        .map(|(w, o)| {
            let ((u0, p0), (u1, p1)) = (w[0], w[1]);
            let off = o[0].max(o[1]);
            let (len, kappa) = bounds(seg, u0, u1);
            Piece {
                a: p0.pos(),
                b: p1.pos(),
                ha: p0.heading,
                hb: p1.heading,
                len,
                kappa_mag: kappa.mag(),
                kappa,
                err: off.pos,
                dir_err: off.dir,
                s: [seg.s0 + u0, seg.s0 + u1],
                segment: idx,
                corridor: None,
            }
        })
        .collect()
}

/// An upper bound of the arc length between local arc lengths u0 < u1, and an enclosure of
/// κ there.
fn bounds(seg: &Segment, u0: f64, u1: f64) -> (f64, Ivl) {
    let h = (Ivl::point(u1) - Ivl::point(u0)).hi;
    match &seg.kind {
        Kind::Line => (h, Ivl::ZERO),
        Kind::Arc { radius } => (h, Ivl::point(1.0) / Ivl::point(*radius)),
        Kind::Clothoid { k0, k1 } => {
            // κ(u) = k0 + (k1 − k0) u / length, monotone in u: its values at the ends.
            let at = |u: f64| {
                Ivl::point(*k0)
                    + (Ivl::point(*k1) - Ivl::point(*k0)) * Ivl::point(u) / Ivl::point(seg.length)
            };
            let (a, b) = (at(u0), at(u1));
            (h, Ivl::new(a.lo.min(b.lo), a.hi.max(b.hi)))
        }
        Kind::Cubic { x, y } => cubic_bounds(x, y, u0 / seg.length, u1 / seg.length),
    }
}

/// Rigorous bounds of the arc length and of κ of the cubic over t ∈ [t0, t1]. The κ
/// enclosure is the hull of enclosures over sub-spans (bisected at binary64 midpoints, so
/// they cover [t0, t1] exactly), refined until its ends are within 0.5 % of the largest
/// |κ| sampled on the piece: the natural extension over a whole piece overestimates κ by
/// 15–25 % on F1TENTH splines (the dependency of x′y″ − y′x″ on |r′|³).
fn cubic_bounds(x: &[f64; 4], y: &[f64; 4], t0: f64, t1: f64) -> (f64, Ivl) {
    let t = Ivl::new(t0, t1);
    let speed = (d1_exact(x, t).sqr() + d1_exact(y, t).sqr()).sqrt();
    let len = (speed * (Ivl::point(t1) - Ivl::point(t0))).hi;
    if !len.is_finite() {
        return (len.max(0.0), Ivl::ENTIRE);
    }
    (len, refined_kappa(x, y, t0, t1))
}

/// κ of the cubic over t, enclosed (ENTIRE where the parametrisation may stop).
fn kappa_over(x: &[f64; 4], y: &[f64; 4], t: Ivl) -> Ivl {
    let (xd, yd) = (d1_exact(x, t), d1_exact(y, t));
    let (xdd, ydd) = (d2_exact(x, t), d2_exact(y, t));
    let speed = (xd.sqr() + yd.sqr()).sqrt();
    let den = speed.sqr() * speed;
    if !(den.lo > 0.0) {
        return Ivl::ENTIRE; // a cusp: no curvature bound
    }
    let k = (xd * ydd - yd * xdd) / den;
    if k.lo.is_nan() || k.hi.is_nan() {
        Ivl::ENTIRE
    } else {
        k
    }
}

/// The refinement of [`cubic_bounds`]: a span is accepted when its enclosure lies within
/// 0.5 % of the sampled extremes (the samples are enclosures at single t, so every accepted
/// end is within 0.5 % of a value κ takes, up to rounding), or at depth 12.
fn refined_kappa(x: &[f64; 4], y: &[f64; 4], t0: f64, t1: f64) -> Ivl {
    let at = |t: f64| kappa_over(x, y, Ivl::point(t));
    let (mut smin, mut smax) = (f64::INFINITY, f64::NEG_INFINITY);
    for t in [t0, 0.5 * t0 + 0.5 * t1, t1] {
        let k = at(t);
        smin = smin.min(k.lo);
        smax = smax.max(k.hi);
    }
    let mut hull: Option<Ivl> = None;
    let mut stack = vec![(t0, t1, 0u32)];
    while let Some((a, b, depth)) = stack.pop() {
        let k = kappa_over(x, y, Ivl::new(a, b));
        let m = 0.5 * a + 0.5 * b;
        let km = at(m);
        smin = smin.min(km.lo);
        smax = smax.max(km.hi);
        let slack = 0.005 * smin.abs().max(smax.abs()).max(1e-9);
        let tight = k.lo >= smin - slack && k.hi <= smax + slack;
        if tight || depth >= 12 || !(a < m && m < b) || (!k.lo.is_finite() && depth >= 6) {
            hull = Some(hull.map_or(k, |h| Ivl::new(h.lo.min(k.lo), h.hi.max(k.hi))));
        } else {
            stack.push((a, m, depth + 1));
            stack.push((m, b, depth + 1));
        }
    }
    hull.unwrap_or(Ivl::ENTIRE)
}

/// x′(t) = c1 + 2c2 t + 3c3 t² enclosed over the interval t.
fn d1_exact(c: &[f64; 4], t: Ivl) -> Ivl {
    Ivl::point(c[1]) + t * (Ivl::point(c[2]).scale(2.0) + t * Ivl::point(c[3]).scale(3.0))
}

/// x″(t) = 2c2 + 6c3 t enclosed over the interval t.
fn d2_exact(c: &[f64; 4], t: Ivl) -> Ivl {
    Ivl::point(c[2]).scale(2.0) + t * Ivl::point(c[3]).scale(6.0)
}
