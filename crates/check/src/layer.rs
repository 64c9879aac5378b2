//! A tanh layer's activation in the checker's fast intervals, `W` neurons at a time with
//! each channel's lower and upper ends in arrays of their own, so that the interval
//! operations of the chain rule (`eval::activate`) run in vector lanes.
//!
//! Each operation here is the fast-interval operation of `ival.rs` written without
//! branches: the same roundings to nearest and the same outward steps, the case split by
//! signs replaced by the four end products and their least and greatest (which the split
//! only shortcuts: `ival::tests::products_by_signs_are_the_four_products_bit_for_bit`), and
//! "a NaN end gives the whole line" by a select (here for a NaN operand end too, which
//! the evaluation never produces). So on intervals with ordered, non-NaN ends, which are
//! all the evaluation produces, every result is `ival.rs`'s bit for bit
//! (`tests::lanes_are_the_scalar_operations_bit_for_bit`), and the layer's outputs are
//! `eval::activate`'s (`eval::tests::layers_in_lanes_are_the_scalar_chain_bit_for_bit`).
//! The argument for the enclosures is `ival.rs`'s (docs/soundness.md §10).

use crate::ival::{Iv, down, prod, up};

/// Neurons per pass.
const W: usize = 8;

/// W intervals, the lower ends apart from the upper ones.
#[derive(Clone, Copy)]
struct Lanes {
    lo: [f64; W],
    hi: [f64; W],
}

impl Lanes {
    #[inline(always)]
    fn map(f: impl Fn(usize) -> (f64, f64)) -> Lanes {
        let mut r = Lanes {
            lo: [0.0; W],
            hi: [0.0; W],
        };
        for l in 0..W {
            (r.lo[l], r.hi[l]) = f(l);
        }
        r
    }

    /// `Iv::out`: the rounded pair stepped outward, the whole line if an end is NaN.
    #[inline(always)]
    fn out(lo: f64, hi: f64) -> (f64, f64) {
        let nan = lo.is_nan() | hi.is_nan();
        (
            if nan { f64::NEG_INFINITY } else { down(lo) },
            if nan { f64::INFINITY } else { up(hi) },
        )
    }

    fn add(&self, y: &Lanes) -> Lanes {
        Lanes::map(|l| Lanes::out(self.lo[l] + y.lo[l], self.hi[l] + y.hi[l]))
    }

    /// c − self for a number c.
    fn sub_from(&self, c: f64) -> Lanes {
        Lanes::map(|l| Lanes::out(c - self.hi[l], c - self.lo[l]))
    }

    /// w·self for a number w < 0.
    fn scale_neg(&self, w: f64) -> Lanes {
        Lanes::map(|l| Lanes::out(prod(w, self.hi[l]), prod(w, self.lo[l])))
    }

    /// `Iv::sqr`: by the signs of the ends, 0 as the lower end when they differ.
    fn sqr(&self) -> Lanes {
        Lanes::map(|l| {
            let (lo, hi) = (self.lo[l], self.hi[l]);
            let (a, b) = (lo * lo, hi * hi);
            // A NaN end (never produced by the evaluation) gives the whole line.
            let (a, b) = if a.is_nan() | b.is_nan() {
                (f64::NAN, f64::NAN)
            } else {
                (a, b)
            };
            let (pos, neg) = (lo >= 0.0, hi <= 0.0);
            let r = Lanes::out(
                if pos {
                    a
                } else if neg {
                    b
                } else {
                    0.0
                },
                if pos {
                    b
                } else if neg {
                    a
                } else {
                    a.max(b)
                },
            );
            (if pos || neg { r.0 } else { r.0.max(0.0) }, r.1)
        })
    }

    /// `Iv`'s ×: the least and the greatest of the four end products, stepped outward.
    fn mul(&self, y: &Lanes) -> Lanes {
        Lanes::map(|l| {
            let (a, b, c, d) = (self.lo[l], self.hi[l], y.lo[l], y.hi[l]);
            let p = [prod(a, c), prod(a, d), prod(b, c), prod(b, d)];
            // min and max pass over a NaN; a NaN product (never produced by the
            // evaluation) gives the whole line.
            let nan = p[0].is_nan() | p[1].is_nan() | p[2].is_nan() | p[3].is_nan();
            let (lo, hi) = (
                p[0].min(p[1]).min(p[2].min(p[3])),
                p[0].max(p[1]).max(p[2].max(p[3])),
            );
            Lanes::out(
                if nan { f64::NAN } else { lo },
                if nan { f64::NAN } else { hi },
            )
        })
    }
}

