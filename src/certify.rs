//! `clfcert certify`: proves each asked condition, or refutes it, or says it is open.
//!
//! Per cover condition (decrease, positivity, controller_decrease): branch and bound in
//! intervals covers the set first. The certified side of the margin is the worst bound over
//! the closed leaves. A float search proposes the point closest to failure, which interval
//! arithmetic then evaluates:
//! - when the intervals have closed every box, the search starts near the closed leaves
//!   ([`sampling::Grid::maximize_near`]), and its point is the attained side of the margin;
//! - otherwise the full search over the region's grid ([`sampling::Grid::maximize`]) runs,
//!   and a counterexample at its point ends the condition as refuted, in place of what the
//!   intervals found; if there is none, z3 takes the boxes left open. Without a deadline
//!   this gives the result of the order before the intervals went first (a refuted
//!   condition's verdict and counterexample are the same), so `train`, whose next round
//!   learns from them, trains the same networks. With a deadline, intervals that use it up
//!   leave the search no time: the condition is inconclusive where the old order might have
//!   refuted it first.
//!
//! `roa` searches first: its float estimates choose the level the covers prove. So do a
//! part of a sharded proof (over the whole set, so that every part refutes a condition that
//! fails anywhere, and the parts merge) and the z3 engine.

#![deny(clippy::disallowed_methods)] // libm refused: clfcert_core::float (docs/determinism.md)

use crate::bnb::{self, Budget, Named, Progress, Search, Stop};
use crate::conditions::cache::JetCache;
use crate::conditions::controller::{ControllerJudge, max_steering, worst_point};
use crate::conditions::decrease::DecreaseJudge;
use crate::conditions::level::{LevelJudge, Side};
use crate::conditions::{Setup, Ws, jet};
use crate::interval::iv;
use crate::residual::{
    CrossCheck, Residual, Z3Options, Z3Stats, cross_check, resolve_open, z3_engine,
};
use crate::sampling::{self, Grid, Objective};
use clfcert_cert::verdict::Verdict;
use clfcert_cert::{Claim, ConditionKind, Counterexample, Shape, Shard};
use clfcert_core::activation::Order;
use clfcert_core::arith::F64;
use clfcert_core::dynamics::{Frenet, decrease_tilde, lie_tilde};
use clfcert_core::float;
use clfcert_core::network::Jet;
use clfcert_core::network::batch::Batch;
use clfcert_core::region::{ShapeOps, circle_point};
use rayon::prelude::*;
use std::time::Instant;

/// What to prove and with which budget.
#[derive(Clone, Debug)]
pub struct Options {
    /// What to certify: the claim's conditions are proved, in their canonical order.
    pub claim: Claim,
    pub budget: Budget,
    /// Grid resolution of the float search (n×n candidates).
    pub samples: usize,
    /// z3 on the leaves left open at the minimum width (`None`: intervals only).
    pub z3: Option<Z3Options>,
    /// Which engine covers the set.
    pub engine: Engine,
    /// Re-prove this many interval-closed leaves per condition with z3.
    pub cross_check: usize,
    /// Prove only this part of the initial cover (`--shard K/N`).
    pub shard: Option<Shard>,
}

/// How the set is covered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Engine {
    /// Interval branch and bound, z3 on the residual boxes.
    Interval,
    /// z3 alone: one query per box of a 2^depth grid.
    Z3 { depth: u32 },
}

impl Options {
    pub fn new(claim: impl Into<Claim>) -> Options {
        Options {
            claim: claim.into(),
            budget: Budget::default(),
            samples: 48,
            z3: Some(Z3Options::default()),
            engine: Engine::Interval,
            cross_check: 0,
            shard: None,
        }
    }
}

/// The claim a model is certified for when none is asked: `closed_loop` when it comes with
/// a linear law, else `invariance`.
pub fn default_claim(controller: bool) -> Claim {
    if controller {
        Claim::ClosedLoop
    } else {
        Claim::Invariance
    }
}

/// The proof of one condition, as far as it went.
#[derive(Clone, Debug)]
pub enum Evidence {
    /// A cover of the set by closed and dropped leaves.
    Cover(Search),
    /// V < τ on the inner disc and V > τ on the outer circle, with their covers;
    /// `outer_angle` locates the circle point of the margin's attained side.
    Levels {
        tau: f64,
        outer_angle: f64,
        disc: Search,
        circle: Search,
    },
    /// max_A |k·x| ≤ `upper` ≤ u_max.
    Bound { upper: f64 },
    /// Nothing to show (refuted by a point, or not attempted).
    None,
}

