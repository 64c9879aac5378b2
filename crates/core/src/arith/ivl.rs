//! A portable interval type: every operation rounds to nearest and then steps one ulp
//! outward. `+ − × ÷ √` are correctly rounded in IEEE 754, so the exact result lies within
//! half an ulp of the rounded one and the widened pair encloses it, on any architecture.
//! No intrinsics, no rounding-mode changes, no allocation: this is what the runtime monitor
//! runs on (ARM included) and what the activation enclosures are written in.

use clfcert_cert::Range;

/// `x.next_up()`, bit for bit, without std's branches: on the bits of x + 0.0 (which turns
/// −0 into +0), +1 for a non-negative x and −1 for a negative one; +∞ and NaN stay (one
/// comparison, a select). `tests::steps_are_std_for_every_class`.
#[inline(always)]
pub fn up(x: f64) -> f64 {
    let b = (x + 0.0).to_bits();
    let r = f64::from_bits(b.wrapping_add(1).wrapping_sub((b >> 63) << 1));
    if x < f64::INFINITY { r } else { x }
}

/// `x.next_down()`, bit for bit: −up(−x).
#[inline(always)]
pub fn down(x: f64) -> f64 {
    -up(-x)
}

/// A closed interval [lo, hi] of reals (lo ≤ hi; ±∞ endpoints mean unbounded). `repr(C)`:
/// the affine maps load (lo, hi) as a pair (`dot`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Ivl {
    pub lo: f64,
    pub hi: f64,
}

/// Product of two endpoints where 0·∞ (NaN) counts as 0: in set-based interval arithmetic
/// ±∞ endpoints only mark unboundedness, and 0 times any real is 0. A NaN operand stays NaN
/// (the callers then answer the entire line: `min`/`max` would silently drop it).
#[inline(always)]
fn pmul(x: f64, y: f64) -> f64 {
    let r = x * y;
    if r.is_nan() && !x.is_nan() && !y.is_nan() {
        0.0
    } else {
        r
    }
}

