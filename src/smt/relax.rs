//! Sound polynomial enclosures of the activations and of sin/cos for SMT queries, with
//! exact rational constants computed by MPFR with directed rounding (docs/soundness.md,
//! "SMT encodings").
//!
//! For z ∈ [l, u] and a = f(z):
//! - tanh and the logistic function are increasing, concave on z ≥ 0 and convex on z ≤ 0:
//!   on a one-signed interval the chord (through endpoint values rounded toward the inside
//!   of the graph) bounds f on one side and the tangents at l and u (slopes rounded so the
//!   line stays on the safe side, using the sign of z − l ≥ 0 and z − u ≤ 0) on the other;
//!   across 0, the Lipschitz lines of slopes min f′ and max f′ from both endpoints, and the
//!   tangent at the inflection point 0 on each side (tanh z ≤ z for z ≥ 0, …);
//! - softplus is increasing and convex: chord above, tangents below;
//! - Relu / LeakyRelu: exact, `ite`;
//! - derivatives: tanh′ = 1 − a², logistic′ = a(1 − a) (exact identities in the relaxed
//!   variable), softplus′ = logistic(z) (relaxed the same way);
//! - sin, cos on θ ∈ [c − ρ, c + ρ]: the degree-3 Taylor polynomial at c, with sin c and cos c
//!   as variables bounded by MPFR enclosures and the Lagrange remainder ρ⁴/24 (rounded up).

use super::rat_mp;
use super::term::{Smt, Term};
use crate::interval::iv;
use clfcert_core::activation::{ActJet, Order};
use clfcert_core::arith::Algebra;
use clfcert_input::activation::Activation;
use inari::Interval;
use rug::Float;
use rug::float::Round;

const PREC: u32 = 64;

fn mp(x: f64) -> Float {
    Float::with_val(PREC, x)
}

/// An increasing function with the derivative, evaluated by MPFR with rounding `r`.
#[derive(Clone, Copy)]
enum Sig {
    Tanh,
    Logistic,
    Softplus,
}

impl Sig {
    fn value(self, x: f64, r: Round) -> Float {
        let x = mp(x);
        match self {
            Sig::Tanh => Float::with_val_round(PREC, x.tanh_ref(), r).0,
            Sig::Logistic => logistic(x, r),
            Sig::Softplus => {
                // ln(1 + e^x) is increasing in e^x: round every step the same way.
                let (e, _) = Float::with_val_round(PREC, x.exp_ref(), r);
                let (s, _) = Float::with_val_round(PREC, e + 1u32, r);
                Float::with_val_round(PREC, s.ln_ref(), r).0
            }
        }
    }
    /// f′(x) rounded in direction `r`.
    fn slope(self, x: f64, r: Round) -> Float {
        match self {
            // tanh′ = sech², logistic′ = sech²(x/2)/4: sech > 0, so rounding sech and the
            // square the same way rounds the product that way.
            Sig::Tanh | Sig::Logistic => {
                let arg = if matches!(self, Sig::Tanh) {
                    mp(x)
                } else {
                    mp(x) / 2u32
                };
                let (s, _) = Float::with_val_round(PREC, arg.sech_ref(), r);
                let (sq, _) = Float::with_val_round(PREC, &s * &s, r);
                if matches!(self, Sig::Tanh) {
                    sq
                } else {
                    sq / 4u32
                }
            }
            Sig::Softplus => logistic(mp(x), r),
        }
    }
    /// The value at the inflection point 0 and the largest slope (for S-shaped functions).
    fn inflection(self) -> (f64, f64) {
        match self {
            Sig::Tanh => (0.0, 1.0),
            Sig::Logistic => (0.5, 0.25),
            Sig::Softplus => unreachable!("softplus is convex"),
        }
    }
}

