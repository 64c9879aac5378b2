//! The curvature limits of Prop. 1, as docs/math.md states them, in outward-rounded arithmetic.
//!
//! With gap = tan u_max − tan u_req (sign-aware u_req) and d_max bounding |d| on the region:
//! - paper (as printed): |κ| < gap / (L + d_max);
//! - exact consequence of the same argument: |κ| < gap / (L + gap·d_max), valid for any gap;
//!   the paper's is the smaller (safe) one when gap ≤ 1 and wrong when gap > 1.
//!
//! Both are rounded down (a certified lower bound of the limit) from a certified lower
//! bound of the gap and upper bounds of L and d_max.

use inari::Interval;

fn iv(x: f64) -> Interval {
    Interval::try_from((x, x)).unwrap_or(Interval::ENTIRE)
}

/// gap / (L + d_max), rounded down; 0 when gap ≤ 0.
pub fn paper(gap: f64, l: f64, d_max: f64) -> f64 {
    if !(gap > 0.0) {
        return 0.0;
    }
    (iv(gap) / (iv(l) + iv(d_max))).inf().max(0.0)
}

/// gap / (L + gap·d_max), rounded down; 0 when gap ≤ 0.
pub fn exact(gap: f64, l: f64, d_max: f64) -> f64 {
    if !(gap > 0.0) {
        return 0.0;
    }
    // Decreasing in the denominator: use its upper bound.
    let den = (iv(l) + iv(gap) * iv(d_max)).sup();
    (iv(gap) / iv(den)).inf().max(0.0)
}

/// A certified lower bound of tan(u_max) − t for t = tan(u_req) ≤ `t_hi`.
pub fn gap(tan_max_lo: f64, t_hi: f64) -> f64 {
    (iv(tan_max_lo) - iv(t_hi)).inf()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's arithmetic (docs/math.md): tan(u_req)/L = 0.496, L = 0.3, u_max = π/4,
    /// d_max = 0.8: gap = 1 − 0.1488 = 0.8512, Prop. 1 gives 0.7738 m⁻¹ (R ≥ 1.292 m) and
    /// the exact form 0.8677 m⁻¹ (R ≥ 1.152 m).
    #[test]
    fn the_papers_numbers() {
        let l = 0.3;
        let t_req = 0.496 * l;
        let g = gap(1.0, t_req);
        assert!((g - 0.8512).abs() < 1e-12);
        let p = paper(g, l, 0.8);
        let e = exact(g, l, 0.8);
        assert!((p - 0.7738).abs() < 5e-5, "{p}");
        assert!((1.0 / p - 1.292).abs() < 5e-4);
        assert!((e - 0.8677).abs() < 5e-5, "{e}");
        assert!((1.0 / e - 1.152).abs() < 5e-4);
        assert!(p <= e, "the paper's bound is the smaller one for gap <= 1");
    }

    #[test]
    fn orderings_and_edge_cases() {
        // gap > 1: the printed bound is larger than the exact one (and wrong).
        assert!(paper(1.5, 0.3, 0.8) > exact(1.5, 0.3, 0.8));
        // A smaller d_max gives a larger limit.
        assert!(exact(0.5, 0.3, 0.4) > exact(0.5, 0.3, 0.8));
        assert!(paper(0.5, 0.3, 0.4) > paper(0.5, 0.3, 0.8));
        assert_eq!(paper(-0.1, 0.3, 0.8), 0.0);
        assert_eq!(exact(0.0, 0.3, 0.8), 0.0);
        // Rounded down: never above the real value.
        let e = exact(0.8512, 0.3, 0.8);
        assert!(e <= 0.8512 / (0.3 + 0.8512 * 0.8));
    }
}
