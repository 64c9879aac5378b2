//! C² cubic splines through waypoints (chord-length parametrization): natural end
//! conditions for open paths, periodic for closed ones. Each span becomes a
//! [`Kind::Cubic`](super::Kind) segment; its curvature is bounded rigorously per piece by
//! interval arithmetic over the parameter (`Segment::pieces`).
//!
//! The tridiagonal (or cyclic) systems for the second derivatives are solved directly
//! (Thomas' algorithm; Sherman–Morrison for the cyclic case): a few lines, no dependency.

/// Second derivatives m_i of the spline through values `v` at knots with spacings `h`.
fn second_derivatives(v: &[f64], h: &[f64], periodic: bool) -> Vec<f64> {
    let n = v.len();
    if periodic {
        // Knots 0..n-1 with v[n] = v[0]: cyclic tridiagonal system of size n.
        let m = n;
        let (mut a, mut b, mut c, mut r) = (vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        for i in 0..m {
            let (hp, hn) = (h[(i + m - 1) % m], h[i]);
            a[i] = hp;
            b[i] = 2.0 * (hp + hn);
            c[i] = hn;
            let (vp, vi, vn) = (v[(i + m - 1) % m], v[i], v[(i + 1) % m]);
            r[i] = 6.0 * ((vn - vi) / hn - (vi - vp) / hp);
        }
        cyclic(&a, &b, &c, &r)
    } else {
        // Natural: m_0 = m_{n-1} = 0.
        let mut m = vec![0.0; n];
        if n < 3 {
            return m;
        }
        let k = n - 2;
        let (mut a, mut b, mut c, mut r) = (vec![0.0; k], vec![0.0; k], vec![0.0; k], vec![0.0; k]);
        for j in 0..k {
            let i = j + 1;
            a[j] = h[i - 1];
            b[j] = 2.0 * (h[i - 1] + h[i]);
            c[j] = h[i];
            r[j] = 6.0 * ((v[i + 1] - v[i]) / h[i] - (v[i] - v[i - 1]) / h[i - 1]);
        }
        let s = thomas(&a, &b, &c, &r);
        m[1..n - 1].copy_from_slice(&s);
        m
    }
}

fn thomas(a: &[f64], b: &[f64], c: &[f64], r: &[f64]) -> Vec<f64> {
    let n = b.len();
    let (mut cp, mut dp) = (vec![0.0; n], vec![0.0; n]);
    cp[0] = c[0] / b[0];
    dp[0] = r[0] / b[0];
    for i in 1..n {
        let den = b[i] - a[i] * cp[i - 1];
        cp[i] = c[i] / den;
        dp[i] = (r[i] - a[i] * dp[i - 1]) / den;
    }
    let mut x = vec![0.0; n];
    x[n - 1] = dp[n - 1];
    for i in (0..n - 1).rev() {
        x[i] = dp[i] - cp[i] * x[i + 1];
    }
    x
}

/// Cyclic tridiagonal solve (Sherman–Morrison).
fn cyclic(a: &[f64], b: &[f64], c: &[f64], r: &[f64]) -> Vec<f64> {
    let n = b.len();
    let gamma = -b[0];
    let mut bb = b.to_vec();
    bb[0] -= gamma;
    bb[n - 1] -= a[0] * c[n - 1] / gamma;
    let mut aa = a.to_vec();
    aa[0] = 0.0;
    let mut cc = c.to_vec();
    cc[n - 1] = 0.0;
    let x = thomas(&aa, &bb, &cc, r);
    let mut u = vec![0.0; n];
    u[0] = gamma;
    u[n - 1] = c[n - 1];
    let z = thomas(&aa, &bb, &cc, &u);
    let fact = (x[0] + a[0] * x[n - 1] / gamma) / (1.0 + z[0] + a[0] * z[n - 1] / gamma);
    x.iter().zip(&z).map(|(xi, zi)| xi - fact * zi).collect()
}

/// The spans of a C² spline through `pts` as cubic coefficients in a local parameter
/// t ∈ [0, 1]: ([x coefficients], [y coefficients]) per span. `closed`: periodic, the last
/// point joined to the first.
pub fn fit(pts: &[[f64; 2]], closed: bool) -> Vec<([f64; 4], [f64; 4])> {
    let n = pts.len();
    let spans = if closed { n } else { n - 1 };
    let h: Vec<f64> = (0..spans)
        .map(|i| {
            let (p, q) = (pts[i], pts[(i + 1) % n]);
            (q[0] - p[0]).hypot(q[1] - p[1])
        })
        .collect();
    let xs: Vec<f64> = pts.iter().map(|p| p[0]).collect();
    let ys: Vec<f64> = pts.iter().map(|p| p[1]).collect();
    let (mx, my) = (
        second_derivatives(&xs, &h, closed),
        second_derivatives(&ys, &h, closed),
    );
    (0..spans)
        .map(|i| {
            let j = (i + 1) % n;
            let coef = |v: &[f64], m: &[f64]| {
                // On the span, with s = t·h: v(s) = v_i + b s + m_i/2 s² + (m_j − m_i)/(6h) s³.
                let hh = h[i];
                let b = (v[j] - v[i]) / hh - hh * (2.0 * m[i] + m[j]) / 6.0;
                [
                    v[i],
                    b * hh,
                    0.5 * m[i] * hh * hh,
                    (m[j] - m[i]) * hh * hh / 6.0,
                ]
            };
            (coef(&xs, &mx), coef(&ys, &my))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(c: &[f64; 4], t: f64) -> f64 {
        c[0] + t * (c[1] + t * (c[2] + t * c[3]))
    }

    #[test]
    fn interpolates_and_is_c2() {
        for closed in [false, true] {
            let pts: Vec<[f64; 2]> = (0..12)
                .map(|i| {
                    let a = i as f64 * 0.5;
                    [3.0 * a.cos() + 0.1 * i as f64, 2.0 * a.sin()]
                })
                .collect();
            let sp = fit(&pts, closed);
            for (i, (x, y)) in sp.iter().enumerate() {
                assert!(
                    (eval(x, 0.0) - pts[i][0]).abs() < 1e-12
                        && (eval(y, 0.0) - pts[i][1]).abs() < 1e-12
                );
                let j = (i + 1) % pts.len();
                assert!(
                    (eval(x, 1.0) - pts[j][0]).abs() < 1e-9
                        && (eval(y, 1.0) - pts[j][1]).abs() < 1e-9
                );
            }
            // First and second derivatives (in arc-length scale) match across knots.
            for i in 0..sp.len() - 1 {
                let (a, b) = (&sp[i], &sp[i + 1]);
                let hi = (pts[i + 1][0] - pts[i][0]).hypot(pts[i + 1][1] - pts[i][1]);
                let hj = (pts[(i + 2) % pts.len()][0] - pts[i + 1][0])
                    .hypot(pts[(i + 2) % pts.len()][1] - pts[i + 1][1]);
                let d1a = (a.0[1] + 2.0 * a.0[2] + 3.0 * a.0[3]) / hi;
                let d1b = b.0[1] / hj;
                assert!((d1a - d1b).abs() < 1e-9, "C1 at {i}");
                let d2a = (2.0 * a.0[2] + 6.0 * a.0[3]) / (hi * hi);
                let d2b = 2.0 * b.0[2] / (hj * hj);
                assert!((d2a - d2b).abs() < 1e-8, "C2 at {i}");
            }
        }
    }
}
