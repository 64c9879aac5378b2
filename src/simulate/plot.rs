//! The SVG of a batch: the path, the certified funnel (maximal ROA d-range), the
//! obstacles, and each controller's trajectories in its own colour.

use super::Run;
use crate::error::Error;
use clfcert_core::path::geometry::Cell;
use clfcert_input::path::{Obstacle, Path};
use plotters::prelude::*;
use std::path::Path as FsPath;

const COLOURS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

pub fn write(
    file: &FsPath,
    path: &Path,
    funnel: Option<[f64; 2]>,
    batches: &[(String, Vec<Run>)],
) -> Result<(), Error> {
    let e = |x: String| Error::Write {
        path: file.to_path_buf(),
        source: std::io::Error::other(x),
    };
    let pieces = clfcert_core::path::pieces(path);
    let mut xs: Vec<f64> = pieces.iter().flat_map(|p| [p.a[0], p.b[0]]).collect();
    let mut ys: Vec<f64> = pieces.iter().flat_map(|p| [p.a[1], p.b[1]]).collect();
    for (_, runs) in batches {
        for r in runs {
            xs.extend(r.trajectory.iter().map(|p| p[0]));
            ys.extend(r.trajectory.iter().map(|p| p[1]));
        }
    }
    let finite = |v: &Vec<f64>| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect::<Vec<_>>()
    };
    let (xs, ys) = (finite(&xs), finite(&ys));
    let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (cx, cy) = (0.5 * (lo(&xs) + hi(&xs)), 0.5 * (lo(&ys) + hi(&ys)));
    let half = 0.5 * (hi(&xs) - lo(&xs)).max(hi(&ys) - lo(&ys)) + 1.0;
    let root = SVGBackend::new(file, (900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("simulate {}", path.name), ("sans-serif", 20))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(cx - half..cx + half, cy - half..cy + half)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    if let Some([dlo, dhi]) = funnel {
        let colour = RGBColor(200, 225, 250);
        chart
            .draw_series(
                pieces
                    .iter()
                    .filter_map(|p| Cell::of(p, dhi.max(0.0), (-dlo).max(0.0)))
                    .map(|c| {
                        let v = c.corners_f64();
                        Polygon::new(
                            v.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                            colour.filled(),
                        )
                    }),
            )
            .map_err(|x| e(x.to_string()))?
            .label(format!("certified funnel d in [{dlo:.3}, {dhi:.3}] m"))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled()));
    }
    for o in &path.obstacles {
        let brown = RGBColor(140, 90, 50);
        match o {
            Obstacle::Circle { center, radius } => {
                let n = 48;
                let pts: Vec<(f64, f64)> = (0..n)
                    .map(|k| {
                        let a = std::f64::consts::TAU * k as f64 / n as f64;
                        (center[0] + radius * a.cos(), center[1] + radius * a.sin())
                    })
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(pts, brown.filled())))
                    .map_err(|x| e(x.to_string()))?;
            }
            Obstacle::Polygon { vertices } => {
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        vertices.iter().map(|v| (v[0], v[1])).collect::<Vec<_>>(),
                        brown.filled(),
                    )))
                    .map_err(|x| e(x.to_string()))?;
            }
        }
    }
    let line: Vec<(f64, f64)> = pieces
        .iter()
        .map(|p| (p.a[0], p.a[1]))
        .chain(pieces.last().map(|p| (p.b[0], p.b[1])))
        .collect();
    chart
        .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))
        .map_err(|x| e(x.to_string()))?
        .label("path")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], BLACK.stroke_width(2)));
    for (i, (name, runs)) in batches.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        for (k, r) in runs.iter().enumerate() {
            let s = chart
                .draw_series(LineSeries::new(
                    r.trajectory.iter().map(|p| (p[0], p[1])),
                    c.stroke_width(1),
                ))
                .map_err(|x| e(x.to_string()))?;
            if k == 0 {
                s.label(name.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(2))
                });
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|x| e(x.to_string()))?;
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(())
}
