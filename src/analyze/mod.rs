//! `clfcert analyze`: the certified figures of docs/math.md — u_req, the curvature limits, the
//! level sets β* and β_in, the maximal region of attraction, the invariant set from a start
//! state and the deviations they guarantee, the convergence time and the steady state.
//!
//! Every figure is an enclosure [lo, hi] whose *sound* side is certified by a proof (a cover
//! closed by the prover's judges, found by certified bisection: [`bisect`]) and whose other
//! side is attained at an actual point (re-evaluated with intervals), so the user sees how
//! tight it is. Which side is sound is stated with each figure (`Figure::sound`).

#![deny(clippy::disallowed_methods)]
// libm refused: clfcert_core::float (docs/determinism.md)

// Checks are written `!(x < y)` on purpose: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bisect;
pub mod limits;
pub mod plot;
mod sets;

use crate::bnb::{Budget, Silent};
use crate::certify::{Options as CertifyOptions, certify};
use crate::conditions::Setup;
use crate::interval::iv;
use clfcert_cert::verdict::Verdict;
use clfcert_cert::{Claim, ConditionKind, Disturbance, Sound};
use serde::{Deserialize, Serialize};
use std::time::Instant;

pub use sets::{Analyzer, Margin, Paving};

/// What to compute.
#[derive(Clone, Debug)]
pub struct Options {
    /// A start state (d_e, θ_e).
    pub start: Option<[f64; 2]>,
    /// The sampling period for the sampled-time steady state, s.
    pub dt: f64,
    /// Relative tolerance of the bisections.
    pub tol: f64,
    /// Compute the direct curvature limits (the slowest figure).
    pub direct: bool,
    /// A level C in [β_in, β*): the extents of S_C and the direct curvature limit on
    /// S_C ∩ A (what a mission with funnel level c_m = C uses; `analyze --level`).
    pub level: Option<f64>,
    pub budget: Budget,
    /// The claim of the base run (its conditions are proved and go into the certificate);
    /// the figures need decrease and roa, which every named claim includes.
    pub claim: Claim,
    /// Compute the disturbance margin, along this direction (a0 m/s, b0 rad/s; `None`: the
    /// default, the car's own lateral speed and yaw-rate authority).
    pub disturbance: bool,
    pub disturbance_direction: Option<Disturbance>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            claim: Claim::Invariance,
            start: None,
            dt: 150e-6,
            tol: 1e-3,
            direct: true,
            level: None,
            disturbance: true,
            disturbance_direction: None,
            budget: Budget {
                max_boxes: 2_000_000,
                min_width: 1e-6,
                deadline: None,
                ..Budget::default()
            },
        }
    }
}

/// A certified figure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    pub value: [f64; 2],
    pub sound: Sound,
    /// The point attaining the other end, when there is one.
    pub witness: Option<[f64; 2]>,
}

/// The range of a coordinate over a set: `outer` contains it (sound), `inner` is attained by
/// points of the set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Extent {
    pub outer: [f64; 2],
    pub inner: [f64; 2],
}

/// u_req (sign-aware) on a region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UReq {
    /// tan(u_req) at the largest wheelbase (sound: upper).
    pub tan: Figure,
    /// u_req in radians and degrees, and tan(u_req)/L as the paper prints it.
    pub rad: [f64; 2],
    pub deg: [f64; 2],
    pub tan_over_l: [f64; 2],
}

/// The paper's Eq. (4) (absolute value): unbounded for every useful certified CLF.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum PaperUReq {
    /// V_θ changes sign on the segment d = `d`, θ ∈ `theta` inside A, where V_d sin θ is
    /// bounded away from 0: the ratio |V_d sin θ / V_θ| is unbounded near the zero.
    Unbounded {
        d: f64,
        theta: [f64; 2],
        note: String,
    },
    /// No such segment was found (the sign-aware figure still holds).
    Undetermined { note: String },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UReqs {
    /// On A.
    pub sign_aware: Option<UReq>,
    /// On S_c ∩ A (the region of attraction).
    pub sign_aware_roa: Option<UReq>,
    pub paper: PaperUReq,
}

/// A figure on the two regions of docs/math.md.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerRegion<T> {
    #[serde(rename = "A")]
    pub a: Option<T>,
    /// S_c ∩ A, with d_max from the certified ROA extent.
    pub roa: Option<T>,
}