/// 1/(1 + e^{−x}) rounded in direction `r` (increasing in x: e^{−x} rounded the other way).
fn logistic(x: Float, r: Round) -> Float {
    let opp = if r == Round::Down {
        Round::Up
    } else {
        Round::Down
    };
    let (e, _) = Float::with_val_round(PREC, (-x).exp_ref(), opp);
    let (s, _) = Float::with_val_round(PREC, e + 1u32, opp);
    Float::with_val_round(PREC, s.recip_ref(), r).0
}

/// Asserts the relaxation of a = f(z) over z ∈ [l, u].
fn lines(s: &mut Smt, f: Sig, a: &str, z: &Term) {
    let (l, u) = (z.iv.inf(), z.iv.sup());
    if !l.is_finite() || !u.is_finite() {
        return;
    }
    let (fl_lo, fl_hi) = (
        rat_mp(&f.value(l, Round::Down)),
        rat_mp(&f.value(l, Round::Up)),
    );
    let (fu_lo, fu_hi) = (
        rat_mp(&f.value(u, Round::Down)),
        rat_mp(&f.value(u, Round::Up)),
    );
    s.q.assert(format!("(<= {fl_lo} {a})"));
    s.q.assert(format!("(<= {a} {fu_hi})"));
    if l == u {
        return;
    }
    let (rl, ru, z) = (super::rat(l), super::rat(u), &z.e);
    let chord =
        |y0: &str, y1: &str| format!("(+ {y0} (* (/ (- {y1} {y0}) (- {ru} {rl})) (- {z} {rl})))");
    let tangent = |y: &str, k: &Float, x0: &str| format!("(+ {y} (* {} (- {z} {x0})))", rat_mp(k));
    let concave = matches!(f, Sig::Tanh | Sig::Logistic) && l >= 0.0;
    let convex = matches!(f, Sig::Softplus) || u <= 0.0;
    if concave {
        s.q.assert(format!("(>= {a} {})", chord(&fl_lo, &fu_lo)));
        s.q.assert(format!(
            "(<= {a} {})",
            tangent(&fl_hi, &f.slope(l, Round::Up), &rl)
        ));
        s.q.assert(format!(
            "(<= {a} {})",
            tangent(&fu_hi, &f.slope(u, Round::Down), &ru)
        ));
    } else if convex {
        s.q.assert(format!("(<= {a} {})", chord(&fl_hi, &fu_hi)));
        s.q.assert(format!(
            "(>= {a} {})",
            tangent(&fl_lo, &f.slope(l, Round::Down), &rl)
        ));
        s.q.assert(format!(
            "(>= {a} {})",
            tangent(&fu_lo, &f.slope(u, Round::Up), &ru)
        ));
    } else {
        // l < 0 < u, S-shaped: slopes lie in [min(f′(l), f′(u)), f′(0)].
        let (f0, kmax) = f.inflection();
        let kmin = f.slope(l, Round::Down).min(&f.slope(u, Round::Down));
        let (km, kx) = (rat_mp(&kmin), super::rat(kmax));
        s.q.assert(format!("(>= {a} (+ {fl_lo} (* {km} (- {z} {rl}))))"));
        s.q.assert(format!("(<= {a} (+ {fl_hi} (* {kx} (- {z} {rl}))))"));
        s.q.assert(format!("(<= {a} (- {fu_hi} (* {km} (- {ru} {z}))))"));
        s.q.assert(format!("(>= {a} (- {fu_lo} (* {kx} (- {ru} {z}))))"));
        let (r0, rk) = (super::rat(f0), super::rat(kmax));
        s.q.assert(format!("(=> (>= {z} 0.0) (<= {a} (+ {r0} (* {rk} {z}))))"));
        s.q.assert(format!("(=> (<= {z} 0.0) (>= {a} (+ {r0} (* {rk} {z}))))"));
    }
}

/// The relaxation of f(z) as a fresh variable with its enclosure `i`.
fn relaxed(s: &mut Smt, f: Sig, z: &Term, i: Interval) -> Term {
    let a = s.free("a", i);
    lines(s, f, &a.e, z);
    a
}

