//! The checker's own path geometry, written from docs/mission.md: the pieces of the path
//! between its cuts with their bounds, the funnel's cell around each piece, and the three
//! geometric claims of a mission (the funnel is narrower than the path's reach, it misses
//! every obstacle, it stays in the track corridor). inari throughout; nothing of the
//! prover's geometry is used.

use super::truth::{self, TruePose};
use crate::eval::{ONE, pt, span};
use clfcert_cert::Params;
use clfcert_input::path::{Kind, Obstacle, Path, Pose, Segment};
use inari::Interval;
use std::collections::HashMap;

/// A piece of the path between two consecutive cuts.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Piece {
    /// The chord's ends and the path's headings there.
    pub a: [f64; 2],
    pub b: [f64; 2],
    pub ha: f64,
    pub hb: f64,
    /// Upper bound of the arc length.
    pub len: f64,
    /// An upper bound of |κ| on the piece (capped by the certificate's proved record).
    pub kmag: f64,
    /// Bound of the ends' distance from the true points (`truth`).
    pub err: f64,
    /// Bound of |(cos h, sin h) − t*| at the ends: the tangents' (and normals') error.
    pub dir: f64,
    /// Arc-length range.
    pub s: [f64; 2],
    pub corridor: Option<(f64, f64)>,
}

impl Piece {
    /// Every point of the piece lies within this distance of its chord (κℓ²/8 + error).
    fn sagitta(&self) -> f64 {
        (pt(self.kmag) * pt(self.len).sqr() * pt(0.125) + pt(self.err)).sup()
    }
}

/// κ and |r′| of a cubic (x(t), y(t)) over the parameter interval t.
fn cubic(x: &[f64; 4], y: &[f64; 4], t: Interval) -> (Interval, Interval) {
    let d1 = |c: &[f64; 4]| pt(c[1]) + t * (pt(2.0) * pt(c[2]) + t * (pt(3.0) * pt(c[3])));
    let d2 = |c: &[f64; 4]| pt(2.0) * pt(c[2]) + t * (pt(6.0) * pt(c[3]));
    let (xd, yd, xdd, ydd) = (d1(x), d1(y), d2(x), d2(y));
    let speed = (xd.sqr() + yd.sqr()).sqrt();
    let den = speed.sqr() * speed;
    let kappa = if den.inf() > 0.0 {
        (xd * ydd - yd * xdd) / den
    } else {
        Interval::ENTIRE // the parametrisation may stop: no bound
    };
    (kappa, speed)
}

/// The arc-length bound and the κ enclosure between local arc lengths u0 < u1.
fn bounds(seg: &Segment, u0: f64, u1: f64) -> (f64, Interval) {
    let du = pt(u1) - pt(u0);
    match &seg.kind {
        Kind::Line => (du.sup(), pt(0.0)),
        Kind::Arc { radius } => (du.sup(), ONE / pt(*radius)),
        Kind::Clothoid { k0, k1 } => {
            // κ is linear in arc length: its values at the two ends bound it.
            let at = |u: f64| pt(*k0) + (pt(*k1) - pt(*k0)) * pt(u) / pt(seg.length);
            (du.sup(), at(u0).convex_hull(at(u1)))
        }
        Kind::Cubic { x, y } => {
            // The cuts of a cubic are at t = u/length (the same division the path's own
            // evaluation makes); its arc length is at most sup |r′| · Δt.
            let (t0, t1) = (u0 / seg.length, u1 / seg.length);
            let (kappa, speed) = cubic(x, y, span(t0, t1));
            ((speed * (pt(t1) - pt(t0))).sup(), kappa)
        }
    }
}

