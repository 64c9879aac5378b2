//! The direct curvature limit: the largest k with D̃ < 0 on the region for κ = ±k
//! (docs/math.md, "Curvature limits").
//!
//! The proved end comes from a gallop down from a refuted end: a state x* where the critical
//! curvature κ*(x) is least, found by dense sampling, with κ*(x*) rounded up until the
//! interval check at x* confirms D̃ ≥ 0 there for κ = +k or −k. Without one (κ* reaches
//! 1/d_max, where the curvature term stops being defined), the bisection from κ = 0 up.

use super::{Analyzer, proof};
use crate::analyze::bisect::{bisect_relative, gallop_relative, refuted_above};
use crate::conditions::Ws;
use crate::sampling::Objective;
use clfcert_cert::{FigureClaim, Sound};
use clfcert_core::arith::F64;
use clfcert_core::dynamics::{Frenet, decrease_tilde};
use clfcert_core::network::Jet;

/// κ = ±k as the judges take it (a single 0 when k = 0).
fn kappas(k: f64) -> Vec<f64> {
    if k == 0.0 { vec![0.0] } else { vec![-k, k] }
}

impl Analyzer<'_> {
    /// The direct curvature limit: [largest k proved, a k refuted at a state or not proved],
    /// to the relative tolerance. The same statement always gets the same bracket (the search
    /// depends on nothing else), so a mission's limit is reproduced by `analyze --level`.
    /// `region` names the figure: `curvature.direct.{region}`.
    pub fn direct_limit(&mut self, region: &str, cap: Option<f64>, d_max: f64) -> Option<[f64; 2]> {
        let kmax = (1.0 / d_max) * (1.0 - 1e-9);
        let rel = self.opts.tol;
        let refuted = self.refuting_curvature(cap, kmax);
        let prove = |a: &mut Self, k: f64| a.decrease_proof(None, kappas(k), 0.0, cap, None);
        let br = match refuted {
            Some(k_ref) => gallop_relative(k_ref, rel, |k| prove(self, k)),
            None => bisect_relative(kmax, rel, |k| prove(self, k)),
        };
        let (k, search) = br.proved?;
        let claim = FigureClaim::Decrease {
            tan_steer: None,
            kappas: kappas(k),
            below: 0.0,
            cap,
            disturbance: None,
            set: None,
            floor: None,
        };
        self.record(
            &format!("curvature.direct.{region}"),
            [k, br.unproved],
            Sound::Lower,
            vec![proof(claim, &search)],
        );
        Some([k, br.unproved])
    }

    /// The least curvature refuted at a state of the region (∩ {V ≤ cap}), below `kmax`.
    ///
    /// With a = −D̃(x, 0) and b = V_θ cos θ, D̃(x, κ) = −a − bκ/(1 − dκ); for 1 − |d|k > 0 both
    /// D̃(x, k) < 0 and D̃(x, −k) < 0 hold iff k·|b − a·d| < a, so the critical curvature is
    /// κ*(x) = a/|b − a·d| (0 where a ≤ 0). The float search minimises it; the interval check
    /// decides.
    fn refuting_curvature(&self, cap: Option<f64>, kmax: f64) -> Option<f64> {
        let s = self.setup;
        let auth = s.authority.inf();
        let dist = s.dist.map(|w| [w[0].sup(), w[1].sup()]);
        let f = |x: [f64; 2], j: &Jet<f64>| {
            if cap.is_some_and(|c| j.v > c) {
                return f64::NEG_INFINITY;
            }
            let fx = Frenet::new(&mut F64, &x[0], &x[1]);
            let a = -decrease_tilde(&mut F64, &j.g, &fx, 0.0, &auth, dist.as_ref());
            if !(a > 0.0) {
                return 0.0;
            }
            let den = (j.g[1] * fx.cos_t - a * x[0]).abs();
            -(a / den).min(kmax)
        };
        let (p, neg) = self.maximize(&s.region, 48, &Objective::of_gradient(&f));
        if !(neg.is_finite() && -neg < kmax) {
            return None;
        }
        self.confirm_curvature(cap, p, -neg, kmax)
    }

    /// The least k just above `k0` (and below `kmax`) at which the interval check at `x`
    /// refutes D̃ < 0 for κ = ±k, if a few steps up from the float estimate find one.
    fn confirm_curvature(&self, cap: Option<f64>, x: [f64; 2], k0: f64, kmax: f64) -> Option<f64> {
        let mut ws = Ws::new(&self.setup.net);
        refuted_above(k0, kmax, |k| {
            let j = self.decrease_judge(None, kappas(k), 0.0, cap, None);
            j.counterexample_at(x, &mut ws).is_some()
        })
    }
}
