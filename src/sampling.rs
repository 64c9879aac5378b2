//! Float-only search for extreme points: where a condition is closest to failing. Sampling
//! never decides a verdict; it only proposes points that interval arithmetic then checks
//! (a counterexample, or the attained side of a margin).

use clfcert_cert::Shape;
use clfcert_core::network::Workspace;
use clfcert_core::region::{BoxOps, ShapeOps};
use clfcert_input::network::Network;

/// A float objective evaluated with a reusable network workspace.
pub type Objective<'a> = dyn Fn(&mut Workspace<f64>, [f64; 2]) -> f64 + Sync + 'a;

/// Points of an n×n grid over the shape's root square that lie in the shape (by a float
/// test; candidates only). For a circle: n·4 points on the circle.
pub fn candidates(shape: &Shape, n: usize) -> Vec<[f64; 2]> {
    match *shape {
        Shape::Circle { r } => (0..4 * n)
            .map(|i| {
                let phi = -std::f64::consts::PI
                    + 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / (4 * n) as f64;
                [r * phi.cos(), r * phi.sin()]
            })
            .collect(),
        _ => {
            let root = shape.root();
            let (lo, inner, outer) = match *shape {
                Shape::Annulus { r_in, r_out } => (root.d.lo, r_in, r_out),
                Shape::Disc { r } => (root.d.lo, 0.0, r),
                Shape::Circle { .. } => unreachable!(),
            };
            let w = root.width(0);
            let mut v = Vec::with_capacity(n * n);
            for i in 0..n {
                for k in 0..n {
                    let p = [
                        lo + w * (i as f64 + 0.5) / n as f64,
                        lo + w * (k as f64 + 0.5) / n as f64,
                    ];
                    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
                    if r >= inner && r <= outer {
                        v.push(p);
                    }
                }
            }
            // Extremes often lie on the boundary circles: sample them too.
            for r in [inner, outer] {
                if r > 0.0 {
                    for i in 0..8 * n {
                        let phi = 2.0 * std::f64::consts::PI * (i as f64 + 0.25) / (8 * n) as f64;
                        v.push(project(shape, [r * phi.cos(), r * phi.sin()]));
                    }
                }
            }
            if v.is_empty() {
                v.push([inner.max(0.0), 0.0]);
            }
            v
        }
    }
}

/// Projects a point onto the shape (float; for keeping local search inside it).
pub fn project(shape: &Shape, p: [f64; 2]) -> [f64; 2] {
    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
    let (lo, hi) = match *shape {
        Shape::Annulus { r_in, r_out } => (r_in, r_out),
        Shape::Disc { r } => (0.0, r),
        Shape::Circle { r } => (r, r),
    };
    if r == 0.0 {
        return if lo > 0.0 { [lo, 0.0] } else { p };
    }
    let t = r.clamp(lo, hi) / r;
    [p[0] * t, p[1] * t]
}

/// Moves a point radially, by a relative 1e-9 or less, until [`Shape::contains_point`]
/// proves it inside the shape (boundary points from the projection usually are not).
pub fn settle(shape: &Shape, p: [f64; 2]) -> [f64; 2] {
    if shape.contains_point(p) {
        return p;
    }
    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
    let (lo, hi) = match *shape {
        Shape::Annulus { r_in, r_out } => (r_in, r_out),
        Shape::Disc { r } => (0.0, r),
        Shape::Circle { .. } => return p,
    };
    if r == 0.0 {
        return p;
    }
    for eps in [1e-12, 1e-10, 1e-9, 1e-7] {
        let target = r.clamp(lo * (1.0 + eps), hi * (1.0 - eps));
        let q = [p[0] * target / r, p[1] * target / r];
        if shape.contains_point(q) {
            return q;
        }
    }
    p
}

