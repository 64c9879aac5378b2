//! The independent checker behind `clfcert audit`: re-verifies a certificate without any
//! search, sharing almost no code with the prover (varisat's discipline: one bug should not
//! be able to hit both).
//!
//! What it shares: the model and vehicle parsers (the input both read), inari (the trusted
//! interval library) and the certificate's serde types. What it does not share: network
//! evaluation (`eval`, MPFR elementary functions instead of the prover's tables), the
//! region geometry, the condition formulas and the mean-value forms, all re-implemented
//! here in a few hundred lines meant to be read.
//!
//! It checks, and reports where anything fails:
//! 1. the model file's SHA-256 and the canonical parameters' SHA-256 match the certificate;
//! 2. each cover: the root contains the set, the split string rebuilds exactly the listed
//!    leaf boxes, every `outside` leaf is disjoint from the set, every closed leaf's bound
//!    holds (re-evaluated), no leaf is open in a condition claimed certified;
//! 3. margins, witnesses, V(0) and counterexamples, re-evaluated;
//! 4. the overall verdict is the worst of the conditions'.

// Checks are written `!(x <= bound)` on purpose: a NaN anywhere must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod eval;
mod figures;
mod mission;

use crate::bnb::{Counterexample, Method};
use crate::certificate::{Certificate, ConditionCert, Cover, Leaf, Proof};
use crate::conditions::ConditionKind;
use crate::model::{LinearController, Model};
use crate::network::Network;
use crate::region::Box2;
use crate::vehicle::Params;
use crate::verdict::Verdict;
use eval::{ONE, Taylor, ZERO, pt, span, taylor};
use inari::Interval;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The result of checking one condition.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ConditionAudit {
    pub name: ConditionKind,
    pub claimed: Verdict,
    pub ok: bool,
    pub leaves: usize,
    pub open: usize,
    /// Leaves closed by z3 that were not re-checked (audit without `--with-z3`).
    pub smt_unchecked: usize,
    /// Which: `cover: leaf i (box)`.
    pub smt_unchecked_leaves: Vec<String>,
    pub problems: Vec<String>,
}

/// The result of an audit.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AuditReport {
    /// True when every claim of the certificate was re-verified.
    pub valid: bool,
    /// The verdict the certificate claims.
    pub verdict: Verdict,
    pub conditions: Vec<ConditionAudit>,
    /// Problems not tied to one condition (hashes, verdict, V(0)).
    pub problems: Vec<String>,
    pub leaves_checked: usize,
    /// Figures of `analyze --certificate` checked.
    pub figures_checked: usize,
    /// Leaves closed by z3 that were not re-checked (audit without `--with-z3`); the
    /// certificate is then neither valid nor invalid as far as this audit can tell.
    pub smt_unchecked: usize,
    /// A mission certificate audited without its path file (`audit --path`): the mission
    /// section was not re-checked.
    #[serde(default)]
    pub mission_unchecked: bool,
    pub seconds: f64,
}

/// A set of the plane, as the checker sees it.
#[derive(Clone, Copy)]
enum Set {
    Annulus(f64, f64),
    Disc(f64),
    Circle(f64),
}

impl Set {
    fn radii(self) -> (f64, f64) {
        match self {
            Set::Annulus(a, b) => (a, b),
            Set::Disc(r) => (0.0, r),
            Set::Circle(r) => (r, r),
        }
    }
}

fn sq(r: f64) -> Interval {
    pt(r).sqr()
}

fn boxi(b: &Box2) -> [Interval; 2] {
    [span(b.d.lo, b.d.hi), span(b.t.lo, b.t.hi)]
}

/// A box containing b ∩ set, or `None` when b misses the set (proved).
fn meets(set: Set, b: &Box2) -> Option<[Interval; 2]> {
    let (inner, outer) = set.radii();
    let [mut d, mut t] = boxi(b);
    let n2 = d.sqr() + t.sqr();
    if n2.inf() > sq(outer).sup() || n2.sup() < sq(inner).inf() {
        return None;
    }
    // On the set, x² ≤ outer² − y² ≤ outer² − mig(y)².
    let cap = |x: Interval, y: Interval| -> Option<Interval> {
        let room = (sq(outer) - pt(y.mig()).sqr()).sup();
        if room < 0.0 {
            return None;
        }
        let m = pt(room).sqrt().sup();
        let r = x.intersection(span(-m, m));
        (!r.is_empty()).then_some(r)
    };
    // On the set, x² ≥ inner² − y² ≥ inner² − mag(y)²; usable when x has one sign.
    let floor = |x: Interval, y: Interval| -> Option<Interval> {
        let need = (sq(inner) - pt(y.mag()).sqr()).inf();
        if need <= 0.0 || (x.inf() < 0.0 && x.sup() > 0.0) {
            return Some(x);
        }
        let m = pt(need).sqrt().inf();
        let r = if x.inf() >= 0.0 {
            x.intersection(span(m, f64::INFINITY))
        } else {
            x.intersection(span(f64::NEG_INFINITY, -m))
        };
        (!r.is_empty()).then_some(r)
    };
    for _ in 0..2 {
        d = cap(d, t)?;
        t = cap(t, d)?;
    }
    if inner > 0.0 {
        d = floor(d, t)?;
        t = floor(t, d)?;
        d = floor(d, t)?;
    }
    Some([d, t])
}

