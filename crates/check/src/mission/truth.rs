//! The checker's own enclosures of the path's true poses (docs/mission.md, "The path's
//! own evaluation"): where a segment really is at a local arc length u and which way it
//! points, from the segment's definition in inari. The parsed path's binary64 poses (libm
//! `sin`, `cos`, `atan2`) are measured against them, never trusted.
//!
//! - line: p₀ + u (cos h₀, sin h₀);
//! - arc of radius R: the chord 2R sin(u/(2R)) at heading h₀ + u/(2R); tangent at
//!   h₀ + u/R;
//! - clothoid: heading φ(s) = h₀ + k₀ s + (k₁ − k₀) s²/(2ℓ), the position by enclosed
//!   16-node Gauss–Legendre steps of at most 5 cm, grown by the rule's truncation bound
//!   `CLOTHOID_ERR`;
//! - cubic: r(t) at t = u/ℓ (binary64, as the pieces take it), tangent r′(t)/|r′(t)|.

use crate::eval::{pt, span};
use clfcert_input::path::{CLOTHOID_ERR, GL_W, GL_X, Kind, Path, Pose, Segment};
use inari::Interval;
use std::sync::LazyLock;

/// An enclosure of a true pose: position and unit tangent.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TruePose {
    pub p: [Interval; 2],
    pub t: [Interval; 2],
    /// The true heading, where it is known (not for a cubic, whose tangent is r′/|r′|).
    pub h: Option<Interval>,
}

/// Bounds of a binary64 pose's distance from the true one: `pos` (m), and `dir`, of
/// |(cos h, sin h) − t*| at its heading h (the normals differ by as much).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Offset {
    pub pos: f64,
    pub dir: f64,
}

impl Offset {
    pub fn max(self, o: Offset) -> Offset {
        Offset {
            pos: self.pos.max(o.pos),
            dir: self.dir.max(o.dir),
        }
    }

    /// A bound of the heading's error modulo 2π: tangents e apart are Δ ∈ [0, π] apart in
    /// angle with e = 2 sin(Δ/2) ≥ 2Δ/π.
    pub fn heading(self) -> f64 {
        (pt(self.dir) * Interval::PI * pt(0.5)).sup()
    }
}

/// sup |a − b| over the enclosures (+∞ for an empty or unbounded one).
fn apart(a: [Interval; 2], b: [Interval; 2]) -> f64 {
    let d = ((a[0] - b[0]).sqr() + (a[1] - b[1]).sqr()).sqrt();
    if d.is_empty() || d.sup().is_nan() {
        f64::INFINITY
    } else {
        d.sup()
    }
}

fn tangent(h: Interval) -> [Interval; 2] {
    [h.cos(), h.sin()]
}

impl TruePose {
    pub fn offset(&self, q: &Pose) -> Offset {
        Offset {
            pos: apart(self.p, [pt(q.x), pt(q.y)]),
            // |t(h) − t(h*)| = 2|sin((h − h*)/2)| ≤ |h − h*|: no elementary call where the
            // true heading is known.
            dir: match self.h {
                Some(h) => {
                    let d = (pt(q.heading) - h).mag();
                    if d.is_nan() { f64::INFINITY } else { d }
                }
                None => apart(self.t, tangent(pt(q.heading))),
            },
        }
    }

    /// `len` further along the tangent.
    pub fn ahead(&self, len: f64) -> TruePose {
        TruePose {
            p: [
                self.p[0] + self.t[0] * pt(len),
                self.p[1] + self.t[1] * pt(len),
            ],
            ..*self
        }
    }
}

/// Enclosures of 1/j! for j ≤ 23 (each from the previous by an outward division).
static RECIP: LazyLock<[Interval; 24]> = LazyLock::new(|| {
    let mut r = [pt(1.0); 24];
    for j in 1..24 {
        r[j] = r[j - 1] / pt(j as f64);
    }
    r
});