/// σ(z), σ′(z), σ″(z) as terms for the activation `act`.
pub fn activation(s: &mut Smt, act: Activation, z: &Term, order: Order) -> ActJet<Term> {
    // The interval enclosures (prover's, sound) bound every fresh variable.
    let j = clfcert_core::activation::enclose(
        act,
        clfcert_core::arith::Ivl::new(z.iv.inf(), z.iv.sup()),
        order,
    );
    let ivl = |x: clfcert_core::arith::Ivl| iv(x.lo, x.hi);
    let one = Term {
        e: "1.0".into(),
        iv: iv(1.0, 1.0),
    };
    let zero = Term {
        e: "0.0".into(),
        iv: iv(0.0, 0.0),
    };
    let grad = order >= Order::Gradient;
    let hess = order >= Order::Hessian;
    match act {
        Activation::Identity => ActJet {
            v: z.clone(),
            d1: one,
            d2: zero,
        },
        Activation::Tanh | Activation::Sigmoid => {
            let f = if act == Activation::Tanh {
                Sig::Tanh
            } else {
                Sig::Logistic
            };
            let a = relaxed(s, f, z, ivl(j.v));
            if !grad {
                return ActJet {
                    v: a,
                    d1: zero.clone(),
                    d2: zero,
                };
            }
            let one_minus = |a: &Term| Term {
                e: format!("(- 1.0 {})", a.e),
                iv: iv(1.0, 1.0) - a.iv,
            };
            let d1 = if act == Activation::Tanh {
                let a2 = s.sqr(&a);
                s.define("g", one_minus(&a2).e, ivl(j.d1))
            } else {
                let m = s.mccormick(&a, &one_minus(&a));
                s.define("g", m.e, ivl(j.d1))
            };
            let d2 = if !hess {
                zero
            } else {
                // tanh″ = −2a·tanh′, logistic″ = logistic′·(1 − 2a).
                let f = if act == Activation::Tanh {
                    Term {
                        e: format!("(* (- 2.0) {})", a.e),
                        iv: a.iv * iv(-2.0, -2.0),
                    }
                } else {
                    Term {
                        e: format!("(- 1.0 (* 2.0 {}))", a.e),
                        iv: iv(1.0, 1.0) - a.iv * iv(2.0, 2.0),
                    }
                };
                let m = s.mccormick(&d1, &f);
                s.define("h", m.e, ivl(j.d2))
            };
            ActJet { v: a, d1, d2 }
        }
        Activation::Softplus => {
            let a = relaxed(s, Sig::Softplus, z, ivl(j.v));
            if !grad {
                return ActJet {
                    v: a,
                    d1: zero.clone(),
                    d2: zero,
                };
            }
            let d1 = relaxed(s, Sig::Logistic, z, ivl(j.d1));
            let d2 = if hess {
                let om = Term {
                    e: format!("(- 1.0 {})", d1.e),
                    iv: iv(1.0, 1.0) - d1.iv,
                };
                let m = s.mccormick(&d1, &om);
                s.define("h", m.e, ivl(j.d2))
            } else {
                zero
            };
            ActJet { v: a, d1, d2 }
        }
        Activation::Relu | Activation::LeakyRelu { .. } => {
            let alpha = if let Activation::LeakyRelu { alpha } = act {
                alpha
            } else {
                0.0
            };
            let ra = super::rat(alpha);
            let v = s.define(
                "a",
                format!("(ite (>= {0} 0.0) {0} (* {ra} {0}))", z.e),
                ivl(j.v),
            );
            if !grad {
                return ActJet {
                    v,
                    d1: zero.clone(),
                    d2: zero,
                };
            }
            // Per-neuron Clarke derivative: 1 on z > 0, α on z < 0, anything in [α, 1] on the
            // kink. (The decrease query of piecewise-linear networks uses the exact vertex
            // encoding of `encode` instead.)
            let d1 = s.free("c", ivl(j.d1));
            s.q.assert(format!("(=> (> {} 0.0) (= {} 1.0))", z.e, d1.e));
            s.q.assert(format!("(=> (< {} 0.0) (= {} {ra}))", z.e, d1.e));
            let d2 = s.free("h", Interval::ENTIRE);
            ActJet { v, d1, d2 }
        }
    }
}

