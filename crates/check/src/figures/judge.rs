//! What each figure's certified end follows from: one function per kind of figure (the
//! table in the parent module's docs). Each returns why the figure does not follow from its
//! proofs, or `Ok`.
//!
//! The figures of one set (`roa`, `steady`, …) describe one set S_c: all its extents are
//! proved at one level c, and the region of attraction's c is the binary64 number just below
//! β*'s certified end, as are the caps of the proofs on it (`u_req.tan.roa`,
//! `disturbance.roa.*`, `convergence_time_s`; `curvature.*.roa` through their d-range). An
//! extent proved at a lower level bounds a smaller set (regression, 2026-12-25: `roa.d.max`
//! with the proof of `steady.d.max` audited valid).

use super::{fig, sampling_fault};
use crate::checker::Checker;
use crate::eval::pt;
use crate::sets::covers_square;
use clfcert_cert::{
    Box2, Certificate, ConditionKind, FigureCert, FigureClaim, Sampling, Shape, Sound, Verdict,
};

/// Why a figure does not follow from its proofs.
type Judged = Result<(), String>;

/// The sets whose extents are figures `{set}.{d,theta}.{min,max}`.
const SETS: [&str; 7] = [
    "roa",
    "start",
    "steady",
    "steady_sampled",
    "mission",
    "level",
    "ultimate",
];

/// The sets whose level must reach β_in's certified end (they contain the inner disc's set,
/// so none is empty: with β* lowered to −1000, a region of attraction pinned below it made
/// every proof capped on it vacuous; a review, 2026-12-25).
const ABOVE_BETA_IN: [&str; 6] = [
    "roa",
    "steady",
    "steady_sampled",
    "start",
    "mission",
    "level",
];

/// The figures about V and D̃ on A itself, which need no invariant set; every other figure
/// is about a level set of V and needs decrease and roa certified (regression, a review of
/// 2026-12-25: the region of attraction was accepted beside a claim of positivity alone,
/// and beside an inconclusive decrease).
const ON_A: [&str; 8] = [
    "beta_in",
    "beta_star",
    "u_req.tan",
    "curvature.direct.A",
    "curvature.paper.A",
    "curvature.exact.A",
    "disturbance.A.d",
    "disturbance.A.theta",
];

fn fail(why: &str) -> Judged {
    Err(why.to_string())
}

/// `Ok` when `ok`, else `why`.
fn need(ok: bool, why: &str) -> Judged {
    if ok { Ok(()) } else { fail(why) }
}

fn sound(f: &FigureCert, s: Sound) -> Judged {
    need(f.sound == s, "the certified end is the wrong one")
}

fn unfit() -> Judged {
    fail("unknown figure, or proofs that do not fit it")
}

/// The claim of a figure with exactly one proof, and that proof's root box.
fn one(f: &FigureCert) -> Option<(&FigureClaim, Box2)> {
    match f.proofs.as_slice() {
        [p] => Some((&p.claim, p.cover.root)),
        _ => None,
    }
}

/// The level of an extent figure's one `V > c` proof.
fn extent_level(f: &FigureCert) -> Option<f64> {
    match one(f) {
        Some((FigureClaim::Above { level, .. }, _)) => Some(*level),
        _ => None,
    }
}

/// The figures' shared facts: β*'s and β_in's certified ends, and the levels each set's
/// extents are proved at.
pub(super) struct Judge<'a> {
    ch: &'a Checker<'a>,
    figs: &'a [FigureCert],
    r_out: f64,
    beta_star: Option<f64>,
    beta_in: Option<f64>,
    /// Per set of [`SETS`], the lowest and highest level its extents are proved at.
    levels: [Option<(f64, f64)>; SETS.len()],
    /// The least level of the sampled steady set, β_in + ε (rounded up), or why there is
    /// none.
    sampled: Result<f64, String>,
    /// The claim includes decrease and roa and the certificate certifies both: the level
    /// sets of V below β* are invariant.
    invariance: bool,
    /// The certificate has a mission section (its funnel's figures need one).
    mission: bool,
}