/// Proves that the path's curvature lies in [lo, hi] (the certificate's record): each
/// piece's enclosure, and for a spline piece the enclosures over halves of its parameter
/// span (binary64 midpoints, so they cover it exactly), down to 40 halvings, until each is
/// inside. `Err` names the first place where it is not.
pub(crate) fn curvature_inside(path: &Path, lo: f64, hi: f64) -> Result<(), String> {
    let inside = |k: Interval| !k.is_empty() && lo <= k.inf() && k.sup() <= hi;
    for seg in &path.segments {
        for w in seg.chain().windows(2) {
            let (u0, u1) = (w[0].0, w[1].0);
            let (_, k) = bounds(seg, u0, u1);
            if inside(k) {
                continue;
            }
            let fail = || {
                Err(format!(
                    "the curvature near s = {:.3} m is not proved inside the recorded [{lo}, {hi}]",
                    seg.s0 + u0
                ))
            };
            let Kind::Cubic { x, y } = &seg.kind else {
                return fail();
            };
            let mut stack = vec![(u0 / seg.length, u1 / seg.length, 0u32)];
            while let Some((a, b, depth)) = stack.pop() {
                if inside(cubic(x, y, span(a, b)).0) {
                    continue;
                }
                let m = 0.5 * a + 0.5 * b;
                if depth >= 40 || !(a < m && m < b) {
                    return fail();
                }
                stack.push((a, m, depth + 1));
                stack.push((m, b, depth + 1));
            }
        }
    }
    Ok(())
}

/// The pieces of the path, each between two cuts of a segment.
pub(crate) fn pieces(path: &Path) -> Vec<Piece> {
    let mut out = Vec::new();
    for (i, (seg, start)) in path.segments.iter().zip(truth::starts(path)).enumerate() {
        let corridor = path.corridor_over(i);
        let chain = seg.chain();
        let offsets = truth::offsets(seg, &start, &chain);
        for (w, o) in chain.windows(2).zip(offsets.windows(2)) {
            let ((u0, p0), (u1, p1)) = (w[0], w[1]);
            let off = o[0].max(o[1]);
            let (len, kappa) = bounds(seg, u0, u1);
            let kmag = if kappa.is_empty() {
                f64::INFINITY
            } else {
                kappa.mag()
            };
            out.push(Piece {
                a: p0.pos(),
                b: p1.pos(),
                ha: p0.heading,
                hb: p1.heading,
                len: if len.is_nan() { f64::INFINITY } else { len },
                kmag: if kmag.is_nan() { f64::INFINITY } else { kmag },
                err: off.pos,
                dir: off.dir,
                s: [seg.s0 + u0, seg.s0 + u1],
                corridor,
            });
        }
    }
    out
}

/// The straight extensions of an open path: `before` behind its start and `after` past
/// its end, along the end tangents (the body reaches there). Their binary64 ends are
/// measured against the true rays (`truth`).
fn extensions(path: &Path, starts: &[truth::Start], before: f64, after: f64) -> Vec<Piece> {
    let (Some(first), Some(last)) = (path.segments.first(), path.segments.last()) else {
        return vec![];
    };
    let ray = |p: Pose, len: f64| Pose {
        x: p.x + len * p.heading.cos(),
        y: p.y + len * p.heading.sin(),
        ..p
    };
    let total = path.length();
    let piece = |(a, ta): (Pose, TruePose), (b, tb): (Pose, TruePose), len, s| {
        let off = ta.offset(&a).max(tb.offset(&b));
        Piece {
            a: a.pos(),
            b: b.pos(),
            ha: a.heading,
            hb: b.heading,
            len,
            kmag: 0.0,
            err: off.pos,
            dir: off.dir,
            s,
            corridor: None,
        }
    };
    let start = (first.start, truth::at(first, &starts[0], 0.0));
    let end = (
        last.end(),
        truth::at(last, &starts[starts.len() - 1], last.length),
    );
    vec![
        piece(
            (ray(start.0, -before), start.1.ahead(-before)),
            start,
            before,
            [-before, 0.0],
        ),
        piece(
            end,
            (ray(end.0, after), end.1.ahead(after)),
            after,
            [total, total + after],
        ),
    ]
}

