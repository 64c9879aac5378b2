//! The largest certified disturbance along a direction (docs/math.md, "Disturbance").
//!
//! For the direction (a0, b0) and a scale λ ≥ 0 the robust decrease is
//! D̃ + λ(a0|V_d| + b0|V_θ|)/v_lo < 0, non-decreasing in λ at every state: proved at λ, it holds
//! at every smaller scale, so a certified bisection over λ gives the proved end. The other
//! end is a state x* found by dense sampling where λ(x) = −D̃(x)/((a0|V_d| + b0|V_θ|)/v_lo) is
//! least, and the robust decrease at λ(x*) (rounded up) fails at x* in interval arithmetic:
//! every λ at or above it is refuted there.
//!
//! The ultimate bound under the vehicle's disturbance: the least level c (< β*) such that the
//! robust decrease holds on the inner disc ∩ {V ≥ c}. With decrease on A it then holds on
//! D_out ∩ {V ≥ c}, so from S_{c'} (c ≤ c' < β*) V falls below every level above c and S_c
//! is invariant: the state converges into S_c, not to 0. Its attained end is V at a state of
//! the inner disc where the robust decrease fails (re-checked with intervals).

use super::{Analyzer, ok, proof};
use crate::analyze::Figure;
use crate::analyze::bisect::{bisect_relative, gallop, gallop_relative, refuted_above};
use crate::bnb::{self, Search, Silent};
use crate::conditions::Ws;
use crate::conditions::decrease::DecreaseJudge;
use crate::sampling::Objective;
use clfcert_cert::{Disturbance, FigureClaim, Shape, Sound};
use clfcert_core::activation::Order;
use clfcert_core::arith::F64;
use clfcert_core::dynamics::{Frenet, decrease_tilde};
use clfcert_core::float;
use clfcert_core::network::{Evaluate, Jet};
use clfcert_core::region::ShapeOps;
use serde::{Deserialize, Serialize};

/// The margin on one region: the disturbance λ·(a0, b0) is withstood for every λ up to
/// `fraction[0]` (proved) and not at `fraction[1]` (refuted at `counterexample`, or only
/// not proved when that is `None`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Margin {
    pub fraction: [f64; 2],
    /// λ·a0 at both ends, m/s of lateral slip.
    pub d_m_s: [f64; 2],
    /// λ·b0 at both ends, rad/s and deg/s of yaw-rate error.
    pub theta_rad_s: [f64; 2],
    pub theta_deg_s: [f64; 2],
    /// The state where the robust decrease fails at the upper end (re-checked with intervals).
    pub counterexample: Option<[f64; 2]>,
}

impl Margin {
    fn new(dir: Disturbance, fraction: [f64; 2], counterexample: Option<[f64; 2]>) -> Margin {
        let th = [dir.theta * fraction[0], dir.theta * fraction[1]];
        Margin {
            fraction,
            d_m_s: [dir.d * fraction[0], dir.d * fraction[1]],
            theta_rad_s: th,
            theta_deg_s: [th[0].to_degrees(), th[1].to_degrees()],
            counterexample,
        }
    }
}

