//! The sets of the plane and the boxes of a cover, as the checker sees them: a leaf's
//! disjointness from a set and its contraction to it in the checker's fast intervals, a
//! point's membership with inari, and the split of a cover rebuilt from its string.

use crate::eval::{pt, span};
use crate::ival::{Iv, down, up};
use clfcert_cert::{Box2, Cover, Shape};
use inari::Interval;

/// A set of the plane: r_in ≤ ‖x‖ ≤ r_out, ‖x‖ ≤ r, or ‖x‖ = r.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Set {
    Annulus(f64, f64),
    Disc(f64),
    Circle(f64),
}

impl Set {
    pub(crate) fn of(s: &Shape) -> Set {
        match *s {
            Shape::Annulus { r_in, r_out } => Set::Annulus(r_in, r_out),
            Shape::Disc { r } => Set::Disc(r),
            Shape::Circle { r } => Set::Circle(r),
        }
    }

    pub(crate) fn shape(self) -> Shape {
        match self {
            Set::Annulus(r_in, r_out) => Shape::Annulus { r_in, r_out },
            Set::Disc(r) => Shape::Disc { r },
            Set::Circle(r) => Shape::Circle { r },
        }
    }

    pub(crate) fn radii(self) -> (f64, f64) {
        match self {
            Set::Annulus(a, b) => (a, b),
            Set::Disc(r) => (0.0, r),
            Set::Circle(r) => (r, r),
        }
    }
}

pub(crate) fn sq(r: f64) -> Interval {
    pt(r).sqr()
}

pub(crate) fn boxi(b: &Box2) -> [Interval; 2] {
    [span(b.d.lo, b.d.hi), span(b.t.lo, b.t.hi)]
}

/// A box containing b ∩ set, or `None` when b misses the set (proved).
///
/// In the checker's fast intervals (`ival.rs`, docs/soundness.md §10), not inari's: it runs
/// on every leaf, and each of inari's operations switches the rounding mode twice, which
/// cost more than the rest of this function. Each step encloses what it states (the
/// squares, the differences and, through `up` / `down` of the correctly rounded square
/// root, the caps), so the box returned contains b ∩ set, and `None` follows from a proved
/// ‖x‖² > outer² or ‖x‖² < inner² on the box, or from an empty cap.
pub(crate) fn meets(set: Set, b: &Box2) -> Option<[Interval; 2]> {
    let (inner, outer) = set.radii();
    let (in2, out2) = (Iv::pt(inner).sqr(), Iv::pt(outer).sqr());
    let [mut d, mut t] = boxi(b).map(Iv::of);
    let n2 = d.sqr() + t.sqr();
    if n2.lo > out2.hi || n2.hi < in2.lo {
        return None;
    }
    // On the set, x² ≤ outer² − y² ≤ outer² − mig(y)².
    let cap = |x: Iv, y: Iv| -> Option<Iv> {
        let room = (out2 - Iv::at(y.mig()).sqr()).hi;
        if room < 0.0 {
            return None;
        }
        let m = up(room.sqrt());
        clip(x, -m, m)
    };
    // On the set, x² ≥ inner² − y² ≥ inner² − mag(y)²; usable when x has one sign.
    let floor = |x: Iv, y: Iv| -> Option<Iv> {
        let need = (in2 - Iv::at(y.mag()).sqr()).lo;
        if need <= 0.0 || (x.lo < 0.0 && x.hi > 0.0) {
            return Some(x);
        }
        let m = down(need.sqrt());
        if x.lo >= 0.0 {
            clip(x, m, f64::INFINITY)
        } else {
            clip(x, f64::NEG_INFINITY, -m)
        }
    };
    for _ in 0..2 {
        d = cap(d, t)?;
        t = cap(t, d)?;
    }
    if inner > 0.0 {
        d = floor(d, t)?;
        t = floor(t, d)?;
        d = floor(d, t)?;
    }
    Some([d.to_inari(), t.to_inari()])
}

