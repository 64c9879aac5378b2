//! Rigorous plane geometry for the mission check: the funnel cell of a piece, its
//! distance to circles, its separation from convex polygons (separating axes), distances
//! between pieces (for the bottleneck), in outward-rounded arithmetic ([`Ivl`]).

// Checks are written `!(x < bound)` on purpose: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::Piece;
use crate::arith::Ivl;

fn iv(x: f64) -> Ivl {
    Ivl::point(x)
}

/// The unit normal (−sin h, cos h) at heading h, enclosed for any h (`Ivl::sin` and `cos`
/// take a heading past the tables' domain by whole turns).
fn normal(h: f64) -> (Ivl, Ivl) {
    (-iv(h).sin(), iv(h).cos())
}

/// The funnel over one piece, enclosed: the quadrilateral spanned by the offset points
/// a − right·n_a, b − right·n_b, b + left·n_b, a + left·n_a (n the path's unit normal at
/// the piece's ends), grown by `grow`.
///
/// Why it encloses: for a fixed offset x ∈ [−right, left] the offset curve p(s) + x n(s)
/// runs from a + x n_a to b + x n_b with curvature ≤ κ/(1 − wκ) and length ≤ ℓ(1 + wκ)
/// (w = max(left, right) < 1/κ, which the reach check demands), so it stays within
/// κ′ℓ′²/8 of its chord, and that chord lies in the quadrilateral (a convex combination
/// of its corners). `grow` is that sagitta plus the pieces' endpoint error and rounding.
/// With pieces of ≤ 5 cm the growth is below 1e-4 m on the paths clfcert is meant for.
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    /// Corners, enclosed (counter-clockwise when the cell is not degenerate).
    pub corners: [(Ivl, Ivl); 4],
    pub grow: f64,
}

impl Cell {
    /// The cell of a piece for half-widths `left` ≥ 0 and `right` ≥ 0 (m). `None` when the
    /// half-widths reach the centre of curvature (wκ ≥ 1: the offset curves fold).
    pub fn of(p: &Piece, left: f64, right: f64) -> Option<Cell> {
        let w = left.max(right);
        let k = iv(p.kappa_mag);
        let wk = (iv(w) * k).hi;
        if !(wk < 1.0) {
            return None;
        }
        let kp = k / (iv(1.0) - iv(wk));
        let lp = iv(p.len) * (iv(1.0) + iv(wk));
        // The corners are offset along the normals at the binary64 headings; the true
        // offset points are within err + w·dir_err of them (pieces::Piece).
        let err = iv(p.err) + iv(w) * iv(p.dir_err);
        let grow = (kp * lp.sqr() * iv(0.125) + err).hi;
        let at =
            |q: [f64; 2], n: (Ivl, Ivl), x: f64| (iv(q[0]) + n.0 * iv(x), iv(q[1]) + n.1 * iv(x));
        let (na, nb) = (normal(p.ha), normal(p.hb));
        Some(Cell {
            corners: [
                at(p.a, na, -right),
                at(p.b, nb, -right),
                at(p.b, nb, left),
                at(p.a, na, left),
            ],
            grow,
        })
    }

    /// A box holding the cell (its corners' enclosures grown by `grow`, rounded outward):
    /// what the obstacle search prunes with.
    pub fn bbox(&self) -> [f64; 4] {
        let g = iv(self.grow);
        let (mut b, mut t) = (
            [f64::INFINITY, f64::NEG_INFINITY],
            [f64::INFINITY, f64::NEG_INFINITY],
        );
        for (x, y) in self.corners {
            b = [b[0].min((x - g).lo), b[1].max((x + g).hi)];
            t = [t[0].min((y - g).lo), t[1].max((y + g).hi)];
        }
        [b[0], b[1], t[0], t[1]]
    }

    /// Float corners for drawing.
    pub fn corners_f64(&self) -> [[f64; 2]; 4] {
        self.corners.map(|(x, y)| [x.mid(), y.mid()])
    }