/// The result for one condition.
#[derive(Clone, Debug)]
pub struct ConditionResult {
    pub kind: ConditionKind,
    pub verdict: Verdict,
    /// Enclosure [lo, hi] of the condition's extreme value (`ConditionKind::margin_meaning`).
    pub margin: Option<[f64; 2]>,
    /// The point attaining the attained side of the margin.
    pub witness: Option<[f64; 2]>,
    pub counterexample: Option<Counterexample>,
    pub evidence: Evidence,
    pub boxes: usize,
    pub seconds: f64,
    pub stopped: Option<Stop>,
    pub note: Option<String>,
    /// What z3 did on the residual boxes.
    pub z3: Z3Stats,
    /// The z3 cross-check of interval-closed leaves, if asked.
    pub cross_check: Option<CrossCheck>,
}

impl ConditionResult {
    fn new(kind: ConditionKind) -> Self {
        ConditionResult {
            kind,
            verdict: Verdict::Inconclusive,
            margin: None,
            witness: None,
            counterexample: None,
            evidence: Evidence::None,
            boxes: 0,
            seconds: 0.0,
            stopped: None,
            note: None,
            z3: Z3Stats::default(),
            cross_check: None,
        }
    }

    /// The boxes left open.
    pub fn open_boxes(&self) -> Vec<clfcert_cert::Box2> {
        match &self.evidence {
            Evidence::Cover(s) => s.open_boxes(),
            Evidence::Levels { disc, circle, .. } => {
                let mut v = disc.open_boxes();
                v.extend(circle.open_boxes());
                v
            }
            _ => vec![],
        }
    }
}

/// The result of a run.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The claim the run set out to certify.
    pub claim: Claim,
    pub conditions: Vec<ConditionResult>,
    pub verdict: Verdict,
    /// V(0) enclosed.
    pub v0: [f64; 2],
    pub seconds: f64,
    /// The part proved, for a sharded run.
    pub shard: Option<Shard>,
}

impl Outcome {
    pub fn get(&self, k: ConditionKind) -> Option<&ConditionResult> {
        self.conditions.iter().find(|c| c.kind == k)
    }

    pub fn boxes(&self) -> usize {
        self.conditions.iter().map(|c| c.boxes).sum()
    }
}

/// The float search's finding at its worst point: a rigorous counterexample, or the point
/// (the attained side of a margin).
type Attempt<'a> = dyn Fn() -> Result<[f64; 2], Counterexample> + 'a;

/// Covers `root` with the chosen engine (z3 on the residual boxes, a cross-check if asked),
/// accumulating z3's figures into `r`. With the interval engine, [`intervals_first`]; z3
/// then takes the open boxes. The z3 engine runs the float search (`attempt`) first. A
/// counterexample of the float search ends the condition (the module doc). Returns the
/// search and the float search's point, if it ran.
fn cover<J: bnb::Judge + Residual>(
    judge: &J,
    root: clfcert_cert::Box2,
    opts: &Options,
    progress: &dyn Progress,
    r: &mut ConditionResult,
    attempt: &Attempt,
) -> Result<(Search, Option<[f64; 2]>), Refutation> {
    let z = Z3Options {
        deadline: opts.budget.deadline,
        cancel: opts.budget.cancel,
        ..opts.z3.unwrap_or_default()
    };
    let (search, point) = match opts.engine {
        Engine::Interval => {
            let (mut s, point) = intervals_first(judge, root, opts, progress, attempt)?;
            if opts.z3.is_some() {
                r.z3.add(&resolve_open(judge, &mut s, &z, progress));
            }
            (s, point)
        }
        Engine::Z3 { depth } => {
            let point = attempt().map_err(|counterexample| Refutation {
                counterexample,
                boxes: 0,
            })?;
            let (s, st) = z3_engine(judge, root, depth, &z, progress);
            r.z3.add(&st);
            (s, Some(point))
        }
    };
    if opts.cross_check > 0 && opts.engine == Engine::Interval {
        let cc = cross_check(judge, &search, opts.cross_check, &z);
        match &mut r.cross_check {
            Some(acc) => {
                acc.checked += cc.checked;
                acc.agreed += cc.agreed;
                acc.unconfirmed += cc.unconfirmed;
                acc.unknown += cc.unknown;
                acc.disagreements.extend(cc.disagreements);
            }
            None => r.cross_check = Some(cc),
        }
    }
    Ok((search, point))
}