/// A quadrilateral enclosing the funnel over a piece, grown by `grow`: its corners are the
/// offset points a − right·n_a, b − right·n_b, b + left·n_b, a + left·n_a (n the unit
/// normal). For an offset x the offset curve has curvature ≤ κ/(1 − wκ) and length
/// ≤ ℓ(1 + wκ) (w the wider half-width, wκ < 1), so it stays within κ′ℓ′²/8 of its chord,
/// which lies in the quadrilateral's convex hull.
struct Cell {
    corners: [[Interval; 2]; 4],
    grow: f64,
}

fn cell(p: &Piece, left: f64, right: f64) -> Option<Cell> {
    let w = left.max(right);
    let wk = (pt(w) * pt(p.kmag)).sup();
    if !(wk < 1.0) {
        return None; // the funnel reaches the centre of curvature
    }
    let kp = pt(p.kmag) / (ONE - pt(wk));
    let lp = pt(p.len) * (ONE + pt(wk));
    // The true offset points are within err + w·dir of the corners at the binary64
    // headings (Piece).
    let err = pt(p.err) + pt(w) * pt(p.dir);
    let grow = (kp * lp.sqr() * pt(0.125) + err).sup();
    // The normal's sine and cosine once per end (MPFR calls are most of a cell's cost).
    let (na, nb) = (
        [pt(p.ha).sin(), pt(p.ha).cos()],
        [pt(p.hb).sin(), pt(p.hb).cos()],
    );
    let off =
        |q: [f64; 2], [s, c]: [Interval; 2], x: f64| [pt(q[0]) - s * pt(x), pt(q[1]) + c * pt(x)];
    Some(Cell {
        corners: [
            off(p.a, na, -right),
            off(p.b, nb, -right),
            off(p.b, nb, left),
            off(p.a, na, left),
        ],
        grow,
    })
}

/// A direction (not normalised) as an enclosed unit vector; `None` for a zero vector.
fn unit(v: [f64; 2]) -> Option<[Interval; 2]> {
    let (x, y) = (pt(v[0]), pt(v[1]));
    let n = (x.sqr() + y.sqr()).sqrt();
    (n.inf() > 0.0 && n.sup().is_finite()).then(|| [x / n, y / n])
}

fn dot(u: [Interval; 2], z: [Interval; 2]) -> Interval {
    u[0] * z[0] + u[1] * z[1]
}

impl Cell {
    fn mids(&self) -> [[f64; 2]; 4] {
        self.corners.map(|c| [c[0].mid(), c[1].mid()])
    }

    /// Upper bound of max u·z over the grown cell, for a unit u.
    fn support(&self, u: [Interval; 2]) -> f64 {
        let h = self
            .corners
            .iter()
            .map(|c| dot(u, *c).sup())
            .fold(f64::NEG_INFINITY, f64::max);
        (pt(h) + pt(self.grow)).sup()
    }

    /// Candidate separating directions: the normals of every pair of corners (the edges of
    /// the convex hull among them), both ways.
    fn normals(&self) -> Vec<[f64; 2]> {
        let c = self.mids();
        let mut v = Vec::with_capacity(12);
        for i in 0..4 {
            for j in i + 1..4 {
                let e = [c[j][0] - c[i][0], c[j][1] - c[i][1]];
                v.push([e[1], -e[0]]);
                v.push([-e[1], e[0]]);
            }
        }
        v
    }

    /// True when the disc of centre `q` and radius `r` is proved disjoint from the grown
    /// cell: some unit u has u·q − r above the cell's support (a strict separating line).
    fn misses_circle(&self, q: [f64; 2], r: f64) -> bool {
        let mut dirs = self.normals();
        dirs.extend(self.mids().map(|c| [q[0] - c[0], q[1] - c[1]]));
        let qq = [pt(q[0]), pt(q[1])];
        dirs.into_iter().filter_map(unit).any(|u| {
            let gap = dot(u, qq) - pt(r) - pt(self.support(u));
            gap.inf() > 0.0
        })
    }