/// sin θ (or cos θ when `cos`) of a term by the degree-3 Taylor polynomial at the centre of
/// its enclosure with the Lagrange remainder; outside |θ| ≤ 4 only the bound [−1, 1].
pub fn sin_cos(s: &mut Smt, t: &Term, cos: bool) -> Term {
    let (l, u) = (t.iv.inf(), t.iv.sup());
    let enc = {
        let i = clfcert_core::arith::Ivl::new(l, u);
        let r = if cos { i.cos() } else { i.sin() };
        iv(r.lo, r.hi)
    };
    let out = s.free("s", enc);
    if !(l.is_finite() && u.is_finite() && l.abs() <= 4.0 && u.abs() <= 4.0) {
        return out;
    }
    let c = 0.5 * l + 0.5 * u;
    let rho = (u - c).max(c - l).next_up();
    // sin c and cos c, bounded by MPFR enclosures.
    let x = mp(c);
    let sc = (
        Float::with_val_round(PREC, x.sin_ref(), Round::Down).0,
        Float::with_val_round(PREC, x.sin_ref(), Round::Up).0,
    );
    let cc = (
        Float::with_val_round(PREC, x.cos_ref(), Round::Down).0,
        Float::with_val_round(PREC, x.cos_ref(), Round::Up).0,
    );
    let vs = s.q.fresh("sc");
    let vc = s.q.fresh("cc");
    for (v, (lo, hi)) in [(&vs, &sc), (&vc, &cc)] {
        // MPFR rounds correctly in the direction asked: the exact value lies in [lo, hi].
        s.q.assert(format!("(<= {} {v})", rat_mp(lo)));
        s.q.assert(format!("(<= {v} {})", rat_mp(hi)));
    }

    let delta = Term {
        e: format!("(- {} {})", t.e, super::rat(c)),
        iv: t.iv - iv(c, c),
    };
    let dv = s.define("dl", delta.e.clone(), delta.iv);
    let sc_t = Term {
        e: vs.clone(),
        iv: iv(sc.0.to_f64_round(Round::Down), sc.1.to_f64_round(Round::Up)),
    };
    let cc_t = Term {
        e: vc.clone(),
        iv: iv(cc.0.to_f64_round(Round::Down), cc.1.to_f64_round(Round::Up)),
    };
    // sin(c+δ) = S + Cδ − Sδ²/2 − Cδ³/6 + R;  cos(c+δ) = C − Sδ − Cδ²/2 + Sδ³/6 + R.
    let (p0, p1) = if cos {
        (cc_t.clone(), s.neg(&sc_t))
    } else {
        (sc_t.clone(), cc_t.clone())
    };
    let d2 = s.sqr(&dv);
    let d3 = s.mul(&d2, &dv);
    let t1 = s.mul(&p1, &dv);
    let t2 = s.mul(&p0, &d2);
    let t3 = s.mul(&p1, &d3);
    let poly = format!(
        "(+ {} {} (* (- (/ 1.0 2.0)) {}) (* (- (/ 1.0 6.0)) {}))",
        p0.e, t1.e, t2.e, t3.e
    );
    // ρ⁴ is exact at 256 bits (ρ has 53); the division by 24 is rounded up.
    let r1 = Float::with_val(256, rho);
    let r2 = Float::with_val(256, &r1 * &r1);
    let rho4 = Float::with_val(256, &r2 * &r2);
    let (r4, _) = Float::with_val_round(PREC, &rho4 / 24u32, Round::Up);
    let r = rat_mp(&r4);
    s.q.assert(format!("(<= (- {poly} {r}) {})", out.e));
    s.q.assert(format!("(<= {} (+ {poly} {r}))", out.e));
    out
}