/// The curvature limits (strict: |κ| < limit, 1/m; sound: the lower end).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurvatureLimits {
    /// Prop. 1 as printed, gap / (L + d_max).
    pub paper: PerRegion<[f64; 2]>,
    /// The exact consequence, gap / (L + gap·d_max).
    pub exact: PerRegion<[f64; 2]>,
    /// The largest k with D(x, κ) < 0 proved for all x in the region and κ ∈ [−k, k]:
    /// [proved, not proved] (bisection to `tolerance`).
    pub direct: PerRegion<[f64; 2]>,
    pub gap: PerRegion<[f64; 2]>,
    pub d_max: PerRegion<f64>,
    pub tolerance: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Roa {
    /// The level: just below the certified lower bound of β*.
    pub c: f64,
    pub d: Extent,
    pub theta: Extent,
    pub paving: Paving,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FromStart {
    pub state: [f64; 2],
    /// V(x0) enclosed.
    pub c0: [f64; 2],
    /// ‖x0‖ ≤ r_out and V(x0) < β* proved.
    pub inside: bool,
    /// The level max(c0, β_in): [attained lower, certified upper].
    pub level: [f64; 2],
    pub deviation: Option<Extent>,
    pub theta: Option<Extent>,
}

/// The largest certified disturbance along a direction (docs/math.md, "Disturbance").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DisturbanceMargins {
    /// (a0 m/s, b0 rad/s): the disturbance at fraction 1.
    pub direction: Disturbance,
    /// The default direction (v_lo, v_lo·tan(u_max)/L_max): fractions of the car's own
    /// lateral speed and yaw-rate authority.
    pub default_direction: bool,
    /// On A, and on S_c ∩ A (the region of attraction at its level c).
    #[serde(rename = "A")]
    pub a: Option<Margin>,
    pub roa: Option<Margin>,
}

/// Where the state converges under the vehicle's disturbance: S_c for c = `level`'s
/// certified (upper) end, and that set's extents (docs/math.md, "Disturbance").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ultimate {
    pub level: Figure,
    pub d: Extent,
    pub theta: Extent,
}

/// The figures at a given level C (`analyze --level C`): the mission's funnel figures for
/// c_m = C, so a mission's curvature limit can be reproduced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AtLevel {
    pub c: f64,
    pub d: Extent,
    pub theta: Extent,
    /// max |d| over S_C (from the outer extents).
    pub d_max: f64,
    /// The direct curvature limit on S_C ∩ A: [proved, not proved] (strict: |κ| < proved).
    pub direct: Option<[f64; 2]>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Steady {
    /// Continuous time: the d-range of S_{β_in}.
    pub continuous: Extent,
    /// Sampled time: the d-range of S_{β_in + ε}, ε proved for the sampling period.
    pub sampled: Option<Sampled>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sampled {
    pub dt: f64,
    pub epsilon: f64,
    pub deviation: Extent,
}

/// Everything `analyze` reports (`--json` prints it; keys are stable, docs/analyze.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Analysis {
    pub tool: String,
    pub network: String,
    pub parameters: clfcert_cert::Params,
    /// The conditions the guarantees rest on.
    pub decrease: Verdict,
    pub roa_condition: Verdict,
    pub beta_star: Option<Figure>,
    pub beta_in: Option<Figure>,
    /// β_in < β* proved: a region of attraction exists.
    pub roa_certified: bool,
    pub u_req: UReqs,
    pub curvature_limit: CurvatureLimits,
    pub roa: Option<Roa>,
    pub from_start: Option<FromStart>,
    /// The start states on the path (d = 0) with the largest certified |θ|: the segment
    /// {0} × [θ_neg, θ_pos] lies in the region of attraction.
    pub on_path_theta: Option<[f64; 2]>,
    /// Time to enter the inner disc from S_c for the minimising input (sound: upper), s.
    pub convergence_time_s: Option<Figure>,
    pub steady_state_deviation: Option<Steady>,
    /// The figures at `--level C`.
    pub level: Option<AtLevel>,
    /// The disturbance margin (absent with `--no-disturbance`).
    pub disturbance: Option<DisturbanceMargins>,
    /// The ultimate bound under the vehicle file's disturbance (absent without one).
    pub ultimate_bound: Option<Ultimate>,
    pub notes: Vec<String>,
    /// Proofs (searches) made.
    pub proofs: usize,
    pub seconds: f64,
}

/// An analysis with what proves it: the base run (decrease and the ROA condition) and the
/// figures' proofs, for `analyze --certificate`.
pub struct Analyzed {
    pub analysis: Analysis,
    pub base: crate::certify::Outcome,
    pub figures: Vec<clfcert_cert::FigureCert>,
}

