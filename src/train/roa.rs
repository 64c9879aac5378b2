//! The ROA objective with a target extent (`train --objective roa --target-extent X`):
//! train for the largest *certified* region of attraction, judged by the prover.
//!
//! Three pieces (docs/train.md, "Training for the region of attraction"):
//! - the shaping target is a nearly round quadratic q(x) = d² + 2ε·s·dθ + θ² (s the sign of
//!   the LQR's cross term, ε = [`ROUNDNESS`]) instead of the LQR's xᵀPx. Its sublevel set at
//!   min_{‖x‖ = r_out} q is an ellipse of axis ratio √((1 − ε)/(1 + ε)) that reaches
//!   r_out/√(1 + ε) in d, where the LQR's elongated ellipse reaches about half of r_out; and
//!   q is itself a CLF of the kinematic model on A: with a = ∂q/∂θ / 2 = ε·s·d + θ, the
//!   steering can make 2a·θ' as negative as −2|a|·v·tan(u_max)/L, which dominates the drift
//!   term 2(d + ε·s·θ)·v·sin θ except on the ridge a = 0, where that drift term is
//!   −2(1 − ε²)·v·d·sin(ε·d) < 0 for d ≠ 0 (s = +1 for this model);
//! - a fill term ([`super::loss`]) pushes V below (1 − μ_f)·β* on the circle of radius
//!   `target + 0.02` (at most 0.99 r_out), so that S_{β*} contains it;
//! - the stopping rule: a round whose network is certified is analysed like `analyze` does
//!   (β_in, β*, then the inner d-extent of S_c, c just below the certified β*: points proved
//!   inside S_c); training stops when both sides reach the target, else it goes on with a
//!   doubled fill weight, keeping the best certified network so far.

use crate::analyze::{Analyzer, Options as AnalyzeOptions};
use crate::conditions::Setup;
use crate::simulate::Rng;
use clfcert_cert::{LinearController, Params};
use clfcert_core::float;
use clfcert_input::network::Network;
use std::time::Instant;

/// ε of the round shaping quadratic: larger gives more decrease margin on the ridge, less
/// reach (r_out/√(1 + ε) in d).
pub const ROUNDNESS: f64 = 0.1;

/// The fill weight of the first round.
pub const FILL_WEIGHT: f64 = 1.0;

/// The fill weight never grows past this.
const FILL_MAX: f64 = 64.0;

/// The round shaping quadratic's matrix for an LQR matrix `lqr_p` (whose cross term's sign
/// it keeps), unscaled.
pub fn round_quadratic(lqr_p: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let s = if lqr_p[0][1] < 0.0 { -1.0 } else { 1.0 };
    [[1.0, ROUNDNESS * s], [ROUNDNESS * s, 1.0]]
}

/// The radius of the fill circle for a target d-extent.
pub fn fill_radius(target: f64, r_out: f64) -> f64 {
    (target + 0.02).min(0.99 * r_out)
}

/// `n` points on the circle of radius `rho`, at random angles.
pub fn fill_circle(rng: &mut Rng, rho: f64, n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|_| {
            let a = std::f64::consts::TAU * rng.uniform();
            [rho * float::cos(a), rho * float::sin(a)]
        })
        .collect()
}

/// The next round's fill weight after a certified round that fell short.
pub fn grow(fill: f64) -> f64 {
    (2.0 * fill).min(FILL_MAX)
}

/// The certified reach of the maximal ROA of `net` in d, `[negative side, positive side]`
/// as distances (both ≥ 0): points proved inside S_c with c just below the certified lower
/// end of β*. `None` when β_in < β* is not proved within the deadline. Decrease must have
/// been certified by the caller.
pub fn certified_reach(
    net: &Network,
    p: &Params,
    k: Option<LinearController>,
    deadline: Instant,
) -> Option<[f64; 2]> {
    let setup = Setup::new(net.clone(), p.clone(), k);
    let mut opts = AnalyzeOptions::default();
    opts.budget.deadline = Some(deadline);
    let mut a = Analyzer::new(&setup, &opts);
    let bi = a.beta_in()?;
    let bs = a.beta_star()?;
    if bi.value[1] >= bs.value[0] {
        return None;
    }
    let c = bs.value[0].next_down();
    let (d, _) = a.extents("roa", c, c);
    Some([(-d.inner[0]).max(0.0), d.inner[1].max(0.0)])
}

/// The smaller side of a reach.
pub fn worse_side(reach: [f64; 2]) -> f64 {
    reach[0].min(reach[1])
}

/// Keeps the certified round whose reach has the larger smaller side: replaces `best` by
/// `(reach, make())` when `reach` is strictly better (the earlier round wins a tie).
pub fn keep_better<T>(best: &mut Option<([f64; 2], T)>, reach: [f64; 2], make: impl FnOnce() -> T) {
    if best
        .as_ref()
        .is_none_or(|b| worse_side(reach) > worse_side(b.0))
    {
        *best = Some((reach, make()));
    }
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // libm is the reference here
mod tests {
    use super::*;

    #[test]
    fn the_round_quadratic_keeps_the_lqr_sign_and_is_positive_definite() {
        for (p01, s) in [(0.7, 1.0), (-0.7, -1.0), (0.0, 1.0)] {
            let q = round_quadratic([[2.0, p01], [p01, 1.5]]);
            assert_eq!(q[0][1], ROUNDNESS * s);
            assert!(q[0][0] * q[1][1] - q[0][1] * q[1][0] > 0.0);
        }
        assert_eq!(fill_radius(0.72, 0.8), 0.74);
        assert_eq!(fill_radius(0.79, 0.8), 0.99 * 0.8);
        assert_eq!(grow(1.0), 2.0);
        assert_eq!(grow(60.0), FILL_MAX);
        assert_eq!(worse_side([0.75, 0.73]), 0.73);
    }

    #[test]
    fn the_best_certified_round_is_kept() {
        let mut best = None;
        for (round, reach) in [
            [0.70, 0.60],
            [0.50, 0.90],
            [0.65, 0.66],
            [0.66, 0.65],
            [0.2, 0.3],
        ]
        .into_iter()
        .enumerate()
        {
            keep_better(&mut best, reach, || round);
        }
        // Round 2 ([0.65, 0.66]): its smaller side 0.65 beats 0.60 and 0.50; round 3 ties.
        assert_eq!(best, Some(([0.65, 0.66], 2)));
    }

    /// The claim of the module doc: q is a CLF of the kinematic model on the paper's annulus
    /// (κ = 0), checked on a dense float grid (a sanity check of the design, not a proof;
    /// the prover judges every trained network).
    #[test]
    fn the_round_quadratic_decreases_on_the_annulus() {
        let q = round_quadratic([[1.0, 0.5], [0.5, 1.0]]);
        let authority = 1.0 / 0.3; // tan(π/4)/L
        let n = 400;
        let mut worst = f64::NEG_INFINITY;
        for i in 0..=n {
            for j in 0..=n {
                let x = [
                    0.8 * (2.0 * i as f64 / n as f64 - 1.0),
                    0.8 * (2.0 * j as f64 / n as f64 - 1.0),
                ];
                let r = x[0].hypot(x[1]);
                if !(0.2..=0.8).contains(&r) {
                    continue;
                }
                let g = [
                    2.0 * (q[0][0] * x[0] + q[0][1] * x[1]),
                    2.0 * (q[1][0] * x[0] + q[1][1] * x[1]),
                ];
                let d = super::super::loss::dtilde(g, x, 0.0, authority).0;
                worst = worst.max(d);
            }
        }
        assert!(worst < 0.0, "max D = {worst}");
    }
}