impl Ivl {
    pub const ENTIRE: Ivl = Ivl {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
    pub const ZERO: Ivl = Ivl { lo: 0.0, hi: 0.0 };
    pub const ONE: Ivl = Ivl { lo: 1.0, hi: 1.0 };

    #[inline(always)]
    pub const fn new(lo: f64, hi: f64) -> Ivl {
        Ivl { lo, hi }
    }
    #[inline(always)]
    pub const fn point(x: f64) -> Ivl {
        Ivl { lo: x, hi: x }
    }
    /// The interval from the pair `(lo, hi)` stepped one ulp outward.
    #[inline(always)]
    pub fn widened(lo: f64, hi: f64) -> Ivl {
        Ivl {
            lo: down(lo),
            hi: up(hi),
        }
    }
    #[inline(always)]
    fn add_(self, o: Ivl) -> Ivl {
        Ivl::widened(self.lo + o.lo, self.hi + o.hi)
    }
    #[inline(always)]
    fn sub_(self, o: Ivl) -> Ivl {
        Ivl::widened(self.lo - o.hi, self.hi - o.lo)
    }
    #[inline(always)]
    fn neg_(self) -> Ivl {
        Ivl {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
    #[inline]
    fn mul_(self, o: Ivl) -> Ivl {
        let (a, b, c, d) = (
            pmul(self.lo, o.lo),
            pmul(self.lo, o.hi),
            pmul(self.hi, o.lo),
            pmul(self.hi, o.hi),
        );
        if a.is_nan() || b.is_nan() || c.is_nan() || d.is_nan() {
            return Ivl::ENTIRE;
        }
        Ivl::widened(a.min(b).min(c.min(d)), a.max(b).max(c.max(d)))
    }
    /// self × c for a constant c (exact value of the binary64 number c).
    #[inline(always)]
    pub fn scale(self, c: f64) -> Ivl {
        if c.is_nan() || self.lo.is_nan() || self.hi.is_nan() {
            Ivl::ENTIRE
        } else if c >= 0.0 {
            Ivl::widened(pmul(self.lo, c), pmul(self.hi, c))
        } else {
            Ivl::widened(pmul(self.hi, c), pmul(self.lo, c))
        }
    }
    /// self ÷ o; the entire line when o contains 0.
    #[inline]
    fn div_(self, o: Ivl) -> Ivl {
        if o.lo <= 0.0 && o.hi >= 0.0 {
            return Ivl::ENTIRE;
        }
        let (a, b, c, d) = (
            self.lo / o.lo,
            self.lo / o.hi,
            self.hi / o.lo,
            self.hi / o.hi,
        );
        Ivl::widened(a.min(b).min(c.min(d)), a.max(b).max(c.max(d)))
    }
    #[inline]
    pub fn sqr(self) -> Ivl {
        let (a, b) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Ivl {
                lo: 0.0,
                hi: up(a.max(b)),
            }
        } else {
            Ivl {
                lo: down(a.min(b)).max(0.0),
                hi: up(a.max(b)),
            }
        }
    }
    /// √ of the non-negative part (the empty case, hi < 0, gives [0, 0]).
    #[inline]
    pub fn sqrt(self) -> Ivl {
        let lo = if self.lo <= 0.0 {
            0.0
        } else {
            down(self.lo.sqrt()).max(0.0)
        };
        let hi = if self.hi <= 0.0 {
            0.0
        } else {
            up(self.hi.sqrt())
        };
        Ivl { lo, hi }
    }
    #[inline]
    pub fn abs(self) -> Ivl {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            Ivl {
                lo: 0.0,
                hi: (-self.lo).max(self.hi),
            }
        }
    }
    /// Smallest |x| over the interval.
    #[inline]
    pub fn mig(self) -> f64 {
        if self.lo > 0.0 {
            self.lo
        } else if self.hi < 0.0 {
            -self.hi
        } else {
            0.0
        }
    }
    /// Largest |x| over the interval.
    #[inline]
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }
    #[inline]
    pub fn contains_zero(self) -> bool {
        self.lo <= 0.0 && self.hi >= 0.0
    }
    #[inline]
    pub fn hull(self, o: Ivl) -> Ivl {
        Ivl {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }
    /// The intersection, or `None` when empty.
    #[inline]
    pub fn meet(self, o: Ivl) -> Option<Ivl> {
        let r = Ivl {
            lo: self.lo.max(o.lo),
            hi: self.hi.min(o.hi),
        };
        (r.lo <= r.hi).then_some(r)
    }
    /// A midpoint (any point of the interval would do; this one is finite for finite ends).
    #[inline]
    pub fn mid(self) -> f64 {
        let m = 0.5 * self.lo + 0.5 * self.hi;
        m.clamp(self.lo, self.hi)
    }
    #[inline]
    pub fn width(self) -> f64 {
        self.hi - self.lo
    }
    #[inline]
    pub fn is_finite(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }
    /// sin over the interval. The tables cover |x| ≤ 4 ([`crate::elementary::TRIG_DOMAIN`]);
    /// past it the interval is first moved by a whole number of turns (`turned`).
    #[inline]
    pub fn sin(self) -> Ivl {
        let t = self.turned();
        let (lo, hi) = crate::elementary::sin_interval(t.lo, t.hi);
        Ivl { lo, hi }
    }
    /// cos over the interval, as [`Ivl::sin`].
    #[inline]
    pub fn cos(self) -> Ivl {
        let t = self.turned();
        let (lo, hi) = crate::elementary::cos_interval(t.lo, t.hi);
        Ivl { lo, hi }
    }
    /// The interval itself within the trigonometric tables' domain; past it, the interval
    /// less k turns, k the nearest integer to its midpoint's turns, with 2π enclosed by its
    /// binary64 neighbours: sin and cos are 2π-periodic, so they take the same values on the
    /// exact x − 2πk, which lies in the result. (If that is still outside the domain, the
    /// tables give [−1, 1].)
    #[inline]
    fn turned(self) -> Ivl {
        let domain = crate::elementary::TRIG_DOMAIN;
        if (self.lo >= -domain && self.hi <= domain) || !self.is_finite() {
            return self;
        }
        let tau = std::f64::consts::TAU;
        let turns = (0.5 * self.lo + 0.5 * self.hi) / tau;
        self - Ivl::point(turns.round()) * Ivl::new(down(tau), up(tau))
    }
}

macro_rules! op {
    ($tr:ident, $f:ident, $g:ident) => {
        impl std::ops::$tr for Ivl {
            type Output = Ivl;
            #[inline(always)]
            fn $f(self, o: Ivl) -> Ivl {
                self.$g(o)
            }
        }
    };
}
op!(Add, add, add_);
op!(Sub, sub, sub_);
op!(Mul, mul, mul_);
op!(Div, div, div_);

impl std::ops::Neg for Ivl {
    type Output = Ivl;
    #[inline(always)]
    fn neg(self) -> Ivl {
        self.neg_()
    }
}

/// A parameter range or a box side as an interval (the same two numbers).
impl From<Range> for Ivl {
    fn from(r: Range) -> Ivl {
        Ivl::new(r.lo, r.hi)
    }
}

impl From<Ivl> for Range {
    fn from(x: Ivl) -> Range {
        Range { lo: x.lo, hi: x.hi }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use inari::Interval;

    /// `up` and `down` are std's `next_up` and `next_down`, bit for bit, on every class of
    /// binary64 number (zeros, subnormals, normals, the largest, infinities, NaNs with any
    /// payload) and on random bit patterns.
    #[test]
    fn steps_are_std_for_every_class() {
        let mut v = vec![
            0.0,
            f64::from_bits(1),
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE.next_down(),
            1.0,
            f64::MAX,
            f64::INFINITY,
            f64::EPSILON,
            f64::NAN,
            f64::from_bits(0x7fff_ffff_ffff_ffff),
            f64::from_bits(0x7ff0_0000_0000_0001),
        ];
        let mut s = 11_u64;
        for _ in 0..200_000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            v.push(f64::from_bits(s));
        }
        let n = v.len();
        for i in 0..n {
            v.push(-v[i]);
        }
        for x in v {
            assert_eq!(up(x).to_bits(), x.next_up().to_bits(), "up {x:e}");
            assert_eq!(down(x).to_bits(), x.next_down().to_bits(), "down {x:e}");
        }
    }