/// The float search's counterexample, and the boxes the intervals had judged before it.
struct Refutation {
    counterexample: Counterexample,
    boxes: usize,
}

/// The interval branch and bound over `root`; if it leaves a box open or finds a
/// counterexample, then the float search (`attempt`), whose counterexample takes
/// precedence. A part of a sharded proof searches first, over the whole set as before:
/// every part then refutes a condition that fails anywhere, and the parts merge. Returns the
/// search and the float search's point, if it ran.
fn intervals_first<J: bnb::Judge>(
    judge: &J,
    root: clfcert_cert::Box2,
    opts: &Options,
    progress: &dyn Progress,
    attempt: &Attempt,
) -> Result<(Search, Option<[f64; 2]>), Refutation> {
    let refutes = |boxes| {
        move |counterexample| Refutation {
            counterexample,
            boxes,
        }
    };
    if opts.shard.is_some() {
        let p = attempt().map_err(refutes(0))?;
        let s = bnb::search_part(judge, root, opts.shard, &opts.budget, progress);
        return Ok((s, Some(p)));
    }
    let s = bnb::search_part(judge, root, None, &opts.budget, progress);
    if s.complete() {
        return Ok((s, None));
    }
    let p = attempt().map_err(refutes(s.boxes))?;
    Ok((s, Some(p)))
}

/// The full float search over the region's grid ([`Grid::maximize`]) and `refutes`'s rigorous
/// check of its point: a counterexample there, or the point.
fn full_search(
    setup: &Setup,
    opts: &Options,
    grid: &Grid,
    f: &sampling::Objective,
    refutes: impl Fn([f64; 2], &mut Ws) -> Option<Counterexample>,
) -> Result<[f64; 2], Counterexample> {
    let (p, _) = grid.maximize(f, &opts.budget);
    refutes(p, &mut Ws::new(&setup.net)).map_or(Ok(p), Err)
}

/// At most this many closed leaves, the worst-bounded, seed the search for a certified
/// margin's witness: its work and memory stay bounded on the biggest proofs.
const NEAR_LEAVES: usize = 1 << 15;

/// The witness of a certified extreme (`max`: a maximum, else a minimum; `f` is maximized
/// either way): the float search's point if it ran, else the best point near the proof's
/// worst-bounded closed leaves ([`Grid::maximize_near`]); only a point proved to lie in
/// the region (the checker asks for that).
fn witness(
    setup: &Setup,
    opts: &Options,
    grid: &Grid,
    (search, max): (&Search, bool),
    point: Option<[f64; 2]>,
    f: &sampling::Objective,
) -> Option<[f64; 2]> {
    let near = || {
        let boxes = search.worst_closed(max, NEAR_LEAVES);
        Some(grid.maximize_near(f, &boxes, &opts.budget).0)
    };
    point
        .or_else(near)
        .filter(|&p| setup.region.contains_point(p))
}

fn finish(mut r: ConditionResult, search: Search) -> ConditionResult {
    r.boxes += search.boxes;
    r.seconds += search.seconds;
    if let Some(c) = &search.counterexample {
        r.counterexample = Some(c.clone());
        r.verdict = Verdict::Refuted;
    } else if search.stopped.is_none() {
        r.verdict = Verdict::Certified;
    } else {
        r.stopped = search.stopped;
    }
    r.evidence = Evidence::Cover(search);
    r
}

