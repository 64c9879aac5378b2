//! The level-set figure: contours of V over the outer disc with the Lyapunov region, the
//! certified levels (β_in, β*, the funnel's c_m, the start set's level), the ROA's certified
//! extents, the start box and any counterexample. V is evaluated in binary64 on a grid
//! (drawing only).

use crate::facts::Levels;
use crate::svg::{Frame, path};
use clfcert_core::activation::Order;
use clfcert_core::arith::F64;
use clfcert_core::network::{Evaluate, Workspace};
use clfcert_input::network::Network;
use std::fmt::Write;

/// The grid of V over [−r, r]², n × n cells (binary64; drawing only).
pub struct Grid {
    r: f64,
    n: usize,
    v: Vec<f64>,
}

impl Grid {
    pub fn new(net: &Network, r: f64, n: usize) -> Grid {
        let mut ws = Workspace::new(net, 0.0);
        let h = 2.0 * r / n as f64;
        let mut v = Vec::with_capacity((n + 1) * (n + 1));
        for i in 0..=n {
            for k in 0..=n {
                let x = [-r + h * i as f64, -r + h * k as f64];
                v.push(net.eval(&mut F64, x, Order::Value, &mut ws).v);
            }
        }
        Grid { r, n, v }
    }

    fn at(&self, i: usize) -> f64 {
        -self.r + 2.0 * self.r * i as f64 / self.n as f64
    }

    fn value(&self, i: usize, k: usize) -> f64 {
        self.v[i * (self.n + 1) + k]
    }

    /// The smallest and largest V on the grid inside the disc of radius r.
    pub fn range(&self) -> (f64, f64) {
        let mut out = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..=self.n {
            for k in 0..=self.n {
                if self.at(i).hypot(self.at(k)) <= self.r {
                    let v = self.value(i, k);
                    out = (out.0.min(v), out.1.max(v));
                }
            }
        }
        out
    }

    /// Marching squares: the segments of the contour V = level.
    pub fn contour(&self, level: f64) -> Vec<[(f64, f64); 2]> {
        let mut segs = Vec::new();
        let lerp = |a: (f64, f64, f64), b: (f64, f64, f64)| {
            let t = a.2 / (a.2 - b.2);
            (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
        };
        for i in 0..self.n {
            for k in 0..self.n {
                let c = [(i, k), (i + 1, k), (i + 1, k + 1), (i, k + 1)]
                    .map(|(a, b)| (self.at(a), self.at(b), self.value(a, b) - level));
                let mut pts = Vec::new();
                for e in 0..4 {
                    let (a, b) = (c[e], c[(e + 1) % 4]);
                    if (a.2 < 0.0) != (b.2 < 0.0) {
                        pts.push(lerp(a, b));
                    }
                }
                if pts.len() >= 2 {
                    segs.push([pts[0], pts[1]]);
                }
                if pts.len() == 4 {
                    segs.push([pts[2], pts[3]]);
                }
            }
        }
        segs
    }
}

/// The `d` attribute of a set of segments (each its own move-to).
fn segments(f: &Frame, segs: &[[(f64, f64); 2]]) -> String {
    let mut d = String::new();
    for s in segs {
        d += &f.line(s.iter().copied());
    }
    d
}

fn circle(f: &Frame, r: f64) -> String {
    f.line((0..=180).map(|i| {
        let a = (2 * i) as f64 * std::f64::consts::PI / 180.0;
        (r * a.cos(), r * a.sin())
    }))
}

/// The figure (an `<svg>` with its legend).
pub fn figure(net: &Network, lv: &Levels) -> String {
    let r = lv.r_out;
    let f = Frame::new((-r, r), (-r, r), 560.0, 520.0);
    let grid = Grid::new(net, r, 160);
    let mut s = f.clip("levels");
    s += &f.axes("d_e (m)", "θ_e (rad)");
    s += "<g clip-path=\"url(#clip-levels)\">";
    // Faint contours for the shape of V.
    let (lo, hi) = grid.range();
    if lo < hi {
        for j in 1..8 {
            let level = lo + (hi - lo) * (j as f64 / 8.0).powi(2);
            s += &path("c-shape", &segments(&f, &grid.contour(level)));
        }
    }
    s += &path("c-rin", &circle(&f, lv.r_in));
    s += &path("c-rout", &circle(&f, lv.r_out));
    let mut items: Vec<(&str, String)> = vec![
        ("c-shape", "contours of V (binary64 grid, for shape)".into()),
        ("c-rin", format!("inner circle r_in = {}", lv.r_in)),
        ("c-rout", format!("outer circle r_out = {}", lv.r_out)),
    ];
    for (class, level, text) in &lv.levels {
        s += &path(class, &segments(&f, &grid.contour(*level)));
        items.push((class, text.clone()));
    }
    if let Some(b) = &lv.roa_box {
        let d = f.line([
            (b[0], b[2]),
            (b[1], b[2]),
            (b[1], b[3]),
            (b[0], b[3]),
            (b[0], b[2]),
        ]);
        s += &path("c-roa", &d);
        items.push(("c-roa", "certified extent of the ROA (outer bounds)".into()));
    }
    if let Some(b) = &lv.start {
        let (x, y) = f.px(0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]));
        let _ = write!(
            s,
            "<circle class=\"m-start\" cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"5\"/>"
        );
        items.push((
            "m-start",
            "start state (its certified box is smaller than the dot)".into(),
        ));
    }
    for c in &lv.counterexamples {
        let (x, y) = f.px(c.0[0], c.0[1]);
        let _ = write!(
            s,
            "<path class=\"m-cex\" d=\"M{a:.1} {b:.1}l12 12m0 -12l-12 12\"/>",
            a = x - 6.0,
            b = y - 6.0
        );
    }
    if !lv.counterexamples.is_empty() {
        let names: Vec<&str> = lv.counterexamples.iter().map(|c| c.1.as_str()).collect();
        items.push(("m-cex", format!("counterexamples ({})", names.join(", "))));
    }
    s += "</g>";
    f.figure(
        "fig-levels",
        "Level sets of V over the outer disc",
        &s,
        &items,
    )
}