    /// True when the convex polygon is proved disjoint from the grown cell: an edge normal
    /// of either separates their projections strictly.
    fn misses_polygon(&self, poly: &[[f64; 2]]) -> bool {
        let mut dirs = self.normals();
        for i in 0..poly.len() {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            dirs.push([q[1] - p[1], p[0] - q[0]]);
            dirs.push([p[1] - q[1], q[0] - p[0]]);
        }
        dirs.into_iter().filter_map(unit).any(|u| {
            let lo_poly = poly
                .iter()
                .map(|v| dot(u, [pt(v[0]), pt(v[1])]).inf())
                .fold(f64::INFINITY, f64::min);
            self.support(u) < lo_poly
        })
    }
}

/// A lower bound of the distance between the chords [a, b] and [c, d]: for any unit u the
/// gap between their projections on u is one (the sets lie in two half-planes that far
/// apart); the candidates are both chords' normals and the directions between their ends,
/// among which is the direction of the closest pair when they do not meet.
fn chord_distance_lb(p: &Piece, q: &Piece) -> f64 {
    let ends = |x: &Piece| [[pt(x.a[0]), pt(x.a[1])], [pt(x.b[0]), pt(x.b[1])]];
    let (e1, e2) = (ends(p), ends(q));
    let mut dirs = vec![];
    for x in [p, q] {
        let e = [x.b[0] - x.a[0], x.b[1] - x.a[1]];
        dirs.push([e[1], -e[0]]);
        dirs.push([-e[1], e[0]]);
    }
    for m in [p.a, p.b] {
        for n in [q.a, q.b] {
            dirs.push([n[0] - m[0], n[1] - m[1]]);
        }
    }
    dirs.into_iter()
        .filter_map(unit)
        .map(|u| {
            let hi_p = e1
                .iter()
                .map(|z| dot(u, *z).sup())
                .fold(f64::NEG_INFINITY, f64::max);
            let lo_q = e2
                .iter()
                .map(|z| dot(u, *z).inf())
                .fold(f64::INFINITY, f64::min);
            (pt(lo_q) - pt(hi_p)).inf()
        })
        .fold(0.0, f64::max)
}

/// Lines cut to at most `h` (the bottleneck pairs pieces at least a separation apart; a long
/// line would otherwise pair with its own neighbours). Interpolated ends carry a few ulps
/// more error.
fn cut_lines(pieces: &[Piece], h: f64) -> Vec<Piece> {
    let mut out = Vec::with_capacity(pieces.len());
    for p in pieces {
        if !(p.kmag == 0.0 && p.len > h) {
            out.push(*p);
            continue;
        }
        let n = (p.len / h).ceil().min(1e7) as usize;
        let at = |i: usize| {
            let t = i as f64 / n as f64;
            [
                p.a[0] + (p.b[0] - p.a[0]) * t,
                p.a[1] + (p.b[1] - p.a[1]) * t,
            ]
        };
        let ds = (p.s[1] - p.s[0]) / n as f64;
        let extra = 1e-15 * (1.0 + p.a[0].abs() + p.a[1].abs() + p.b[0].abs() + p.b[1].abs());
        for i in 0..n {
            out.push(Piece {
                a: at(i),
                b: at(i + 1),
                len: (pt(p.len) / pt(n as f64)).sup(),
                err: (pt(p.err) + pt(extra)).sup(),
                s: [p.s[0] + ds * i as f64, p.s[0] + ds * (i + 1) as f64],
                ..*p
            });
        }
    }
    out
}

/// Enclosures of the arc length along the path before each piece: entry i encloses the
/// length of pieces 0..i, from upper bounds (`hi`) and from lower bounds (`lo`: the chord,
/// less twice the ends' error) of each piece's length.
struct Along {
    hi: Vec<Interval>,
    lo: Vec<Interval>,
}

