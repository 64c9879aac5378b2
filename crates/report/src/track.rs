//! The mission figures: the funnel along the path with the track corridor, the obstacles
//! and every offending section (world frame), and the path's curvature κ(s) against the
//! limit. The path is sampled in binary64 (drawing only); the certified numbers are in the
//! tables. Drawn for the report (from a mission certificate) and for `mission --plot` (from
//! the mission check, rejected missions included), from the same [`MissionView`].

use crate::html::{ival, num};
use crate::svg::{self, Frame, simplify};
use clfcert_cert::{MissionCert, Params, Pose};
use clfcert_input::path::track::Track;
use clfcert_input::path::{Obstacle, Path};
use std::fmt::Write;

/// The car's length from its rear overhang to its front (the wheelbase alone without a
/// footprint).
pub fn car_length(p: &Params) -> f64 {
    p.wheelbase.hi
        + p.footprint
            .map_or(0.0, |f| f.front_overhang + f.rear_overhang)
}

/// A section of the path that fails a check.
#[derive(Clone, Debug)]
pub struct Spot {
    pub s: [f64; 2],
    pub at: [f64; 2],
    pub what: String,
}

/// What the mission figures show.
#[derive(Clone, Debug)]
pub struct MissionView {
    /// The funnel's half-widths (m, body included); `None` when no funnel was computed.
    pub funnel: Option<(f64, f64)>,
    pub start: Pose,
    /// The car's length, rear overhang to front (m): the start arrow's length.
    pub car_length: f64,
    /// Enclosure of the path's curvature.
    pub curvature: [f64; 2],
    /// The limit's kind and value, if one was proved.
    pub limit: Option<(String, f64)>,
    pub offences: Vec<Spot>,
}

impl MissionView {
    /// The view of a (certified) mission certificate for a car with these parameters.
    pub fn of(m: &MissionCert, p: &Params) -> MissionView {
        MissionView {
            funnel: Some((m.left, m.right)),
            start: m.start_pose,
            car_length: car_length(p),
            curvature: m.curvature,
            limit: Some((m.limit.kind.clone(), m.limit.value)),
            offences: vec![],
        }
    }
}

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

fn extent(ss: &[Sample], path: &Path, m: &MissionView) -> ((f64, f64), (f64, f64)) {
    let (mut x, mut y) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    let mut add = |px: f64, py: f64, r: f64| {
        x = (x.0.min(px - r), x.1.max(px + r));
        y = (y.0.min(py - r), y.1.max(py + r));
    };
    let w = m.funnel.map_or(0.0, |(l, r)| l.max(r));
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
    add(m.start.x, m.start.y, 0.0);
    let pad = 0.03 * (x.1 - x.0).max(y.1 - y.0) + 0.1;
    ((x.0 - pad, x.1 + pad), (y.0 - pad, y.1 + pad))
}

/// The funnel map: path, funnel edges, corridor, obstacles, offences, start pose.
pub fn funnel(path: &Path, m: &MissionView) -> String {
    let ss = samples(path);
    let (x, y) = extent(&ss, path, m);
    // As tall as the track needs (equal scales), between 260 and 640 px.
    let h = (44.0 + 12.0 + 680.0 * (y.1 - y.0) / (x.1 - x.0)).clamp(260.0, 640.0);
    let f = Frame::equal(x, y, 760.0, h);
    let line = |pts: Vec<(f64, f64)>| f.line(simplify(&f, &pts, 0.25));
    let mut s = f.clip("funnel");
    s += &f.axes("x (m)", "y (m)");
    s += "<g clip-path=\"url(#clip-funnel)\">";
    let mut items: Vec<(&str, String)> = Vec::new();
    if path.corridor.is_some() {
        s += &svg::path(
            "c-corridor",
            &line(offset(&ss, |q| q.corridor.map(|c| c.1))),
        );
        s += &svg::path(
            "c-corridor",
            &line(offset(&ss, |q| q.corridor.map(|c| -c.0))),
        );
        items.push((
            "c-corridor",
            "track edges (the corridor the funnel must stay in)".into(),
        ));
    }
    if let Some((left, right)) = m.funnel {
        s += &svg::path("c-funnel", &line(offset(&ss, |_| Some(left))));
        s += &svg::path("c-funnel", &line(offset(&ss, |_| Some(-right))));
        items.push((
            "c-funnel",
            format!(
                "funnel edges: {} m left, {} m right of the path (body included)",
                num(left),
                num(right)
            ),
        ));
    }
    s += &svg::path(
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
                s += &svg::path("obstacle", &d);
            }
        }
    }
    if !path.obstacles.is_empty() {
        items.push(("obstacle", format!("obstacles ({})", path.obstacles.len())));
    }
    for o in &m.offences {
        let (cx, cy) = f.px(o.at[0], o.at[1]);
        let _ = write!(
            s,
            "<circle class=\"m-offence\" cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"6\"><title>{}</title></circle>",
            crate::html::esc(&o.what)
        );
    }
    if !m.offences.is_empty() {
        items.push((
            "m-offence",
            format!(
                "offending sections ({}), at each one's worst place",
                m.offences.len()
            ),
        ));
    }
    s += &arrow(&f, &m.start, m.car_length);
    items.push((
        "m-start",
        format!(
            "start pose (arrow: heading, the car's length {} m)",
            num(m.car_length)
        ),
    ));
    s += "</g>";
    f.figure(
        "fig-funnel",
        "The mission's funnel along the path",
        &s,
        &items,
    )
}