/// The tangent `t` = (cos φ, sin φ) turned by δ: (cos(φ + δ), sin(φ + δ)) by the angle
/// sum, with cos δ and sin δ by their Taylor polynomials to degrees 2n and 2n + 1 and
/// Lagrange's remainders |δ|^(2n+2)/(2n+2)! and |δ|^(2n+3)/(2n+3)!, n the least (≤ 10)
/// that brings them below 1e-20. `None` when |δ| may exceed 1. A clothoid step's nodes are
/// its midpoint's heading turned by δ = φ(node) − φ(mid): one elementary call per step
/// instead of one per node.
fn turned(t: [Interval; 2], d: Interval) -> Option<[Interval; 2]> {
    let mag = d.mag();
    if !(mag <= 1.0) {
        return None;
    }
    let (r, m2) = (&*RECIP, pt(mag).sqr());
    let (mut n, mut pow) = (0, m2); // pow = |δ|^(2n+2)
    while n < 10 && (pow * r[2 * n + 2]).sup() > 1e-20 {
        pow *= m2;
        n += 1;
    }
    let (rc, rs) = (
        (pow * r[2 * n + 2]).sup(),
        (pow * pt(mag) * r[2 * n + 3]).sup(),
    );
    let (d2, mut c, mut s) = (d.sqr(), pt(0.0), pt(0.0));
    for j in (0..=n).rev() {
        let sign = if j % 2 == 0 { pt(1.0) } else { pt(-1.0) };
        c = sign * r[2 * j] + d2 * c;
        s = sign * r[2 * j + 1] + d2 * s;
    }
    let (c, s) = (c + span(-rc, rc), d * s + span(-rs, rs));
    Some([t[0] * c - t[1] * s, t[1] * c + t[0] * s])
}

/// φ(s) = h₀ + k₀ s + (k₁ − k₀) s²/(2ℓ), with (h₀, k₀, (k₁ − k₀)/(2ℓ)) given enclosed.
fn clothoid_heading((h0, k0, half_rate): (Interval, Interval, Interval), s: Interval) -> Interval {
    h0 + k0 * s + half_rate * s.sqr()
}

/// The true start of a segment: the previous segment's true end and heading (the path's
/// start, a datum, for the first). The readers chain segments from binary64 ends; the true
/// path chains them exactly. A cubic's points are its coefficients' and ignore it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Start {
    pub p: [Interval; 2],
    pub h: Interval,
}

impl Start {
    pub fn exact(p: Pose) -> Start {
        Start {
            p: [pt(p.x), pt(p.y)],
            h: pt(p.heading),
        }
    }
}

/// The true starts of the path's segments, each at the true end of the one before; the
/// heading's turn over a line, arc or clothoid is exact arithmetic, after a cubic it is not
/// tracked (the entire line: a loose bound, never a wrong one).
pub(crate) fn starts(path: &Path) -> Vec<Start> {
    let Some(first) = path.segments.first() else {
        return Vec::new();
    };
    let mut out = vec![Start::exact(first.start)];
    for seg in &path.segments[..path.segments.len() - 1] {
        let s = *out.last().expect("a start");
        let end = at(seg, &s, seg.length);
        let l = pt(seg.length);
        let turn = match seg.kind {
            Kind::Line => Some(pt(0.0)),
            Kind::Arc { radius } => Some(l / pt(radius)),
            Kind::Clothoid { k0, k1 } => Some(pt(0.5) * (pt(k0) + pt(k1)) * l),
            Kind::Cubic { .. } => None,
        };
        out.push(Start {
            p: end.p,
            h: turn.map_or(Interval::ENTIRE, |t| s.h + t),
        });
    }
    out
}

/// The poses of a clothoid at its start and at the ends of the steps between consecutive
/// `cuts` (from 0). Each step's displacement is summed apart from the position (one
/// rounding of the position a step, not sixteen, far from the origin).
fn clothoid(
    seg: &Segment,
    (k0, k1): (f64, f64),
    start: &Start,
    cuts: impl Iterator<Item = f64>,
) -> Vec<TruePose> {
    let k = (
        start.h,
        pt(k0),
        pt(0.5) * (pt(k1) - pt(k0)) / pt(seg.length),
    );
    let mut d = [pt(0.0), pt(0.0)];
    let mut out = vec![TruePose {
        p: start.p,
        t: tangent(start.h),
        h: Some(start.h),
    }];
    let mut a = 0.0;
    let e = span(-CLOTHOID_ERR, CLOTHOID_ERR);
    for b in cuts {
        let (m, r) = (pt(0.5) * (pt(a) + pt(b)), pt(0.5) * (pt(b) - pt(a)));
        let phi_m = clothoid_heading(k, m);
        let mid = tangent(phi_m);
        let mut step = [pt(0.0), pt(0.0)];
        for (x, w) in GL_X.iter().zip(GL_W) {
            for sgn in [-1.0, 1.0] {
                let phi = clothoid_heading(k, m + r * pt(sgn * x));
                let t = turned(mid, phi - phi_m).unwrap_or_else(|| tangent(phi));
                step = [step[0] + r * pt(w) * t[0], step[1] + r * pt(w) * t[1]];
            }
        }
        d = [d[0] + step[0], d[1] + step[1]];
        let h = clothoid_heading(k, pt(b));
        out.push(TruePose {
            p: [start.p[0] + d[0] + e, start.p[1] + d[1] + e],
            t: tangent(h),
            h: Some(h),
        });
        a = b;
    }
    out
}