/// Proves the point lies in the set (never for a circle).
fn holds_point(set: Set, p: [f64; 2]) -> bool {
    let n2 = pt(p[0]).sqr() + pt(p[1]).sqr();
    match set {
        Set::Annulus(a, b) => n2.inf() >= sq(a).sup() && n2.sup() <= sq(b).inf(),
        Set::Disc(r) => n2.sup() <= sq(r).inf(),
        Set::Circle(_) => false,
    }
}

/// The constants of the conditions, computed here from the parameters (not read from the
/// certificate).
struct Consts {
    authority: Interval,
    inv_l: Interval,
    kappas: Vec<f64>,
    v_lo: Interval,
    speed: Interval,
}

impl Consts {
    fn new(p: &Params) -> Consts {
        Consts {
            authority: pt(p.max_steer).tan() / pt(p.wheelbase.hi),
            inv_l: span(p.wheelbase.lo, p.wheelbase.hi).recip(),
            kappas: if p.curvature.lo == p.curvature.hi {
                vec![p.curvature.lo]
            } else {
                vec![p.curvature.lo, p.curvature.hi]
            },
            v_lo: pt(p.speed.lo),
            speed: span(p.speed.lo, p.speed.hi),
        }
    }
}

/// κ cos θ / (1 − dκ) and its partials ∂/∂d, ∂/∂θ.
fn curvature(d: Interval, t: Interval, kappa: f64) -> [Interval; 3] {
    if kappa == 0.0 {
        return [ZERO; 3];
    }
    let k = pt(kappa);
    let den = ONE - d * k;
    [
        k * t.cos() / den,
        k * k * t.cos() / den.sqr(),
        -(k * t.sin()) / den,
    ]
}

/// What a leaf must satisfy.
#[derive(Clone, Copy)]
enum Claim<'d> {
    /// D̃ ≤ bound (< below) for every curvature in the spec (on {V ≤ cap} with a cap).
    Decrease(&'d Dec),
    /// ∇V·f(x, k·x)/v ≤ bound (< 0) for every curvature endpoint and wheelbase.
    Closed(LinearController),
    /// V ≥ bound (> level).
    Above(f64),
    /// V ≤ bound (< level).
    Below(f64),
}

/// The parameters of a decrease claim: the condition's, or a figure's.
struct Dec {
    authority: Interval,
    kappas: Vec<f64>,
    below: f64,
    cap: Option<f64>,
}

struct Checker<'a> {
    net: &'a Network,
    p: &'a Params,
    c: Consts,
    /// The decrease condition itself: the vehicle's authority and curvatures, bound 0.
    dec: Dec,
    /// With `--with-z3`: the setup the SMT encoder needs, and the per-query time-out. The
    /// encoder is the prover's (the one piece of code the checker shares for z3 leaves): it
    /// regenerates each leaf's query, which must equal the stored text, and z3 must answer
    /// `unsat` again.
    z3: Option<(crate::conditions::Setup, u32)>,
    /// A partial certificate (`certify --shard`): leaves of other shards are excused.
    partial: bool,
}

/// What checking one leaf found.
enum LeafCheck {
    Ok,
    Problem(String),
    /// Closed by z3, not re-checked (no `--with-z3`).
    Unchecked,
}

impl Set {
    fn shape(self) -> crate::region::Shape {
        use crate::region::Shape;
        match self {
            Set::Annulus(r_in, r_out) => Shape::Annulus { r_in, r_out },
            Set::Disc(r) => Shape::Disc { r },
            Set::Circle(r) => Shape::Circle { r },
        }
    }
}

