//! SVG figures of an analysis (plotters' SVG backend, no fonts needed): the level sets of V
//! over the outer disc with the Lyapunov region, the β* and β_in contours, the ROA paving
//! with its extents, and the set of the start state.

#![allow(clippy::disallowed_methods)] // a drawing: its pixels need not be the same bits everywhere

use super::{Analysis, Extent};
use crate::error::Error;
use clfcert_cert::Box2;
use clfcert_core::activation::Order;
use clfcert_core::arith::F64;
use clfcert_core::network::{Evaluate, Workspace};
use clfcert_core::region::BoxOps;
use clfcert_input::network::Network;
use clfcert_report::levels::Grid;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

type Res<T> = Result<T, Error>;

fn err(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |e| Error::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    }
}

fn circle(r: f64) -> Vec<(f64, f64)> {
    (0..=360)
        .map(|i| (i as f64).to_radians())
        .map(|a| (r * a.cos(), r * a.sin()))
        .collect()
}

fn rect(b: &Box2) -> [(f64, f64); 2] {
    [(b.d.lo, b.t.lo), (b.d.hi, b.t.hi)]
}

/// Dashed lines at the outer (sound) and dotted at the inner (attained) extents.
fn extent_lines(e: &Extent, vertical: bool, r: f64) -> Vec<(Vec<(f64, f64)>, bool)> {
    let mut v = Vec::new();
    for (vals, sound) in [(e.outer, true), (e.inner, false)] {
        for x in vals {
            if x.is_finite() {
                v.push((
                    if vertical {
                        vec![(x, -r), (x, r)]
                    } else {
                        vec![(-r, x), (r, x)]
                    },
                    sound,
                ));
            }
        }
    }
    v
}

/// Writes the figures into `dir`; returns the files written.
pub fn write(dir: &Path, a: &Analysis, net: &Network) -> Res<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let mut files = vec![];
    let levels = dir.join("levels.svg");
    levels_figure(&levels, a, net)?;
    files.push(levels);
    if let Some(roa) = &a.roa {
        let p = dir.join("roa.svg");
        paving_figure(
            &p,
            a,
            &roa.paving.inside,
            &roa.paving.boundary,
            &roa.d,
            &roa.theta,
            &format!("Maximal region of attraction S_c, c = {:.6}", roa.c),
        )?;
        files.push(p);
    }
    if let Some(fs) = &a.from_start {
        if let (Some(d), Some(t)) = (&fs.deviation, &fs.theta) {
            let p = dir.join("start.svg");
            let paving = paving_at(a, net, fs.level[1]);
            paving_figure(
                &p,
                a,
                &paving.0,
                &paving.1,
                d,
                t,
                &format!(
                    "Invariant set from ({}, {}): V <= {:.6}",
                    fs.state[0], fs.state[1], fs.level[1]
                ),
            )?;
            files.push(p);
        }
    }
    Ok(files)
}

/// A coarse paving of {V ≤ c} in f64 for the start-state figure (drawing only).
fn paving_at(a: &Analysis, net: &Network, c: f64) -> (Vec<Box2>, Vec<Box2>) {
    let r = a.parameters.r_out;
    let n = 96;
    let h = 2.0 * r / n as f64;
    let mut ws = Workspace::new(net, 0.0);
    let mut inside = Vec::new();
    for i in 0..n {
        for k in 0..n {
            let b = Box2::new(
                -r + h * i as f64,
                -r + h * (i + 1) as f64,
                -r + h * k as f64,
                -r + h * (k + 1) as f64,
            );
            let cpt = b.center();
            if cpt[0].hypot(cpt[1]) <= r && net.eval(&mut F64, cpt, Order::Value, &mut ws).v <= c {
                inside.push(b);
            }
        }
    }
    (inside, vec![])
}