fn closed_form(seg: &Segment, start: &Start, u: f64) -> TruePose {
    let ([x0, y0], h0) = (start.p, start.h);
    match &seg.kind {
        Kind::Line => {
            let t = tangent(h0);
            TruePose {
                p: [x0 + pt(u) * t[0], y0 + pt(u) * t[1]],
                t,
                h: Some(h0),
            }
        }
        Kind::Arc { radius } => arc(*radius, start, u, &mut None),
        Kind::Cubic { x, y } => {
            let t = pt(u / seg.length);
            let ev = |c: &[f64; 4]| pt(c[0]) + t * (pt(c[1]) + t * (pt(c[2]) + t * pt(c[3])));
            let d1 = |c: &[f64; 4]| pt(c[1]) + t * (pt(2.0) * pt(c[2]) + t * (pt(3.0) * pt(c[3])));
            let (dx, dy) = (d1(x), d1(y));
            let speed = (dx.sqr() + dy.sqr()).sqrt();
            TruePose {
                p: [ev(x), ev(y)],
                t: [dx / speed, dy / speed],
                h: None,
            }
        }
        Kind::Clothoid { .. } => unreachable!("clothoids are stepped"),
    }
}

/// An arc's tangents at the half and the whole turn of local arc length `u`, kept to turn
/// from for the next cuts.
type Anchor = (f64, [Interval; 2], [Interval; 2]);

/// The true pose at local arc length u on an arc of radius R from `start`: the chord
/// 2R sin(u/2R) at heading h₀ + u/2R, the tangent at h₀ + u/R. The tangents are turned from
/// the `anchor` (by [`turned`]) while it lies within R of u, else computed afresh (MPFR) and
/// kept there; sin(u/2R) by [`turned`] from (1, 0) when u/2R may not exceed 1: about one MPFR
/// call per radian of arc instead of five per cut.
fn arc(radius: f64, start: &Start, u: f64, anchor: &mut Option<Anchor>) -> TruePose {
    let ([x0, y0], h0) = (start.p, start.h);
    let two_r = pt(2.0) * pt(radius);
    let half = pt(u) / two_r;
    let near = |&(ua, _, _): &Anchor| ((pt(u) - pt(ua)) / pt(radius)).mag() <= 1.0;
    let turned_from = |&(ua, mid, end): &Anchor| {
        let d = (pt(u) - pt(ua)) / two_r;
        Some((turned(mid, d)?, turned(end, pt(2.0) * d)?))
    };
    let (mid, end) = match anchor.as_ref().filter(|a| near(a)).and_then(turned_from) {
        Some(t) => t,
        None => {
            let t = (tangent(h0 + half), tangent(h0 + pt(2.0) * half));
            *anchor = Some((u, t.0, t.1));
            t
        }
    };
    let sin_half = turned([pt(1.0), pt(0.0)], half).map_or_else(|| half.sin(), |t| t[1]);
    let chord = two_r * sin_half;
    TruePose {
        p: [x0 + chord * mid[0], y0 + chord * mid[1]],
        t: end,
        h: Some(h0 + pt(2.0) * half),
    }
}

/// The true pose at local arc length u of a segment starting at `start` ([`starts`]): a
/// clothoid by the steps `Segment::pose` takes, the last ending at u exactly.
pub(crate) fn at(seg: &Segment, start: &Start, u: f64) -> TruePose {
    match seg.kind {
        Kind::Clothoid { k0, k1 } => {
            let n = (u / 0.05).ceil().max(1.0) as usize;
            let h = u / n as f64;
            let cuts = (1..=n).map(|i| if i == n { u } else { i as f64 * h });
            *clothoid(seg, (k0, k1), start, cuts).last().expect("a step")
        }
        _ => closed_form(seg, start, u),
    }
}

