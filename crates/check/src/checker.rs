//! The checker's statement of each condition on a box, from docs/math.md, and the check of
//! one cover: every leaf closed, dropped or (for a partial certificate) left to another part.

use crate::eval::{Arith, Points, ZERO, pt, span, taylor, taylor_point};
use crate::ival::Iv;
use crate::memo::Memo;
use crate::problem::{Fault, LeafFault, Place, Problem};
use crate::sets::{Set, covers_square, meets, rebuild};
use crate::smt::{SmtGoal, SmtReplay};
use crate::trig::{cos, sin, tan};
use clfcert_cert::{Cover, Disturbance, Leaf, LinearController, Method, Params, Shard};
use clfcert_input::network::Network;
use inari::Interval;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The arithmetic a condition is stated in: inari's intervals at points (exact wherever the
/// operations are), the checker's fast intervals on the leaves (`ival.rs`: no change of the
/// rounding mode, which inari makes twice per operation).
pub(crate) trait Field:
    Arith + std::ops::Div<Output = Self> + std::ops::Neg<Output = Self>
{
}

impl<A: Arith + std::ops::Div<Output = A> + std::ops::Neg<Output = A>> Field for A {}

/// sin θ and cos θ over a θ range (the checker's own enclosures, `trig.rs`): once per
/// box, for every curvature.
#[derive(Clone, Copy)]
pub(crate) struct SinCos<A = Interval> {
    pub sin: A,
    pub cos: A,
}

impl SinCos {
    pub(crate) fn of(t: Interval) -> SinCos {
        SinCos {
            sin: sin(t),
            cos: cos(t),
        }
    }

    /// The same enclosures in the fast intervals.
    fn fast(self) -> SinCos<Iv> {
        SinCos {
            sin: Iv::of(self.sin),
            cos: Iv::of(self.cos),
        }
    }
}

/// κ cos θ / (1 − dκ) and its partials ∂/∂d, ∂/∂θ, with `t` θ's sine and cosine.
pub(crate) fn curvature<A: Field>(d: A, t: SinCos<A>, kappa: f64) -> [A; 3] {
    if kappa == 0.0 {
        return [A::num(0.0); 3];
    }
    let k = A::num(kappa);
    let den = A::num(1.0) - d * k;
    [
        k * t.cos / den,
        k * k * t.cos / den.sqr(),
        -(k * t.sin) / den,
    ]
}

/// The parameters of a decrease statement: D̃ < `below` with steering authority
/// `authority` = tan(steer)/L_max, for every κ in `kappas`, on the set (∩ {V ≤ cap},
/// ∩ {V ≥ floor}); with a disturbance, D̃ + w_d |V_d| + w_θ |V_θ| < `below` with `dist` =
/// [w_d, w_θ].
#[derive(Clone, Debug)]
pub(crate) struct Dec {
    pub authority: Interval,
    pub kappas: Vec<f64>,
    pub below: f64,
    pub cap: Option<f64>,
    pub floor: Option<f64>,
    pub dist: Option<[Interval; 2]>,
}

/// The weights of a disturbance (a, b) in D̃'s units: [a, b] / v_lo, enclosed. Since
/// D = v·D̃ and the disturbance adds a|V_d| + b|V_θ| to D, the robust decrease at speed v is
/// v·(D̃ + (a/v)|V_d| + (b/v)|V_θ|), whose sign is worst at the slowest speed.
pub(crate) fn weights(w: Option<Disturbance>, v_lo: f64) -> Option<[Interval; 2]> {
    w.map(|w| [pt(w.d) / pt(v_lo), pt(w.theta) / pt(v_lo)])
}

/// sup over the box of w_d |V_d| + w_θ |V_θ| (natural form), 0 without a disturbance.
fn dist_sup<A: Field>(dist: Option<[Interval; 2]>, g: [A; 2]) -> A {
    match dist {
        Some(w) => A::of(w[0]) * g[0].abs() + A::of(w[1]) * g[1].abs(),
        None => A::num(0.0),
    }
}

/// What every leaf of a cover must satisfy.
#[derive(Clone, Copy)]
pub(crate) enum Goal<'d> {
    /// D̃ ≤ bound (< `below`) for every curvature of the statement.
    Decrease(&'d Dec),
    /// ∇V·f(x, k·x)/v ≤ bound (< 0) for every curvature endpoint and wheelbase.
    Closed(LinearController),
    /// V ≥ bound (> level).
    Above(f64),
    /// V ≤ bound (< level).
    Below(f64),
}

/// V's gradient and Hessian over a box (the Hessian for the mean-value form) and θ's sine
/// and cosine there; for the mean-value form, the same at the box's centre (the gradient).
/// None of it depends on the curvature, so it is computed once per leaf, and none of it on
/// the condition, so once per box of the audit ([`crate::memo`]). In the fast intervals,
/// as the leaf's statements use them.
#[derive(Clone)]
pub(crate) struct Evals {
    g: [Iv; 2],
    h: [Iv; 3],
    sc: SinCos<Iv>,
    centre: Option<Centre>,
}

/// The smaller of a natural bound and, where there is one, a mean-value bound.
fn least((natural, mean_value): (f64, Option<f64>)) -> f64 {
    mean_value.map_or(natural, |b| natural.min(b))
}

/// The linear law's tangent over a leaf (`Checker::law`).
pub(crate) struct Law {
    tan: Interval,
    tan_centre: Interval,
    saturates: bool,
}

/// A box's centre (a point), V's gradient and θ's sine and cosine there.
#[derive(Clone, Copy)]
pub(crate) struct Centre {
    x: [Iv; 2],
    g: [Iv; 2],
    sc: SinCos<Iv>,
}