fn levels_figure(path: &Path, a: &Analysis, net: &Network) -> Res<()> {
    let r = a.parameters.r_out;
    let e = err(path);
    let root = SVGBackend::new(path, (760, 720)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Level sets of V ({})", a.network),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(56)
        .build_cartesian_2d(-r..r, -r..r)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("d_e (m)")
        .y_desc("θ_e (rad)")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    // V as a grey-scale background over the outer disc.
    let n = 80;
    let h = 2.0 * r / n as f64;
    let mut ws = Workspace::new(net, 0.0);
    let mut cells = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        for k in 0..n {
            let (x, y) = (-r + h * (i as f64 + 0.5), -r + h * (k as f64 + 0.5));
            if x.hypot(y) <= r {
                let v = net.eval(&mut F64, [x, y], Order::Value, &mut ws).v;
                lo = lo.min(v);
                hi = hi.max(v);
                cells.push((x, y, v));
            }
        }
    }
    chart
        .draw_series(cells.iter().map(|&(x, y, v)| {
            let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
            let g = (235.0 - 120.0 * t) as u8;
            Rectangle::new(
                [(x - h / 2.0, y - h / 2.0), (x + h / 2.0, y + h / 2.0)],
                RGBColor(g, g, 255 - (60.0 * t) as u8).filled(),
            )
        }))
        .map_err(|x| e(x.to_string()))?;
    for (rad, label, color) in [
        (a.parameters.r_in, "r_in", RGBColor(110, 110, 110)),
        (a.parameters.r_out, "r_out", BLACK),
    ] {
        chart
            .draw_series(LineSeries::new(circle(rad), color.stroke_width(2)))
            .map_err(|x| e(x.to_string()))?
            .label(format!("Lyapunov region A: {label} = {rad}"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
    }
    let mut contours: Vec<(f64, RGBColor, String)> = Vec::new();
    if let Some(b) = &a.beta_in {
        contours.push((
            b.value[1],
            BLUE,
            format!("V = beta_in <= {:.5}", b.value[1]),
        ));
    }
    if let Some(b) = &a.beta_star {
        contours.push((b.value[0], RED, format!("V = beta* >= {:.5}", b.value[0])));
    }
    if let Some(fs) = &a.from_start {
        if fs.level[1].is_finite() {
            contours.push((
                fs.level[1],
                MAGENTA,
                format!("V = max(c0, beta_in) <= {:.5}", fs.level[1]),
            ));
        }
    }
    let grid = Grid::new(net, r, 160);
    for (level, color, label) in contours {
        let segs = grid.contour(level);
        let mut first = true;
        for s in segs {
            let series = chart
                .draw_series(LineSeries::new(s.to_vec(), color.stroke_width(2)))
                .map_err(|x| e(x.to_string()))?;
            if first {
                series.label(label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
                first = false;
            }
        }
    }
    if let Some(fs) = &a.from_start {
        chart
            .draw_series(std::iter::once(Circle::new(
                (fs.state[0], fs.state[1]),
                5,
                MAGENTA.filled(),
            )))
            .map_err(|x| e(x.to_string()))?
            .label("start state")
            .legend(|(x, y)| Circle::new((x + 9, y), 5, MAGENTA.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|x| e(x.to_string()))?;
    root.present().map_err(|x| e(x.to_string()))
}

fn paving_figure(
    path: &Path,
    a: &Analysis,
    inside: &[Box2],
    boundary: &[Box2],
    d: &Extent,
    t: &Extent,
    title: &str,
) -> Res<()> {
    let r = a.parameters.r_out;
    let e = err(path);
    let root = SVGBackend::new(path, (760, 720)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(56)
        .build_cartesian_2d(-r..r, -r..r)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("d_e (m)")
        .y_desc("θ_e (rad)")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    let green = RGBColor(120, 200, 120);
    let yellow = RGBColor(240, 200, 80);
    chart
        .draw_series(
            inside
                .iter()
                .map(|b| Rectangle::new(rect(b), green.filled())),
        )
        .map_err(|x| e(x.to_string()))?
        .label("proved inside")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], green.filled()));
    chart
        .draw_series(
            boundary
                .iter()
                .map(|b| Rectangle::new(rect(b), yellow.filled())),
        )
        .map_err(|x| e(x.to_string()))?
        .label("boundary (undecided at this resolution)")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], yellow.filled()));
    chart
        .draw_series(LineSeries::new(circle(r), BLACK.stroke_width(2)))
        .map_err(|x| e(x.to_string()))?
        .label(format!("outer circle r_out = {r}"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
    let mut lines = extent_lines(d, true, r);
    lines.extend(extent_lines(t, false, r));
    let (mut first_o, mut first_i) = (true, true);
    for (pts, sound) in lines {
        let color = if sound { RED } else { BLUE };
        let series = chart
            .draw_series(LineSeries::new(
                pts,
                color.stroke_width(if sound { 2 } else { 1 }),
            ))
            .map_err(|x| e(x.to_string()))?;
        if sound && first_o {
            series
                .label("extent, certified (outer)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
            first_o = false;
        } else if !sound && first_i {
            series
                .label("extent, attained (inner)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE));
            first_i = false;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|x| e(x.to_string()))?;
    root.present().map_err(|x| e(x.to_string()))
}