impl Along {
    fn of(pieces: &[Piece]) -> Along {
        let (mut hi, mut lo) = (vec![pt(0.0)], vec![pt(0.0)]);
        for p in pieces {
            let chord = ((pt(p.b[0]) - pt(p.a[0])).sqr() + (pt(p.b[1]) - pt(p.a[1])).sqr()).sqrt();
            let short = (chord - pt(2.0) * pt(p.err)).inf().max(0.0);
            hi.push(hi[hi.len() - 1] + pt(p.len));
            lo.push(lo[lo.len() - 1] + pt(short));
        }
        Along { hi, lo }
    }

    /// An upper bound of the separation along the path (the shorter way round a closed
    /// one) of a point of piece i and a point of piece j > i.
    fn far(&self, i: usize, j: usize, closed: bool) -> f64 {
        let most = (self.hi[j + 1] - self.hi[i]).sup();
        if !closed {
            return most;
        }
        let total = self.hi[self.hi.len() - 1].sup();
        let least = (self.lo[j] - self.lo[i + 1]).inf().max(0.0);
        most.min((pt(total) - pt(least)).sup())
            .min((pt(total) * pt(0.5)).sup())
    }
}

/// Proves that a funnel of half-width `w` is narrower than the path's reach (docs/mission.md,
/// "Well-posed"): w·κ_max < 1, and any two points of the path at least π/κ_max apart along
/// it are more than 2w apart. Pairs are found through a grid of their pieces' boxes grown by
/// w and the sagitta: two pieces whose grown boxes are disjoint are more than 2w apart, and
/// two boxes that meet share a grid cell. Separations along the path are bounded from the
/// pieces' length bounds, not from their nominal arc lengths. `Err` names the first failure.
pub(crate) fn within_reach(pieces: &[Piece], w: f64, closed: bool) -> Result<(), String> {
    let kmax = pieces.iter().map(|p| p.kmag).fold(0.0, f64::max);
    if !((pt(w) * pt(kmax)).sup() < 1.0) {
        return Err(format!(
            "the funnel's half-width {w} is not below the least radius of curvature 1/{kmax}"
        ));
    }
    if kmax == 0.0 {
        return Ok(()); // a straight path: every two points are as far apart as along it
    }
    let sep = (pt(std::f64::consts::PI) / pt(kmax)).inf();
    let cut = cut_lines(pieces, sep / 8.0);
    // Two points of one piece are less than its length apart along the path: neighbours,
    // as long as every piece is shorter than the separation.
    if let Some(p) = cut.iter().find(|p| !(p.len < sep)) {
        return Err(format!(
            "the piece at s = {:.3} m turns by pi or more (length {} at curvature up to {kmax})",
            p.s[0], p.len
        ));
    }
    let along = Along::of(&cut);
    let grown: Vec<[f64; 4]> = cut
        .iter()
        .map(|p| {
            let g = (pt(w) + pt(p.sagitta())).sup();
            [
                (pt(p.a[0].min(p.b[0])) - pt(g)).inf(),
                (pt(p.a[0].max(p.b[0])) + pt(g)).sup(),
                (pt(p.a[1].min(p.b[1])) - pt(g)).inf(),
                (pt(p.a[1].max(p.b[1])) + pt(g)).sup(),
            ]
        })
        .collect();
    let widest = grown
        .iter()
        .map(|b| (b[1] - b[0]).max(b[3] - b[2]))
        .fold(0.0, f64::max);
    let mut sizes: Vec<f64> = grown
        .iter()
        .map(|b| (b[1] - b[0]).max(b[3] - b[2]))
        .collect();
    sizes.sort_by(f64::total_cmp);
    let typical = sizes.get(sizes.len() * 9 / 10).copied().unwrap_or(1.0);
    let h = typical.max(widest / 16.0).max(1e-9);
    let (x0, y0) = (
        grown.iter().map(|b| b[0]).fold(f64::INFINITY, f64::min),
        grown.iter().map(|b| b[2]).fold(f64::INFINITY, f64::min),
    );
    if !(h.is_finite() && x0.is_finite() && y0.is_finite()) {
        return Err("the path's pieces have no finite bounds".into());
    }
    // A monotone map from coordinates to cell indices: overlapping ranges share a cell.
    let idx = |x: f64, o: f64| ((x - o) / h).floor() as i64;
    let mut grid: HashMap<(i64, i64), Vec<u32>> = HashMap::new();
    for (i, b) in grown.iter().enumerate() {
        for gx in idx(b[0], x0)..=idx(b[1], x0) {
            for gy in idx(b[2], y0)..=idx(b[3], y0) {
                grid.entry((gx, gy)).or_default().push(i as u32);
            }
        }
    }
    // Each cell lists its pieces in path order, so i < j below.
    for ids in grid.values() {
        for (k, &i) in ids.iter().enumerate() {
            for &j in &ids[k + 1..] {
                let (bi, bj) = (&grown[i as usize], &grown[j as usize]);
                if bi[1] < bj[0] || bj[1] < bi[0] || bi[3] < bj[2] || bj[3] < bi[2] {
                    continue;
                }
                let (p, q) = (&cut[i as usize], &cut[j as usize]);
                if along.far(i as usize, j as usize, closed) < sep {
                    continue;
                }
                let d = pt(chord_distance_lb(p, q)) - pt(p.sagitta()) - pt(q.sagitta());
                if !(d.inf() > (pt(2.0) * pt(w)).sup()) {
                    return Err(format!(
                        "parts of the path near ({:.3}, {:.3}) and ({:.3}, {:.3}), at least {sep:.3} m apart along it, are not proved more than twice the funnel's half-width {w} apart",
                        p.a[0], p.a[1], q.a[0], q.a[1]
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The geometric claims of a mission with funnel half-widths `left`, `right` (body
/// included): the reasons they fail, empty when all hold.
pub(crate) fn clearances(
    path: &Path,
    starts: &[truth::Start],
    pieces: &[Piece],
    p: &Params,
    left: f64,
    right: f64,
) -> Vec<String> {
    let mut reasons = Vec::new();
    let w = left.max(right);
    if let Err(e) = within_reach(pieces, w, path.closed) {
        reasons.push(format!("reach: {e}"));
    }
    // Obstacles, along the path and, for an open one, along its end extensions.
    let mut all = pieces.to_vec();
    if !path.closed {
        let (fo, ro) = p
            .footprint
            .map_or((0.0, 0.0), |f| (f.front_overhang, f.rear_overhang));
        let after = (pt(p.wheelbase.hi) + pt(w) + pt(fo)).sup();
        let before = (pt(ro) + pt(w)).sup();
        all.extend(extensions(path, starts, before, after));
    }
    let cells: Vec<Option<Cell>> = all.iter().map(|q| cell(q, left, right)).collect();
    for (i, o) in path.obstacles.iter().enumerate() {
        let hit = all.iter().zip(&cells).find(|(_, c)| match (o, c) {
            (_, None) => true,
            (Obstacle::Circle { center, radius }, Some(c)) => !c.misses_circle(*center, *radius),
            (Obstacle::Polygon { vertices }, Some(c)) => !c.misses_polygon(vertices),
        });
        if let Some((q, _)) = hit {
            reasons.push(format!(
                "obstacle {} is not proved outside the funnel (near s = {:.3} m)",
                i + 1,
                q.s[0]
            ));
        }
    }
    // The corridor is given in the path's frame, like the funnel: it holds when both
    // half-widths are below the corridor's on every piece.
    if let Some(q) = pieces.iter().find(|q| {
        q.corridor
            .is_some_and(|(wr, wl)| !(left < wl && right < wr))
    }) {
        reasons.push(format!(
            "corridor: the funnel [-{right}, {left}] m leaves the track near s = {:.3} m",
            q.s[0]
        ));
    }
    reasons
}