impl Evals {
    pub(crate) fn new(net: &Network, x: [Interval; 2], mvf: bool) -> Evals {
        let tb = taylor(net, x, if mvf { 2 } else { 1 });
        let centre = mvf.then(|| {
            let cp = [pt(x[0].mid()), pt(x[1].mid())];
            Centre {
                x: cp.map(Iv::of),
                g: taylor(net, cp, 1).g.map(Iv::of),
                sc: SinCos::of(cp[1]).fast(),
            }
        });
        Evals {
            g: tb.g.map(Iv::of),
            h: tb.h.map(Iv::of),
            sc: SinCos::of(x[1]).fast(),
            centre,
        }
    }
}

/// The checker of one certificate's proofs.
pub(crate) struct Checker<'a> {
    pub net: &'a Network,
    pub p: &'a Params,
    /// The decrease condition itself: the vehicle's authority and curvature endpoints.
    pub dec: Dec,
    /// 1/L over the wheelbase range.
    pub inv_l: Interval,
    /// The re-runner of z3 leaves, if the caller gave one.
    pub smt: Option<&'a dyn SmtReplay>,
    /// A partial certificate (`certify --shard`): the initial boxes of the other parts are
    /// `shard` leaves in its condition covers.
    pub shard: Option<Shard>,
    /// The leaves' evaluations, shared between the covers.
    memo: Memo,
    /// The audit's time budget: no leaf is checked after it (`audit --timeout`).
    pub deadline: Option<Instant>,
    /// The leaves of every cover left unchecked because the budget ran out.
    out_of_time: AtomicUsize,
}

/// The result of checking one cover.
pub(crate) struct CoverCheck {
    pub leaves: usize,
    pub open: usize,
    /// The leaves closed by z3 that were not re-checked.
    pub unchecked: Vec<Place>,
    /// The extreme bound over the closed leaves (max, or min for an `Above` goal).
    pub extreme: Option<f64>,
    /// Leaves not checked because the time budget ran out.
    pub out_of_time: usize,
    pub problems: Vec<Problem>,
}

enum LeafCheck {
    Ok,
    Fault(LeafFault),
    /// Closed by z3, not re-checked (no replay given).
    Unchecked,
    /// Not checked: the time budget ran out first.
    OutOfTime,
}

