//! The arithmetic every evaluation in clfcert runs on, behind one trait.
//!
//! [`Algebra`] abstracts the scalar: the network ([`crate::network`]) and the dynamics
//! ([`crate::dynamics`]) are written once against it and run on
//! - [`F64`]: plain binary64, for simulation, sampling and training (never a proof);
//! - [`Portable`]: the portable intervals of [`ivl`], for the runtime monitor;
//! - in the prover (`clfcert`): inari's outward-rounded intervals, and z3 terms (an algebra
//!   whose activations add constraints to a solver).
//!
//! Methods take `&mut self` so that an algebra may record side conditions (z3). For the
//! interval algebras every method is an enclosure: its result contains the exact real
//! result for every real input in its arguments.

pub mod dot;
pub mod ivl;

pub use ivl::Ivl;

use crate::activation::{self, ActJet, Order};
use crate::float;
use clfcert_input::activation::Activation;

pub trait Algebra {
    type S: Clone + std::fmt::Debug;
    /// Whether results depend on the order of calls (an algebra recording side conditions,
    /// z3, names its terms in call order): the evaluator then keeps the call sequence of
    /// the first versions, one sum at a time, instead of forming several sums together.
    const ORDERED: bool = false;
    /// The exact value of the binary64 number `c`.
    fn cst(&mut self, c: f64) -> Self::S;
    fn add(&mut self, a: &Self::S, b: &Self::S) -> Self::S;
    fn sub(&mut self, a: &Self::S, b: &Self::S) -> Self::S;
    fn mul(&mut self, a: &Self::S, b: &Self::S) -> Self::S;
    fn div(&mut self, a: &Self::S, b: &Self::S) -> Self::S;
    fn neg(&mut self, a: &Self::S) -> Self::S;
    fn abs(&mut self, a: &Self::S) -> Self::S;
    fn sin(&mut self, a: &Self::S) -> Self::S;
    fn cos(&mut self, a: &Self::S) -> Self::S;
    /// a².
    fn sqr(&mut self, a: &Self::S) -> Self::S {
        self.mul(a, a)
    }
    /// a × c for a constant c.
    fn scale(&mut self, a: &Self::S, c: f64) -> Self::S {
        let c = self.cst(c);
        self.mul(a, &c)
    }
    /// b + Σᵢ wᵢ xᵢ.
    fn affine(&mut self, w: &[f64], x: &[Self::S], b: f64) -> Self::S {
        let mut acc = self.cst(b);
        for (wi, xi) in w.iter().zip(x) {
            let t = self.scale(xi, *wi);
            acc = self.add(&acc, &t);
        }
        acc
    }
    /// [`Algebra::affine`] of C vectors sharing the row `w` (a layer's value, gradient and
    /// Hessian channels): the same results as C calls, which an algebra may interleave.
    fn affine_n<const C: usize>(
        &mut self,
        w: &[f64],
        x: [&[Self::S]; C],
        b: [f64; C],
    ) -> [Self::S; C] {
        std::array::from_fn(|c| self.affine(w, x[c], b[c]))
    }
    /// [`Algebra::affine_n`] for R rows over the same C vectors (R neurons of a layer):
    /// the same results as R calls, which an algebra may interleave.
    fn affine_rows<const R: usize, const C: usize>(
        &mut self,
        w: [&[f64]; R],
        x: [&[Self::S]; C],
        b: [[f64; C]; R],
    ) -> [[Self::S; C]; R] {
        std::array::from_fn(|r| self.affine_n(w[r], x, b[r]))
    }
    /// σ(z) and, up to `order`, σ′(z), σ″(z) (Clarke-sound at kinks).
    fn activation(&mut self, act: Activation, z: &Self::S, order: Order) -> ActJet<Self::S>;
}

/// Plain binary64 arithmetic with libm's functions. Not rigorous: for simulation, sampling
/// and training only.
#[derive(Clone, Copy, Debug, Default)]
pub struct F64;

impl Algebra for F64 {
    type S = f64;
    #[inline(always)]
    fn cst(&mut self, c: f64) -> f64 {
        c
    }
    #[inline(always)]
    fn add(&mut self, a: &f64, b: &f64) -> f64 {
        a + b
    }
    #[inline(always)]
    fn sub(&mut self, a: &f64, b: &f64) -> f64 {
        a - b
    }
    #[inline(always)]
    fn mul(&mut self, a: &f64, b: &f64) -> f64 {
        a * b
    }
    #[inline(always)]
    fn div(&mut self, a: &f64, b: &f64) -> f64 {
        a / b
    }
    #[inline(always)]
    fn neg(&mut self, a: &f64) -> f64 {
        -a
    }
    #[inline(always)]
    fn abs(&mut self, a: &f64) -> f64 {
        a.abs()
    }
    #[inline(always)]
    fn sin(&mut self, a: &f64) -> f64 {
        float::sin(*a)
    }
    #[inline(always)]
    fn cos(&mut self, a: &f64) -> f64 {
        float::cos(*a)
    }
    #[inline(always)]
    fn scale(&mut self, a: &f64, c: f64) -> f64 {
        a * c
    }
    #[inline(always)]
    fn affine(&mut self, w: &[f64], x: &[f64], b: f64) -> f64 {
        let [r] = self.affine_n(w, [x], [b]);
        r
    }
    #[inline(always)]
    fn affine_n<const C: usize>(&mut self, w: &[f64], x: [&[f64]; C], b: [f64; C]) -> [f64; C] {
        let [r] = self.affine_rows([w], x, [b]);
        r
    }
    /// Each sum's fused multiply-adds in the order of [`Algebra::affine`] (the same results
    /// bit for bit), the R·C chains side by side.
    #[inline(always)]
    fn affine_rows<const R: usize, const C: usize>(
        &mut self,
        w: [&[f64]; R],
        x: [&[f64]; C],
        b: [[f64; C]; R],
    ) -> [[f64; C]; R] {
        let len = |r: usize, c: usize| w[r].len().min(x[c].len());
        let n = len(0, 0);
        if (0..R).any(|r| (0..C).any(|c| len(r, c) != n)) {
            // Sums of different lengths: each on its own, as `affine` would.
            return std::array::from_fn(|r| {
                std::array::from_fn(|c| {
                    let m = len(r, c);
                    self.affine_rows([&w[r][..m]], [&x[c][..m]], [[b[r][c]]])[0][0]
                })
            });
        }
        let (w, x) = (w.map(|wr| &wr[..n]), x.map(|xc| &xc[..n]));
        let mut acc = b;
        for k in 0..n {
            for (acc_r, wr) in acc.iter_mut().zip(&w) {
                let wk = wr[k];
                for (a, xc) in acc_r.iter_mut().zip(&x) {
                    *a = wk.mul_add(xc[k], *a);
                }
            }
        }
        acc
    }
    #[inline]
    fn activation(&mut self, act: Activation, z: &f64, _order: Order) -> ActJet<f64> {
        let (v, d1, d2) = activation::eval_f64(act, *z);
        ActJet { v, d1, d2 }
    }
}

