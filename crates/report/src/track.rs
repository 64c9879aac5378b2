//! The mission figures: the funnel along the path with the track corridor and the
//! obstacles (world frame), and the path's curvature κ(s) against the certified limit.
//! The path is sampled in binary64 (drawing only); the certified numbers are in the tables.

use crate::html::{ival, num};
use crate::svg::{Frame, legend, path, simplify};
use clfcert_cert::MissionCert;
use clfcert_input::path::track::Track;
use clfcert_input::path::{Obstacle, Path};
use std::fmt::Write;

/// One sample of the path: arc length, position, heading, curvature, corridor widths
/// (right, left) when the path has a corridor.
struct Sample {
    s: f64,
    p: [f64; 2],
    heading: f64,
    kappa: f64,
    corridor: Option<(f64, f64)>,
}

fn samples(path: &Path) -> Vec<Sample> {
    let track = Track::new(path);
    let len = track.length();
    let n = ((len / 0.05).ceil() as usize).clamp(200, 20_000);
    (0..=n)
        .map(|i| {
            let s = len * i as f64 / n as f64;
            let (pose, kappa) = track.at(s);
            Sample {
                s,
                p: pose.pos(),
                heading: pose.heading,
                kappa,
                corridor: corridor_at(path, s),
            }
        })
        .collect()
}

/// The corridor's half-widths at arc length s (linear over each segment, as the path file
/// states them).
fn corridor_at(path: &Path, s: f64) -> Option<(f64, f64)> {
    let c = path.corridor.as_ref()?;
    let i = path
        .segments
        .partition_point(|g| g.s0 <= s)
        .saturating_sub(1);
    let g = path.segments.get(i)?;
    let t = if g.length > 0.0 {
        ((s - g.s0) / g.length).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (a, b) = (c.get(i)?, c.get(i + 1).or(c.get(i))?);
    Some((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)))
}

/// The points at signed offset `off(sample)` to the left of the path.
fn offset(ss: &[Sample], off: impl Fn(&Sample) -> Option<f64>) -> Vec<(f64, f64)> {
    ss.iter()
        .map(|q| match off(q) {
            Some(o) => (q.p[0] - o * q.heading.sin(), q.p[1] + o * q.heading.cos()),
            None => (f64::NAN, f64::NAN),
        })
        .collect()
}

fn extent(ss: &[Sample], path: &Path, m: &MissionCert) -> ((f64, f64), (f64, f64)) {
    let (mut x, mut y) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    let mut add = |px: f64, py: f64, r: f64| {
        x = (x.0.min(px - r), x.1.max(px + r));
        y = (y.0.min(py - r), y.1.max(py + r));
    };
    let w = m.left.max(m.right);
    for q in ss {
        let c = q.corridor.map_or(0.0, |(a, b)| a.max(b));
        add(q.p[0], q.p[1], w.max(c));
    }
    for o in &path.obstacles {
        match o {
            Obstacle::Circle { center, radius } => add(center[0], center[1], *radius),
            Obstacle::Polygon { vertices } => vertices.iter().for_each(|v| add(v[0], v[1], 0.0)),
        }
    }
    add(m.start_pose.x, m.start_pose.y, 0.0);
    let pad = 0.03 * (x.1 - x.0).max(y.1 - y.0) + 0.1;
    ((x.0 - pad, x.1 + pad), (y.0 - pad, y.1 + pad))
}