/// The offsets of the binary64 poses of a chain of cuts from the true poses there.
pub(crate) fn offsets(seg: &Segment, start: &Start, chain: &[(f64, Pose)]) -> Vec<Offset> {
    let truth = match seg.kind {
        Kind::Clothoid { k0, k1 } => {
            clothoid(seg, (k0, k1), start, chain.iter().skip(1).map(|c| c.0))
        }
        Kind::Arc { radius } => {
            let mut anchor = None;
            (chain.iter())
                .map(|c| arc(radius, start, c.0, &mut anchor))
                .collect()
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
#[allow(clippy::disallowed_methods)] // libm builds the test paths
mod tests {
    use super::*;
    use clfcert_input::path::files::parse_toml;
    use rug::Float;
    use std::path::Path;

    fn f(x: f64) -> Float {
        Float::with_val(256, x)
    }

    fn holds(i: Interval, v: &Float) -> bool {
        *v >= i.inf() && *v <= i.sup()
    }

    fn segment(h: f64, text: &str) -> Segment {
        let head = format!("[start]\nx = -41.0\ny = 7.5\nheading = {h}\n");
        parse_toml(Path::new("t.toml"), &(head + text))
            .unwrap()
            .path
            .segments[0]
            .clone()
    }

    /// Lines, arcs (a 900 km radius among them) and constant-curvature clothoids (the
    /// stepped path, with an arc's closed form): the exact points are enclosed, at headings
    /// past 64 rad too, and the binary64 chain is measured within 1e-9 m of them.
    #[test]
    fn the_true_poses_hold_the_exact_points() {
        let cases = [
            (
                "[[segment]]\ntype = \"line\"\nlength = 60.0\n",
                f64::INFINITY,
            ),
            (
                "[[segment]]\ntype = \"arc\"\nradius = -4.0\nangle = 5.5\n",
                -4.0,
            ),
            (
                "[[segment]]\ntype = \"arc\"\nradius = 900000.0\nangle = 0.0003\n",
                9e5,
            ),
            (
                "[[segment]]\ntype = \"clothoid\"\nk0 = -0.5\nk1 = -0.5\nlength = 2.5\n",
                -2.0,
            ),
        ];
        for h in [0.1, -3.0, 70.2] {
            for (text, r) in cases {
                let seg = segment(h, text);
                let chain = seg.chain();
                let mut anchor = None;
                for ((u, _), off) in
                    chain
                        .iter()
                        .zip(offsets(&seg, &Start::exact(seg.start), &chain))
                {
                    let hu = f(h) + if r.is_finite() { f(*u) / f(r) } else { f(0.0) };
                    let (x, y) = if r.is_finite() {
                        (
                            f(-41.0) + f(r) * (hu.clone().sin() - f(h).sin()),
                            f(7.5) - f(r) * (hu.clone().cos() - f(h).cos()),
                        )
                    } else {
                        (f(-41.0) + f(*u) * f(h).cos(), f(7.5) + f(*u) * f(h).sin())
                    };
                    let t = at(&seg, &Start::exact(seg.start), *u);
                    assert!(
                        holds(t.p[0], &x) && holds(t.p[1], &y),
                        "{text} u = {u}: {:?}",
                        t.p
                    );
                    assert!(holds(t.t[0], &hu.clone().cos()) && holds(t.t[1], &hu.clone().sin()));
                    if let Kind::Arc { radius } = seg.kind {
                        // Turned from the anchor the chain's cuts share.
                        let a = arc(radius, &Start::exact(seg.start), *u, &mut anchor);
                        assert!(holds(a.p[0], &x) && holds(a.p[1], &y), "{text} u = {u}");
                        assert!(holds(a.t[0], &hu.clone().cos()) && holds(a.t[1], &hu.sin()));
                        assert!(a.p[0].wid() < 1e-9 && a.t[0].wid() < 1e-13, "{a:?}");
                    }
                    assert!(off.pos < 2e-9 && off.dir < 1e-13, "{text} u = {u}: {off:?}");
                }
            }
        }
    }

    /// A clothoid that really turns (κ from −30 to 40 1/m): the enclosures hold a reference
    /// from the same rule on steps 64 times finer, in MPFR.
    #[test]
    fn a_clothoid_is_enclosed_against_a_finer_reference() {
        let seg = segment(
            70.0,
            "[[segment]]\ntype = \"clothoid\"\nk0 = -30.0\nk1 = 40.0\nlength = 0.4\n",
        );
        let (k0, k1, l) = (f(-30.0), f(40.0), f(0.4));
        let phi = |s: &Float| f(70.0) + k0.clone() * s + (k1.clone() - &k0) / &l * s * s / 2u32;
        let (mut x, mut y, mut s0) = (f(-41.0), f(7.5), f(0.0));
        for (u, _) in seg.chain().iter().skip(1) {
            let n = 64u32;
            let h = Float::with_val(256, f(*u) - &s0) / n;
            for i in 0..n {
                let m = s0.clone() + h.clone() * (f(i as f64) + f(0.5));
                let r = h.clone() / 2u32;
                for (xk, wk) in GL_X.iter().zip(GL_W) {
                    for sgn in [-1.0, 1.0] {
                        let p = phi(&(m.clone() + r.clone() * f(sgn * xk)));
                        x += r.clone() * f(wk) * p.clone().cos();
                        y += r.clone() * f(wk) * p.sin();
                    }
                }
            }
            s0 = f(*u);
            let t = at(&seg, &Start::exact(seg.start), *u);
            assert!(holds(t.p[0], &x) && holds(t.p[1], &y), "u = {u}: {:?}", t.p);
            assert!(t.p[0].wid() < 3e-9, "{:?}", t.p);
        }
    }

    /// The angle sum with Taylor polynomials holds cos(φ + δ), sin(φ + δ) (MPFR) for |δ| up
    /// to 1, tight to 1e-15, and refuses a larger |δ|.
    #[test]
    fn a_tangent_turned_by_a_small_angle_is_enclosed() {
        for phi in [0.0, 1.3, -2.9, 71.0] {
            for d in [0.0, 1e-9, -0.003, 0.05, 0.4, -0.77, 1.0] {
                let t = turned(tangent(pt(phi)), pt(d)).expect("|δ| ≤ 1");
                let e = f(phi) + f(d);
                assert!(
                    holds(t[0], &e.clone().cos()) && holds(t[1], &e.sin()),
                    "{phi} {d}"
                );
                assert!(t[0].wid() < 1e-15 && t[1].wid() < 1e-15, "{phi} {d}: {t:?}");
            }
        }
        assert!(turned(tangent(pt(0.2)), span(0.9, 1.01)).is_none());
    }

    /// Regression (review): segments were enclosed from their binary64 starts, so the
    /// enclosures followed the libm chain, not the file's exact one. Now each start is the
    /// previous segment's enclosed true end: the exact chain (MPFR) stays inside.
    #[test]
    fn regression_the_joins_follow_the_exact_chain() {
        let mut text = String::from("[start]\nx = 123456.7\ny = -98765.4\nheading = 99.0\n");
        for i in 0..200 {
            text += match i % 4 {
                0 => "[[segment]]\ntype = \"arc\"\nradius = 0.37\nangle = 1.1\n",
                2 => "[[segment]]\ntype = \"arc\"\nradius = -0.37\nangle = 1.1\n",
                _ => "[[segment]]\ntype = \"line\"\nlength = 40.0\n",
            };
        }
        let path = parse_toml(Path::new("t.toml"), &text).unwrap().path;
        let (mut x, mut y, mut h) = (f(123456.7), f(-98765.4), f(99.0));
        for (seg, start) in path.segments.iter().zip(starts(&path)) {
            assert!(holds(start.p[0], &x) && holds(start.p[1], &y) && holds(start.h, &h));
            let len = f(seg.length);
            (x, y, h) = match seg.kind {
                Kind::Arc { radius } => {
                    let h1 = h.clone() + Float::with_val(256, len / f(radius));
                    let x1 = x + f(radius) * (h1.clone().sin() - h.clone().sin());
                    let y1 = y - f(radius) * (h1.clone().cos() - h.cos());
                    (x1, y1, h1)
                }
                _ => (
                    x + len.clone() * h.clone().cos(),
                    y + len * h.clone().sin(),
                    h,
                ),
            };
            let end = at(seg, &start, seg.length);
            assert!(holds(end.p[0], &x) && holds(end.p[1], &y), "{}", seg.origin);
        }
    }

    /// The bounds measure the evaluation: a chain off by 1e-7 m and 1e-6 rad is reported so.
    #[test]
    fn offsets_measure_a_wrong_evaluation() {
        let seg = segment(
            80.0,
            "[[segment]]\ntype = \"arc\"\nradius = 12.0\nangle = 2.0\n",
        );
        let bad: Vec<(f64, Pose)> = (seg.chain().into_iter())
            .map(|(u, p)| {
                let q = Pose {
                    y: p.y - 1e-7,
                    heading: p.heading - 1e-6,
                    ..p
                };
                (u, q)
            })
            .collect();
        for o in offsets(&seg, &Start::exact(seg.start), &bad) {
            assert!(
                o.pos >= 0.99e-7 && o.dir >= 0.99e-6 && o.heading() >= 1e-6,
                "{o:?}"
            );
        }
    }
}
