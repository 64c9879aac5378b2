//! Exact comparisons of the time between two measurements with the configured bounds.
//!
//! The gap t − t_prev of two binary64 times is a real number; its rounded difference may be
//! off by half an ulp. The difference and its rounding error are computed exactly
//! (Knuth's TwoSum: g + e = t − t_prev exactly, |e| ≤ ulp(g)/2). A period the integrator
//! means to be exactly `dt_max` is a binary64 difference of binary64 times, a few ulps either
//! side of it: [`horizon`] is `dt_max` widened by 1e-9 of itself, the proof covers that
//! horizon, and a gap passes when it is at most the horizon. So a nominal period of `dt_max`
//! keeps the induction, soundly, and only a real excess fails.

/// The proof's horizon for a configured period `dt_max`: dt_max (1 + 1e-9), rounded up.
pub fn horizon(dt_max: f64) -> f64 {
    (dt_max + dt_max * 1e-9).next_up()
}

/// The gap t − t_prev, exactly, as a rounded value and its error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gap {
    pub g: f64,
    pub e: f64,
}

impl Gap {
    /// t − t_prev for finite times.
    pub fn between(t_prev: f64, t: f64) -> Gap {
        let (a, b) = (t, -t_prev);
        let g = a + b;
        let bv = g - a;
        let av = g - bv;
        Gap {
            g,
            e: (a - av) + (b - bv),
        }
    }

    /// Whether the exact gap is at most `x` (a finite binary64 number).
    pub fn at_most(self, x: f64) -> bool {
        if self.g != x {
            // |e| ≤ ulp(g)/2 cannot cross to another binary64 number.
            return self.g < x;
        }
        self.e <= 0.0
    }

    /// Whether the exact gap is at least `x`.
    pub fn at_least(self, x: f64) -> bool {
        if self.g != x {
            return self.g > x;
        }
        self.e >= 0.0
    }

    /// A lower bound of the exact gap minus `x`, as a binary64 number (rounded down).
    pub fn minus_lower(self, x: f64) -> f64 {
        // (g − x) + e, each operation rounded down by one step outward.
        ((self.g - x).next_down() + self.e).next_down()
    }

    /// An upper bound of the exact gap (rounded up).
    pub fn upper(self) -> f64 {
        (self.g + self.e).next_up()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (campaign): a period of exactly dt_max counted as too late (stepping t by
    /// 0.012 s, 528 of 600 runs ended in stale_measurement): the rounded difference was
    /// stepped up before the comparison. Times made by repeated addition or by k·dt, and a
    /// gap that really exceeds the period.
    #[test]
    fn regression_a_period_of_exactly_dt_max_passes() {
        for dt in [0.012, 0.01, 0.0015, 0.02] {
            let h = horizon(dt);
            let mut t = 12.345f64;
            for k in 0..100_000u32 {
                let next = t + dt;
                assert!(Gap::between(t, next).at_most(h), "dt {dt}: added, step {k}");
                let (a, b) = (f64::from(k) * dt, f64::from(k + 1) * dt);
                assert!(Gap::between(a, b).at_most(h), "dt {dt}: k*dt, step {k}");
                t = next;
            }
            assert!(
                !Gap::between(1.0, 1.0 + dt * 1.000001).at_most(h),
                "dt {dt}"
            );
        }
        // Exactly representable cases.
        assert!(Gap::between(1.0, 1.5).at_most(0.5));
        assert!(!Gap::between(1.0, 1.5).at_most(0.5f64.next_down()));
        assert!(Gap::between(1.0, 1.5).at_least(0.5));
        assert!(!Gap::between(1.0, 1.5).at_least(0.5f64.next_up()));
    }

    #[test]
    fn the_error_is_exact() {
        let g = Gap::between(1e16, 1e16 + 3.0);
        assert_eq!(g.g + g.e, 4.0); // 1e16 + 3 rounds to 1e16 + 4: the gap is 4, exactly
        let g = Gap::between(0.1, 0.3);
        assert!(g.at_least(0.19) && g.at_most(0.21));
        assert!(g.minus_lower(0.1) <= 0.1 + 1e-16 && g.upper() >= 0.2);
    }
}