    /// Candidate separating directions: the edge normals and the directions from each
    /// corner to `q` (binary64; any direction gives a valid bound, these give the exact
    /// distance up to rounding: MATH of support functions, see `distance_lb`).
    fn axes(&self, q: Option<[f64; 2]>) -> Vec<[f64; 2]> {
        let c = self.corners_f64();
        let mut ax = Vec::with_capacity(8);
        for i in 0..4 {
            let (p, r) = (c[i], c[(i + 1) % 4]);
            ax.push([r[1] - p[1], -(r[0] - p[0])]);
            ax.push([-(r[1] - p[1]), r[0] - p[0]]);
            if let Some(q) = q {
                ax.push([q[0] - p[0], q[1] - p[1]]);
            }
        }
        ax.retain(|a| a[0].is_finite() && a[1].is_finite() && (a[0] != 0.0 || a[1] != 0.0));
        ax
    }

    /// The cell's support along `u` (enclosed axis), grown: an upper bound of max u·z over
    /// the grown cell.
    fn support(&self, ux: Ivl, uy: Ivl) -> f64 {
        let h = self
            .corners
            .iter()
            .map(|(x, y)| (*x * ux + *y * uy).hi)
            .fold(f64::NEG_INFINITY, f64::max);
        (iv(h) + iv(self.grow) * (ux.sqr() + uy.sqr()).sqrt()).hi
    }

    /// A lower bound of the distance from q to the grown cell (0 if q may be inside).
    ///
    /// For a convex set K and any unit u, dist(q, K) ≥ u·q − max over K of u·z; the maximum
    /// over u is the distance, attained at the edge normal or at the direction from the
    /// nearest corner. u is the binary64 axis normalised in interval arithmetic.
    pub fn distance_lb(&self, q: [f64; 2]) -> f64 {
        let mut best = 0.0f64;
        for a in self.axes(Some(q)) {
            let (ax, ay) = (iv(a[0]), iv(a[1]));
            let len = (ax.sqr() + ay.sqr()).sqrt();
            let (ux, uy) = (ax / len, ay / len);
            let lb = (iv(q[0]) * ux + iv(q[1]) * uy - iv(self.support(ux, uy))).lo;
            if lb.is_finite() {
                best = best.max(lb);
            }
        }
        best
    }

    /// True when the grown cell and the disc are proved disjoint.
    pub fn misses_circle(&self, c: [f64; 2], r: f64) -> bool {
        (iv(self.distance_lb(c)) - iv(r)).lo > 0.0
    }

    /// True when the grown cell and the convex polygon are proved disjoint: an edge normal
    /// of either separates their projections with a strict gap (separating axes).
    pub fn misses_polygon(&self, poly: &[[f64; 2]]) -> bool {
        let mut axes = self.axes(None);
        for i in 0..poly.len() {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            axes.push([-(q[1] - p[1]), q[0] - p[0]]);
        }
        axes.iter().any(|a| {
            let (ax, ay) = (iv(a[0]), iv(a[1]));
            let hi_cell = self.support(ax, ay);
            let lo_cell = -self.support(-ax, -ay);
            let proj = poly
                .iter()
                .map(|v| iv(v[0]) * ax + iv(v[1]) * ay)
                .reduce(|a, b| a.hull(b))
                .expect("vertices");
            hi_cell < proj.lo || proj.hi < lo_cell
        })
    }
}