/// b + Σ wᵢ xᵢ operation by operation (each product and sum stepped outward): where the
/// one-bound argument of [`dot`] does not apply (infinite ends, overflow).
fn stepwise(w: &[f64], x: &[Ivl], b: f64) -> Ivl {
    let mut acc = Ivl::point(b);
    for (wi, xi) in w.iter().zip(x) {
        acc = acc + xi.scale(*wi);
    }
    acc
}

/// The R·C = M sums of [`Algebra::affine_rows`] as one [`dot::affine_terms`] call (term
/// r·C + c is row r on channel c).
#[inline(always)]
fn rows_at_once<const R: usize, const C: usize, const M: usize>(
    w: [&[f64]; R],
    x: [&[Ivl]; C],
    b: [[f64; C]; R],
) -> [[Ivl; C]; R] {
    debug_assert_eq!(R * C, M);
    let r = dot::affine_terms::<M>(
        std::array::from_fn(|i| w[i / C]),
        std::array::from_fn(|i| x[i % C]),
        std::array::from_fn(|i| b[i / C][i % C]),
    );
    std::array::from_fn(|ro| {
        std::array::from_fn(|c| r[ro * C + c].unwrap_or_else(|| stepwise(w[ro], x[c], b[ro][c])))
    })
}

/// The portable intervals of [`ivl`]: the runtime monitor's arithmetic.
#[derive(Clone, Copy, Debug, Default)]
pub struct Portable;

impl Algebra for Portable {
    type S = Ivl;
    #[inline(always)]
    fn cst(&mut self, c: f64) -> Ivl {
        Ivl::point(c)
    }
    #[inline(always)]
    fn add(&mut self, a: &Ivl, b: &Ivl) -> Ivl {
        *a + *b
    }
    #[inline(always)]
    fn sub(&mut self, a: &Ivl, b: &Ivl) -> Ivl {
        *a - *b
    }
    #[inline(always)]
    fn mul(&mut self, a: &Ivl, b: &Ivl) -> Ivl {
        *a * *b
    }
    #[inline(always)]
    fn sqr(&mut self, a: &Ivl) -> Ivl {
        a.sqr()
    }
    #[inline(always)]
    fn div(&mut self, a: &Ivl, b: &Ivl) -> Ivl {
        *a / *b
    }
    #[inline(always)]
    fn neg(&mut self, a: &Ivl) -> Ivl {
        -*a
    }
    #[inline(always)]
    fn abs(&mut self, a: &Ivl) -> Ivl {
        a.abs()
    }
    #[inline(always)]
    fn sin(&mut self, a: &Ivl) -> Ivl {
        a.sin()
    }
    #[inline(always)]
    fn cos(&mut self, a: &Ivl) -> Ivl {
        a.cos()
    }
    #[inline(always)]
    fn scale(&mut self, a: &Ivl, c: f64) -> Ivl {
        a.scale(c)
    }
    /// One error bound per end ([`dot::affine`]); operation by operation where it does not
    /// apply (infinite ends, overflow).
    #[inline]
    fn affine(&mut self, w: &[f64], x: &[Ivl], b: f64) -> Ivl {
        let [r] = self.affine_n(w, [x], [b]);
        r
    }
    /// [`dot::affine_n`]: the channels in one pass, each with its own error bound.
    #[inline]
    fn affine_n<const C: usize>(&mut self, w: &[f64], x: [&[Ivl]; C], b: [f64; C]) -> [Ivl; C] {
        let r = dot::affine_n(w, x, b);
        std::array::from_fn(|c| r[c].unwrap_or_else(|| stepwise(w, x[c], b[c])))
    }
    /// [`dot::affine_terms`] over every row and channel at once (the evaluator's 4 × 1 and
    /// 2 × 3 blocks), else row by row.
    #[inline]
    fn affine_rows<const R: usize, const C: usize>(
        &mut self,
        w: [&[f64]; R],
        x: [&[Ivl]; C],
        b: [[f64; C]; R],
    ) -> [[Ivl; C]; R] {
        match R * C {
            4 => rows_at_once::<R, C, 4>(w, x, b),
            6 => rows_at_once::<R, C, 6>(w, x, b),
            _ => std::array::from_fn(|r| self.affine_n(w[r], x, b[r])),
        }
    }
    #[inline]
    fn activation(&mut self, act: Activation, z: &Ivl, order: Order) -> ActJet<Ivl> {
        activation::enclose(act, *z, order)
    }
}