/// Proves the asked conditions.
pub fn certify(setup: &Setup, opts: &Options, progress: &dyn Progress) -> Outcome {
    let start = Instant::now();
    if opts.budget.expired() == Some(Stop::Arithmetic) {
        return unproved(opts, Stop::Arithmetic, start);
    }
    let mut ws = Ws::new(&setup.net);
    let v0 = jet(
        &setup.net,
        [iv(0.0, 0.0), iv(0.0, 0.0)],
        Order::Value,
        &mut ws,
    )
    .v;
    let shared = Shared {
        // A quarter of the memory budget for the jets the conditions share.
        jets: JetCache::new(opts.budget.max_memory / 4),
        grid: Grid::new(&setup.region, opts.samples, &setup.net),
    };
    // The conditions are independent proofs, proved at once (each in parallel inside), so
    // that the cores stay busy while one search's levels are narrow; the results are the
    // same as one after the other (the shared jets are the ones each would compute).
    let kinds = opts.claim.required();
    let results: Vec<ConditionResult> = kinds
        .par_iter()
        .with_max_len(1)
        .map(|&kind| {
            let progress = &Named {
                what: kind.name(),
                to: progress,
            };
            let t = Instant::now();
            let mut r = prove(setup, opts, progress, &shared, kind);
            r.seconds = t.elapsed().as_secs_f64();
            r
        })
        .collect();
    let verdict = Verdict::worst(results.iter().map(|r| r.verdict));
    Outcome {
        claim: opts.claim.clone(),
        conditions: results,
        verdict,
        v0: [v0.inf(), v0.sup()],
        seconds: start.elapsed().as_secs_f64(),
        shard: opts.shard,
    }
}

/// Nothing proved: every condition inconclusive, stopped by `why` before it began, and
/// V(0) known only to be a number.
fn unproved(opts: &Options, why: Stop, start: Instant) -> Outcome {
    Outcome {
        claim: opts.claim.clone(),
        conditions: (opts.claim.required().into_iter())
            .map(|kind| stopped(kind, why))
            .collect(),
        verdict: Verdict::Inconclusive,
        v0: [f64::MIN, f64::MAX],
        seconds: start.elapsed().as_secs_f64(),
        shard: opts.shard,
    }
}

/// A condition stopped by `why` before it began.
fn stopped(kind: ConditionKind, why: Stop) -> ConditionResult {
    ConditionResult {
        stopped: Some(why),
        ..ConditionResult::new(kind)
    }
}

/// What the conditions of one run share: the network's jets over boxes and at points (the
/// covers of decrease and controller_decrease judge many of the same boxes), and the
/// region's grid of float candidates with V's jets there (their float searches').
struct Shared<'a> {
    jets: JetCache,
    grid: Grid<'a>,
}

/// One condition's proof, on this thread's arithmetic if it is IEEE 754's default.
fn prove(
    setup: &Setup,
    opts: &Options,
    progress: &dyn Progress,
    shared: &Shared,
    kind: ConditionKind,
) -> ConditionResult {
    if opts.budget.expired() == Some(Stop::Arithmetic) {
        return stopped(kind, Stop::Arithmetic);
    }
    match kind {
        ConditionKind::Decrease => decrease(setup, opts, progress, shared),
        ConditionKind::Positivity => positivity(setup, opts, progress, &shared.grid),
        ConditionKind::Roa => roa(setup, opts, progress),
        ConditionKind::ControllerBound => controller_bound(setup),
        ConditionKind::ControllerDecrease => {
            // Proved again here (no boxes: one interval evaluation) rather than waited for.
            let bound_ok = controller_bound(setup).verdict;
            controller_decrease(setup, opts, progress, bound_ok, shared)
        }
    }
}