/// A lower bound of the distance between two segments (of the chords; 0 if they may meet).
pub fn segment_distance_lb(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> f64 {
    // Two segments that do not cross properly (each one's ends strictly on both sides of
    // the other's line) are at the least distance of an endpoint from the other segment
    // (collinear ones included); orientation tests exclude a proper crossing rigorously.
    let orient = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        (iv(q[0]) - iv(p[0])) * (iv(r[1]) - iv(p[1]))
            - (iv(q[1]) - iv(p[1])) * (iv(r[0]) - iv(p[0]))
    };
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    let sep = |x: Ivl, y: Ivl| (x.lo >= 0.0 && y.lo >= 0.0) || (x.hi <= 0.0 && y.hi <= 0.0);
    // Or: their projections on one segment's direction are disjoint (this settles the
    // collinear case, where the orientations' enclosures straddle 0).
    let apart = |u0: [f64; 2], u1: [f64; 2]| {
        let (ux, uy) = (iv(u1[0]) - iv(u0[0]), iv(u1[1]) - iv(u0[1]));
        let pr = |p: [f64; 2]| iv(p[0]) * ux + iv(p[1]) * uy;
        let (s, t) = (pr(a).hull(pr(b)), pr(c).hull(pr(d)));
        s.hi < t.lo || t.hi < s.lo
    };
    if !sep(o1, o2) && !sep(o3, o4) && !apart(a, b) && !apart(c, d) {
        return 0.0; // may cross properly
    }
    let pt_seg = |p: [f64; 2], s: [f64; 2], e: [f64; 2]| -> f64 {
        let (dx, dy) = (iv(e[0]) - iv(s[0]), iv(e[1]) - iv(s[1]));
        let (px, py) = (iv(p[0]) - iv(s[0]), iv(p[1]) - iv(s[1]));
        let len2 = dx.sqr() + dy.sqr();
        let t = (px * dx + py * dy) / len2;
        let t = if t.lo >= 1.0 {
            Ivl::ONE
        } else if t.hi <= 0.0 || !t.is_finite() {
            Ivl::ZERO
        } else {
            Ivl::new(t.lo.max(0.0), t.hi.min(1.0))
        };
        let (qx, qy) = (px - dx * t, py - dy * t);
        (qx.sqr() + qy.sqr()).sqrt().lo.max(0.0)
    };
    pt_seg(a, c, d)
        .min(pt_seg(b, c, d))
        .min(pt_seg(c, a, b))
        .min(pt_seg(d, a, b))
}

/// A lower bound of the path's bottleneck: the closest approach of two of its points whose
/// arc-length separation is at least `sep` (along the path, the shorter way round for a
/// closed path). +∞ when no two pieces are that far apart.
///
/// A dual-tree search over a bounding-volume tree of the pieces in path order
/// ([`Tree`]): a pair of nodes is skipped when no two of their points can be `sep` apart
/// along the path, or when their boxes (each piece's chord box grown by its sagitta, which
/// holds every point of the piece) are at least the best bound found so far apart, so
/// every pair skipped has a true distance ≥ the result. O(n log n) on tracks; the
/// quadratic all-pairs form is kept as the test oracle ([`bottleneck_all_pairs`]).
pub fn bottleneck(pieces: &[Piece], sep: f64, closed: bool) -> f64 {
    let pieces = cut_lines(pieces, sep / 8.0);
    // A piece as long as the separation may turn back towards itself (a piece is never
    // paired with itself): no bound.
    if pieces.iter().any(|p| !(p.len < sep)) {
        return 0.0;
    }
    if pieces.len() < 2 {
        return f64::INFINITY;
    }
    let (pos, total) = positions(&pieces);
    let boxes: Vec<[f64; 4]> = pieces.iter().map(piece_box).collect();
    let tree = Tree::new(&boxes, &pos);
    let mut search = Search {
        tree: &tree,
        pieces: &pieces,
        sep,
        total,
        closed,
        best: f64::INFINITY,
    };
    search.same(0);
    search.best
}

/// The same bound by all pairs of pieces (quadratic; the oracle of the tree search).
pub fn bottleneck_all_pairs(pieces: &[Piece], sep: f64, closed: bool) -> f64 {
    let pieces = cut_lines(pieces, sep / 8.0);
    if pieces.iter().any(|p| !(p.len < sep)) {
        return 0.0;
    }
    let (pos, total) = positions(&pieces);
    let mut best = f64::INFINITY;
    for (i, p) in pieces.iter().enumerate() {
        for (j, q) in pieces.iter().enumerate().skip(i + 1) {
            if far(pos[i], pos[j], total, closed) >= sep {
                best = best.min(pair(p, q));
            }
        }
    }
    best
}

