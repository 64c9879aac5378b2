//! The sets a proof covers: the Lyapunov region A = {r_in ≤ ‖x‖ ≤ r_out}, discs and circles,
//! and boxes in (d_e, θ_e) against them (docs/math.md, "The CLF conditions").
//!
//! A box is dropped from a cover only when [`ShapeOps::overlap`] proves it disjoint from the
//! set. A box that meets the set is *contracted* to a smaller box that still contains its
//! intersection with the set (HC4-style projections of r_in² ≤ d² + θ² ≤ r_out²), and the
//! condition is then proved on the contracted box: proving it on a superset of box ∩ A is
//! sound, so the union of the leaves covers A and nothing of A is lost. Points are members
//! only when interval arithmetic proves it.
//!
//! Geometry runs on the portable intervals ([`Ivl`]) so the runtime monitor shares it.

use crate::arith::Ivl;
use clfcert_cert::{Box2, Shape};

/// The prover's operations on a box: its dimensions as intervals, and the split.
pub trait BoxOps {
    /// Dimension k (0 = d, 1 = θ) as an interval.
    fn dim(&self, k: usize) -> Ivl;
    fn width(&self, k: usize) -> f64 {
        self.dim(k).width()
    }
    fn max_width(&self) -> f64 {
        self.width(0).max(self.width(1))
    }
    /// The wider dimension (d on ties).
    fn widest(&self) -> usize {
        if self.width(1) > self.width(0) { 1 } else { 0 }
    }
    fn center(&self) -> [f64; 2] {
        [self.dim(0).mid(), self.dim(1).mid()]
    }
    /// The split point of dimension k: the binary64 midpoint `0.5·lo + 0.5·hi` (clamped
    /// into the dimension), strictly inside when the dimension has two or more floats
    /// (docs/certificate.md states it; the checker computes it on its own).
    fn split_point(&self, k: usize) -> f64 {
        self.dim(k).mid()
    }
    /// The two halves along dimension k; they share the split coordinate, so their union is
    /// exactly `self`.
    fn split(&self, k: usize) -> (Box2, Box2);
    /// True when the box can still be split along k (its midpoint lies strictly inside).
    fn splittable(&self, k: usize) -> bool {
        let (i, m) = (self.dim(k), self.split_point(k));
        i.lo < m && m < i.hi
    }
    /// Enclosure of ‖x‖² = d² + θ² over the box.
    fn norm2(&self) -> Ivl {
        self.dim(0).sqr() + self.dim(1).sqr()
    }
}

impl BoxOps for Box2 {
    fn dim(&self, k: usize) -> Ivl {
        if k == 0 { self.d.into() } else { self.t.into() }
    }
    fn split(&self, k: usize) -> (Box2, Box2) {
        let m = self.split_point(k);
        let (mut a, mut b) = (*self, *self);
        if k == 0 {
            a.d.hi = m;
            b.d.lo = m;
        } else {
            a.t.hi = m;
            b.t.lo = m;
        }
        (a, b)
    }
}

/// How a box relates to a set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Overlap {
    /// Proved disjoint.
    Disjoint,
    /// May meet the set; the box given contains box ∩ set.
    Meets(Box2),
}

/// r² enclosed.
fn sq(r: f64) -> Ivl {
    Ivl::point(r).sqr()
}

/// Shrinks `x` to the values with x² ≤ r2 − y² for some y in `y` (upper bound of |x|).
fn cap(x: Ivl, y: Ivl, r2: Ivl) -> Option<Ivl> {
    let room = r2 - Ivl::point(y.mig()).sqr(); // r² − min y², rounded outward
    if room.hi < 0.0 {
        return None;
    }
    let m = Ivl::new(0.0, room.hi).sqrt().hi;
    x.meet(Ivl::new(-m, m))
}