impl Analyzer<'_> {
    /// The ultimate bound c_u ∈ [attained, proved] under the vehicle's disturbance, with
    /// β_in's certified upper end `bi` (the search starts just above it, where the statement
    /// holds vacuously); records `ultimate.level`. `None` without a disturbance.
    pub fn ultimate(&mut self, bi: f64) -> Option<Figure> {
        self.setup.dist?;
        let disc = Shape::Disc {
            r: self.setup.params.r_in,
        };
        let (att, witness) = self.failing_level(disc);
        let top = bi.next_up();
        let tol = self.tol(top);
        let br = gallop(att, top, tol, |c| self.floor_proof(disc, c));
        let (c, search) = br.proved?;
        let claim = FigureClaim::Decrease {
            tan_steer: None,
            kappas: self.setup.kappas.clone(),
            below: 0.0,
            cap: None,
            disturbance: None,
            set: Some(disc),
            floor: Some(c),
        };
        let value = [att.min(c), c];
        self.record(
            "ultimate.level",
            value,
            Sound::Upper,
            vec![proof(claim, &search)],
        );
        Some(Figure {
            value,
            sound: Sound::Upper,
            witness,
        })
    }

    fn floor_proof(&mut self, disc: Shape, floor: f64) -> Option<Search> {
        self.proofs += 1;
        let j = DecreaseJudge {
            shape: disc,
            floor: Some(floor),
            jets: Some(&self.jets),
            ..DecreaseJudge::new(self.setup)
        };
        ok(bnb::search(&j, disc.root(), &self.budget, &Silent))
    }

    /// The largest V at a sampled state of `disc` where the robust decrease fails, confirmed
    /// with intervals (its lower end), and the state; (0, None) when none is found.
    fn failing_level(&self, disc: Shape) -> (f64, Option<[f64; 2]>) {
        let s = self.setup;
        let auth = s.tan_max.inf() / s.params.wheelbase.hi;
        let w = s.dist.map(|w| [w[0].sup(), w[1].sup()]);
        let net = &s.net;
        let f = |x: [f64; 2], j: &Jet<f64>| {
            let fx = Frenet::new(&mut F64, &x[0], &x[1]);
            let d = s
                .kappas
                .iter()
                .map(|&k| decrease_tilde(&mut F64, &j.g, &fx, k, &auth, w.as_ref()))
                .fold(f64::NEG_INFINITY, f64::max);
            if d >= 0.0 { j.v } else { f64::NEG_INFINITY }
        };
        let (p, _) = self.maximize(&disc, 64, &Objective::of_gradient(&f));
        let mut ws = Ws::new(net);
        let j = DecreaseJudge {
            shape: disc,
            ..DecreaseJudge::new(s)
        };
        if j.counterexample_at(p, &mut ws).is_none() {
            return (0.0, None);
        }
        (self.value_at(p)[0].max(0.0), Some(p))
    }

    /// The default direction: (v_lo, v_lo·tan(u_max)/L_max), the car's own lateral speed and
    /// yaw-rate authority, so λ reads as a fraction of them.
    pub fn default_direction(&self) -> Disturbance {
        let p = &self.setup.params;
        Disturbance {
            d: p.speed.lo,
            theta: p.speed.lo * float::tan(p.max_steer) / p.wheelbase.hi,
        }
    }

    /// The margin along `dir` on A (`cap = None`, region name "A") or on S_c ∩ A ("roa"),
    /// trying the `hints` as refuting states besides the sampled one; records the figures `disturbance.{region}.d` (with the proof) and `.theta`.
    pub fn disturbance_margin(
        &mut self,
        region: &str,
        cap: Option<f64>,
        dir: Disturbance,
        hints: &[[f64; 2]],
    ) -> Option<Margin> {
        let refuted = self.refuting_scale(cap, dir, hints);
        let top = refuted.map_or(4.0, |(l, _)| l);
        let rel = self.opts.tol;
        let prove = |a: &mut Self, l: f64| a.margin_proof(cap, dir.scaled(l));
        let br = match refuted {
            Some((r, _)) => gallop_relative(r, rel, |l| prove(self, l)),
            None => bisect_relative(top, rel, |l| prove(self, l)),
        };
        let (l, search) = br.proved?;
        let upper = match refuted {
            Some((r, _)) if br.unproved >= r => r,
            _ => br.unproved,
        };
        let cex = refuted.filter(|(r, _)| *r == upper).map(|(_, x)| x);
        let claim = FigureClaim::Decrease {
            tan_steer: None,
            kappas: self.setup.kappas.clone(),
            below: 0.0,
            cap,
            disturbance: Some(dir.scaled(l)),
            set: None,
            floor: None,
        };
        let sound = Sound::Lower;
        let d_end = [dir.d * l, dir.d * upper];
        let t_end = [dir.theta * l, dir.theta * upper];
        let name = format!("disturbance.{region}");
        self.record(
            &format!("{name}.d"),
            d_end,
            sound,
            vec![proof(claim, &search)],
        );
        self.record(&format!("{name}.theta"), t_end, sound, vec![]);
        Some(Margin::new(dir, [l, upper], cex))
    }

    fn margin_proof(&mut self, cap: Option<f64>, w: Disturbance) -> Option<Search> {
        let k = self.setup.kappas.clone();
        self.decrease_proof(None, k, 0.0, cap, Some(w))
    }

    /// The least scale refuted at a state, with that state: among the best sampled state and
    /// the `hints` (states refuting on a larger set), λ(x) rounded up until the interval check
    /// at x confirms D̃_robust ≥ 0 there.
    fn refuting_scale(
        &self,
        cap: Option<f64>,
        dir: Disturbance,
        hints: &[[f64; 2]],
    ) -> Option<(f64, [f64; 2])> {
        let s = self.setup;
        let v_lo = s.params.speed.lo;
        let c = [dir.d / v_lo, dir.theta / v_lo];
        let auth = s.tan_max.inf() / s.params.wheelbase.hi;
        let net = &s.net;
        // −λ(x), to be maximised; a state failing without disturbance has λ = 0.
        let f = |x: [f64; 2], j: &Jet<f64>| {
            if cap.is_some_and(|cap| j.v > cap) {
                return f64::NEG_INFINITY;
            }
            let fx = Frenet::new(&mut F64, &x[0], &x[1]);
            let d = s
                .kappas
                .iter()
                .map(|&k| decrease_tilde(&mut F64, &j.g, &fx, k, &auth, None))
                .fold(f64::NEG_INFINITY, f64::max);
            let per = c[0] * j.g[0].abs() + c[1] * j.g[1].abs();
            if d >= 0.0 { 0.0 } else { d / per }
        };
        let (p, _) = self.maximize(&s.region, 64, &Objective::of_gradient(&f));
        let mut ws = clfcert_core::network::Workspace::new(net, 0.0);
        let mut iws = Ws::new(net);
        let mut best: Option<(f64, [f64; 2])> = None;
        for x in std::iter::once(p).chain(hints.iter().copied()) {
            let neg = f(x, &net.eval(&mut F64, x, Order::Gradient, &mut ws));
            if !(neg.is_finite() && neg <= 0.0) {
                continue;
            }
            if let Some(l) = self.confirm(cap, dir, x, -neg, &mut iws) {
                if best.is_none_or(|(b, _)| l < b) {
                    best = Some((l, x));
                }
            }
        }
        best
    }

    /// The least scale just above `lambda` at which the interval check at `x` refutes the
    /// robust decrease (a few steps up from the float estimate), if one is found.
    fn confirm(
        &self,
        cap: Option<f64>,
        dir: Disturbance,
        x: [f64; 2],
        lambda: f64,
        ws: &mut Ws,
    ) -> Option<f64> {
        let kappas = &self.setup.kappas;
        refuted_above(lambda, f64::INFINITY, |l| {
            let j = self.decrease_judge(None, kappas.clone(), 0.0, cap, Some(dir.scaled(l)));
            j.counterexample_at(x, ws).is_some()
        })
    }
}