/// Rigorous arc-length positions: every point of piece i lies at a true arc length in
/// `pos[i]` from the path's start, between the sum of the earlier pieces' chords (less their
/// end errors) and the sum of the length bounds up to and including piece i (outward
/// rounded); and an upper bound of the whole length. A spline's nominal arc length (its
/// parameter scaled by the span's length) is not its arc length, so the nominal `s` of the
/// pieces bounds nothing.
fn positions(pieces: &[Piece]) -> (Vec<[f64; 2]>, f64) {
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    let mut pos = Vec::with_capacity(pieces.len());
    for p in pieces {
        let chord = ((iv(p.b[0]) - iv(p.a[0])).sqr() + (iv(p.b[1]) - iv(p.a[1])).sqr()).sqrt();
        let short = (chord - iv(2.0 * p.err)).lo.max(0.0);
        let next_hi = (iv(hi) + iv(p.len)).hi;
        pos.push([lo, next_hi]);
        lo = (iv(lo) + iv(short)).lo;
        hi = next_hi;
    }
    (pos, hi)
}

/// Pairs of pieces are kept when some of their points may be `sep` apart, so a long piece
/// would pair with its own neighbours: straight pieces are cut to at most `h` = sep/8 first
/// (the pairs then kept are at least sep − sep/4 apart along the path, which only lowers
/// the bound).
fn cut_lines(pieces: &[Piece], h: f64) -> Vec<Piece> {
    let mut cut = Vec::with_capacity(pieces.len());
    for p in pieces {
        if p.kappa_mag == 0.0 && p.len > h {
            let n = (p.len / h).ceil() as usize;
            let at = |i: usize| {
                let t = i as f64 / n as f64;
                [
                    p.a[0] + (p.b[0] - p.a[0]) * t,
                    p.a[1] + (p.b[1] - p.a[1]) * t,
                ]
            };
            let ds = (p.s[1] - p.s[0]) / n as f64;
            for i in 0..n {
                let mut q = *p;
                q.a = at(i);
                q.b = at(i + 1);
                q.len = (p.len / n as f64).next_up();
                // Interpolated ends: within a few ulps of the chord's points.
                q.err = p.err
                    + 1e-15 * (1.0 + p.a[0].abs() + p.a[1].abs() + p.b[0].abs() + p.b[1].abs());
                q.s = [p.s[0] + ds * i as f64, p.s[0] + ds * (i + 1) as f64];
                cut.push(q);
            }
        } else {
            cut.push(*p);
        }
    }
    cut
}

/// An upper bound of the separation along the path of a point at arc length in `a` and one
/// in `b` (b after a), on a path of length at most `total`: Δ ranges over [b₀ − a₁, b₁ − a₀];
/// on a closed path the separation is min(Δ, T − Δ), largest at Δ = T/2 or at the end nearest
/// it (T taken at its upper bound, which only raises the bound). `far < sep` rules the whole
/// pair out.
fn far(a: [f64; 2], b: [f64; 2], total: f64, closed: bool) -> f64 {
    let dlo = (iv(b[0]) - iv(a[1])).lo.max(0.0);
    let dhi = (iv(b[1]) - iv(a[0])).hi;
    if !closed {
        dhi
    } else if dlo <= 0.5 * total && 0.5 * total <= dhi {
        0.5 * total
    } else {
        let f = |d: f64| d.min((iv(total) - iv(d)).hi);
        f(dlo).max(f(dhi))
    }
}

/// The bound for two pieces: their chords' distance less both sagittas.
fn pair(p: &Piece, q: &Piece) -> f64 {
    (segment_distance_lb(p.a, p.b, q.a, q.b) - p.sagitta() - q.sagitta()).max(0.0)
}

/// A node of the tree: the boxes `lo..hi` (in the order given), the box holding them all,
/// and the range of their arc lengths.
struct Node {
    lo: usize,
    hi: usize,
    bbox: [f64; 4],
    s: [f64; 2],
    kids: Option<(usize, usize)>,
}

