//! Hand-written inline SVG: a frame that maps data to pixels, axes with ticks, and paths
//! written with one decimal (a 400 m track stays a few tens of kilobytes). Drawing only:
//! nothing drawn is a certified figure; the tables hold those.

use crate::html::{esc, num};
use std::fmt::Write;

/// A plot area: data ranges `x`, `y` drawn into `w` × `h` pixels inside margins.
pub struct Frame {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub w: f64,
    pub h: f64,
    /// Left, right, top, bottom margins (px).
    pub pad: [f64; 4],
}

impl Frame {
    pub fn new(x: (f64, f64), y: (f64, f64), w: f64, h: f64) -> Frame {
        Frame {
            x,
            y,
            w,
            h,
            pad: [64.0, 16.0, 12.0, 44.0],
        }
    }

    /// The same, with the shorter data range widened so that one metre is as long on both
    /// axes (maps of the world frame).
    pub fn equal(x: (f64, f64), y: (f64, f64), w: f64, h: f64) -> Frame {
        let f = Frame::new(x, y, w, h);
        let (pw, ph) = (f.plot_w(), f.plot_h());
        let (sx, sy) = ((x.1 - x.0) / pw, (y.1 - y.0) / ph);
        let s = sx.max(sy);
        let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
        Frame {
            x: (cx - 0.5 * s * pw, cx + 0.5 * s * pw),
            y: (cy - 0.5 * s * ph, cy + 0.5 * s * ph),
            ..f
        }
    }

    fn plot_w(&self) -> f64 {
        self.w - self.pad[0] - self.pad[1]
    }

    fn plot_h(&self) -> f64 {
        self.h - self.pad[2] - self.pad[3]
    }

    /// Pixel coordinates of a data point.
    pub fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.pad[0] + (x - self.x.0) / (self.x.1 - self.x.0) * self.plot_w(),
            self.pad[2] + (self.y.1 - y) / (self.y.1 - self.y.0) * self.plot_h(),
        )
    }

    /// Pixels per data unit along x.
    pub fn scale(&self) -> f64 {
        self.plot_w() / (self.x.1 - self.x.0)
    }

    /// The `d` attribute of a polyline through `pts`; a non-finite point breaks the line.
    pub fn line(&self, pts: impl IntoIterator<Item = (f64, f64)>) -> String {
        let mut d = String::new();
        let mut pen = false;
        for (x, y) in pts {
            if !(x.is_finite() && y.is_finite()) {
                pen = false;
                continue;
            }
            let (a, b) = self.px(x, y);
            let _ = write!(d, "{}{:.1} {:.1}", if pen { "L" } else { "M" }, a, b);
            pen = true;
        }
        d
    }

    /// The frame, the ticks with their labels and the axis names.
    pub fn axes(&self, xlabel: &str, ylabel: &str) -> String {
        let (x0, y0) = (self.pad[0], self.pad[2]);
        let (pw, ph) = (self.plot_w(), self.plot_h());
        let mut s = format!(
            "<rect class=\"frame\" x=\"{x0}\" y=\"{y0}\" width=\"{pw:.1}\" height=\"{ph:.1}\"/>"
        );
        for t in ticks(self.x.0, self.x.1) {
            let (a, _) = self.px(t, self.y.0);
            let _ = write!(
                s,
                "<path class=\"tick\" d=\"M{a:.1} {b:.1}v5\"/><text x=\"{a:.1}\" y=\"{c:.1}\" text-anchor=\"middle\">{}</text>",
                num(t),
                b = y0 + ph,
                c = y0 + ph + 18.0
            );
        }
        for t in ticks(self.y.0, self.y.1) {
            let (_, b) = self.px(self.x.0, t);
            let _ = write!(
                s,
                "<path class=\"tick\" d=\"M{x0} {b:.1}h-5\"/><text x=\"{a:.1}\" y=\"{c:.1}\" text-anchor=\"end\">{}</text>",
                num(t),
                a = x0 - 8.0,
                c = b + 4.0
            );
        }
        let _ = write!(
            s,
            "<text class=\"axis\" x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            x0 + pw / 2.0,
            self.h - 6.0,
            esc(xlabel)
        );
        let _ = write!(
            s,
            "<text class=\"axis\" transform=\"translate(14 {:.1}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            y0 + ph / 2.0,
            esc(ylabel)
        );
        s
    }

    /// A clip path to the plot area (id `clip-<id>`), so that lines end at the frame.
    pub fn clip(&self, id: &str) -> String {
        format!(
            "<clipPath id=\"clip-{id}\"><rect x=\"{}\" y=\"{}\" width=\"{:.1}\" height=\"{:.1}\"/></clipPath>",
            self.pad[0],
            self.pad[2],
            self.plot_w(),
            self.plot_h()
        )
    }
}