impl Analyzed {
    /// Puts the figures into `cert` (a certificate of `base`), with the sampling period and
    /// ε that the `steady_sampled.*` figures are at.
    pub fn attach(&self, cert: &mut clfcert_cert::Certificate) {
        cert.figures = self.figures.clone();
        cert.sampling = self
            .analysis
            .steady_state_deviation
            .as_ref()
            .and_then(|s| s.sampled.as_ref())
            .map(|s| clfcert_cert::Sampling {
                dt: s.dt,
                epsilon: s.epsilon,
            });
    }
}

/// Runs the analysis.
pub fn analyze(setup: &Setup, opts: &Options) -> Analyzed {
    let start = Instant::now();
    let mut a = Analyzer::new(setup, opts);
    let mut notes = Vec::new();
    // The guarantees need decrease on A and β_in < β*.
    let base = certify(
        setup,
        &CertifyOptions {
            budget: opts.budget,
            ..CertifyOptions::new(opts.claim.clone())
        },
        &Silent,
    );
    let decrease = base
        .get(ConditionKind::Decrease)
        .map_or(Verdict::Inconclusive, |c| c.verdict);
    let roa_condition = base
        .get(ConditionKind::Roa)
        .map_or(Verdict::Inconclusive, |c| c.verdict);
    let beta_in = a.beta_in();
    let beta_star = a.beta_star();
    // The audit takes the level-set figures only beside a certified roa condition.
    let roa_certified = roa_condition == Verdict::Certified
        && matches!((&beta_in, &beta_star), (Some(bi), Some(bs)) if bi.value[1] < bs.value[0]);
    let mut out = Analysis {
        tool: format!("clfcert {}", env!("CARGO_PKG_VERSION")),
        network: setup.net.describe(),
        parameters: setup.params.clone(),
        decrease,
        roa_condition,
        beta_star: beta_star.clone(),
        beta_in: beta_in.clone(),
        roa_certified,
        u_req: UReqs {
            sign_aware: None,
            sign_aware_roa: None,
            paper: PaperUReq::Undetermined {
                note: String::new(),
            },
        },
        curvature_limit: CurvatureLimits {
            paper: PerRegion { a: None, roa: None },
            exact: PerRegion { a: None, roa: None },
            direct: PerRegion { a: None, roa: None },
            gap: PerRegion { a: None, roa: None },
            d_max: PerRegion {
                a: Some(setup.params.r_out),
                roa: None,
            },
            tolerance: opts.tol,
        },
        roa: None,
        from_start: None,
        on_path_theta: None,
        convergence_time_s: None,
        steady_state_deviation: None,
        level: None,
        disturbance: None,
        ultimate_bound: None,
        notes: vec![],
        proofs: 0,
        seconds: 0.0,
    };
    if decrease != Verdict::Certified {
        notes.push(format!(
            "the decrease condition is {decrease} on A: u_req, the curvature limits and every invariant set need it; not computed"
        ));
    } else {
        out.u_req.sign_aware = a.u_req(None);
        out.u_req.paper = a.paper_u_req();
        if let Some(u) = &out.u_req.sign_aware {
            fill_limits(
                &mut a,
                &mut out.curvature_limit,
                u,
                setup.params.r_out,
                None,
                opts,
                true,
            );
        }
    }
    let dir = opts
        .disturbance_direction
        .unwrap_or_else(|| a.default_direction());
    if opts.disturbance {
        out.disturbance = Some(DisturbanceMargins {
            direction: dir,
            default_direction: opts.disturbance_direction.is_none(),
            a: a.disturbance_margin("A", None, dir, &[]),
            roa: None,
        });
    }
    if !roa_certified {
        notes.push("beta_in < beta* is not proved: no region of attraction is certified".into());
    }
    if decrease == Verdict::Certified && roa_certified {
        let bs = beta_star.clone().expect("beta*");
        let bi = beta_in.clone().expect("beta_in");
        let c = bs.value[0].next_down();
        let roa = a.region(c, c);
        let d_max = roa.d.outer[0].abs().max(roa.d.outer[1].abs());
        out.curvature_limit.d_max.roa = Some(d_max);
        out.u_req.sign_aware_roa = a.u_req(Some(("roa", c)));
        if let Some(u) = &out.u_req.sign_aware_roa {
            fill_limits(
                &mut a,
                &mut out.curvature_limit,
                u,
                d_max,
                Some(c),
                opts,
                false,
            );
        }
        if let Some(m) = &mut out.disturbance {
            let hint: Vec<[f64; 2]> = m.a.iter().filter_map(|x| x.counterexample).collect();
            m.roa = a.disturbance_margin("roa", Some(c), dir, &hint);
        }
        if opts.disturbance && setup.dist.is_some() {
            out.ultimate_bound = a.ultimate(bi.value[1]).map(|level| {
                let (d, theta) = a.extents("ultimate", level.value[1], level.value[0]);
                Ultimate { level, d, theta }
            });
        }
        out.on_path_theta = a.on_path(bs.value[0]);
        out.convergence_time_s = a.convergence_time(c);
        let cont = a.extents("steady", bi.value[1], bi.value[0]);
        let sampled = a.epsilon(opts.dt).and_then(|eps| {
            let lvl = (iv(bi.value[1], bi.value[1]) + iv(eps, eps)).sup();
            (lvl < bs.value[0]).then(|| Sampled {
                dt: opts.dt,
                epsilon: eps,
                deviation: a.extents("steady_sampled", lvl, bi.value[0]).0,
            })
        });
        if sampled.is_none() {
            notes.push(format!("the sampled-time steady state for dt = {} s is not certified (beta_in + epsilon reaches beta*)", opts.dt));
        }
        out.steady_state_deviation = Some(Steady {
            continuous: cont.0,
            sampled,
        });
        if let Some(x0) = opts.start {
            out.from_start = Some(a.from_start(x0, &bi, &bs));
        }
        if let Some(c) = opts.level {
            if bi.value[1] <= c && c < bs.value[0] {
                let (d, theta) = a.extents("level", c, c);
                let d_max = d.outer[0].abs().max(d.outer[1].abs());
                let direct = a.direct_limit("level", Some(c), d_max);
                out.level = Some(AtLevel {
                    c,
                    d,
                    theta,
                    d_max,
                    direct,
                });
            } else {
                notes.push(format!(
                    "--level {c}: not in [beta_in, beta*) = [{}, {}): no figures at it",
                    bi.value[1], bs.value[0]
                ));
            }
        }
        out.roa = Some(roa);
    } else if let Some(x0) = opts.start {
        let c0 = a.value_at(x0);
        out.from_start = Some(FromStart {
            state: x0,
            c0,
            inside: false,
            level: [f64::NAN; 2],
            deviation: None,
            theta: None,
        });
        notes.push("the start state cannot be certified inside: there is no certified region of attraction".into());
    }
    notes.append(&mut a.notes);
    out.notes = notes;
    out.proofs = a.proofs;
    out.seconds = start.elapsed().as_secs_f64();
    // The Prop. 1 limits are derived from the u_req figures (audit recomputes them).
    let derived = [
        ("paper", &out.curvature_limit.paper),
        ("exact", &out.curvature_limit.exact),
    ];
    for (kind, per) in derived {
        for (region, v) in [("A", per.a), ("roa", per.roa)] {
            if let Some(v) = v {
                a.records.push(clfcert_cert::FigureCert {
                    name: format!("curvature.{kind}.{region}"),
                    value: v,
                    sound: Sound::Lower,
                    proofs: vec![],
                });
            }
        }
    }
    Analyzed {
        analysis: out,
        base,
        figures: a.records,
    }
}