/// x ∩ [lo, hi], or `None` when it is empty.
fn clip(x: Iv, lo: f64, hi: f64) -> Option<Iv> {
    let (lo, hi) = (x.lo.max(lo), x.hi.min(hi));
    (lo <= hi).then_some(Iv { lo, hi })
}

/// Proves the point lies in the set (never for a circle).
pub(crate) fn holds_point(set: Set, p: [f64; 2]) -> bool {
    let n2 = pt(p[0]).sqr() + pt(p[1]).sqr();
    match set {
        Set::Annulus(a, b) => n2.inf() >= sq(a).sup() && n2.sup() <= sq(b).inf(),
        Set::Disc(r) => n2.sup() <= sq(r).inf(),
        Set::Circle(_) => false,
    }
}

/// True when the box contains the square [−r, r]².
pub(crate) fn covers_square(b: &Box2, r: f64) -> bool {
    b.d.lo <= -r && b.d.hi >= r && b.t.lo <= -r && b.t.hi >= r
}

/// The split point of [lo, hi] as docs/certificate.md states it: the binary64 value of
/// 0.5·lo + 0.5·hi, kept inside [lo, hi]. (Written here from the format's text; the prover
/// has its own.)
fn midpoint(lo: f64, hi: f64) -> f64 {
    (0.5 * lo + 0.5 * hi).max(lo).min(hi)
}