impl Checker<'_> {
    /// sup D̃ over the box x for curvature κ: natural form, and the mean-value form when
    /// `mvf`; the smaller is returned.
    fn decrease_sup(&self, x: [Interval; 2], kappa: f64, mvf: bool, a: Interval) -> f64 {
        let tb = taylor(self.net, x, if mvf { 2 } else { 1 });
        let [phi, phi_d, phi_t] = curvature(x[0], x[1], kappa);
        let (s, co) = (x[1].sin(), x[1].cos());
        let natural = (tb.g[0] * s - tb.g[1] * phi - a * tb.g[1].abs()).sup();
        if !mvf {
            return natural;
        }
        let cp = [pt(x[0].mid()), pt(x[1].mid())];
        let tc = taylor(self.net, cp, 1);
        let [phic, _, _] = curvature(cp[0], cp[1], kappa);
        let (sc, dx) = (cp[1].sin(), [x[0] - cp[0], x[1] - cp[1]]);
        let [hdd, hdt, htt] = tb.h;
        // g = V_d sin θ − V_θ φ and its gradient over the box.
        let gd = hdd * s - hdt * phi - tb.g[1] * phi_d;
        let gt = hdt * s + tb.g[0] * co - htt * phi - tb.g[1] * phi_t;
        let gc = tc.g[0] * sc - tc.g[1] * phic;
        let vt = tb.g[1];
        let bound = if vt.inf() > 0.0 || vt.sup() < 0.0 {
            let sa = pt(if vt.inf() > 0.0 { 1.0 } else { -1.0 }) * a;
            (gc - sa * tc.g[1] + (gd - sa * hdt) * dx[0] + (gt - sa * htt) * dx[1]).sup()
        } else {
            let g_sup = (gc + gd * dx[0] + gt * dx[1]).sup();
            let change = (hdt * dx[0] + htt * dx[1]).mag();
            let abs_lo = (pt(tc.g[1].mig()) - pt(change)).inf().max(0.0);
            (pt(g_sup) - a * pt(abs_lo)).sup()
        };
        natural.min(bound)
    }

    /// tan(k·x) over the box, k·x clipped to the steering limits (the bound condition).
    fn tan_law(&self, k: &LinearController, x: [Interval; 2]) -> Interval {
        let u = pt(k.k[0]) * x[0] + pt(k.k[1]) * x[1];
        let m = self.p.max_steer;
        let u = u.intersection(span(-m, m));
        if u.is_empty() {
            span(-m, m).tan()
        } else {
            u.tan()
        }
    }

    /// sup of (∇V·f)/v over the box for the linear law (natural, then mean-value).
    fn closed_sup(&self, k: &LinearController, x: [Interval; 2], kappa: f64, mvf: bool) -> f64 {
        let lie = |tb: &Taylor, x: [Interval; 2], phi: Interval| {
            tb.g[0] * x[1].sin() + tb.g[1] * (self.tan_law(k, x) * self.c.inv_l - phi)
        };
        let tb = taylor(self.net, x, if mvf { 2 } else { 1 });
        let [phi, phi_d, phi_t] = curvature(x[0], x[1], kappa);
        let natural = lie(&tb, x, phi).sup();
        if !mvf {
            return natural;
        }
        let cp = [pt(x[0].mid()), pt(x[1].mid())];
        let tc = taylor(self.net, cp, 1);
        let [phic, _, _] = curvature(cp[0], cp[1], kappa);
        let tau = self.tan_law(k, x);
        let sec2 = ONE + tau.sqr();
        let m = self.c.inv_l;
        let rate = tau * m - phi;
        let [hdd, hdt, htt] = tb.h;
        let hd = hdd * x[1].sin() + hdt * rate + tb.g[1] * (sec2 * pt(k.k[0]) * m - phi_d);
        let ht = hdt * x[1].sin()
            + tb.g[0] * x[1].cos()
            + htt * rate
            + tb.g[1] * (sec2 * pt(k.k[1]) * m - phi_t);
        let bound = (lie(&tc, cp, phic) + hd * (x[0] - cp[0]) + ht * (x[1] - cp[1])).sup();
        natural.min(bound)
    }

    /// The enclosure of V over the box: natural, tightened by the mean-value form.
    fn value(&self, x: [Interval; 2], mvf: bool) -> Interval {
        let tb = taylor(self.net, x, if mvf { 1 } else { 0 });
        if !mvf {
            return tb.v;
        }
        let cp = [pt(x[0].mid()), pt(x[1].mid())];
        let vc = taylor(self.net, cp, 0).v;
        let m = vc + tb.g[0] * (x[0] - cp[0]) + tb.g[1] * (x[1] - cp[1]);
        m.intersection(tb.v)
    }

    /// Checks one closed leaf; `None` when it holds, else what failed.
    fn leaf(&self, set: Set, leaf: &Leaf, claim: Claim) -> Option<String> {
        let x = meets(set, &leaf.b)?; // a leaf missing the set holds vacuously
        let Some(bound) = leaf.bound else {
            return Some("closed leaf without a bound".into());
        };
        let mvf = leaf.by == Method::MeanValue;
        match claim {
            Claim::Decrease(_) | Claim::Closed(_) => {
                let (below, kappas) = match claim {
                    Claim::Decrease(dec) => {
                        if dec.cap.is_some_and(|cap| self.value(x, true).inf() > cap) {
                            return None; // outside S_cap
                        }
                        (dec.below, &dec.kappas)
                    }
                    _ => (0.0, &self.c.kappas),
                };
                if !(bound < below) {
                    return Some(format!("bound {bound} is not below {below}"));
                }
                for &kappa in kappas {
                    let s = match claim {
                        Claim::Closed(k) => self.closed_sup(&k, x, kappa, mvf),
                        Claim::Decrease(dec) => self.decrease_sup(x, kappa, mvf, dec.authority),
                        _ => unreachable!(),
                    };
                    if !(s <= bound) {
                        return Some(format!(
                            "at kappa = {kappa} the checker bounds the quantity by {s}, not by {bound}"
                        ));
                    }
                }
                None
            }
            Claim::Above(level) => {
                let v = self.value(x, mvf);
                if !(bound > level) {
                    Some(format!("bound {bound} is not above {level}"))
                } else if !(v.inf() >= bound) {
                    Some(format!(
                        "V >= {bound} not confirmed (checker: V >= {})",
                        v.inf()
                    ))
                } else {
                    None
                }
            }
            Claim::Below(level) => {
                let v = self.value(x, mvf);
                if !(bound < level) {
                    Some(format!("bound {bound} is not below {level}"))
                } else if !(v.sup() <= bound) {
                    Some(format!(
                        "V <= {bound} not confirmed (checker: V <= {})",
                        v.sup()
                    ))
                } else {
                    None
                }
            }
        }
    }

    /// Checks a leaf closed by z3: its bound is the claim's level, and (with z3) its stored
    /// queries are the regenerated ones and are `unsat` again.
    fn smt_leaf(&self, set: Set, leaf: &Leaf, claim: Claim) -> LeafCheck {
        use crate::smt::encode::{Claim as Q, query};
        let (level, claims): (f64, Vec<Q>) = match claim {
            Claim::Decrease(dec) if !std::ptr::eq(dec, &self.dec) => {
                return LeafCheck::Problem(
                    "z3 leaves are only supported for the decrease condition itself".into(),
                );
            }
            Claim::Decrease(_) => (
                0.0,
                self.c
                    .kappas
                    .iter()
                    .map(|&kappa| Q::Decrease { kappa })
                    .collect(),
            ),
            Claim::Above(l) => (l, vec![Q::Above(l)]),
            Claim::Below(l) => (l, vec![Q::Below(l)]),
            Claim::Closed(_) => {
                return LeafCheck::Problem(
                    "z3 leaves are not supported for the closed loop".into(),
                );
            }
        };
        if leaf.bound != Some(level) {
            return LeafCheck::Problem(format!(
                "a z3 leaf's bound must be the level {level}, not {:?}",
                leaf.bound
            ));
        }
        if leaf.smt.len() != claims.len() {
            return LeafCheck::Problem(format!(
                "{} queries stored, {} expected",
                leaf.smt.len(),
                claims.len()
            ));
        }
        let Some((setup, timeout)) = &self.z3 else {
            return LeafCheck::Unchecked;
        };
        for (q, stored) in claims.iter().zip(&leaf.smt) {
            match query(setup, set.shape(), &leaf.b, *q) {
                None => return LeafCheck::Problem("no query can be made for this leaf".into()),
                Some(text) if &text != stored => {
                    return LeafCheck::Problem(
                        "the stored query is not the one the leaf's claim gives".into(),
                    );
                }
                Some(text) => match crate::smt::solve(&text, *timeout) {
                    crate::smt::Answer::Unsat => {}
                    other => {
                        return LeafCheck::Problem(format!("z3 now answers {other:?}, not unsat"));
                    }
                },
            }
        }
        LeafCheck::Ok
    }

    /// Checks a cover; returns (leaves, open leaves, z3 leaves not re-checked, extreme bound,
    /// problems).
    fn cover(
        &self,
        what: &str,
        set: Set,
        cover: &Cover,
        claim: Claim,
        full_root: bool,
    ) -> (usize, usize, Vec<String>, Option<f64>, Vec<String>) {
        let mut problems = Vec::new();
        let (_, outer) = set.radii();
        let r = &cover.root;
        if full_root
            && !(r.d.lo <= -outer && r.d.hi >= outer && r.t.lo <= -outer && r.t.hi >= outer)
        {
            problems.push(format!(
                "{what}: root {r:?} does not contain the square [-{outer}, {outer}]^2"
            ));
            return (0, 0, vec![], None, problems);
        }
        if let Err(e) = rebuild(cover) {
            problems.push(format!("{what}: {e}"));
            return (0, 0, vec![], None, problems);
        }
        let of = |o: Option<String>| o.map_or(LeafCheck::Ok, LeafCheck::Problem);
        let results: Vec<LeafCheck> = cover
            .leaves
            .par_iter()
            .map(|leaf| match leaf.by {
                Method::Outside => of(meets(set, &leaf.b).and_then(|x| {
                    // With a level cap, a box where V exceeds the cap is outside the set too.
                    let capped = matches!(claim, Claim::Decrease(d) if d.cap.is_some_and(|cap| self.value(x, true).inf() > cap));
                    (!capped).then(|| "not proved disjoint from the set".to_string())
                })),
                Method::Open => LeafCheck::Ok,
                Method::Shard if self.partial => LeafCheck::Ok,
                Method::Shard => {
                    LeafCheck::Problem("a leaf left to another shard in a whole certificate".into())
                }
                Method::Interval | Method::MeanValue => of(self.leaf(set, leaf, claim)),
                Method::Smt => self.smt_leaf(set, leaf, claim),
            })
            .collect();
        let unchecked: Vec<String> = results
            .iter()
            .enumerate()
            .filter(|(_, r)| matches!(r, LeafCheck::Unchecked))
            .map(|(i, _)| {
                let b = &cover.leaves[i].b;
                format!(
                    "{what}: leaf {i} (d in [{}, {}], theta in [{}, {}])",
                    b.d.lo, b.d.hi, b.t.lo, b.t.hi
                )
            })
            .collect();
        for (i, res) in results.into_iter().enumerate() {
            if let LeafCheck::Problem(msg) = res {
                let b = &cover.leaves[i].b;
                problems.push(format!(
                    "{what}: leaf {i} (d in [{}, {}], theta in [{}, {}]): {msg}",
                    b.d.lo, b.d.hi, b.t.lo, b.t.hi
                ));
            }
        }
        let open = cover.leaves.iter().filter(|l| l.by == Method::Open).count();
        let closed = cover
            .leaves
            .iter()
            .filter(|l| matches!(l.by, Method::Interval | Method::MeanValue | Method::Smt));
        let extreme = match claim {
            Claim::Decrease(_) | Claim::Closed(_) | Claim::Below(_) => {
                closed.filter_map(|l| l.bound).reduce(f64::max)
            }
            Claim::Above(_) => closed.filter_map(|l| l.bound).reduce(f64::min),
        };
        (cover.leaves.len(), open, unchecked, extreme, problems)
    }

    /// max over the curvature endpoints of a lower bound of D̃ at a point.
    fn decrease_at(&self, p: [f64; 2]) -> f64 {
        let x = [pt(p[0]), pt(p[1])];
        let tb = taylor(self.net, x, 1);
        self.c
            .kappas
            .iter()
            .map(|&k| {
                let [phi, _, _] = curvature(x[0], x[1], k);
                (tb.g[0] * x[1].sin() - tb.g[1] * phi - self.c.authority * tb.g[1].abs()).inf()
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// max over curvature and wheelbase endpoints of a lower bound of (∇V·f)/v at a point.
    fn closed_at(&self, k: &LinearController, p: [f64; 2]) -> f64 {
        let x = [pt(p[0]), pt(p[1])];
        let tb = taylor(self.net, x, 1);
        let tan = self.tan_law(k, x);
        let mut best = f64::NEG_INFINITY;
        for &kappa in &self.c.kappas {
            let [phi, _, _] = curvature(x[0], x[1], kappa);
            for l in [self.p.wheelbase.lo, self.p.wheelbase.hi] {
                best = best.max((tb.g[0] * x[1].sin() + tb.g[1] * (tan / pt(l) - phi)).inf());
            }
        }
        best
    }

    fn circle_box(&self, phi: f64) -> [Interval; 2] {
        let (r, f) = (pt(self.p.r_out), pt(phi));
        [r * f.cos(), r * f.sin()]
    }
}

/// Rebuilds the leaf boxes from the root and the split string and compares them.
fn rebuild(cover: &Cover) -> Result<(), String> {
    let chars: Vec<char> = cover.splits.chars().collect();
    let mut pos = 0usize;
    let mut leaf = 0usize;
    let mut stack = vec![cover.root];
    while let Some(b) = stack.pop() {
        let Some(&c) = chars.get(pos) else {
            return Err("split string ends early".into());
        };
        pos += 1;
        match c {
            '.' => {
                let Some(l) = cover.leaves.get(leaf) else {
                    return Err("more leaves in the split string than listed".into());
                };
                if l.b != b {
                    return Err(format!(
                        "leaf {leaf} is {:?} but the split string gives {:?}",
                        l.b, b
                    ));
                }
                leaf += 1;
            }
            'd' | 't' => {
                let k = if c == 'd' { 0 } else { 1 };
                let m = b.split_point(k);
                let (mut lo, mut hi) = (b, b);
                if k == 0 {
                    lo.d.hi = m;
                    hi.d.lo = m;
                } else {
                    lo.t.hi = m;
                    hi.t.lo = m;
                }
                stack.push(hi);
                stack.push(lo);
            }
            other => return Err(format!("unknown character {other:?} in the split string")),
        }
    }
    if pos != chars.len() {
        return Err("split string continues after the tree is complete".into());
    }
    if leaf != cover.leaves.len() {
        return Err(format!(
            "{} leaves listed, the split string has {leaf}",
            cover.leaves.len()
        ));
    }
    Ok(())
}

fn within(x: f64, m: Option<[f64; 2]>, low_side: bool) -> bool {
    match m {
        Some([lo, hi]) => {
            if low_side {
                lo <= x
            } else {
                x <= hi
            }
        }
        None => true,
    }
}

/// Checks one condition's record.
fn condition(
    ch: &Checker,
    cc: &ConditionCert,
    controller: Option<LinearController>,
) -> ConditionAudit {
    let name = cc.name.name();
    let mut a = ConditionAudit {
        name: cc.name,
        claimed: cc.verdict,
        ok: true,
        leaves: 0,
        open: 0,
        smt_unchecked: 0,
        smt_unchecked_leaves: vec![],
        problems: vec![],
    };
    let annulus = Set::Annulus(ch.p.r_in, ch.p.r_out);
    if let Some(cex) = &cc.counterexample {
        if let Some(e) = check_counterexample(ch, cc.name, cex, controller) {
            a.problems
                .push(format!("{name}: counterexample {:?}: {e}", cex.state));
        }
    } else if cc.verdict == Verdict::Refuted {
        a.problems
            .push(format!("{name}: claimed refuted without a counterexample"));
    }
    let certified = cc.verdict == Verdict::Certified;
    match (&cc.proof, cc.name) {
        (
            Proof::Cover { cover },
            ConditionKind::Decrease | ConditionKind::ControllerDecrease | ConditionKind::Positivity,
        ) => {
            let claim = match cc.name {
                ConditionKind::Decrease => Claim::Decrease(&ch.dec),
                ConditionKind::Positivity => Claim::Above(0.0),
                _ => match controller {
                    Some(k) => Claim::Closed(k),
                    None => {
                        a.problems
                            .push(format!("{name}: no controller to check against"));
                        a.ok = false;
                        return a;
                    }
                },
            };
            let (n, open, unchecked, extreme, p) = ch.cover(name, annulus, cover, claim, true);
            a.leaves = n;
            a.open = open;
            a.smt_unchecked = unchecked.len();
            a.smt_unchecked_leaves = unchecked;
            a.problems.extend(p);
            if certified && open > 0 {
                a.problems
                    .push(format!("{name}: claimed certified with {open} open leaves"));
            }
            if certified {
                check_margin(ch, cc, claim, extreme, controller, &mut a.problems);
            }
        }
        (
            Proof::Levels {
                tau,
                outer_angle,
                disc,
                circle,
            },
            ConditionKind::Roa,
        ) => {
            let (n1, o1, u1, b_in, p1) = ch.cover(
                "roa (inner disc)",
                Set::Disc(ch.p.r_in),
                disc,
                Claim::Below(*tau),
                true,
            );
            let (n2, o2, u2, b_out, p2) = ch.cover(
                "roa (outer circle)",
                Set::Circle(ch.p.r_out),
                circle,
                Claim::Above(*tau),
                true,
            );
            a.leaves = n1 + n2;
            a.open = o1 + o2;
            a.smt_unchecked = u1.len() + u2.len();
            a.smt_unchecked_leaves = [u1, u2].concat();
            a.problems.extend(p1);
            a.problems.extend(p2);
            if certified && a.open > 0 {
                a.problems.push(format!(
                    "roa: claimed certified with {} open leaves",
                    a.open
                ));
            }
            if certified {
                if let (Some(bi), Some(bo), Some([lo, hi])) = (b_in, b_out, cc.margin) {
                    if !((pt(bo) - pt(bi)).inf() >= lo) {
                        a.problems.push(format!(
                            "roa: margin lower end {lo} exceeds the proved gap {bo} - {bi}"
                        ));
                    }
                    let w = cc.witness.unwrap_or([f64::NAN; 2]);
                    let vin = ch.value([pt(w[0]), pt(w[1])], false);
                    let vout = ch.value(ch.circle_box(*outer_angle), false);
                    if !holds_point(Set::Disc(ch.p.r_in), w) || !((vout - vin).sup() <= hi) {
                        a.problems.push(format!(
                            "roa: margin upper end {hi} not attained by the witness {w:?}"
                        ));
                    }
                } else if b_in.is_none() || b_out.is_none() {
                    a.problems
                        .push("roa: a level cover has no closed leaf".into());
                }
            }
        }
        (Proof::Bound { upper }, ConditionKind::ControllerBound) => match controller {
            Some(k) => {
                let m = (pt(k.k[0]).sqr() + pt(k.k[1]).sqr()).sqrt() * pt(ch.p.r_out);
                if !(m.sup() <= *upper && *upper <= ch.p.max_steer) {
                    a.problems.push(format!(
                        "controller_bound: r_out |k| <= {} <= max_steer not confirmed ({})",
                        upper,
                        m.sup()
                    ));
                }
                let gap = pt(ch.p.max_steer) - m;
                if let Some([lo, hi]) = cc.margin {
                    if !(lo <= gap.inf() && gap.sup() <= hi) {
                        a.problems.push(format!(
                            "controller_bound: margin [{lo}, {hi}] does not contain [{}, {}]",
                            gap.inf(),
                            gap.sup()
                        ));
                    }
                }
            }
            None => a
                .problems
                .push("controller_bound: no controller to check against".into()),
        },
        (Proof::None, _) => {
            if certified {
                a.problems
                    .push(format!("{name}: claimed certified without a proof"));
            }
        }
        (_, _) => a.problems.push(format!(
            "{name}: the proof's kind does not fit the condition"
        )),
    }
    a.ok = a.problems.is_empty() && a.smt_unchecked == 0;
    a
}

fn check_margin(
    ch: &Checker,
    cc: &ConditionCert,
    claim: Claim,
    extreme: Option<f64>,
    controller: Option<LinearController>,
    problems: &mut Vec<String>,
) {
    let name = cc.name.name();
    let (Some(m), Some(ext)) = (cc.margin, extreme) else {
        return;
    };
    let w = cc.witness.unwrap_or([f64::NAN; 2]);
    if !holds_point(Set::Annulus(ch.p.r_in, ch.p.r_out), w) {
        problems.push(format!(
            "{name}: margin witness {w:?} is not proved to lie in A"
        ));
        return;
    }
    let scaled = |x: f64, up: bool| {
        let p = ch.c.v_lo * pt(x);
        if up { p.sup() } else { p.inf() }
    };
    let (hi_ok, lo_ok) = match claim {
        Claim::Decrease(_) => (
            within(scaled(ext, true), cc.margin, false),
            within(scaled(ch.decrease_at(w), false), cc.margin, true),
        ),
        Claim::Closed(k) => (
            within(scaled(ext, true), cc.margin, false),
            within(scaled(ch.closed_at(&k, w), false), cc.margin, true),
        ),
        Claim::Above(_) => (
            within(
                ch.value([pt(w[0]), pt(w[1])], false).sup(),
                cc.margin,
                false,
            ),
            within(ext, cc.margin, true),
        ),
        Claim::Below(_) => (true, true),
    };
    let _ = controller;
    if !hi_ok || !lo_ok {
        problems.push(format!(
            "{name}: margin [{}, {}] is not confirmed by the leaves and the witness",
            m[0], m[1]
        ));
    }
}

fn check_counterexample(
    ch: &Checker,
    kind: ConditionKind,
    cex: &Counterexample,
    controller: Option<LinearController>,
) -> Option<String> {
    let p = cex.state;
    let annulus = Set::Annulus(ch.p.r_in, ch.p.r_out);
    let in_a = holds_point(annulus, p);
    match kind {
        ConditionKind::Decrease => {
            if !in_a {
                return Some("not proved to lie in A".into());
            }
            let d = ch.decrease_at(p);
            (d < 0.0).then(|| {
                format!(
                    "D is not proved >= 0 there (lower bound {})",
                    (ch.c.speed * pt(d)).inf()
                )
            })
        }
        ConditionKind::Positivity => {
            let v = ch.value([pt(p[0]), pt(p[1])], false);
            (!in_a || v.sup() > 0.0)
                .then(|| format!("V <= 0 not proved there (V in [{}, {}])", v.inf(), v.sup()))
        }
        ConditionKind::ControllerDecrease => {
            let k = controller?;
            (!in_a || ch.closed_at(&k, p) < 0.0)
                .then(|| "the closed-loop derivative is not proved >= 0 there".to_string())
        }
        ConditionKind::ControllerBound => {
            let k = controller?;
            let u = (pt(k.k[0]) * pt(p[0]) + pt(k.k[1]) * pt(p[1])).abs();
            (!in_a || u.inf() <= ch.p.max_steer)
                .then(|| "|k.x| > max_steer not proved there".to_string())
        }
        ConditionKind::Roa => {
            let Some(phi) = cex.circle_angle else {
                return Some("no outer-circle point given".into());
            };
            let vin = ch.value([pt(p[0]), pt(p[1])], false);
            let vout = ch.value(ch.circle_box(phi), false);
            (!holds_point(Set::Disc(ch.p.r_in), p) || vin.inf() < vout.sup()).then(|| {
                format!(
                    "V(inner) >= V(circle point) not proved ({} vs {})",
                    vin.inf(),
                    vout.sup()
                )
            })
        }
    }
}

/// Re-verifies `cert` against the model file (its bytes were hashed into `model.sha256`),
/// the parameters and the controller the caller supplies.
///
/// `z3`: re-run the queries of the leaves closed by z3, with this time-out per query (ms);
/// without it those leaves are counted in `smt_unchecked` and the report is not valid.
pub fn audit(
    cert: &Certificate,
    model: &Model,
    params: &Params,
    controller: Option<LinearController>,
    z3: Option<u32>,
) -> AuditReport {
    audit_with_path(cert, model, params, controller, z3, None)
}

/// [`audit`], with the path file of a mission certificate (its mission section is
/// re-checked against it; without it the report says `mission_unchecked`).
pub fn audit_with_path(
    cert: &Certificate,
    model: &Model,
    params: &Params,
    controller: Option<LinearController>,
    z3: Option<u32>,
    path: Option<&crate::path::Path>,
) -> AuditReport {
    let start = std::time::Instant::now();
    let mut problems = Vec::new();
    if cert.model.sha256 != model.sha256 {
        problems.push(format!(
            "model: the file's SHA-256 {} differs from the certificate's {} (a different or edited model)",
            model.sha256, cert.model.sha256
        ));
    }
    if &cert.parameters != params || cert.parameters_sha256 != params.sha256() {
        problems.push(format!(
            "parameters: the vehicle file gives {} (SHA-256 {}), the certificate was made for {} (SHA-256 {})",
            params.canonical_json(),
            params.sha256(),
            cert.parameters.canonical_json(),
            cert.parameters_sha256
        ));
    }
    if cert.controller != controller {
        problems.push(format!(
            "controller: the certificate records {:?}, the model and flags give {:?}",
            cert.controller, controller
        ));
    }
    let mut names: Vec<ConditionKind> = cert.conditions.iter().map(|c| c.name).collect();
    names.sort();
    names.dedup();
    if names.len() != cert.conditions.len() {
        problems.push("conditions: a condition is listed twice".into());
    }
    let worst = Verdict::worst(cert.conditions.iter().map(|c| c.verdict));
    if worst != cert.verdict {
        problems.push(format!(
            "verdict: claimed {} but the conditions give {worst}",
            cert.verdict
        ));
    }
    // Only check the proofs when the inputs match: otherwise they are about something else.
    let mut conditions = Vec::new();
    if problems.is_empty() {
        let ch = Checker {
            net: &model.network,
            p: params,
            dec: Dec {
                authority: Consts::new(params).authority,
                kappas: Consts::new(params).kappas,
                below: 0.0,
                cap: None,
            },
            c: Consts::new(params),
            z3: z3.map(|t| {
                (
                    crate::conditions::Setup::new(
                        model.network.clone(),
                        params.clone(),
                        controller,
                    ),
                    t,
                )
            }),
            partial: cert.shard.is_some(),
        };
        let v0 = ch.value([ZERO, ZERO], false);
        if !(cert.v0[0] <= v0.inf() && v0.sup() <= cert.v0[1]) {
            problems.push(format!(
                "V0: recorded [{}, {}] does not contain V(0) in [{}, {}]",
                cert.v0[0],
                cert.v0[1],
                v0.inf(),
                v0.sup()
            ));
        }
        conditions = cert
            .conditions
            .iter()
            .map(|c| condition(&ch, c, controller))
            .collect();
        problems.extend(figures::check(&ch, cert));
        if let (Some(m), Some(path)) = (&cert.mission, path) {
            problems.extend(mission::check(&ch, cert, m, path));
        }
    }
    let mission_unchecked = cert.mission.is_some() && path.is_none();
    let valid = problems.is_empty()
        && conditions.iter().all(|c: &ConditionAudit| c.ok)
        && !mission_unchecked;
    AuditReport {
        smt_unchecked: conditions.iter().map(|c| c.smt_unchecked).sum(),
        mission_unchecked,
        figures_checked: cert.figures.len(),
        valid,
        verdict: cert.verdict,
        leaves_checked: conditions.iter().map(|c| c.leaves).sum(),
        conditions,
        problems,
        seconds: start.elapsed().as_secs_f64(),
    }
}