impl<'a> Judge<'a> {
    pub(super) fn new(ch: &'a Checker<'a>, cert: &'a Certificate) -> Judge<'a> {
        let figs = &cert.figures;
        let r_out = ch.p.r_out;
        let beta_star = fig(figs, "beta_star").and_then(|f| match one(f) {
            Some((
                FigureClaim::Above {
                    set: Shape::Circle { r },
                    level,
                },
                _,
            )) if *r == r_out && f.value[0] <= *level => Some(f.value[0]),
            _ => None,
        });
        let mut levels = [None; SETS.len()];
        for f in figs {
            let set = SETS.iter().position(|s| is_extent(&f.name, s));
            if let (Some(i), Some(c)) = (set, extent_level(f)) {
                let (lo, hi) = levels[i].unwrap_or((c, c));
                levels[i] = Some((lo.min(c), hi.max(c)));
            }
        }
        let beta_in = fig(figs, "beta_in").map(|f| f.value[1]);
        let needed = cert.claim.required();
        let invariance = [ConditionKind::Decrease, ConditionKind::Roa]
            .iter()
            .all(|k| {
                needed.contains(k)
                    && cert
                        .condition(*k)
                        .is_some_and(|c| c.verdict == Verdict::Certified)
            });
        Judge {
            ch,
            figs,
            r_out,
            beta_star,
            beta_in,
            levels,
            sampled: sampled_level(ch, cert.sampling, beta_in),
            invariance,
            mission: cert.mission.is_some(),
        }
    }

    fn below_star(&self, c: f64) -> bool {
        self.beta_star.is_some_and(|b| c < b)
    }

    /// The region of attraction's level: the binary64 number just below β*'s certified end,
    /// when it reaches β_in's certified end (else no ROA: with β* understated to −1000 the
    /// set would be empty and every proof capped on it vacuous; a review, 2026-12-25).
    fn roa_level(&self) -> Option<f64> {
        let c = self.beta_star?.next_down();
        self.beta_in.is_some_and(|b| c >= b).then_some(c)
    }

    /// Whether a proof capped at `cap` covers the set its figure names: none on A, the
    /// region of attraction's level on `roa`, the level of the funnel's extents on
    /// `mission` (which its own check requires to reach c_m; a cap only below β* let a
    /// u_req at the cap −1000 hold vacuously: a review, 2026-12-25).
    fn cap_fits(&self, set: &str, cap: Option<f64>) -> bool {
        match (set, cap) {
            ("A", None) => true,
            ("roa", Some(c)) => self.roa_level() == Some(c),
            ("mission", Some(c)) => self.set_range("mission") == Some((c, c)),
            _ => false,
        }
    }

    /// The lowest and highest level of `set`'s extents (`set` one of [`SETS`]).
    fn set_range(&self, set: &str) -> Option<(f64, f64)> {
        SETS.iter()
            .position(|s| *s == set)
            .and_then(|i| self.levels[i])
    }

    fn covers(&self, root: Box2) -> bool {
        covers_square(&root, self.r_out)
    }

    /// Why `f` does not follow from its proofs, if it does not.
    pub(super) fn figure(&self, f: &FigureCert) -> Judged {
        let name = f.name.as_str();
        need(
            self.invariance || ON_A.contains(&name),
            "the figure rests on the decrease and roa conditions, which the certificate does not claim or does not certify",
        )?;
        need(
            self.mission || !(name.starts_with("mission.") || name.ends_with(".mission")),
            "a mission's funnel figure in a certificate without a mission",
        )?;
        match name {
            "beta_in" => self.beta_in(f),
            "beta_star" => self.beta_star(f),
            "u_req.tan" | "u_req.tan.roa" | "u_req.tan.mission" => self.u_req(f),
            "curvature.direct.A"
            | "curvature.direct.roa"
            | "curvature.direct.mission"
            | "curvature.direct.level" => self.direct(f),
            "ultimate.level" => self.ultimate_level(f),
            "start.level" => self.start_level(f),
            "on_path.theta.max" | "on_path.theta.min" => self.on_path(f),
            "convergence_time_s" => self.convergence_time(f),
            "curvature.paper.A"
            | "curvature.paper.roa"
            | "curvature.exact.A"
            | "curvature.exact.roa" => self.prop1(f),
            _ if name.starts_with("disturbance.") && f.proofs.is_empty() => {
                self.disturbance_theta(f)
            }
            _ if name.starts_with("disturbance.") => self.disturbance(f),
            _ => match SETS.iter().find(|s| is_extent(name, s)) {
                Some(set) => self.extent(f, set),
                None => unfit(),
            },
        }
    }

    fn beta_in(&self, f: &FigureCert) -> Judged {
        let Some((
            FigureClaim::Below {
                set: Shape::Disc { r },
                level,
            },
            root,
        )) = one(f)
        else {
            return unfit();
        };
        need(
            *r == self.ch.p.r_in && covers_square(&root, *r) && f.value[1] >= *level,
            "the proof does not cover the inner disc at the stated level",
        )?;
        sound(f, Sound::Upper)
    }

    fn beta_star(&self, f: &FigureCert) -> Judged {
        let Some((
            FigureClaim::Above {
                set: Shape::Circle { r },
                level,
            },
            root,
        )) = one(f)
        else {
            return unfit();
        };
        need(
            *r == self.r_out && self.covers(root) && f.value[0] <= *level,
            "the proof does not cover the outer circle at the stated level",
        )?;
        sound(f, Sound::Lower)
    }
}

/// The least level of S_{β_in + ε} for the certificate's sampling: β_in's certified end
/// plus ε, rounded up, where ε must be at least the checker's own bound ([`rise`](super::rise)) for the
/// period and the vehicle's curvature range.
fn sampled_level(ch: &Checker, s: Option<Sampling>, beta_in: Option<f64>) -> Result<f64, String> {
    let Some(s) = s else {
        return Err("the certificate records no sampling period (dt, epsilon)".into());
    };
    if let Some(why) = sampling_fault(ch, s, ch.p.curvature.mag()) {
        return Err(why);
    }
    beta_in
        .map(|b| (pt(b) + pt(s.epsilon)).sup())
        .ok_or_else(|| "the beta_in figure is missing".into())
}

/// Whether `name` is an extent figure `{set}.{d,theta}.{min,max}` of `set`.
fn is_extent(name: &str, set: &str) -> bool {
    let mut parts = name.split('.');
    parts.next() == Some(set)
        && matches!(parts.next(), Some("d" | "theta"))
        && matches!(parts.next(), Some("min" | "max"))
        && parts.next().is_none()
}

mod decrease;
mod sets;