/// Shrinks `x` to the values with x² ≥ r2 − y² for some y in `y`, when x has one sign.
fn floor(x: Ivl, y: Ivl, r2: Ivl) -> Option<Ivl> {
    let need = r2 - Ivl::point(y.mag()).sqr(); // r² − max y²
    if need.lo <= 0.0 {
        return Some(x);
    }
    let m = Ivl::new(need.lo, need.lo).sqrt().lo; // lower bound of √(r² − max y²)
    if x.lo >= 0.0 {
        x.meet(Ivl::new(m, f64::INFINITY))
    } else if x.hi <= 0.0 {
        x.meet(Ivl::new(f64::NEG_INFINITY, -m))
    } else {
        Some(x)
    }
}

fn boxed(d: Ivl, t: Ivl) -> Box2 {
    Box2 {
        d: d.into(),
        t: t.into(),
    }
}

fn contract_outer(b: Box2, r: f64) -> Option<Box2> {
    let r2 = sq(r);
    let d = cap(b.dim(0), b.dim(1), r2)?;
    let t = cap(b.dim(1), d, r2)?;
    let d = cap(d, t, r2)?;
    Some(boxed(d, t))
}

fn contract_inner(b: Box2, r: f64) -> Option<Box2> {
    if r <= 0.0 {
        return Some(b);
    }
    let r2 = sq(r);
    let d = floor(b.dim(0), b.dim(1), r2)?;
    let t = floor(b.dim(1), d, r2)?;
    Some(boxed(d, t))
}

/// The prover's operations on a set.
pub trait ShapeOps {
    /// The square the cover of this set starts from.
    fn root(&self) -> Box2;
    /// Classifies `b` against the set (see the module documentation).
    fn overlap(&self, b: &Box2) -> Overlap;
    /// True only if the point provably lies in the set (never for a circle: a binary64
    /// point is on a circle only by accident; circle points are handled as small boxes).
    fn contains_point(&self, x: [f64; 2]) -> bool;
}

impl ShapeOps for Shape {
    fn root(&self) -> Box2 {
        match *self {
            Shape::Annulus { r_out, .. } => Box2::square(r_out),
            Shape::Disc { r } | Shape::Circle { r } => Box2::square(r),
        }
    }

    fn overlap(&self, b: &Box2) -> Overlap {
        let n2 = b.norm2();
        let (inner, outer) = self.radii();
        if n2.lo > sq(outer).hi || n2.hi < sq(inner).lo {
            return Overlap::Disjoint;
        }
        match contract_outer(*b, outer).and_then(|c| contract_inner(c, inner)) {
            Some(c) => Overlap::Meets(c),
            None => Overlap::Disjoint,
        }
    }

    fn contains_point(&self, x: [f64; 2]) -> bool {
        let n2 = Box2::point(x).norm2();
        match *self {
            Shape::Annulus { r_in, r_out } => n2.lo >= sq(r_in).hi && n2.hi <= sq(r_out).lo,
            Shape::Disc { r } => n2.hi <= sq(r).lo,
            Shape::Circle { .. } => false,
        }
    }
}