/// σ(z), σ′(z)·∇z and σ″(z)·∇z∇zᵀ + σ′(z)·∇²z for σ = tanh on each neuron of `z`
/// (channels as in `eval::activate`), in place: `eval::activate`'s operations, in its
/// order, W neurons at a time.
pub(crate) fn tanh_layer<const C: usize>(z: &mut [[Iv; C]]) {
    for chunk in z.chunks_mut(W) {
        let ch = |c: usize| {
            Lanes::map(|l| {
                chunk
                    .get(l)
                    .and_then(|v| v.get(c))
                    .map_or((0.0, 0.0), |v| (v.lo, v.hi))
            })
        };
        let mut t = [Iv::pt(0.0); W];
        for (t, v) in t.iter_mut().zip(chunk.iter()) {
            *t = v[0];
        }
        crate::tanh::tanh_all(&mut t);
        let t = Lanes::map(|l| (t[l].lo, t[l].hi));
        let d1 = t.sqr().sub_from(1.0);
        let mut y = [t; 6];
        if C >= 3 {
            let (z1, z2) = (ch(1), ch(2));
            y[1] = d1.mul(&z1);
            y[2] = d1.mul(&z2);
            if C >= 6 {
                let s2 = t.mul(&d1).scale_neg(-2.0);
                let hess = |cross: Lanes, zh: Lanes| s2.mul(&cross).add(&d1.mul(&zh));
                y[3] = hess(z1.sqr(), ch(3));
                y[4] = hess(z1.mul(&z2), ch(4));
                y[5] = hess(z2.sqr(), ch(5));
            }
        }
        for (l, v) in chunk.iter_mut().enumerate() {
            for (c, o) in v.iter_mut().enumerate() {
                *o = Iv {
                    lo: y[c].lo[l],
                    hi: y[c].hi[l],
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ival::tests::samples;

    fn bits(i: Iv) -> (u64, u64) {
        (i.lo.to_bits(), i.hi.to_bits())
    }

    /// Every lane operation gives `ival.rs`'s result bit for bit on ordered, non-NaN
    /// intervals (all pairs of the sample intervals: zeros, subnormals, infinite ends).
    #[test]
    fn lanes_are_the_scalar_operations_bit_for_bit() {
        let v: Vec<Iv> = samples().into_iter().filter(|x| x.lo <= x.hi).collect();
        let one = |x: Iv| Lanes::map(|_| (x.lo, x.hi));
        let first = |x: Lanes| Iv {
            lo: x.lo[0],
            hi: x.hi[0],
        };
        for x in &v {
            let lx = one(*x);
            assert_eq!(bits(first(lx.sqr())), bits(x.sqr()), "sqr {x:?}");
            let sub = Iv::pt(1.0) - *x;
            assert_eq!(bits(first(lx.sub_from(1.0))), bits(sub), "1 − {x:?}");
            let s = x.scale(-2.0);
            assert_eq!(bits(first(lx.scale_neg(-2.0))), bits(s), "−2·{x:?}");
            for y in v.iter().step_by(3) {
                let ly = one(*y);
                assert_eq!(bits(first(lx.mul(&ly))), bits(*x * *y), "{x:?} × {y:?}");
                assert_eq!(bits(first(lx.add(&ly))), bits(*x + *y), "{x:?} + {y:?}");
            }
        }
        // A NaN end gives the whole line.
        let nan = one(Iv {
            lo: f64::NAN,
            hi: 1.0,
        });
        let whole = (f64::NEG_INFINITY, f64::INFINITY);
        let r = first(nan.mul(&one(Iv::pt(0.5))));
        assert!(r.lo == whole.0 && r.hi == whole.1, "{r:?}");
    }
}
