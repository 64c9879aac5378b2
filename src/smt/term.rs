//! The SMT algebra: scalars are SMT-LIB terms paired with an interval enclosure.
//!
//! Each nonlinear operation introduces a fresh variable with its defining equation, so the
//! script stays linear in the size of the network; each fresh variable also gets the bounds
//! of its interval enclosure (implied, but they help the solver). Activations and sin/cos add
//! the sound polynomial enclosures of [`super::relax`]. Soundness: every real point of the
//! box, with every intermediate variable set to its exact value, satisfies all assertions,
//! so an `unsat` answer covers every point of the box.

use super::{Query, rat, relax};
use crate::interval::iv;
use clfcert_core::activation::{ActJet, Order};
use clfcert_core::arith::Algebra;
use clfcert_input::activation::Activation;
use inari::Interval;

/// A term and an enclosure of its value over the box.
#[derive(Clone, Debug)]
pub struct Term {
    pub e: String,
    pub iv: Interval,
}

/// The algebra; it owns the query being built.
pub struct Smt {
    pub q: Query,
}

impl Smt {
    pub fn new() -> Smt {
        Smt { q: Query::new() }
    }

    /// A fresh variable equal to `e`, bounded by the enclosure.
    pub fn define(&mut self, prefix: &str, e: String, i: Interval) -> Term {
        let v = self.q.fresh(prefix);
        self.q.assert(format!("(= {v} {e})"));
        self.bound(&v, i);
        Term { e: v, iv: i }
    }

    /// Asserts the finite bounds of `i` on `v`.
    pub fn bound(&mut self, v: &str, i: Interval) {
        if i.inf().is_finite() {
            self.q.assert(format!("(<= {} {v})", rat(i.inf())));
        }
        if i.sup().is_finite() {
            self.q.assert(format!("(<= {v} {})", rat(i.sup())));
        }
    }

    /// The product a·b as a fresh variable bounded by McCormick's envelope over the boxes of a
    /// and b (linear inequalities, exact for the true product of values in those boxes):
    /// (a − a_lo)(b − b_lo) ≥ 0, (a_hi − a)(b_hi − b) ≥ 0, (a_hi − a)(b − b_lo) ≥ 0 and
    /// (a − a_lo)(b_hi − b) ≥ 0 expanded. Keeps queries linear apart from the set's circles,
    /// which z3 decides fast; the envelope's gap is at most a quarter of the product of the
    /// widths, tiny on the small boxes queries are made for.
    pub fn mccormick(&mut self, a: &Term, b: &Term) -> Term {
        let v = self.free("m", a.iv * b.iv);
        let (al, ah, bl, bh) = (a.iv.inf(), a.iv.sup(), b.iv.inf(), b.iv.sup());
        if ![al, ah, bl, bh].iter().all(|x| x.is_finite()) {
            // Unbounded factor: keep the exact product (nonlinear, still sound).
            self.q.assert(format!("(= {} (* {} {}))", v.e, a.e, b.e));
            return v;
        }
        let (al, ah, bl, bh) = (rat(al), rat(ah), rat(bl), rat(bh));
        let (x, y, m) = (&a.e, &b.e, &v.e);
        self.q.assert(format!(
            "(>= {m} (- (+ (* {al} {y}) (* {bl} {x})) (* {al} {bl})))"
        ));
        self.q.assert(format!(
            "(>= {m} (- (+ (* {ah} {y}) (* {bh} {x})) (* {ah} {bh})))"
        ));
        self.q.assert(format!(
            "(<= {m} (- (+ (* {ah} {y}) (* {bl} {x})) (* {ah} {bl})))"
        ));
        self.q.assert(format!(
            "(<= {m} (- (+ (* {al} {y}) (* {bh} {x})) (* {al} {bh})))"
        ));
        v
    }

    /// A fresh variable constrained only by its enclosure (and what the caller adds).
    pub fn free(&mut self, prefix: &str, i: Interval) -> Term {
        let v = self.q.fresh(prefix);
        self.bound(&v, i);
        Term { e: v, iv: i }
    }
}

impl Default for Smt {
    fn default() -> Self {
        Smt::new()
    }
}

impl Algebra for Smt {
    type S = Term;
    /// Terms are named in call order and stored queries are compared as text.
    const ORDERED: bool = true;
    fn cst(&mut self, c: f64) -> Term {
        Term {
            e: rat(c),
            iv: iv(c, c),
        }
    }
    fn add(&mut self, a: &Term, b: &Term) -> Term {
        Term {
            e: format!("(+ {} {})", a.e, b.e),
            iv: a.iv + b.iv,
        }
    }
    fn sub(&mut self, a: &Term, b: &Term) -> Term {
        Term {
            e: format!("(- {} {})", a.e, b.e),
            iv: a.iv - b.iv,
        }
    }
    fn mul(&mut self, a: &Term, b: &Term) -> Term {
        self.mccormick(a, b)
    }
    fn sqr(&mut self, a: &Term) -> Term {
        let v = self.free("m", a.iv.sqr());
        let (lo, hi) = (a.iv.inf(), a.iv.sup());
        if lo.is_finite() && hi.is_finite() {
            // x² is convex: above the tangents at lo and hi, below the chord.
            let (l, h, x) = (rat(lo), rat(hi), &a.e);
            self.q
                .assert(format!("(>= {} (- (* 2.0 {l} {x}) (* {l} {l})))", v.e));
            self.q
                .assert(format!("(>= {} (- (* 2.0 {h} {x}) (* {h} {h})))", v.e));
            self.q
                .assert(format!("(<= {} (- (* (+ {l} {h}) {x}) (* {l} {h})))", v.e));
        }
        v
    }
    fn div(&mut self, a: &Term, b: &Term) -> Term {
        // v·b = a with b bounded away from 0 (otherwise v is left free: still sound).
        let i = a.iv / b.iv;
        let v = self.free("q", i);
        if b.iv.inf() > 0.0 || b.iv.sup() < 0.0 {
            self.q.assert(format!("(= (* {} {}) {})", v.e, b.e, a.e));
        }
        v
    }
    fn neg(&mut self, a: &Term) -> Term {
        Term {
            e: format!("(- {})", a.e),
            iv: -a.iv,
        }
    }
    fn abs(&mut self, a: &Term) -> Term {
        self.define(
            "b",
            format!("(ite (>= {0} 0.0) {0} (- {0}))", a.e),
            a.iv.abs(),
        )
    }
    fn sin(&mut self, a: &Term) -> Term {
        relax::sin_cos(self, a, false)
    }
    fn cos(&mut self, a: &Term) -> Term {
        relax::sin_cos(self, a, true)
    }
    fn scale(&mut self, a: &Term, c: f64) -> Term {
        if c == 1.0 {
            return a.clone();
        }
        Term {
            e: format!("(* {} {})", rat(c), a.e),
            iv: a.iv * iv(c, c),
        }
    }
    fn affine(&mut self, w: &[f64], x: &[Term], b: f64) -> Term {
        let mut e = format!("(+ {}", rat(b));
        let mut i = iv(b, b);
        for (wi, xi) in w.iter().zip(x) {
            if *wi != 0.0 {
                e.push_str(&format!(" (* {} {})", rat(*wi), xi.e));
                i = xi.iv.mul_add(iv(*wi, *wi), i);
            }
        }
        e.push(')');
        self.define("z", e, i)
    }
    fn activation(&mut self, act: Activation, z: &Term, order: Order) -> ActJet<Term> {
        relax::activation(self, act, z, order)
    }
}