/// The start pose as an arrow as long as the car (at least 12 px, so it reads at any scale).
fn arrow(f: &Frame, p: &Pose, car: f64) -> String {
    let len = car.max(12.0 / f.scale());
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
pub fn curvature(path: &Path, m: &MissionView) -> String {
    let ss = samples(path);
    let len = ss.last().map_or(1.0, |q| q.s).max(1e-9);
    let lim = m.limit.as_ref().map_or(0.0, |l| l.1);
    let sampled = ss.iter().map(|q| q.kappa.abs()).fold(0.0, f64::max);
    let top = lim.max(m.curvature[0].abs()).max(m.curvature[1].abs()) * 1.15;
    // An unbounded enclosure (a cusp) is drawn at the samples' scale.
    let top = if top.is_finite() && top > 0.0 {
        top
    } else {
        (sampled * 1.15).max(1.0)
    };
    let f = Frame::new((0.0, len), (-top, top), 760.0, 300.0);
    let mut s = f.clip("curvature");
    s += &f.axes("arc length s (m)", "κ (1/m)");
    s += "<g clip-path=\"url(#clip-curvature)\">";
    let (a, b) = (
        f.px(0.0, m.curvature[1].min(top)),
        f.px(len, m.curvature[0].max(-top)),
    );
    let _ = write!(
        s,
        "<rect class=\"band\" x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\"/>",
        a.0,
        a.1,
        b.0 - a.0,
        (b.1 - a.1).max(1.0)
    );
    for o in &m.offences {
        let (a, b) = (f.px(o.s[0], top), f.px(o.s[1], -top));
        let _ = write!(
            s,
            "<rect class=\"offence-band\" x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\"/>",
            a.0,
            a.1,
            (b.0 - a.0).max(1.5),
            b.1 - a.1
        );
    }
    if m.limit.is_some() {
        for k in [lim, -lim] {
            s += &svg::path("c-limit", &f.line([(0.0, k), (len, k)]));
        }
    }
    let pts: Vec<(f64, f64)> = ss.iter().map(|q| (q.s, q.kappa)).collect();
    s += &svg::path("c-kappa", &f.line(simplify(&f, &pts, 0.25)));
    s += "</g>";
    let limit = match &m.limit {
        Some((kind, v)) if kind == "vehicle" => {
            format!("the vehicle file's curvature range: |κ| ≤ {}", num(*v))
        }
        Some((kind, v)) => format!("certified limit ({kind}): |κ| < {} 1/m", num(*v)),
        None => "no curvature limit was proved".into(),
    };
    let mut items = vec![
        ("c-kappa", "κ(s) of the path (binary64 samples)".to_string()),
        (
            "band",
            format!("enclosure of the path's curvature {}", ival(m.curvature)),
        ),
        ("c-limit", limit),
    ];
    if !m.offences.is_empty() {
        items.push(("offence-band", "offending sections (any check)".into()));
    }
    f.figure(
        "fig-curvature",
        "The path's curvature against the limit",
        &s,
        &items,
    )
}

/// The standalone SVG of `mission --plot`: the funnel map above κ(s), with the figures'
/// stylesheet inside (no file outside it is needed).
pub fn standalone(path: &Path, m: &MissionView, title: &str) -> String {
    let map = funnel(path, m);
    let kappa = curvature(path, m);
    let height = |svg: &str| -> f64 {
        let at = svg.find("height=\"").map(|i| i + 8).unwrap_or(0);
        svg[at..]
            .split('"')
            .next()
            .and_then(|h| h.parse().ok())
            .unwrap_or(0.0)
    };
    let (h1, h2) = (height(&map), height(&kappa));
    let nest = |svg: &str, y: f64| svg.replacen("<svg ", &format!("<svg y=\"{y}\" "), 1);
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 760 {h}\" width=\"760\" height=\"{h}\"><title>{t}</title><style>{css}</style><rect width=\"100%\" height=\"100%\" fill=\"#fff\"/><text x=\"12\" y=\"22\" class=\"axis\">{t}</text>{a}{b}</svg>\n",
        h = 32.0 + h1 + h2,
        t = crate::html::esc(title),
        css = crate::FIGURE_CSS,
        a = nest(&map, 32.0),
        b = nest(&kappa, 32.0 + h1)
    )
}