/// A `<path>` with a class (its colour and dash come from the stylesheet).
pub fn path(class: &str, d: &str) -> String {
    if d.is_empty() {
        String::new()
    } else {
        format!("<path class=\"{class}\" d=\"{d}\"/>")
    }
}

/// Round tick positions (steps of 1, 2 or 5 × 10^k), the step whose count is nearest six.
pub fn ticks(a: f64, b: f64) -> Vec<f64> {
    let span = b - a;
    if !(span > 0.0 && span.is_finite()) {
        return vec![];
    }
    let p = 10f64.powf((span / 6.0).log10().floor());
    let count = |step: f64| ((b / step).floor() - (a / step).ceil() + 1.0).max(0.0);
    let step = [0.5, 1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .min_by(|x, y| (count(*x) - 6.0).abs().total_cmp(&(count(*y) - 6.0).abs()))
        .unwrap_or(p);
    let first = (a / step).ceil() as i64;
    let last = (b / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// Height of one legend row (px).
const ROW: f64 = 18.0;

/// The legend's swatch for a class: a short line, or a dot / square for the filled ones.
fn swatch(class: &str, x: f64, y: f64) -> String {
    match class {
        "m-start" | "m-offence" => format!(
            "<circle class=\"{class}\" cx=\"{:.1}\" cy=\"{y:.1}\" r=\"5\"/>",
            x + 11.0
        ),
        "obstacle" | "band" | "offence-band" => format!(
            "<rect class=\"{class}\" x=\"{:.1}\" y=\"{:.1}\" width=\"14\" height=\"10\"/>",
            x + 4.0,
            y - 5.0
        ),
        "m-cex" => format!(
            "<path class=\"{class}\" d=\"M{:.1} {:.1}l10 10m0 -10l-10 10\"/>",
            x + 6.0,
            y - 5.0
        ),
        _ => format!("<path class=\"{class}\" d=\"M{x:.1} {y:.1}h22\"/>"),
    }
}

impl Frame {
    /// The whole figure: an `<svg>` of the frame's size plus a legend below the plot area
    /// (two columns; it never covers the drawing), holding `body`.
    pub fn figure(&self, id: &str, title: &str, body: &str, items: &[(&str, String)]) -> String {
        // Two columns when every entry fits in one (12 px text, ~6.5 px a character).
        let cols = if items
            .iter()
            .all(|(_, t)| t.chars().count() as f64 * 6.5 + 36.0 < self.w / 2.0)
        {
            2
        } else {
            1
        };
        let rows = items.len().div_ceil(cols);
        let h = self.h + 8.0 + ROW * rows as f64;
        let mut s = format!(
            "<svg class=\"fig\" id=\"{id}\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" role=\"img\" aria-label=\"{t}\"><title>{t}</title>{body}<g class=\"legend\">",
            w = self.w,
            t = esc(title)
        );
        let col = (self.w - 8.0) / cols as f64;
        for (k, (class, text)) in items.iter().enumerate() {
            let x = 8.0 + col * (k % cols) as f64;
            let y = self.h + 8.0 + ROW * (k / cols) as f64 + ROW / 2.0;
            s += &swatch(class, x, y);
            let _ = write!(
                s,
                "<text x=\"{:.1}\" y=\"{:.1}\">{}</text>",
                x + 28.0,
                y + 4.0,
                esc(text)
            );
        }
        s + "</g></svg>"
    }
}

/// Ramer–Douglas–Peucker on pixel coordinates: the points of `pts` needed to draw it within
/// `tol` pixels (keeps the SVG of a long track small). Non-finite points are kept as breaks.
pub fn simplify(f: &Frame, pts: &[(f64, f64)], tol: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(pts.len() / 4);
    for run in pts.split(|p| !(p.0.is_finite() && p.1.is_finite())) {
        if !out.is_empty() {
            out.push((f64::NAN, f64::NAN));
        }
        let px: Vec<(f64, f64)> = run.iter().map(|p| f.px(p.0, p.1)).collect();
        let mut keep = vec![false; run.len()];
        if let Some(last) = run.len().checked_sub(1) {
            keep[0] = true;
            keep[last] = true;
            let mut stack = vec![(0, last)];
            while let Some((a, b)) = stack.pop() {
                if b <= a + 1 {
                    continue;
                }
                let (p, q) = (px[a], px[b]);
                let (dx, dy) = (q.0 - p.0, q.1 - p.1);
                let len = dx.hypot(dy);
                let dist = |r: (f64, f64)| {
                    if len == 0.0 {
                        (r.0 - p.0).hypot(r.1 - p.1)
                    } else {
                        ((r.0 - p.0) * dy - (r.1 - p.1) * dx).abs() / len
                    }
                };
                let (mut far, mut at) = (0.0, a);
                for (i, r) in px.iter().enumerate().take(b).skip(a + 1) {
                    let d = dist(*r);
                    if d > far {
                        far = d;
                        at = i;
                    }
                }
                if far > tol {
                    keep[at] = true;
                    stack.push((a, at));
                    stack.push((at, b));
                }
            }
        }
        out.extend(run.iter().zip(&keep).filter(|(_, k)| **k).map(|(p, _)| *p));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let t: Vec<String> = ticks(-0.8, 0.8).into_iter().map(num).collect();
        assert_eq!(
            t,
            [
                "-0.8", "-0.6", "-0.4", "-0.2", "0", "0.2", "0.4", "0.6", "0.8"
            ]
        );
        assert_eq!(ticks(0.0, 437.0), vec![0.0, 100.0, 200.0, 300.0, 400.0]);
        assert!(ticks(1.0, 1.0).is_empty());
    }

    #[test]
    fn an_equal_frame_keeps_metres_square() {
        let f = Frame::equal((0.0, 100.0), (0.0, 10.0), 800.0, 600.0);
        let (a, b) = f.px(0.0, 0.0);
        let (c, d) = f.px(10.0, 10.0);
        assert!(((c - a) - (b - d)).abs() < 1e-9, "{a} {b} {c} {d}");
    }

    #[test]
    fn simplifying_keeps_corners_and_drops_collinear_points() {
        let f = Frame::new((0.0, 10.0), (0.0, 10.0), 100.0, 100.0);
        let mut pts: Vec<(f64, f64)> = (0..=100).map(|i| (i as f64 * 0.05, 0.0)).collect();
        pts.extend((1..=100).map(|i| (5.0, i as f64 * 0.05)));
        let s = simplify(&f, &pts, 0.3);
        assert_eq!(s, vec![(0.0, 0.0), (5.0, 0.0), (5.0, 5.0)]);
        assert!(simplify(&f, &[], 0.3).is_empty());
    }

    #[test]
    fn a_line_breaks_at_a_gap() {
        let f = Frame::new((0.0, 1.0), (0.0, 1.0), 100.0, 100.0);
        let d = f.line([(0.0, 0.0), (1.0, 1.0), (f64::NAN, 0.0), (0.5, 0.5)]);
        assert_eq!(d.matches('M').count(), 2);
        assert_eq!(d.matches('L').count(), 1);
    }
}