/// Rebuilds the leaf boxes from the root and the split string and compares them with the
/// listed ones: the leaves then partition the root exactly. Returns, for each leaf, its
/// depth and the index (in pre-order) of the node at depth `initial` above or at it — its
/// box of the initial cover of a split proof — or `None` for a leaf above that depth, or
/// without a split proof (`initial` is `None`).
pub(crate) fn rebuild(
    cover: &Cover,
    initial: Option<u32>,
) -> Result<Vec<(u32, Option<usize>)>, String> {
    let r = cover.root;
    if !(r.d.lo <= r.d.hi && r.t.lo <= r.t.hi) {
        return Err(format!("the root {r:?} has lo > hi"));
    }
    let chars = cover.splits.as_bytes();
    let (mut pos, mut leaf, mut boxes) = (0usize, 0usize, 0usize);
    let mut owners = Vec::with_capacity(cover.leaves.len());
    // (box, depth, the initial box it lies in)
    let mut stack = vec![(r, 0u32, None::<usize>)];
    while let Some((b, depth, mut owner)) = stack.pop() {
        if Some(depth) == initial {
            owner = Some(boxes);
            boxes += 1;
        }
        let Some(&c) = chars.get(pos) else {
            return Err("split string ends early".into());
        };
        pos += 1;
        match c {
            b'.' => {
                let Some(l) = cover.leaves.get(leaf) else {
                    return Err("more leaves in the split string than listed".into());
                };
                if l.b != b {
                    return Err(format!(
                        "leaf {leaf} is {:?} but the split string gives {:?}",
                        l.b, b
                    ));
                }
                owners.push((depth, owner));
                leaf += 1;
            }
            b'd' | b't' => {
                let (mut lo, mut hi) = (b, b);
                if c == b'd' {
                    let m = midpoint(b.d.lo, b.d.hi);
                    (lo.d.hi, hi.d.lo) = (m, m);
                } else {
                    let m = midpoint(b.t.lo, b.t.hi);
                    (lo.t.hi, hi.t.lo) = (m, m);
                }
                if initial.is_some_and(|i| depth < i) && c != [b'd', b't'][depth as usize % 2] {
                    return Err(format!(
                        "the initial cover of a split proof alternates d and t, but depth {depth} splits {}",
                        c as char
                    ));
                }
                stack.push((hi, depth + 1, owner));
                stack.push((lo, depth + 1, owner));
            }
            other => {
                return Err(format!(
                    "unknown character {:?} in the split string",
                    other as char
                ));
            }
        }
    }
    if pos != chars.len() {
        return Err("split string continues after the tree is complete".into());
    }
    if leaf != cover.leaves.len() {
        return Err(format!(
            "{} leaves listed, the split string has {leaf}",
            cover.leaves.len()
        ));
    }
    Ok(owners)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ival::lcg;
    use clfcert_cert::Range;

    /// The same in inari's intervals, as `meets` was: the reference it must contain.
    fn meets_inari(set: Set, b: &Box2) -> Option<[Interval; 2]> {
        let (inner, outer) = set.radii();
        let [mut d, mut t] = boxi(b);
        let n2 = d.sqr() + t.sqr();
        if n2.inf() > sq(outer).sup() || n2.sup() < sq(inner).inf() {
            return None;
        }
        let cap = |x: Interval, y: Interval| -> Option<Interval> {
            let room = (sq(outer) - pt(y.mig()).sqr()).sup();
            if room < 0.0 {
                return None;
            }
            let m = pt(room).sqrt().sup();
            let r = x.intersection(span(-m, m));
            (!r.is_empty()).then_some(r)
        };
        let floor = |x: Interval, y: Interval| -> Option<Interval> {
            let need = (sq(inner) - pt(y.mag()).sqr()).inf();
            if need <= 0.0 || (x.inf() < 0.0 && x.sup() > 0.0) {
                return Some(x);
            }
            let m = pt(need).sqrt().inf();
            let r = if x.inf() >= 0.0 {
                x.intersection(span(m, f64::INFINITY))
            } else {
                x.intersection(span(f64::NEG_INFINITY, -m))
            };
            (!r.is_empty()).then_some(r)
        };
        for _ in 0..2 {
            d = cap(d, t)?;
            t = cap(t, d)?;
        }
        if inner > 0.0 {
            d = floor(d, t)?;
            t = floor(t, d)?;
            d = floor(d, t)?;
        }
        Some([d, t])
    }

    /// On boxes of every size around the sets' circles (and far from them), `meets`
    /// contains the inari reference's box, and misses the set only where the reference
    /// does; it is hardly wider, and misses the set almost as often.
    #[test]
    fn fast_meets_contains_the_inari_one() {
        let mut s = 3_u64;
        let mut r = || (lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
        let sets = [
            Set::Annulus(0.1, 0.8),
            Set::Annulus(0.05, 1.0),
            Set::Disc(0.8),
            Set::Circle(0.8),
            Set::Circle(0.3),
        ];
        let (mut both_none, mut differ) = (0, 0);
        for k in 0..60_000 {
            let set = sets[k % sets.len()];
            let (_, outer) = set.radii();
            let w = [1e-300, 1e-15, 1e-9, 1e-4, 0.01, 0.2, 1.0][k % 7];
            let v: [f64; 6] = std::array::from_fn(|_| r());
            let c = [(2.4 * v[0] - 1.2) * outer, (2.4 * v[1] - 1.2) * outer];
            let range = |c: f64, a: f64, b: f64| Range {
                lo: c - w * a,
                hi: c + w * b,
            };
            let b = Box2 {
                d: range(c[0], v[2], v[3]),
                t: range(c[1], v[4], v[5]),
            };
            match (meets(set, &b), meets_inari(set, &b)) {
                (None, None) => both_none += 1,
                (None, Some(m)) => panic!("{set:?} {b:?}: the fast one misses, inari gives {m:?}"),
                (Some(_), None) => differ += 1,
                (Some(f), Some(m)) => {
                    for (f, m) in f.iter().zip(&m) {
                        assert!(m.subset(*f), "{set:?} {b:?}: {m:?} ⊄ {f:?}");
                        // A few ulps of room under a cap's square root: at most their
                        // square root (≈ 3e-8) where a cap is near 0, ulps elsewhere.
                        let slack = 1e-7;
                        assert!(f.wid() <= m.wid() + slack, "{set:?} {b:?}: {f:?} vs {m:?}");
                    }
                }
            }
        }
        assert!(both_none > 10_000, "{both_none} boxes missed");
        assert!(differ < 60, "{differ} boxes only inari proves disjoint");
    }
}