/// A bounding-volume tree over boxes `[x_lo, x_hi, y_lo, y_hi]` in path order, split at the
/// middle index (so every node is a stretch of the path).
pub struct Tree {
    nodes: Vec<Node>,
}

/// The box of a piece: its chord's ends grown by its sagitta (which holds every point of
/// the piece), rounded outward.
fn piece_box(p: &Piece) -> [f64; 4] {
    let g = p.sagitta();
    [
        (iv(p.a[0].min(p.b[0])) - iv(g)).lo,
        (iv(p.a[0].max(p.b[0])) + iv(g)).hi,
        (iv(p.a[1].min(p.b[1])) - iv(g)).lo,
        (iv(p.a[1].max(p.b[1])) + iv(g)).hi,
    ]
}

impl Tree {
    /// The tree over `boxes`, each with its arc-length range `s`.
    pub fn new(boxes: &[[f64; 4]], s: &[[f64; 2]]) -> Tree {
        let mut t = Tree {
            nodes: Vec::with_capacity(2 * boxes.len()),
        };
        if !boxes.is_empty() {
            t.build(boxes, s, 0, boxes.len());
        }
        t
    }

    fn build(&mut self, boxes: &[[f64; 4]], s: &[[f64; 2]], lo: usize, hi: usize) -> usize {
        let at = self.nodes.len();
        self.nodes.push(Node {
            lo,
            hi,
            bbox: [0.0; 4],
            s: [0.0; 2],
            kids: None,
        });
        let (bbox, range) = if hi - lo == 1 {
            (boxes[lo], [s[lo][0].min(s[lo][1]), s[lo][0].max(s[lo][1])])
        } else {
            let mid = lo + (hi - lo) / 2;
            let (l, r) = (self.build(boxes, s, lo, mid), self.build(boxes, s, mid, hi));
            self.nodes[at].kids = Some((l, r));
            let (a, b) = (&self.nodes[l], &self.nodes[r]);
            (
                [
                    a.bbox[0].min(b.bbox[0]),
                    a.bbox[1].max(b.bbox[1]),
                    a.bbox[2].min(b.bbox[2]),
                    a.bbox[3].max(b.bbox[3]),
                ],
                [a.s[0].min(b.s[0]), a.s[1].max(b.s[1])],
            )
        };
        self.nodes[at].bbox = bbox;
        self.nodes[at].s = range;
        at
    }

    /// Visits the boxes of the nodes `keep` accepts: `keep(bbox)` is asked of every node
    /// from the root down (a node it refuses is skipped with all its boxes), and `visit(i)`
    /// is called for each box i reached. `keep` may depend on what `visit` found so far.
    pub fn search(&self, keep: &mut dyn FnMut(&[f64; 4]) -> bool, visit: &mut dyn FnMut(usize)) {
        let mut stack = if self.nodes.is_empty() {
            vec![]
        } else {
            vec![0]
        };
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i];
            if !keep(&n.bbox) {
                continue;
            }
            match n.kids {
                None => visit(n.lo),
                Some((l, r)) => {
                    stack.push(r);
                    stack.push(l);
                }
            }
        }
    }

    /// A lower bound of the distance from any point of the box to the point q.
    pub fn point_gap(b: &[f64; 4], q: [f64; 2]) -> f64 {
        let side = |lo: f64, hi: f64, x: f64| {
            if x < lo {
                (iv(lo) - iv(x)).lo.max(0.0)
            } else if x > hi {
                (iv(x) - iv(hi)).lo.max(0.0)
            } else {
                0.0
            }
        };
        let (dx, dy) = (side(b[0], b[1], q[0]), side(b[2], b[3], q[1]));
        (iv(dx).sqr() + iv(dy).sqr()).sqrt().lo.max(0.0)
    }

    /// A lower bound of the distance between any point of node i and any of node j.
    fn gap(&self, i: usize, j: usize) -> f64 {
        let (a, b) = (&self.nodes[i].bbox, &self.nodes[j].bbox);
        let side = |lo1: f64, hi1: f64, lo2: f64, hi2: f64| {
            if hi1 < lo2 {
                (iv(lo2) - iv(hi1)).lo.max(0.0)
            } else if hi2 < lo1 {
                (iv(lo1) - iv(hi2)).lo.max(0.0)
            } else {
                0.0
            }
        };
        let (dx, dy) = (side(a[0], a[1], b[0], b[1]), side(a[2], a[3], b[2], b[3]));
        (iv(dx).sqr() + iv(dy).sqr()).sqrt().lo.max(0.0)
    }
}