/// Fills the Prop. 1 limits (and the direct one) for a region.
fn fill_limits(
    a: &mut Analyzer,
    cl: &mut CurvatureLimits,
    u: &UReq,
    d_max: f64,
    cap: Option<f64>,
    opts: &Options,
    on_a: bool,
) {
    let p = &a.setup.params;
    let l = p.wheelbase.hi;
    let t_lo = a.setup.tan_max.inf();
    let t_hi = a.setup.tan_max.sup();
    let gap = [
        limits::gap(t_lo, u.tan.value[1]),
        (iv(t_hi, t_hi) - iv(u.tan.value[0], u.tan.value[0])).sup(),
    ];
    let paper = [
        limits::paper(gap[0], l, d_max),
        if gap[1] > 0.0 {
            (iv(gap[1], gap[1]) / (iv(l, l) + iv(d_max, d_max))).sup()
        } else {
            0.0
        },
    ];
    let exact = [
        limits::exact(gap[0], l, d_max),
        if gap[1] > 0.0 {
            (iv(gap[1], gap[1]) / (iv(l, l) + iv(gap[1], gap[1]) * iv(d_max, d_max))).sup()
        } else {
            0.0
        },
    ];
    let direct = opts
        .direct
        .then(|| a.direct_limit(if on_a { "A" } else { "roa" }, cap, d_max))
        .flatten();
    if on_a {
        cl.gap.a = Some(gap);
        cl.paper.a = Some(paper);
        cl.exact.a = Some(exact);
        cl.direct.a = direct;
    } else {
        cl.gap.roa = Some(gap);
        cl.paper.roa = Some(paper);
        cl.exact.roa = Some(exact);
        cl.direct.roa = direct;
    }
}