impl<'a> Checker<'a> {
    pub(crate) fn new(
        net: &'a Network,
        p: &'a Params,
        smt: Option<&'a dyn SmtReplay>,
        shard: Option<Shard>,
    ) -> Checker<'a> {
        Checker {
            net,
            p,
            dec: Dec {
                authority: pt(p.max_steer).tan() / pt(p.wheelbase.hi),
                kappas: p.curvature.endpoints(),
                below: 0.0,
                cap: None,
                floor: None,
                dist: weights(p.disturbance, p.speed.lo),
            },
            inv_l: span(p.wheelbase.lo, p.wheelbase.hi).recip(),
            smt,
            shard,
            memo: Memo::new(),
            deadline: None,
            out_of_time: AtomicUsize::new(0),
        }
    }

    /// True once the time budget has run out.
    pub(crate) fn out_of_time(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// How many leaves, over every cover checked so far, the budget left unchecked.
    pub(crate) fn leaves_out_of_time(&self) -> usize {
        self.out_of_time.load(Ordering::Relaxed)
    }

    /// sup D̃ (robust: + w_d |V_d| + w_θ |V_θ|) over the box x for curvature κ: the smaller
    /// of [`Self::decrease_sups`]' two.
    fn decrease_sup(&self, x: [Interval; 2], ev: &Evals, kappa: f64, dec: &Dec) -> f64 {
        least(self.decrease_sups(x, ev, kappa, dec))
    }

    /// sup D̃ (robust) over the box x for curvature κ in its natural form and (with the
    /// centre's data) its mean-value form. In the fast intervals: every step encloses its
    /// exact result (docs/soundness.md §10).
    fn decrease_sups(
        &self,
        x: [Interval; 2],
        ev: &Evals,
        kappa: f64,
        dec: &Dec,
    ) -> (f64, Option<f64>) {
        let (g, x) = (ev.g, x.map(Iv::of));
        let [phi, phi_d, phi_t] = curvature(x[0], ev.sc, kappa);
        let (s, co) = (ev.sc.sin, ev.sc.cos);
        // The steering and the yaw-rate disturbance both act through |V_θ|: (T/L − w_θ)|V_θ|.
        let authority = Iv::of(dec.authority);
        let a = dec.dist.map_or(authority, |w| authority - Iv::of(w[1]));
        let w_d = dec.dist.map(|w| Iv::of(w[0]));
        let slip = w_d.map_or(Iv::pt(0.0), |w| w * g[0].abs());
        let natural = (g[0] * s - g[1] * phi - a * g[1].abs() + slip).hi;
        let Some(c) = ev.centre else {
            return (natural, None);
        };
        let cp = c.x;
        let [phic, _, _] = curvature(cp[0], c.sc, kappa);
        let (sc, dx) = (c.sc.sin, [x[0] - cp[0], x[1] - cp[1]]);
        let [hdd, hdt, htt] = ev.h;
        // g = V_d sin θ − V_θ φ (+ w_d |V_d| where V_d keeps its sign) and its gradient.
        let mut gd = hdd * s - hdt * phi - g[1] * phi_d;
        let mut gt = hdt * s + g[0] * co - htt * phi - g[1] * phi_t;
        let mut gc = c.g[0] * sc - c.g[1] * phic;
        // The part of w_d |V_d| not in g: its sup over the box.
        let mut rest = Iv::pt(0.0);
        if let Some(w) = w_d {
            let vd = g[0];
            if vd.lo > 0.0 || vd.hi < 0.0 {
                let sw = if vd.lo > 0.0 { w } else { -w };
                gc += sw * c.g[0];
                gd += sw * hdd;
                gt += sw * hdt;
            } else {
                let change = (hdd * dx[0] + hdt * dx[1]).mag();
                rest = w * (Iv::at(c.g[0].mag()) + Iv::at(change));
            }
        }
        let vt = g[1];
        let bound = if vt.lo > 0.0 || vt.hi < 0.0 {
            let sa = if vt.lo > 0.0 { a } else { -a };
            (gc - sa * c.g[1] + (gd - sa * hdt) * dx[0] + (gt - sa * htt) * dx[1]).hi
        } else {
            let g_sup = (gc + gd * dx[0] + gt * dx[1]).hi;
            let change = (hdt * dx[0] + htt * dx[1]).mag();
            let abs_lo = (Iv::at(c.g[1].mig()) - Iv::at(change)).lo.max(0.0);
            if a.lo >= 0.0 {
                (Iv::at(g_sup) - a * Iv::at(abs_lo)).hi
            } else {
                // The disturbance outweighs the steering: −a|V_θ| grows with |V_θ|.
                let abs_hi = (Iv::at(c.g[1].mag()) + Iv::at(change)).hi;
                let abs = Iv {
                    lo: abs_lo,
                    hi: abs_hi,
                };
                (Iv::at(g_sup) - a * abs).hi
            }
        };
        let bound = if dec.dist.is_some() {
            (Iv::at(bound) + rest).hi
        } else {
            bound
        };
        (natural, Some(bound))
    }

    /// k·x over the box, clipped to the steering limits, and whether the clip cut it: the
    /// law may saturate somewhere in the box.
    fn steer<A: Field>(&self, k: &LinearController, x: [A; 2]) -> (Interval, bool) {
        let u = (x[0].scale(k.k[0]) + x[1].scale(k.k[1])).inari();
        let m = self.p.max_steer;
        let saturates = !(u.inf() >= -m && u.sup() <= m);
        let u = u.intersection(span(-m, m));
        (if u.is_empty() { span(-m, m) } else { u }, saturates)
    }

    /// The law's tangent on a leaf: tan(k·x) over the box and at its centre (k·x in the
    /// fast intervals, clipped to the steering limits), and whether it may saturate in the
    /// box.
    fn law(&self, k: &LinearController, x: [Interval; 2], ev: &Evals) -> Law {
        let (u, saturates) = self.steer(k, x.map(Iv::of));
        let centre = ev.centre.map_or(ZERO, |c| tan(self.steer(k, c.x).0));
        Law {
            tan: tan(u),
            tan_centre: centre,
            saturates,
        }
    }

    /// sup of (∇V·f)/v over the box for the linear law: the smaller of
    /// [`Self::closed_sups`]' two.
    fn closed_sup(
        &self,
        k: &LinearController,
        x: [Interval; 2],
        ev: &Evals,
        law: &Law,
        kappa: f64,
    ) -> f64 {
        least(self.closed_sups(k, x, ev, law, kappa))
    }

    /// sup of (∇V·f)/v over the box for the law u = sat(k·x), in its natural form and (with
    /// the centre's data) its mean-value form. In the fast intervals.
    ///
    /// The mean-value form follows h(x) − h(c) ∈ ∂h(ξ)·(x − c) for some ξ between c and x
    /// (Lebourg's theorem: h is Lipschitz, ∂h its generalized gradient). ξ ranges over the
    /// box, which reaches past A, so past where the law is proved unsaturated: there
    /// ∂ tan(sat(k·x)) = sec²(sat(k·x))·s·k with s ∈ [0, 1] (0 where it saturates, [0, 1] at
    /// the limit), so where the clip cut k·x's range on the box sec² is widened to [0, sec²].
    fn closed_sups(
        &self,
        k: &LinearController,
        x: [Interval; 2],
        ev: &Evals,
        law: &Law,
        kappa: f64,
    ) -> (f64, Option<f64>) {
        let m = Iv::of(self.inv_l);
        let lie =
            |g: [Iv; 2], sin_t: Iv, tan_u: Iv, phi: Iv| g[0] * sin_t + g[1] * (tan_u * m - phi);
        let (g, x) = (ev.g, x.map(Iv::of));
        let (sin_t, tau) = (ev.sc.sin, Iv::of(law.tan));
        let [phi, phi_d, phi_t] = curvature(x[0], ev.sc, kappa);
        // The disturbance's share, natural over the box (0 without one).
        let dist = dist_sup(self.dec.dist, g);
        let natural = (lie(g, sin_t, tau, phi) + dist).hi;
        let Some(c) = ev.centre else {
            return (natural, None);
        };
        let cp = c.x;
        let [phic, _, _] = curvature(cp[0], c.sc, kappa);
        let sec2 = Iv::pt(1.0) + tau.sqr();
        let sec2 = if law.saturates {
            Iv {
                lo: 0.0,
                hi: sec2.hi,
            }
        } else {
            sec2
        };
        let rate = tau * m - phi;
        let [hdd, hdt, htt] = ev.h;
        let hd = hdd * sin_t + hdt * rate + g[1] * (sec2 * Iv::pt(k.k[0]) * m - phi_d);
        let ht = hdt * sin_t
            + g[0] * ev.sc.cos
            + htt * rate
            + g[1] * (sec2 * Iv::pt(k.k[1]) * m - phi_t);
        let at_centre = lie(c.g, c.sc.sin, Iv::of(law.tan_centre), phic);
        let bound = (at_centre + hd * (x[0] - cp[0]) + ht * (x[1] - cp[1]) + dist).hi;
        (natural, Some(bound))
    }

    /// The enclosure of V over the box: natural, tightened by the mean-value form (in the
    /// fast intervals).
    pub(crate) fn value(&self, x: [Interval; 2], mvf: bool) -> Interval {
        let tb = taylor(self.net, x, if mvf { 1 } else { 0 });
        if !mvf {
            return tb.v;
        }
        let cp = [pt(x[0].mid()), pt(x[1].mid())];
        let vc = Iv::of(taylor(self.net, cp, 0).v);
        let ([g0, g1], [x0, x1], [c0, c1]) = (tb.g.map(Iv::of), x.map(Iv::of), cp.map(Iv::of));
        let m = vc + g0 * (x0 - c0) + g1 * (x1 - c1);
        // Two enclosures of V over the box meet; were they ever disjoint, the whole line
        // (inari's empty set would pass every bound check).
        let v = m.to_inari().intersection(tb.v);
        if v.is_empty() { Interval::ENTIRE } else { v }
    }

    /// True when V > cap (or V < floor) is proved on the box: it lies outside the statement's
    /// level-restricted set.
    fn above_cap(&self, x: [Interval; 2], goal: Goal) -> bool {
        let Goal::Decrease(d) = goal else {
            return false;
        };
        if d.cap.is_none() && d.floor.is_none() {
            return false;
        }
        let v = self.value(x, true);
        d.cap.is_some_and(|cap| v.inf() > cap) || d.floor.is_some_and(|f| v.sup() < f)
    }

    /// Checks one closed leaf.
    fn leaf(&self, set: Set, leaf: &Leaf, goal: Goal) -> Option<LeafFault> {
        let x = meets(set, &leaf.b)?; // a leaf missing the set holds vacuously
        let Some(bound) = leaf.bound else {
            return Some(LeafFault::NoBound);
        };
        let mvf = leaf.by == Method::MeanValue;
        let strict = |level: f64, above: bool| LeafFault::BoundNotStrict {
            bound,
            level,
            above,
        };
        match goal {
            Goal::Decrease(_) | Goal::Closed(_) => {
                if self.above_cap(x, goal) {
                    return None; // outside S_cap
                }
                let (below, kappas) = match goal {
                    Goal::Decrease(dec) => (dec.below, &dec.kappas),
                    _ => (0.0, &self.dec.kappas),
                };
                if !(bound < below) {
                    return Some(strict(below, false));
                }
                // The network over the box (and at its centre) once for every κ, and the
                // law's tangent there.
                let ev = self.memo.evals(self.net, x, mvf);
                let law = match goal {
                    Goal::Closed(k) => Some(self.law(&k, x, &ev)),
                    _ => None,
                };
                for &kappa in kappas {
                    let s = match (goal, &law) {
                        (Goal::Closed(k), Some(law)) => self.closed_sup(&k, x, &ev, law, kappa),
                        (Goal::Decrease(dec), _) => self.decrease_sup(x, &ev, kappa, dec),
                        _ => unreachable!("decrease goals only, a law for the closed loop"),
                    };
                    if !(s <= bound) {
                        return Some(LeafFault::NotConfirmed {
                            bound,
                            checker: s,
                            kappa: Some(kappa),
                            above: false,
                        });
                    }
                }
                None
            }
            Goal::Above(level) | Goal::Below(level) => {
                let above = matches!(goal, Goal::Above(_));
                let v = self.value(x, mvf);
                let (side_ok, checker, confirmed) = if above {
                    (bound > level, v.inf(), v.inf() >= bound)
                } else {
                    (bound < level, v.sup(), v.sup() <= bound)
                };
                if !side_ok {
                    Some(strict(level, above))
                } else if !confirmed {
                    Some(LeafFault::NotConfirmed {
                        bound,
                        checker,
                        kappa: None,
                        above,
                    })
                } else {
                    None
                }
            }
        }
    }

    /// Checks a leaf closed by z3: its bound is the goal's level, it stores one query per
    /// curvature endpoint, and (given a replay) each re-runs to `unsat`.
    fn smt_leaf(&self, set: Set, leaf: &Leaf, goal: Goal) -> LeafCheck {
        let smt = |reason: String| LeafCheck::Fault(LeafFault::Smt { reason });
        let (level, goals): (f64, Vec<SmtGoal>) = match goal {
            Goal::Decrease(dec) if !std::ptr::eq(dec, &self.dec) => {
                return smt(
                    "z3 leaves are only supported for the decrease condition itself".into(),
                );
            }
            Goal::Decrease(_) => (
                0.0,
                self.dec
                    .kappas
                    .iter()
                    .map(|&kappa| SmtGoal::Decrease { kappa })
                    .collect(),
            ),
            Goal::Above(l) => (l, vec![SmtGoal::Above(l)]),
            Goal::Below(l) => (l, vec![SmtGoal::Below(l)]),
            Goal::Closed(_) => return smt("z3 leaves are not supported for the closed loop".into()),
        };
        if leaf.bound != Some(level) {
            return smt(format!(
                "a z3 leaf's bound must be the level {level}, not {:?}",
                leaf.bound
            ));
        }
        if leaf.smt.len() != goals.len() {
            return smt(format!(
                "{} queries stored, {} expected",
                leaf.smt.len(),
                goals.len()
            ));
        }
        let Some(replay) = self.smt else {
            return LeafCheck::Unchecked;
        };
        for (g, stored) in goals.iter().zip(&leaf.smt) {
            if let Err(e) = replay.replay(set.shape(), &leaf.b, *g, stored, self.deadline) {
                // A replay cut short by the budget is not a verdict on the leaf.
                return if self.out_of_time() {
                    LeafCheck::OutOfTime
                } else {
                    smt(e)
                };
            }
        }
        LeafCheck::Ok
    }

    fn check_one(&self, set: Set, leaf: &Leaf, goal: Goal) -> LeafCheck {
        let of = |o: Option<LeafFault>| o.map_or(LeafCheck::Ok, LeafCheck::Fault);
        match leaf.by {
            Method::Outside => of(meets(set, &leaf.b).and_then(|x| {
                // With a level cap, a box where V exceeds the cap is outside the set too.
                (!self.above_cap(x, goal)).then_some(LeafFault::NotDisjoint)
            })),
            Method::Open => LeafCheck::Ok,
            // Checked against the initial cover in `cover`.
            Method::Shard => LeafCheck::Ok,
            Method::Interval | Method::MeanValue => of(self.leaf(set, leaf, goal)),
            Method::Smt => self.smt_leaf(set, leaf, goal),
        }
    }

    /// Checks a cover named `what` of `set` against `goal`; with `full_root` its root must
    /// contain the set's square.
    pub(crate) fn cover(
        &self,
        what: &str,
        set: Set,
        cover: &Cover,
        goal: Goal,
        full_root: bool,
    ) -> CoverCheck {
        let mut out = CoverCheck {
            leaves: 0,
            open: 0,
            unchecked: vec![],
            extreme: None,
            out_of_time: 0,
            problems: vec![],
        };
        let at = Place::Cover {
            cover: what.to_string(),
        };
        let (_, outer) = set.radii();
        if full_root && !covers_square(&cover.root, outer) {
            out.problems.push(Problem::new(
                at,
                Fault::Root {
                    root: cover.root,
                    radius: outer,
                },
            ));
            return out;
        }
        // A condition's cover in a partial certificate follows the initial cover of the split
        // proof; no other cover has a part of it left to another machine.
        let sharded = self.shard.filter(|_| full_root);
        let initial = sharded.map(|s| s.depth);
        let owners = match rebuild(cover, initial) {
            Ok(o) => o,
            Err(why) => {
                out.problems.push(Problem::new(at, Fault::Splits { why }));
                return out;
            }
        };
        let results: Vec<LeafCheck> = cover
            .leaves
            .par_iter()
            .zip(&owners)
            .map(|(leaf, &(depth, owner))| match (leaf.by, sharded, owner) {
                _ if self.out_of_time() => LeafCheck::OutOfTime,
                // Left to another part: exactly an initial box that part owns.
                (Method::Shard, Some(sh), Some(i)) if depth == sh.depth && !sh.owns(i) => {
                    LeafCheck::Ok
                }
                (Method::Shard, _, _) => LeafCheck::Fault(LeafFault::ShardInWhole),
                _ => self.check_one(set, leaf, goal),
            })
            .collect();
        for (index, res) in results.into_iter().enumerate() {
            let place = || Place::Leaf {
                cover: what.to_string(),
                index,
                b: cover.leaves[index].b,
            };
            match res {
                LeafCheck::Ok => {}
                LeafCheck::Unchecked => out.unchecked.push(place()),
                LeafCheck::OutOfTime => out.out_of_time += 1,
                LeafCheck::Fault(f) => out.problems.push(Problem::new(place(), Fault::Leaf(f))),
            }
        }
        self.out_of_time
            .fetch_add(out.out_of_time, Ordering::Relaxed);
        out.leaves = cover.leaves.len();
        out.open = cover.leaves.iter().filter(|l| l.by == Method::Open).count();
        let bounds = cover
            .leaves
            .iter()
            .filter(|l| l.by.closes())
            .filter_map(|l| l.bound);
        out.extreme = match goal {
            Goal::Above(_) => bounds.reduce(f64::min),
            _ => bounds.reduce(f64::max),
        };
        out
    }

    /// max over the curvature endpoints of a lower bound of D̃ (robust, with the vehicle's
    /// disturbance) at a point, in inari's arithmetic (`pts`: with MPFR's tanh or ours).
    pub(crate) fn decrease_at(&self, p: [f64; 2], pts: Points) -> f64 {
        let x = [pt(p[0]), pt(p[1])];
        let tb = taylor_point(self.net, x, 1, pts);
        let dist = dist_sup(self.dec.dist, tb.g);
        self.dec
            .kappas
            .iter()
            .map(|&k| {
                let [phi, _, _] = curvature(x[0], SinCos::of(x[1]), k);
                let d = tb.g[0] * x[1].sin() - tb.g[1] * phi - self.dec.authority * tb.g[1].abs();
                (d + dist).inf()
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// max over curvature and wheelbase endpoints of a lower bound of (∇V·f)/v at a point,
    /// in inari's arithmetic (`pts`: with MPFR's tanh or ours).
    pub(crate) fn closed_at(&self, k: &LinearController, p: [f64; 2], pts: Points) -> f64 {
        let x = [pt(p[0]), pt(p[1])];
        let tb = taylor_point(self.net, x, 1, pts);
        let tan = self.steer(k, x).0.tan();
        let dist = dist_sup(self.dec.dist, tb.g);
        let mut best = f64::NEG_INFINITY;
        for &kappa in &self.dec.kappas {
            let [phi, _, _] = curvature(x[0], SinCos::of(x[1]), kappa);
            for l in [self.p.wheelbase.lo, self.p.wheelbase.hi] {
                let lie = tb.g[0] * x[1].sin() + tb.g[1] * (tan / pt(l) - phi);
                best = best.max((lie + dist).inf());
            }
        }
        best
    }

    /// The box of the outer-circle point r_out·(cos φ, sin φ).
    pub(crate) fn circle_box(&self, phi: f64) -> [Interval; 2] {
        let (r, f) = (pt(self.p.r_out), pt(phi));
        [r * f.cos(), r * f.sin()]
    }

    /// V at a point, enclosed in inari's arithmetic (`pts`: with MPFR's tanh or ours).
    pub(crate) fn value_at(&self, p: [f64; 2], pts: Points) -> Interval {
        self.value_near([pt(p[0]), pt(p[1])], pts)
    }

    /// V over a small box around a point (a circle point), in inari's arithmetic.
    pub(crate) fn value_near(&self, x: [Interval; 2], pts: Points) -> Interval {
        taylor_point(self.net, x, 0, pts).v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{ONE, Taylor};
    use clfcert_cert::Box2;
    use clfcert_cert::Disturbance;
    use clfcert_input::activation::Activation;
    use std::path::Path;

    /// The network over the box (to second order for the mean-value form) and, for it, at
    /// the box's centre, in inari's intervals: as `Evals` were before the leaves' statements
    /// moved to the fast intervals.
    fn evals_ref(net: &Network, x: [Interval; 2], mvf: bool) -> (Taylor, Option<CentreRef>) {
        let tb = taylor(net, x, if mvf { 2 } else { 1 });
        let centre = mvf.then(|| {
            let cp = [pt(x[0].mid()), pt(x[1].mid())];
            (cp, taylor(net, cp, 1))
        });
        (tb, centre)
    }

    type CentreRef = ([Interval; 2], Taylor);

    /// The sups as first written, in inari's intervals, with θ's sine and cosine and the
    /// law's tangent computed for every curvature: the reference the per-leaf evaluation is
    /// tested against.
    impl Checker<'_> {
        fn decrease_sup_ref(
            &self,
            x: [Interval; 2],
            mvf: bool,
            kappa: f64,
            dec: &Dec,
        ) -> (f64, Option<f64>) {
            let (tb, centre) = evals_ref(self.net, x, mvf);
            let [phi, phi_d, phi_t] = curvature(x[0], SinCos::of(x[1]), kappa);
            let (s, co) = (sin(x[1]), cos(x[1]));
            // The steering and the yaw-rate disturbance both act through |V_θ|: (T/L − w_θ)|V_θ|.
            let a = dec.dist.map_or(dec.authority, |w| dec.authority - w[1]);
            let w_d = dec.dist.map(|w| w[0]);
            let slip = w_d.map_or(ZERO, |w| w * tb.g[0].abs());
            let natural = (tb.g[0] * s - tb.g[1] * phi - a * tb.g[1].abs() + slip).sup();
            let Some((cp, tc)) = centre else {
                return (natural, None);
            };
            let [phic, _, _] = curvature(cp[0], SinCos::of(cp[1]), kappa);
            let (sc, dx) = (sin(cp[1]), [x[0] - cp[0], x[1] - cp[1]]);
            let [hdd, hdt, htt] = tb.h;
            // g = V_d sin θ − V_θ φ (+ w_d |V_d| where V_d keeps its sign) and its gradient.
            let mut gd = hdd * s - hdt * phi - tb.g[1] * phi_d;
            let mut gt = hdt * s + tb.g[0] * co - htt * phi - tb.g[1] * phi_t;
            let mut gc = tc.g[0] * sc - tc.g[1] * phic;
            // The part of w_d |V_d| not in g: its sup over the box.
            let mut rest = ZERO;
            if let Some(w) = w_d {
                let vd = tb.g[0];
                if vd.inf() > 0.0 || vd.sup() < 0.0 {
                    let sw = pt(if vd.inf() > 0.0 { 1.0 } else { -1.0 }) * w;
                    gc += sw * tc.g[0];
                    gd += sw * hdd;
                    gt += sw * hdt;
                } else {
                    let change = (hdd * dx[0] + hdt * dx[1]).mag();
                    rest = w * (pt(tc.g[0].mag()) + pt(change));
                }
            }
            let vt = tb.g[1];
            let bound = if vt.inf() > 0.0 || vt.sup() < 0.0 {
                let sa = pt(if vt.inf() > 0.0 { 1.0 } else { -1.0 }) * a;
                (gc - sa * tc.g[1] + (gd - sa * hdt) * dx[0] + (gt - sa * htt) * dx[1]).sup()
            } else {
                let g_sup = (gc + gd * dx[0] + gt * dx[1]).sup();
                let change = (hdt * dx[0] + htt * dx[1]).mag();
                let abs_lo = (pt(tc.g[1].mig()) - pt(change)).inf().max(0.0);
                if a.inf() >= 0.0 {
                    (pt(g_sup) - a * pt(abs_lo)).sup()
                } else {
                    // The disturbance outweighs the steering: −a|V_θ| grows with |V_θ|.
                    let abs_hi = (pt(tc.g[1].mag()) + pt(change)).sup();
                    (pt(g_sup) - a * span(abs_lo, abs_hi)).sup()
                }
            };
            let bound = if dec.dist.is_some() {
                (pt(bound) + rest).sup()
            } else {
                bound
            };
            (natural, Some(bound))
        }

        /// sup of (∇V·f)/v over the box for the linear law (natural, then mean-value).
        fn closed_sup_ref(
            &self,
            k: &LinearController,
            x: [Interval; 2],
            mvf: bool,
            kappa: f64,
        ) -> (f64, Option<f64>) {
            let lie = |tb: &Taylor, sin_t: Interval, tan_u: Interval, phi: Interval| {
                tb.g[0] * sin_t + tb.g[1] * (tan_u * self.inv_l - phi)
            };
            let tan_law = |x: [Interval; 2]| tan(self.steer(k, x).0);
            let (tb, centre) = evals_ref(self.net, x, mvf);
            let (sin_t, tau) = (sin(x[1]), tan_law(x));
            let [phi, phi_d, phi_t] = curvature(x[0], SinCos::of(x[1]), kappa);
            // The disturbance's share, natural over the box (0 without one).
            let dist = dist_sup(self.dec.dist, tb.g);
            let natural = (lie(&tb, sin_t, tau, phi) + dist).sup();
            let Some((cp, tc)) = centre else {
                return (natural, None);
            };
            let [phic, _, _] = curvature(cp[0], SinCos::of(cp[1]), kappa);
            let sec2 = ONE + tau.sqr();
            // The law may saturate in the box: sat′ ∈ [0, 1] (`closed_sups`).
            let sec2 = if self.steer(k, x).1 {
                span(0.0, sec2.sup())
            } else {
                sec2
            };
            let m = self.inv_l;
            let rate = tau * m - phi;
            let [hdd, hdt, htt] = tb.h;
            let hd = hdd * sin_t + hdt * rate + tb.g[1] * (sec2 * pt(k.k[0]) * m - phi_d);
            let ht = hdt * sin_t
                + tb.g[0] * cos(x[1])
                + htt * rate
                + tb.g[1] * (sec2 * pt(k.k[1]) * m - phi_t);
            let at_centre = lie(&tc, sin(cp[1]), tan_law(cp), phic);
            let bound = (at_centre + hd * (x[0] - cp[0]) + ht * (x[1] - cp[1]) + dist).sup();
            (natural, Some(bound))
        }
    }

    fn fixture(file: &str) -> (Network, Params) {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../certificates");
        let model = clfcert_input::model::load_model(&root.join(file)).expect("model");
        let p = clfcert_input::vehicle::load_vehicle(&root.join("paper_car.toml")).expect("car");
        (model.network, p)
    }

    /// The leaf's sups (decrease, closed loop; the natural and the mean-value form each; with
    /// and without a disturbance, one of them outweighing the steering; κ = 0, the
    /// vehicle's endpoints and others; tanh and ReLU) are at least the first version's in
    /// inari's intervals, and hardly more, on boxes of every width, from a point to the
    /// whole annulus, and on boxes around the origin, where V_d and V_θ change sign. (Each
    /// fast operation contains inari's result, so the fast sup is never the smaller while
    /// both take the same branches, which here depend only on the network's enclosures,
    /// the same in both.)
    #[test]
    fn sups_per_leaf_contain_the_inari_per_curvature_ones() {
        let (tanh, mut p) = fixture("paper_car_2x6.json");
        let relu = Network::new(
            (tanh.layers().iter())
                .map(|l| clfcert_input::network::Layer {
                    activation: match l.activation {
                        Activation::Tanh => Activation::Relu,
                        a => a,
                    },
                    ..l.clone()
                })
                .collect(),
        )
        .expect("the ReLU network");
        let k = LinearController { k: [-1.2, -2.5] };
        let mut s = 19_u64;
        let mut unit = || (crate::ival::lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
        let dist = |d: f64, theta: f64| Some(Disturbance { d, theta });
        let mut compared = [0usize; 2];
        for (net, dist) in [
            (&tanh, None),
            (&tanh, dist(0.01, 0.02)),
            (&tanh, dist(0.01, 2.0)),
            (&relu, None),
        ] {
            p.disturbance = dist;
            let ch = Checker::new(net, &p, None, None);
            for trial in 0..480 {
                let w = [0.0, 1e-9, 1e-4, 0.05, 0.4, 1.6][trial % 6];
                let c = if trial % 8 == 7 {
                    [0.0, 0.0]
                } else {
                    [unit() * 1.6 - 0.8, unit() * 1.6 - 0.8]
                };
                let x = c.map(|c| span(c - w / 2.0, c + w / 2.0));
                for mvf in [false, true] {
                    let ev = Evals::new(net, x, mvf);
                    let law = ch.law(&k, x, &ev);
                    for kappa in [0.0, 0.25, -0.25, 1.3, -0.7] {
                        let mut close = |new: (f64, Option<f64>), old: (f64, Option<f64>)| {
                            let parts = [(new.0, Some(old.0)), (new.1.unwrap_or(0.0), old.1)];
                            assert_eq!(new.1.is_some(), old.1.is_some());
                            for (new, old) in parts {
                                let Some(old) = old else { continue };
                                let slack = 1e-12 * (1.0 + old.abs());
                                assert!(
                                    old <= new && new <= old + slack,
                                    "{x:?} {kappa} {mvf}: {new} against {old}"
                                );
                                compared[usize::from(old.is_finite())] += 1;
                            }
                        };
                        let dec = ch.decrease_sups(x, &ev, kappa, &ch.dec);
                        close(dec, ch.decrease_sup_ref(x, mvf, kappa, &ch.dec));
                        let closed = ch.closed_sups(&k, x, &ev, &law, kappa);
                        close(closed, ch.closed_sup_ref(&k, x, mvf, kappa));
                    }
                }
            }
        }
        assert!(compared[1] > 30_000, "{compared:?} (infinite, finite) sups");
    }

    /// The curvature term and the steering law are their formulas, which the comparisons
    /// with inari's forms above cannot show (both call them): at points, the enclosures of
    /// κ cos θ/(1 − dκ), κ² cos θ/(1 − dκ)², −κ sin θ/(1 − dκ) and clip(k·x) hold the
    /// values written out in binary64 (to within their roundings), and at a limit the law
    /// is flagged as saturating.
    #[test]
    fn the_curvature_term_and_the_law_are_their_formulas() {
        let (net, p) = fixture("paper_car_2x6.json");
        let ch = Checker::new(&net, &p, None, None);
        let near = |got: Interval, want: f64, what: &str| {
            let slack = 1e-14 * (1.0 + want.abs());
            let ok = got.inf() - slack <= want && want <= got.sup() + slack;
            assert!(ok && got.wid() <= slack, "{what}: {got:?} against {want}");
        };
        let k = LinearController { k: [-1.2, -2.5] };
        for d in [-0.7, -0.2, 0.0, 0.15, 0.6] {
            for t in [-1.2, -0.3, 0.0, 0.4, 1.1] {
                let x = [pt(d), pt(t)];
                for kappa in [-1.1, -0.25, 0.0, 0.5, 1.2] {
                    let [v, vd, vt] = curvature(x[0], SinCos::of(x[1]), kappa);
                    let den = 1.0 - d * kappa;
                    near(v, kappa * t.cos() / den, "phi");
                    near(vd, kappa * kappa * t.cos() / (den * den), "phi_d");
                    near(vt, -kappa * t.sin() / den, "phi_theta");
                    let fast = curvature(Iv::of(x[0]), SinCos::of(x[1]).fast(), kappa);
                    for (f, i) in fast.iter().zip([v, vd, vt]) {
                        assert!(i.subset(f.to_inari()), "{f:?} ⊉ {i:?}");
                    }
                }
                let (u, saturates) = ch.steer(&k, x);
                let raw = k.k[0] * d + k.k[1] * t;
                let m = p.max_steer;
                assert_eq!(saturates, raw.abs() > m, "{raw}");
                if saturates {
                    // Past the limit at a point: the whole range, which holds the limit.
                    assert!(u.contains(raw.clamp(-m, m)), "{u:?} against {raw}");
                } else {
                    near(u, raw, "k.x");
                }
            }
        }
    }

    /// V's mean-value enclosure over a box contains the one first written in inari's
    /// intervals, and is hardly wider, from a point to the whole annulus.
    #[test]
    fn values_contain_the_inari_ones() {
        let (net, p) = fixture("paper_car_2x16x16.json");
        let ch = Checker::new(&net, &p, None, None);
        let mut s = 29_u64;
        let mut unit = || (crate::ival::lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
        for trial in 0..600 {
            let w = [0.0, 1e-9, 1e-4, 0.05, 0.4, 1.6][trial % 6];
            let c = [unit() * 1.6 - 0.8, unit() * 1.6 - 0.8];
            let x = c.map(|c| span(c - w / 2.0, c + w / 2.0));
            let (tb, centre) = evals_ref(&net, x, true);
            let (cp, _) = centre.expect("mean-value data");
            let vc = taylor(&net, cp, 0).v;
            let old = (vc + tb.g[0] * (x[0] - cp[0]) + tb.g[1] * (x[1] - cp[1])).intersection(tb.v);
            let new = ch.value(x, true);
            assert!(old.subset(new), "{x:?}: {new:?} does not contain {old:?}");
            let slack = 1e-12 * (1.0 + old.mag());
            assert!(
                new.wid() <= old.wid() + slack,
                "{x:?}: {new:?} against {old:?}"
            );
        }
    }

    /// Regression (a review, 2026-12-25): the closed loop's mean-value form took the law's
    /// derivative as sec²(k·x)·k over the whole box, though where the law saturates it is
    /// 0. A leaf's box reaches past A, so this mattered even where the law is proved
    /// unsaturated on A (the paper's 2-6-1 comes within 7.9e-4 rad of the limit there, and
    /// its certificate's controller_decrease leaves relied on it). With a steering limit of
    /// 0.5 rad the old form gave a bound of −0.45210 on the box [0.575, 0.6] × [0.25,
    /// 0.275], where a point has −0.45205 (a lower bound). Now no sampled point of a leaf
    /// box in A, on a grid of boxes where the law saturates, has a value above the
    /// mean-value bound.
    #[test]
    fn regression_the_closed_loop_mean_value_form_holds_where_the_law_saturates() {
        let (net, mut p) = fixture("paper_car_2x6.json");
        let k = LinearController {
            k: [-0.46342550808366456, -0.8643718296949797],
        };
        let (mut saturating, mut points) = (0, 0);
        for max_steer in [p.max_steer, 0.5] {
            p.max_steer = max_steer;
            let ch = Checker::new(&net, &p, None, None);
            let set = Set::Annulus(p.r_in, p.r_out);
            for w in [0.025, 0.05, 0.1] {
                let n = (1.6 / w) as usize;
                let at = |i: usize| -0.8 + w * i as f64;
                let range = |i: usize| clfcert_cert::Range {
                    lo: at(i),
                    hi: at(i + 1),
                };
                for (a, b) in (0..n * n).map(|j| (j / n, j % n)) {
                    let b = Box2 {
                        d: range(a),
                        t: range(b),
                    };
                    let Some(x) = meets(set, &b) else { continue };
                    let ev = Evals::new(&net, x, true);
                    let law = ch.law(&k, x, &ev);
                    if !law.saturates {
                        continue;
                    }
                    saturating += 1;
                    let (_, bound) = ch.closed_sups(&k, x, &ev, &law, 0.0);
                    let bound = bound.expect("the mean-value form");
                    let m = 8;
                    for (u, v) in (0..(m + 1) * (m + 1)).map(|j| (j / (m + 1), j % (m + 1))) {
                        let along = |x: Interval, i: usize| {
                            x.inf() + (x.sup() - x.inf()) * i as f64 / m as f64
                        };
                        let q = [along(x[0], u), along(x[1], v)];
                        if crate::sets::holds_point(set, q) {
                            let value = ch.closed_at(&k, q, Points::Fast);
                            assert!(value <= bound, "{x:?} at {q:?}: {value} above {bound}");
                            points += 1;
                        }
                    }
                }
            }
        }
        assert!(
            saturating > 200,
            "{saturating} boxes where the law may saturate"
        );
        assert!(points > 10_000, "{points} points");
    }

    /// Evaluations from the memo (on a miss and on a hit) give every leaf sup bit for bit as
    /// a fresh evaluation does, on boxes of every width and for both forms.
    #[test]
    fn memo_evaluations_give_the_fresh_sups_bit_for_bit() {
        let (net, p) = fixture("paper_car_2x16x16.json");
        let k = LinearController { k: [-0.57, -0.8] };
        let ch = Checker::new(&net, &p, None, None);
        let mut s = 23_u64;
        let mut unit = || (crate::ival::lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
        let sups = |ev: &Evals, x: [Interval; 2]| {
            let law = ch.law(&k, x, ev);
            let d = ch.decrease_sup(x, ev, 0.25, &ch.dec);
            [d, ch.closed_sup(&k, x, ev, &law, -0.25)].map(f64::to_bits)
        };
        // Random boxes, and the boxes of 4×4, 8×8 and 16×16 grids, which share ends.
        let mut boxes = Vec::new();
        for trial in 0..300 {
            let w = [1e-6, 0.01, 0.1, 0.4][trial % 4];
            let c = [unit() * 1.6 - 0.8, unit() * 1.6 - 0.8];
            boxes.push([
                span(c[0] - w / 2.0, c[0] + w / 2.0),
                span(c[1] - w / 2.0, c[1] + w / 2.0),
            ]);
        }
        for n in [4, 8, 16] {
            let at = |i: usize| -0.8 + 1.6 * i as f64 / n as f64;
            let r = |i: usize| span(at(i), at(i + 1));
            boxes.extend((0..n * n).map(|j| [r(j / n), r(j % n)]));
        }
        for &x in &boxes {
            for mvf in [false, true] {
                let fresh = sups(&Evals::new(&net, x, mvf), x);
                for _ in 0..2 {
                    assert_eq!(sups(&ch.memo.evals(&net, x, mvf), x), fresh, "{x:?} {mvf}");
                }
            }
        }
        assert_eq!(ch.memo.len(), 2 * boxes.len());
    }
}