    /// Past the tables' domain sin and cos are taken whole turns back: tight, and enclosing
    /// MPFR's values at sampled points (inari's sin/cos are MPFR's); wider than a turn, [−1, 1].
    #[test]
    fn sin_and_cos_past_four_radians_are_taken_whole_turns_back() {
        for (lo, hi) in [(5.0, 5.1), (-12.3, -12.0), (99.0, 99.0), (-64.5, -64.4)] {
            let (s, c) = (Ivl::new(lo, hi).sin(), Ivl::new(lo, hi).cos());
            assert!(
                s.width() < 0.5 && c.width() < 0.5,
                "[{lo}, {hi}]: {s:?} {c:?}"
            );
            for k in 0..=10 {
                let x = lo + (hi - lo) * k as f64 / 10.0;
                let (es, ec) = (
                    Interval::try_from((x, x)).unwrap().sin(),
                    Interval::try_from((x, x)).unwrap().cos(),
                );
                assert!(
                    s.lo <= es.inf() && es.sup() <= s.hi,
                    "sin {x}: {s:?} {es:?}"
                );
                assert!(
                    c.lo <= ec.inf() && ec.sup() <= c.hi,
                    "cos {x}: {c:?} {ec:?}"
                );
            }
        }
        assert_eq!(Ivl::new(5.0, 12.0).sin(), Ivl::new(-1.0, 1.0));
        assert_eq!(Ivl::new(f64::NEG_INFINITY, 12.0).cos(), Ivl::new(-1.0, 1.0));
    }

    /// Regression (review): a NaN endpoint must not vanish in a product's min/max.
    #[test]
    fn regression_nan_in_a_product_is_the_entire_line() {
        let nan = Ivl::new(f64::NAN, 1.0);
        assert_eq!(nan * Ivl::new(1.0, 2.0), Ivl::ENTIRE);
        assert_eq!(Ivl::new(1.0, 2.0).scale(f64::NAN), Ivl::ENTIRE);
        // 0·∞ is still 0 (set semantics).
        let p = Ivl::ZERO * Ivl::new(1.0, f64::INFINITY);
        assert!(p.lo <= 0.0 && p.hi >= 0.0 && p.hi.is_finite());
    }

    fn inari(x: Ivl) -> Interval {
        Interval::try_from((x.lo, x.hi)).unwrap()
    }

    #[test]
    fn operations_contain_inaris_tightest_results() {
        let vals = [-3.5, -1.0, -0.1, 0.0, 1e-300, 0.3, 1.0, 2.75, 1e10];
        for &a in &vals {
            for &b in &vals {
                for &c in &vals {
                    for &d in &vals {
                        if a > b || c > d {
                            continue;
                        }
                        let (x, y) = (Ivl::new(a, b), Ivl::new(c, d));
                        let (ix, iy) = (inari(x), inari(y));
                        assert!((ix + iy).subset(inari(x + y)));
                        assert!((ix - iy).subset(inari(x - y)));
                        assert!((ix * iy).subset(inari(x * y)));
                        assert!(ix.sqr().subset(inari(x.sqr())));
                        assert!(ix.abs().subset(inari(x.abs())));
                        assert!(
                            (ix * Interval::try_from((c, c)).unwrap()).subset(inari(x.scale(c)))
                        );
                        if !y.contains_zero() {
                            assert!((ix / iy).subset(inari(x / y)));
                        }
                        if a >= 0.0 {
                            assert!(ix.sqrt().subset(inari(x.sqrt())));
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn zero_times_unbounded_is_zero() {
        assert_eq!((Ivl::ENTIRE * Ivl::ZERO).lo, 0.0_f64.next_down());
        assert!((Ivl::ENTIRE * Ivl::ONE).lo.is_infinite());
    }
}