/// Sixteen unit directions (every 22.5°): ridges of max(…, |·|) objectives are narrow.
const DIRECTIONS: [[f64; 2]; 16] = {
    let mut d = [[0.0; 2]; 16];
    let c = [
        1.0,
        0.9238795325112867,
        std::f64::consts::FRAC_1_SQRT_2,
        0.3826834323650898,
    ];
    let mut i = 0;
    while i < 16 {
        let (q, k) = (i / 4, i % 4);
        let (x, y) = (c[k], c[3 - k]);
        d[i] = match q {
            0 => [x, y],
            1 => [-y, x],
            2 => [-x, -y],
            _ => [y, -x],
        };
        i += 1;
    }
    d
};

/// Pattern search from `p0` (float), staying in the shape; stops when the step is below
/// 1e-8 of the shape's size, or after 60 rounds.
fn refine(
    shape: &Shape,
    f: &Objective,
    ws: &mut Workspace<f64>,
    p0: [f64; 2],
    v0: f64,
    step0: f64,
) -> ([f64; 2], f64) {
    let (mut best, mut val, mut step) = (p0, v0, step0);
    let stop = 1e-8 * shape.root().width(0);
    for _ in 0..60 {
        if step <= stop {
            break;
        }
        let mut moved = false;
        for dir in DIRECTIONS {
            let q = project(shape, [best[0] + step * dir[0], best[1] + step * dir[1]]);
            let fq = f(ws, q);
            if fq > val {
                best = q;
                val = fq;
                moved = true;
            }
        }
        if !moved {
            step *= 0.5;
        }
    }
    (best, val)
}

/// The point maximizing `f` (float): the 16 best candidates of an n×n grid and of the
/// boundary circles, at least four grid steps apart, as starting points, each refined by a
/// pattern search, the best kept; finally [`settle`]d into the shape. Returns the point and
/// its float value.
pub fn maximize(shape: &Shape, n: usize, net: &Network, f: &Objective) -> ([f64; 2], f64) {
    use rayon::prelude::*;
    let pts = candidates(shape, n);
    let mut vals: Vec<([f64; 2], f64)> = pts
        .par_iter()
        .map_init(|| Workspace::new(net, 0.0), |ws, &p| (p, f(ws, p)))
        .filter(|(_, v)| !v.is_nan())
        .collect();
    if vals.is_empty() {
        let mut ws = Workspace::new(net, 0.0);
        return (pts[0], f(&mut ws, pts[0]));
    }
    vals.sort_by(|a, b| b.1.total_cmp(&a.1));
    let step = shape.root().width(0) / n as f64;
    let mut starts: Vec<([f64; 2], f64)> = Vec::new();
    for &(p, v) in &vals {
        if starts.len() == 16 {
            break;
        }
        if starts
            .iter()
            .all(|(q, _)| (p[0] - q[0]).hypot(p[1] - q[1]) > 4.0 * step)
        {
            starts.push((p, v));
        }
    }
    polish(
        shape,
        net,
        f,
        &starts.iter().map(|s| s.0).collect::<Vec<_>>(),
        step,
    )
}

/// Refines each start by a pattern search (initial step `step`) and returns the best point,
/// [`settle`]d into the shape, with its float value.
pub fn polish(
    shape: &Shape,
    net: &Network,
    f: &Objective,
    starts: &[[f64; 2]],
    step: f64,
) -> ([f64; 2], f64) {
    use rayon::prelude::*;
    let (best, _) = starts
        .par_iter()
        .map_init(
            || Workspace::new(net, 0.0),
            |ws, &p| {
                let p = project(shape, p);
                let v = f(ws, p);
                refine(shape, f, ws, p, v, step)
            },
        )
        .filter(|(_, v)| !v.is_nan())
        .reduce(
            || (starts[0], f64::NEG_INFINITY),
            |a, b| if b.1 > a.1 { b } else { a },
        );
    let best = settle(shape, best);
    let mut ws = Workspace::new(net, 0.0);
    (best, f(&mut ws, best))
}