/// A box enclosing the point r·(cos φ, sin φ) of the circle of radius r (φ within ±4 rad).
pub fn circle_point(r: f64, phi: f64) -> Option<Box2> {
    let ((sl, sh), (cl, ch)) = crate::elementary::sin_cos(phi)?;
    let rr = Ivl::point(r);
    Some(boxed(rr * Ivl::new(cl, ch), rr * Ivl::new(sl, sh)))
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // libm is the reference here
mod tests {
    use super::*;

    fn grid(b: &Box2, n: usize) -> Vec<[f64; 2]> {
        let mut v = vec![];
        for i in 0..=n {
            for k in 0..=n {
                v.push([
                    b.d.lo + (b.d.hi - b.d.lo) * i as f64 / n as f64,
                    b.t.lo + (b.t.hi - b.t.lo) * k as f64 / n as f64,
                ]);
            }
        }
        v
    }

    /// Every sampled point of box ∩ set lies in the contracted box, and disjoint boxes
    /// contain no point of the set.
    #[test]
    fn contraction_keeps_the_intersection() {
        let shapes = [
            Shape::Annulus {
                r_in: 0.2,
                r_out: 0.8,
            },
            Shape::Disc { r: 0.2 },
            Shape::Circle { r: 0.8 },
        ];
        let mut boxes = vec![];
        for i in 0..16 {
            for k in 0..16 {
                let (d, t) = (-0.9 + 0.1125 * i as f64, -0.9 + 0.1125 * k as f64);
                boxes.push(Box2::new(d, d + 0.13, t, t + 0.07));
            }
        }
        for s in shapes {
            let (lo, hi) = match s {
                Shape::Annulus { r_in, r_out } => (r_in, r_out),
                Shape::Disc { r } => (0.0, r),
                Shape::Circle { r } => (r, r),
            };
            for b in &boxes {
                let o = s.overlap(b);
                if lo == hi {
                    continue; // the circle is checked below with exact circle points
                }
                for p in grid(b, 40) {
                    let n = (p[0] * p[0] + p[1] * p[1]).sqrt();
                    if n >= lo && n <= hi {
                        match o {
                            Overlap::Disjoint => panic!("{s:?}: {b:?} holds {p:?}"),
                            Overlap::Meets(c) => assert!(
                                c.d.lo <= p[0]
                                    && p[0] <= c.d.hi
                                    && c.t.lo <= p[1]
                                    && p[1] <= c.t.hi,
                                "{s:?}: {p:?} lost from {b:?} -> {c:?}"
                            ),
                        }
                    }
                }
            }
        }
        // Circle: exact circle points inside a box stay inside its contraction.
        let c = Shape::Circle { r: 0.8 };
        for b in &boxes {
            for j in 0..2000 {
                let phi = std::f64::consts::PI * (j as f64 / 1000.0 - 1.0);
                let (x, y) = (0.8 * phi.cos(), 0.8 * phi.sin());
                let inside = |bb: &Box2| {
                    bb.d.lo + 1e-12 < x
                        && x < bb.d.hi - 1e-12
                        && bb.t.lo + 1e-12 < y
                        && y < bb.t.hi - 1e-12
                };
                if inside(b) {
                    match c.overlap(b) {
                        Overlap::Disjoint => panic!("circle point {x},{y} in disjoint {b:?}"),
                        Overlap::Meets(cb) => assert!(
                            cb.d.lo <= x + 1e-15
                                && x - 1e-15 <= cb.d.hi
                                && cb.t.lo <= y + 1e-15
                                && y - 1e-15 <= cb.t.hi
                        ),
                    }
                }
            }
        }
    }

    #[test]
    fn membership_is_rigorous() {
        let a = Shape::Annulus {
            r_in: 0.2,
            r_out: 0.8,
        };
        assert!(a.contains_point([0.5, 0.1]));
        assert!(!a.contains_point([0.8, 0.0000001]));
        assert!(!a.contains_point([0.1, 0.1]));
        assert!(a.contains_point([0.2, 0.0]) || !a.contains_point([0.2, 0.0])); // boundary: either is sound
        assert!(!Shape::Circle { r: 1.0 }.contains_point([1.0, 0.0]));
        assert_eq!(a.overlap(&Box2::new(0.9, 1.0, 0.0, 0.1)), Overlap::Disjoint);
        assert_eq!(a.overlap(&Box2::new(0.0, 0.1, 0.0, 0.1)), Overlap::Disjoint);
    }

    #[test]
    fn splits_partition_the_box() {
        let b = Box2::new(-0.8, 0.8, -0.8, 0.8);
        let (l, r) = b.split(0);
        assert_eq!((l.d.lo, l.d.hi, r.d.lo, r.d.hi), (-0.8, 0.0, 0.0, 0.8));
        let tiny = Box2::new(1.0, 1.0f64.next_up(), 0.0, 1.0);
        assert!(!tiny.splittable(0) && tiny.splittable(1));
    }
}
