//! The SVG of a mission: the path, the funnel's edges, the obstacles, the track corridor,
//! the start pose and the offending spots.

use super::Report;
use crate::error::Error;
use clfcert_core::path::geometry::Cell;
use clfcert_input::path::{Obstacle, Path};
use plotters::prelude::*;
use std::path::Path as FsPath;

pub fn write(file: &FsPath, path: &Path, r: &Report) -> Result<(), Error> {
    let e = |x: String| Error::Write {
        path: file.to_path_buf(),
        source: std::io::Error::other(x),
    };
    let pieces = clfcert_core::path::pieces(path);
    let (left, right) = r.funnel.as_ref().map_or((0.0, 0.0), |f| (f.left, f.right));
    // Extent of the drawing.
    let mut xs: Vec<f64> = pieces.iter().flat_map(|p| [p.a[0], p.b[0]]).collect();
    let mut ys: Vec<f64> = pieces.iter().flat_map(|p| [p.a[1], p.b[1]]).collect();
    for o in &path.obstacles {
        match o {
            Obstacle::Circle { center, radius } => {
                xs.extend([center[0] - radius, center[0] + radius]);
                ys.extend([center[1] - radius, center[1] + radius]);
            }
            Obstacle::Polygon { vertices } => {
                xs.extend(vertices.iter().map(|v| v[0]));
                ys.extend(vertices.iter().map(|v| v[1]));
            }
        }
    }
    xs.push(r.start_pose.x);
    ys.push(r.start_pose.y);
    let pad = 1.0 + left.max(right);
    let (x0, x1) = (
        xs.iter().cloned().fold(f64::INFINITY, f64::min) - pad,
        xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max) + pad,
    );
    let (y0, y1) = (
        ys.iter().cloned().fold(f64::INFINITY, f64::min) - pad,
        ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max) + pad,
    );
    // Equal scales: widen the shorter side.
    let (w, h) = (x1 - x0, y1 - y0);
    let (x0, x1, y0, y1) = if w > h {
        (x0, x1, y0 - (w - h) / 2.0, y1 + (w - h) / 2.0)
    } else {
        (x0 - (h - w) / 2.0, x1 + (h - w) / 2.0, y0, y1)
    };
    let root = SVGBackend::new(file, (820, 820)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let title = format!("Mission {}: {:?}", r.path, r.verdict).to_lowercase();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    let funnel_color = RGBColor(150, 200, 250);
    chart
        .draw_series(
            pieces
                .iter()
                .filter_map(|p| Cell::of(p, left, right))
                .map(|cell| {
                    let c = cell.corners_f64();
                    Polygon::new(
                        c.iter().map(|v| (v[0], v[1])).collect::<Vec<_>>(),
                        funnel_color.filled(),
                    )
                }),
        )
        .map_err(|x| e(x.to_string()))?
        .label(format!(
            "certified funnel (left {left:.3} m, right {right:.3} m)"
        ))
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], funnel_color.filled()));
    let line: Vec<(f64, f64)> = pieces
        .iter()
        .map(|p| (p.a[0], p.a[1]))
        .chain(pieces.last().map(|p| (p.b[0], p.b[1])))
        .collect();
    chart
        .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))
        .map_err(|x| e(x.to_string()))?
        .label("path")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
    if let Some(c) = &path.corridor {
        let mut lft = Vec::new();
        let mut rgt = Vec::new();
        for (i, seg) in path.segments.iter().enumerate() {
            let p = seg.start;
            let (wr, wl) = c[i];
            let n = [-p.heading.sin(), p.heading.cos()];
            lft.push((p.x + wl * n[0], p.y + wl * n[1]));
            rgt.push((p.x - wr * n[0], p.y - wr * n[1]));
        }
        for side in [lft, rgt] {
            chart
                .draw_series(LineSeries::new(side, RGBColor(90, 90, 90).stroke_width(1)))
                .map_err(|x| e(x.to_string()))?;
        }
    }
    let ob = RGBColor(120, 60, 20);
    for o in &path.obstacles {
        match o {
            Obstacle::Circle { center, radius } => {
                let pts: Vec<(f64, f64)> = (0..=72)
                    .map(|k| (k as f64 * 5.0).to_radians())
                    .map(|a| (center[0] + radius * a.cos(), center[1] + radius * a.sin()))
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(pts, ob.mix(0.8).filled())))
                    .map_err(|x| e(x.to_string()))?;
            }
            Obstacle::Polygon { vertices } => {
                let pts: Vec<(f64, f64)> = vertices.iter().map(|v| (v[0], v[1])).collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(pts, ob.mix(0.8).filled())))
                    .map_err(|x| e(x.to_string()))?;
            }
        }
    }
    chart
        .draw_series(
            r.offences
                .iter()
                .map(|o| Circle::new((o.at[0], o.at[1]), 6, RED.stroke_width(3))),
        )
        .map_err(|x| e(x.to_string()))?
        .label("offending spot")
        .legend(|(x, y)| Circle::new((x + 9, y), 5, RED.stroke_width(2)));
    let (sx, sy, hd) = (r.start_pose.x, r.start_pose.y, r.start_pose.heading);
    let arrow = 0.08 * (x1 - x0);
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(sx, sy), (sx + arrow * hd.cos(), sy + arrow * hd.sin())],
            MAGENTA.stroke_width(3),
        )))
        .map_err(|x| e(x.to_string()))?
        .label("start pose")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], MAGENTA.stroke_width(3)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|x| e(x.to_string()))?;
    root.present().map_err(|x| e(x.to_string()))
}