/// The float value of D̃ at the worst curvature (for the search of the worst point).
fn decrease_f64<'a>(
    setup: &'a Setup,
    kappas: &[f64],
) -> impl Fn([f64; 2], &Jet<f64>) -> f64 + Sync + 'a {
    let auth = setup.tan_max.inf() / setup.params.wheelbase.hi;
    let dist = setup.dist.map(|w| [w[0].sup(), w[1].sup()]);
    let kappas = kappas.to_vec();
    move |p, j| {
        let fx = Frenet::new(&mut F64, &p[0], &p[1]);
        kappas
            .iter()
            .map(|&k| decrease_tilde(&mut F64, &j.g, &fx, k, &auth, dist.as_ref()))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

fn decrease(
    setup: &Setup,
    opts: &Options,
    progress: &dyn Progress,
    shared: &Shared,
) -> ConditionResult {
    let mut r = ConditionResult::new(ConditionKind::Decrease);
    let judge = DecreaseJudge {
        jets: Some(&shared.jets),
        ..DecreaseJudge::new(setup)
    };
    let mut ws = Ws::new(&setup.net);
    if setup.params.r_in == 0.0 {
        if let Some(c) = judge.counterexample_at([0.0, 0.0], &mut ws) {
            r.counterexample = Some(c);
            r.verdict = Verdict::Refuted;
            return r;
        }
        r.note = Some(
            "r_in = 0: a C1 V attains its minimum over the closed disc; at an interior minimum grad V = 0 and D = 0, \
             so D < 0 on the whole disc is possible only if the minimum lies on the outer circle, where no region of \
             attraction exists. Not searched; use r_in > 0."
                .into(),
        );
        return r;
    }
    let f = decrease_f64(setup, &judge.kappas);
    let f = Objective::of_gradient(&f);
    let grid = &shared.grid;
    let attempt = || {
        full_search(setup, opts, grid, &f, |p, ws| {
            judge.counterexample_at(p, ws)
        })
    };
    let root = setup.region.root();
    let (search, point) = match cover(&judge, root, opts, progress, &mut r, &attempt) {
        Ok(found) => found,
        Err(c) => return refuted(r.kind, c),
    };
    let certified = search.extreme_bound(true);
    let p = witness(setup, opts, grid, (&search, true), point, &f);
    r = finish(r, search);
    if r.verdict == Verdict::Certified {
        if let (Some(hi), Some(p)) = (certified, p) {
            let attained = judge
                .kappas
                .iter()
                .map(|&k| judge.at_point(p, k, &mut ws).inf())
                .fold(f64::NEG_INFINITY, f64::max);
            r.margin = Some([
                setup.scale_by_speed(attained.min(hi), false),
                setup.scale_by_speed(hi, true),
            ]);
            r.witness = Some(p);
        }
    }
    r
}

/// A condition refuted by the float search's point, with nothing else to show (the boxes
/// the intervals judged before it are counted).
fn refuted(kind: ConditionKind, why: Refutation) -> ConditionResult {
    let mut r = ConditionResult::new(kind);
    r.counterexample = Some(why.counterexample);
    r.verdict = Verdict::Refuted;
    r.boxes = why.boxes;
    r
}

fn positivity(
    setup: &Setup,
    opts: &Options,
    progress: &dyn Progress,
    grid: &Grid,
) -> ConditionResult {
    let mut r = ConditionResult::new(ConditionKind::Positivity);
    let judge = LevelJudge {
        setup,
        shape: setup.region,
        side: Side::Above,
        level: 0.0,
        refute: true,
    };
    let f = Objective::of_value(&|_, j| -j.v);
    let attempt = || {
        full_search(setup, opts, grid, &f, |p, ws| {
            let vp = judge.value_at(p, ws);
            (setup.region.contains_point(p) && vp.sup() <= 0.0).then(|| Counterexample {
                state: p,
                value: [vp.inf(), vp.sup()],
                at: String::new(),
                circle_angle: None,
            })
        })
    };
    let root = setup.region.root();
    let (search, point) = match cover(&judge, root, opts, progress, &mut r, &attempt) {
        Ok(found) => found,
        Err(c) => return refuted(r.kind, c),
    };
    let certified = search.extreme_bound(false);
    let p = witness(setup, opts, grid, (&search, false), point, &f);
    r = finish(r, search);
    if r.verdict == Verdict::Certified {
        if let (Some(lo), Some(p)) = (certified, p) {
            let vp = judge.value_at(p, &mut Ws::new(&setup.net));
            r.margin = Some([lo, vp.sup().max(lo)]);
            r.witness = Some(p);
        }
    }
    r
}

fn roa(setup: &Setup, opts: &Options, progress: &dyn Progress) -> ConditionResult {
    let mut r = ConditionResult::new(ConditionKind::Roa);
    let p = &setup.params;
    let (disc, circle) = (Shape::Disc { r: p.r_in }, Shape::Circle { r: p.r_out });
    let mut ws = Ws::new(&setup.net);
    let net = &setup.net;
    // Float estimates: the largest V on the disc, the smallest on the circle (by angle).
    let value = Objective::of_value(&|_, j| j.v);
    let (pin, vin) = sampling::maximize(&disc, opts.samples, net, &value, &opts.budget);
    // V on the outer circle at angles, in blocks of points (each point's own bits).
    let mut batch = Batch::new(net);
    let on_circle = |phi: f64| [p.r_out * float::cos(phi), p.r_out * float::sin(phi)];
    let n_phi = 16 * opts.samples;
    let phis: Vec<f64> = (0..n_phi)
        .map(|i| {
            -std::f64::consts::PI + 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / n_phi as f64
        })
        .collect();
    let pts: Vec<[f64; 2]> = phis.iter().map(|&phi| on_circle(phi)).collect();
    let (mut phi_best, mut vout) = (0.0, f64::INFINITY);
    for (&phi, j) in phis.iter().zip(batch.eval(net, &pts, false)) {
        if j.v < vout {
            (phi_best, vout) = (phi, j.v);
        }
    }
    let mut step = std::f64::consts::PI / n_phi as f64;
    for _ in 0..50 {
        for s in [-step, step] {
            let v = batch.eval(net, &[on_circle(phi_best + s)], false)[0].v;
            if v < vout {
                (phi_best, vout) = (phi_best + s, v);
            }
        }
        step *= 0.6;
    }
    let lj = |shape, side, level| LevelJudge {
        setup,
        shape,
        side,
        level,
        refute: false,
    };
    let v_in = lj(disc, Side::Below, 0.0).value_at(pin, &mut ws);
    let out_box = circle_point(p.r_out, phi_best).expect("|phi| <= pi");
    let v_out = lj(circle, Side::Above, 0.0).value_over(&out_box, &mut ws);
    let in_ok = disc.contains_point(pin);
    if in_ok && v_in.inf() >= v_out.sup() {
        r.verdict = Verdict::Refuted;
        r.counterexample = Some(Counterexample {
            state: pin,
            value: [v_in.inf(), v_in.sup()],
            at: format!(
                "V here >= V(r_out cos {phi_best}, r_out sin {phi_best}) on the outer circle, enclosed in [{}, {}]: \
                 beta_in >= beta*, no region of attraction",
                v_out.inf(),
                v_out.sup()
            ),
            circle_angle: Some(phi_best),
        });
        return r;
    }
    let tau = 0.5 * (vin.max(v_in.inf()) + vout.min(v_out.sup()));
    let (j_disc, j_circle) = (lj(disc, Side::Below, tau), lj(circle, Side::Above, tau));
    // The float search has run: its point is what the covers report.
    let found = || Ok(pin);
    let s_disc = cover(&j_disc, disc.root(), opts, progress, &mut r, &found);
    let s_circle = cover(&j_circle, circle.root(), opts, progress, &mut r, &found);
    let (s_disc, s_circle) = match (s_disc, s_circle) {
        (Ok(d), Ok(c)) => (d.0, c.0),
        (Err(c), _) | (_, Err(c)) => return refuted(r.kind, c),
    };
    r.boxes = s_disc.boxes + s_circle.boxes;
    let done = s_disc.stopped.is_none() && s_circle.stopped.is_none();
    if done {
        r.verdict = Verdict::Certified;
        let b_in = s_disc.extreme_bound(true).unwrap_or(tau);
        let b_out = s_circle.extreme_bound(false).unwrap_or(tau);
        let lo = (iv(b_out, b_out) - iv(b_in, b_in)).inf();
        let hi = (v_out - v_in).sup();
        r.margin = Some([lo, hi.max(lo)]);
        r.witness = Some(pin);
    } else {
        r.stopped = s_disc.stopped.or(s_circle.stopped);
        r.note = Some(format!("could not separate the levels at tau = {tau}"));
    }
    r.evidence = Evidence::Levels {
        tau,
        outer_angle: phi_best,
        disc: s_disc,
        circle: s_circle,
    };
    r
}

fn controller_bound(setup: &Setup) -> ConditionResult {
    let mut r = ConditionResult::new(ConditionKind::ControllerBound);
    let Some(k) = setup.controller else {
        r.note = Some(
            "no linear controller given (--controller k1,k2 or a controller entry in the model)"
                .into(),
        );
        return r;
    };
    let m = max_steering(&k, setup.params.r_out);
    let u = iv(setup.params.max_steer, setup.params.max_steer);
    let gap = u - m;
    if m.sup() <= setup.params.max_steer {
        r.verdict = Verdict::Certified;
        r.margin = Some([gap.inf(), gap.sup()]);
        r.evidence = Evidence::Bound { upper: m.sup() };
    } else {
        let p = worst_point(&k, setup.params.r_out);
        let ux = (iv(k.k[0], k.k[0]) * iv(p[0], p[0]) + iv(k.k[1], k.k[1]) * iv(p[1], p[1])).abs();
        if setup.region.contains_point(p) && ux.inf() > setup.params.max_steer {
            r.verdict = Verdict::Refuted;
            r.counterexample = Some(Counterexample {
                state: p,
                value: [ux.inf(), ux.sup()],
                at: format!("|k.x| exceeds max_steer = {}", setup.params.max_steer),
                circle_angle: None,
            });
        } else {
            r.note = Some(format!(
                "max |k.x| = r_out |k| in [{}, {}] touches max_steer",
                m.inf(),
                m.sup()
            ));
        }
    }
    r
}

fn controller_decrease(
    setup: &Setup,
    opts: &Options,
    progress: &dyn Progress,
    bound: Verdict,
    shared: &Shared,
) -> ConditionResult {
    let mut r = ConditionResult::new(ConditionKind::ControllerDecrease);
    let Some(k) = setup.controller else {
        r.note = Some(
            "no linear controller given (--controller k1,k2 or a controller entry in the model)"
                .into(),
        );
        return r;
    };
    if bound != Verdict::Certified {
        r.note = Some("not attempted: the law is not proved to stay within the steering limits (controller_bound)".into());
        return r;
    }
    let judge = ControllerJudge {
        setup,
        k,
        shape: setup.region,
        jets: Some(&shared.jets),
    };
    let mut ws = Ws::new(&setup.net);
    let kappas = setup.kappas.clone();
    let f = |p: [f64; 2], j: &Jet<f64>| {
        let fx = Frenet::new(&mut F64, &p[0], &p[1]);
        let tu = float::tan(k.k[0] * p[0] + k.k[1] * p[1]);
        let mut worst = f64::NEG_INFINITY;
        for &kap in &kappas {
            for l in setup.params.wheelbase.endpoints() {
                worst = worst.max(lie_tilde(&mut F64, &j.g, &fx, kap, &tu, &(1.0 / l)));
            }
        }
        worst
    };
    let f = Objective::of_gradient(&f);
    let grid = &shared.grid;
    let attempt = || {
        full_search(setup, opts, grid, &f, |p, ws| {
            judge.counterexample_at(p, ws)
        })
    };
    let root = setup.region.root();
    let (search, point) = match intervals_first(&judge, root, opts, progress, &attempt) {
        Ok(found) => found,
        Err(c) => return refuted(r.kind, c),
    };
    let certified = search.extreme_bound(true);
    let p = witness(setup, opts, grid, (&search, true), point, &f);
    r = finish(r, search);
    if r.verdict == Verdict::Certified {
        if let (Some(hi), Some(p)) = (certified, p) {
            let att = judge.at_point(p, &mut ws).min(hi);
            r.margin = Some([
                setup.scale_by_speed(att, false),
                setup.scale_by_speed(hi, true),
            ]);
            r.witness = Some(p);
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conditions::Setup;
    use std::sync::Mutex;

    /// Every report, with the name it came under.
    struct Record(Mutex<Vec<(String, usize, usize)>>);

    impl Progress for Record {
        fn level(&self, _: usize, _: usize) {
            panic!("a level reported without a name")
        }
        fn level_of(&self, what: &str, judged: usize, frontier: usize) {
            let mut r = self.0.lock().unwrap();
            r.push((what.to_string(), judged, frontier));
        }
    }

    /// The conditions are proved at once: each search's levels come under its own name,
    /// and a condition proved by one search reports exactly the boxes it judged.
    #[test]
    fn each_conditions_progress_comes_under_its_name() {
        let file = |f: &str| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(f);
        let m = clfcert_input::model::load_model(&file("certificates/paper_car_2x16x16.json"));
        let car = clfcert_input::vehicle::load_vehicle(&file("certificates/paper_car.toml"));
        let (m, car) = (m.unwrap(), car.unwrap());
        let setup = Setup::new(m.network, car, m.controller);
        let record = Record(Mutex::new(Vec::new()));
        let out = certify(&setup, &Options::new(Claim::ClosedLoop), &record);
        let reports = record.0.into_inner().unwrap();
        for c in &out.conditions {
            let mine: Vec<_> = reports.iter().filter(|r| r.0 == c.kind.name()).collect();
            assert_eq!(mine.is_empty(), c.boxes == 0, "{}: {mine:?}", c.kind.name());
            if matches!(
                c.kind,
                ConditionKind::Decrease | ConditionKind::ControllerDecrease
            ) {
                let last = mine.last().unwrap();
                assert_eq!(last.1 + last.2, c.boxes, "{}", c.kind.name());
            }
        }
        let named = |r: &(String, usize, usize)| ConditionKind::ALL.iter().any(|k| k.name() == r.0);
        assert!(reports.iter().all(named), "{reports:?}");
    }
}