/// The funnel map: path, funnel edges, corridor, obstacles, start pose.
pub fn funnel(path: &Path, m: &MissionCert) -> String {
    let ss = samples(path);
    let (x, y) = extent(&ss, path, m);
    // As tall as the track needs (equal scales), between 260 and 640 px.
    let h = (44.0 + 12.0 + 680.0 * (y.1 - y.0) / (x.1 - x.0)).clamp(260.0, 640.0);
    let f = Frame::equal(x, y, 760.0, h);
    let line = |pts: Vec<(f64, f64)>| f.line(simplify(&f, &pts, 0.25));
    let mut s = f.open("fig-funnel", "The mission's funnel along the path");
    s += &f.clip("funnel");
    s += &f.axes("x (m)", "y (m)");
    s += "<g clip-path=\"url(#clip-funnel)\">";
    let mut items: Vec<(&str, String)> = Vec::new();
    if path.corridor.is_some() {
        s += &path_el(
            "c-corridor",
            &line(offset(&ss, |q| q.corridor.map(|c| c.1))),
        );
        s += &path_el(
            "c-corridor",
            &line(offset(&ss, |q| q.corridor.map(|c| -c.0))),
        );
        items.push((
            "c-corridor",
            "track edges (the corridor the funnel must stay in)".into(),
        ));
    }
    s += &path_el("c-funnel", &line(offset(&ss, |_| Some(m.left))));
    s += &path_el("c-funnel", &line(offset(&ss, |_| Some(-m.right))));
    items.push((
        "c-funnel",
        format!(
            "funnel edges: {} m left, {} m right of the path (body included)",
            num(m.left),
            num(m.right)
        ),
    ));
    s += &path_el(
        "c-path",
        &line(ss.iter().map(|q| (q.p[0], q.p[1])).collect()),
    );
    items.push(("c-path", "the path (reference for d_e)".into()));
    for o in &path.obstacles {
        match o {
            Obstacle::Circle { center, radius } => {
                let (cx, cy) = f.px(center[0], center[1]);
                let _ = write!(
                    s,
                    "<circle class=\"obstacle\" cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{:.1}\"/>",
                    (radius * f.scale()).max(1.0)
                );
            }
            Obstacle::Polygon { vertices } => {
                let mut d = f.line(vertices.iter().map(|v| (v[0], v[1])));
                d.push('Z');
                s += &path_el("obstacle", &d);
            }
        }
    }
    if !path.obstacles.is_empty() {
        items.push(("obstacle", format!("obstacles ({})", path.obstacles.len())));
    }
    s += &arrow(&f, m, (x.1 - x.0).max(y.1 - y.0));
    items.push(("m-start", "start pose (arrow: heading)".into()));
    s += "</g></svg>";
    s + &legend(&items)
}

fn path_el(class: &str, d: &str) -> String {
    path(class, d)
}

/// The start pose as an arrow 4 % of the drawing long.
fn arrow(f: &Frame, m: &MissionCert, span: f64) -> String {
    let p = &m.start_pose;
    let len = 0.04 * span;
    let (c, sn) = (p.heading.cos(), p.heading.sin());
    let tip = (p.x + len * c, p.y + len * sn);
    let head = |a: f64| {
        (
            tip.0 - 0.35 * len * (c * a.cos() - sn * a.sin()),
            tip.1 - 0.35 * len * (sn * a.cos() + c * a.sin()),
        )
    };
    let (h1, h2) = (head(0.45), head(-0.45));
    let d = f.line([(p.x, p.y), tip, h1]) + &f.line([tip, h2]);
    let (sx, sy) = f.px(p.x, p.y);
    format!(
        "<path class=\"m-arrow\" d=\"{d}\"/><circle class=\"m-start\" cx=\"{sx:.1}\" cy=\"{sy:.1}\" r=\"3.5\"/>"
    )
}

/// κ(s) of the path against the certified limit and the certified curvature enclosure.
pub fn curvature(path: &Path, m: &MissionCert) -> String {
    let ss = samples(path);
    let len = ss.last().map_or(1.0, |q| q.s).max(1e-9);
    let lim = m.limit.value;
    let top = lim.max(m.curvature[0].abs()).max(m.curvature[1].abs()) * 1.15;
    let f = Frame::new((0.0, len), (-top, top), 760.0, 300.0);
    let mut s = f.open(
        "fig-curvature",
        "The path's curvature against the certified limit",
    );
    s += &f.clip("curvature");
    s += &f.axes("arc length s (m)", "κ (1/m)");
    s += "<g clip-path=\"url(#clip-curvature)\">";
    let (a, b) = (f.px(0.0, m.curvature[1]), f.px(len, m.curvature[0]));
    let _ = write!(
        s,
        "<rect class=\"band\" x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\"/>",
        a.0,
        a.1,
        b.0 - a.0,
        (b.1 - a.1).max(1.0)
    );
    for k in [lim, -lim] {
        s += &path_el("c-limit", &f.line([(0.0, k), (len, k)]));
    }
    let pts: Vec<(f64, f64)> = ss.iter().map(|q| (q.s, q.kappa)).collect();
    s += &path_el("c-kappa", &f.line(simplify(&f, &pts, 0.25)));
    s += "</g></svg>";
    let limit = if m.limit.kind == "vehicle" {
        format!("the vehicle file's curvature range: |κ| ≤ {}", num(lim))
    } else {
        format!("certified limit ({}): |κ| < {} 1/m", m.limit.kind, num(lim))
    };
    s + &legend(&[
        ("c-kappa", "κ(s) of the path (binary64 samples)".into()),
        (
            "band",
            format!(
                "certified enclosure of the path's curvature {}",
                ival(m.curvature)
            ),
        ),
        ("c-limit", limit),
    ])
}