struct Search<'a> {
    tree: &'a Tree,
    pieces: &'a [Piece],
    sep: f64,
    total: f64,
    closed: bool,
    best: f64,
}

impl Search<'_> {
    /// Every pair of pieces within node i.
    fn same(&mut self, i: usize) {
        if let Some((l, r)) = self.tree.nodes[i].kids {
            self.same(l);
            self.same(r);
            self.cross(l, r);
        }
    }

    /// Every pair of a piece of node i with one of node j (i's pieces before j's).
    fn cross(&mut self, i: usize, j: usize) {
        let (a, b) = (&self.tree.nodes[i], &self.tree.nodes[j]);
        if far(a.s, b.s, self.total, self.closed) < self.sep || self.tree.gap(i, j) >= self.best {
            return;
        }
        match (a.kids, b.kids) {
            (None, None) => {
                let d = pair(&self.pieces[a.lo], &self.pieces[b.lo]);
                self.best = self.best.min(d);
            }
            (ka, kb) => {
                // Split the larger node; visit the nearer pair first (a good bound early
                // prunes more).
                let split_a = match (ka, kb) {
                    (Some(_), None) => true,
                    (None, _) => false,
                    (Some(_), Some(_)) => a.hi - a.lo >= b.hi - b.lo,
                };
                let mut pairs = match (split_a, ka, kb) {
                    (true, Some((l, r)), _) => [(l, j), (r, j)],
                    (false, _, Some((l, r))) => [(i, l), (i, r)],
                    _ => unreachable!("an inner node is split"),
                };
                if self.tree.gap(pairs[1].0, pairs[1].1) < self.tree.gap(pairs[0].0, pairs[0].1) {
                    pairs.swap(0, 1);
                }
                for (x, y) in pairs {
                    self.cross(x, y);
                }
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // libm is the reference here
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// Regression: the normals' enclosures were [−1, 1] past |h| = 4 (the trig tables'
    /// domain), so on a path that had turned more than 230° every cell grew to its width.
    #[test]
    fn regression_a_heading_past_four_radians_gives_a_tight_normal() {
        for h in [5.0, -5.0, 4.2, 12.0, 99.0, -64.5, 0.3] {
            let (nx, ny) = normal(h);
            assert!(
                nx.hi - nx.lo < 1e-12 && ny.hi - ny.lo < 1e-12,
                "{h}: {nx:?} {ny:?}"
            );
            let (s, c) = h.sin_cos();
            assert!(
                nx.lo <= -s && -s <= nx.hi && ny.lo <= c && c <= ny.hi,
                "{h}"
            );
        }
        let piece = |h: f64| Piece {
            a: [0.0, 0.0],
            b: [h.cos(), h.sin()],
            ha: h,
            hb: h,
            len: 1.0,
            kappa_mag: 0.0,
            kappa: Ivl::point(0.0),
            err: 0.0,
            dir_err: 0.0,
            s: [0.0, 1.0],
            segment: 0,
            corridor: None,
        };
        let (wrapped, raw) = (
            Cell::of(&piece(5.0 - TAU), 0.3, 0.3),
            Cell::of(&piece(5.0), 0.3, 0.3),
        );
        for (p, q) in wrapped
            .unwrap()
            .corners
            .iter()
            .zip(raw.unwrap().corners.iter())
        {
            assert!((p.0.hi - q.0.hi).abs() < 1e-12 && (p.1.lo - q.1.lo).abs() < 1e-12);
            assert!(q.0.hi - q.0.lo < 1e-12, "{q:?}");
        }
    }
}
