//! The residual pass: leaves that interval arithmetic left open at the minimum width go to
//! z3 ([`crate::smt`]).
//!
//! For each open leaf and each claim (both curvature endpoints for decrease): `unsat` closes
//! it (`by: "smt"`, the query text kept for the certificate); `sat` gives a candidate point
//! that is re-checked with interval arithmetic — a real counterexample refutes the condition,
//! otherwise the leaf is split (up to `depth` more levels, the relaxations being tighter on
//! smaller boxes) and the halves are queried; `unknown` or a time-out leaves it open. Leaves
//! are resolved in parallel and grafted back in leaf order, so the result is deterministic
//! given z3's answers.

#![deny(clippy::disallowed_methods)] // libm refused: clfcert_core::float (docs/determinism.md)

use crate::bnb::{Graft, Progress, Search, Stop};
use crate::conditions::decrease::DecreaseJudge;
use crate::conditions::level::{LevelJudge, Side};
use crate::conditions::{Setup, Ws};
use crate::smt::encode::{Claim, query};
use crate::smt::{Answer, available, solve, timeout_before};
use clfcert_cert::{Box2, Counterexample, Method, Shape};
use clfcert_core::region::{BoxOps, ShapeOps};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// How z3 is used.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Z3Options {
    /// Time-out per query, ms.
    pub timeout_ms: u32,
    /// Extra split levels below the minimum width after an unconfirmed `sat`.
    pub depth: u32,
    /// The run's deadline: no query is sent after it, and each gets at most the time left.
    #[serde(skip)]
    pub deadline: Option<Instant>,
    /// Set to stop: no query is sent after it.
    #[serde(skip)]
    pub cancel: crate::cancel::Cancel,
}

impl Default for Z3Options {
    fn default() -> Self {
        Z3Options {
            timeout_ms: 5_000,
            depth: 3,
            deadline: None,
            cancel: crate::cancel::Cancel::default(),
        }
    }
}

impl Z3Options {
    /// The time-out of the next query: the per-query one, cut to the time left before the
    /// deadline; `None` once the deadline has passed.
    fn query_timeout(&self) -> Option<u32> {
        if self.cancel.is_set() {
            return None;
        }
        timeout_before(self.timeout_ms, self.deadline)
    }
}

/// What z3 did in one pass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Z3Stats {
    pub queries: usize,
    pub unsat: usize,
    /// `sat` with a candidate the interval check confirmed (a counterexample).
    pub sat_confirmed: usize,
    /// `sat` with a candidate the interval check did not confirm (relaxation gap).
    pub sat_unconfirmed: usize,
    pub unknown: usize,
    /// Leaves closed by z3.
    pub closed: usize,
    /// Queries not sent because the deadline had passed (their boxes stay open).
    #[serde(default)]
    pub skipped: usize,
    /// libz3 could not be opened ([`crate::smt::available`] says why): no query was sent
    /// and the residual boxes stay open.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub unavailable: bool,
    pub seconds: f64,
}

impl Z3Stats {
    pub fn add(&mut self, o: &Z3Stats) {
        self.queries += o.queries;
        self.unsat += o.unsat;
        self.sat_confirmed += o.sat_confirmed;
        self.sat_unconfirmed += o.sat_unconfirmed;
        self.unknown += o.unknown;
        self.closed += o.closed;
        self.skipped += o.skipped;
        self.unavailable |= o.unavailable;
        self.seconds += o.seconds;
    }
}

/// A condition as z3 sees it.
pub trait Residual: Sync {
    fn setup(&self) -> &Setup;
    fn shape(&self) -> Shape;
    /// The claims to prove on every box.
    fn claims(&self) -> Vec<Claim>;
    /// The bound recorded for a leaf closed by z3 (the strict level of the claim).
    fn level(&self) -> f64;
    /// A rigorously checked counterexample at `p`, if it is one.
    fn check_point(&self, p: [f64; 2], ws: &mut Ws) -> Option<Counterexample>;
    /// Whether the SMT encoding states this judge's claim (it encodes the decrease condition
    /// with the setup's authority, 0 as the bound and no level cap).
    fn supported(&self) -> bool {
        true
    }
}

impl Residual for DecreaseJudge<'_> {
    fn setup(&self) -> &Setup {
        self.setup
    }
    fn shape(&self) -> Shape {
        self.shape
    }
    fn claims(&self) -> Vec<Claim> {
        self.kappas
            .iter()
            .map(|&kappa| Claim::Decrease { kappa })
            .collect()
    }
    fn level(&self) -> f64 {
        0.0
    }
    fn check_point(&self, p: [f64; 2], ws: &mut Ws) -> Option<Counterexample> {
        self.counterexample_at(p, ws)
    }
    fn supported(&self) -> bool {
        self.below == 0.0 && self.cap.is_none() && self.authority == self.setup.authority
    }
}

impl Residual for LevelJudge<'_> {
    fn setup(&self) -> &Setup {
        self.setup
    }
    fn shape(&self) -> Shape {
        self.shape
    }
    fn claims(&self) -> Vec<Claim> {
        vec![match self.side {
            Side::Above => Claim::Above(self.level),
            Side::Below => Claim::Below(self.level),
        }]
    }
    fn level(&self) -> f64 {
        self.level
    }
    fn check_point(&self, p: [f64; 2], ws: &mut Ws) -> Option<Counterexample> {
        if !self.refute || !self.shape.contains_point(p) {
            return None;
        }
        let v = self.value_at(p, ws);
        let wrong = match self.side {
            Side::Above => v.sup() <= self.level,
            Side::Below => v.inf() >= self.level,
        };
        wrong.then(|| Counterexample {
            state: p,
            value: [v.inf(), v.sup()],
            at: String::new(),
            circle_angle: None,
        })
    }
}

/// Resolves one box: a graft for its leaf, a counterexample if one was confirmed.
fn resolve<R: Residual>(
    r: &R,
    b: Box2,
    depth: u32,
    o: &Z3Options,
    st: &mut Z3Stats,
    ws: &mut Ws,
) -> (Graft, Option<Counterexample>) {
    let open = Graft::Leaf {
        by: Method::Open,
        bound: f64::NAN,
        smt: vec![],
    };
    if !r.supported() {
        return (open, None);
    }
    let mut texts = Vec::new();
    let mut unconfirmed = false;
    for claim in r.claims() {
        let Some(timeout) = o.query_timeout() else {
            st.skipped += 1;
            return (open, None);
        };
        let Some(text) = query(r.setup(), r.shape(), &b, claim) else {
            return (open, None);
        };
        st.queries += 1;
        match solve(&text, timeout) {
            Answer::Unsat => {
                st.unsat += 1;
                texts.push(text);
            }
            Answer::Sat { d, t } => {
                if d.is_finite() && t.is_finite() {
                    if let Some(c) = r.check_point([d, t], ws) {
                        st.sat_confirmed += 1;
                        return (open, Some(c));
                    }
                }
                st.sat_unconfirmed += 1;
                unconfirmed = true;
                break;
            }
            Answer::Unknown(_) => {
                st.unknown += 1;
                return (open, None);
            }
        }
    }
    if !unconfirmed {
        st.closed += 1;
        return (
            Graft::Leaf {
                by: Method::Smt,
                bound: r.level(),
                smt: texts,
            },
            None,
        );
    }
    let dim = b.widest();
    if depth >= o.depth || !b.splittable(dim) {
        return (open, None);
    }
    let (lo, hi) = b.split(dim);
    let (gl, cl) = resolve(r, lo, depth + 1, o, st, ws);
    if cl.is_some() {
        return (open, cl);
    }
    let (gh, ch) = resolve(r, hi, depth + 1, o, st, ws);
    if ch.is_some() {
        return (open, ch);
    }
    (
        Graft::Split {
            dim,
            lo: Box::new(gl),
            hi: Box::new(gh),
        },
        None,
    )
}

/// Sends the open leaves of `search` to z3 (only when the search stopped at the minimum
/// width: leaves left by a budget stay open) and grafts the results back.
pub fn resolve_open<R: Residual>(
    r: &R,
    search: &mut Search,
    o: &Z3Options,
    progress: &dyn Progress,
) -> Z3Stats {
    if search.stopped != Some(Stop::MinWidth) || search.counterexample.is_some() {
        return Z3Stats::default();
    }
    resolve_leaves(r, search, o, progress)
}

/// Sends every open leaf of `search` to z3 and grafts the results back; `progress` hears
/// of each leaf done.
pub fn resolve_leaves<R: Residual>(
    r: &R,
    search: &mut Search,
    o: &Z3Options,
    progress: &dyn Progress,
) -> Z3Stats {
    let start = Instant::now();
    let open: Vec<(u32, Box2)> = search
        .tree
        .leaves()
        .into_iter()
        .filter(|l| l.by == Method::Open)
        .map(|l| (l.node, l.b))
        .collect();
    if !open.is_empty() && available().is_err() {
        search.stopped = Some(Stop::MinWidth);
        return Z3Stats {
            unavailable: true,
            ..Z3Stats::default()
        };
    }
    let done = AtomicUsize::new(0);
    progress.smt(0, open.len());
    let results: Vec<(u32, Graft, Option<Counterexample>, Z3Stats)> = open
        .par_iter()
        .map_init(
            || Ws::new(&r.setup().net),
            |ws, &(node, b)| {
                let mut st = Z3Stats::default();
                let (g, c) = resolve(r, b, 0, o, &mut st, ws);
                progress.smt(done.fetch_add(1, Ordering::Relaxed) + 1, open.len());
                (node, g, c, st)
            },
        )
        .collect();
    let mut stats = Z3Stats::default();
    for (node, g, c, st) in results {
        stats.add(&st);
        if c.is_some() && search.counterexample.is_none() {
            search.counterexample = c;
        }
        search.tree.graft(node as usize, g);
    }
    let still_open = search.tree.leaves().iter().any(|l| l.by == Method::Open);
    search.stopped = if search.counterexample.is_some() || !still_open {
        None
    } else if stats.skipped > 0 {
        Some(Stop::Timeout)
    } else {
        Some(Stop::MinWidth)
    };
    stats.seconds = start.elapsed().as_secs_f64();
    stats
}

/// The z3-only engine: the root split into a grid of 2^depth boxes (alternating d and θ),
/// boxes disjoint from the set dropped, one query per remaining box (no further splits).
pub fn z3_engine<R: Residual>(
    r: &R,
    root: Box2,
    depth: u32,
    o: &Z3Options,
    progress: &dyn Progress,
) -> (Search, Z3Stats) {
    use crate::bnb::{Node, Tree};
    use clfcert_core::region::Overlap;
    let start = Instant::now();
    let mut tree = Tree {
        boxes: vec![root],
        nodes: vec![Node::Leaf {
            by: Method::Open,
            bound: f64::NAN,
        }],
        smt: Default::default(),
    };
    let mut level = vec![0usize];
    for k in 0..depth {
        let mut next = Vec::new();
        for i in level {
            let g = Graft::Split {
                dim: (k % 2) as usize,
                lo: Box::new(Graft::Leaf {
                    by: Method::Open,
                    bound: f64::NAN,
                    smt: vec![],
                }),
                hi: Box::new(Graft::Leaf {
                    by: Method::Open,
                    bound: f64::NAN,
                    smt: vec![],
                }),
            };
            tree.graft(i, g);
            if let Node::Split { left, .. } = tree.nodes[i] {
                next.extend([left as usize, left as usize + 1]);
            }
        }
        level = next;
    }
    for &i in &level {
        if r.shape().overlap(&tree.boxes[i]) == Overlap::Disjoint {
            tree.nodes[i] = Node::Leaf {
                by: Method::Outside,
                bound: f64::NAN,
            };
        }
    }
    let boxes = tree.boxes.len();
    let mut search = Search {
        tree,
        counterexample: None,
        boxes,
        stopped: Some(Stop::MinWidth),
        seconds: 0.0,
    };
    let o = Z3Options { depth: 0, ..*o };
    let stats = resolve_leaves(r, &mut search, &o, progress);
    search.seconds = start.elapsed().as_secs_f64();
    (search, stats)
}

/// The outcome of re-proving interval-closed leaves with z3.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CrossCheck {
    pub checked: usize,
    /// z3 answered unsat: both engines prove the leaf.
    pub agreed: usize,
    /// z3 answered sat with a candidate the interval check does not confirm (z3's
    /// relaxation is looser than the interval proof on that box; no contradiction).
    pub unconfirmed: usize,
    pub unknown: usize,
    /// z3 found a confirmed counterexample inside a leaf intervals closed: a bug.
    pub disagreements: Vec<String>,
    /// libz3 could not be opened: no leaf was re-proved.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub unavailable: bool,
}

/// Re-proves `n` leaves closed by interval arithmetic (evenly spread in leaf order) with z3.
pub fn cross_check<R: Residual>(r: &R, search: &Search, n: usize, o: &Z3Options) -> CrossCheck {
    let closed: Vec<Box2> = search
        .tree
        .leaves()
        .into_iter()
        .filter(|l| matches!(l.by, Method::Interval | Method::MeanValue))
        .map(|l| l.b)
        .collect();
    let n = n.min(closed.len());
    if n > 0 && available().is_err() {
        return CrossCheck {
            unavailable: true,
            ..CrossCheck::default()
        };
    }
    let picks: Vec<Box2> = (0..n)
        .map(|i| closed[i * closed.len() / n.max(1)])
        .collect();
    let results: Vec<(Answer, Option<Counterexample>)> = picks
        .par_iter()
        .map_init(
            || Ws::new(&r.setup().net),
            |ws, b| {
                for claim in r.claims() {
                    let Some(timeout) = o.query_timeout() else {
                        return (Answer::Unknown("deadline".into()), None);
                    };
                    let Some(text) = query(r.setup(), r.shape(), b, claim) else {
                        continue;
                    };
                    match solve(&text, timeout) {
                        Answer::Unsat => continue,
                        Answer::Sat { d, t } => {
                            let c = if d.is_finite() && t.is_finite() {
                                r.check_point([d, t], ws)
                            } else {
                                None
                            };
                            return (Answer::Sat { d, t }, c);
                        }
                        a => return (a, None),
                    }
                }
                (Answer::Unsat, None)
            },
        )
        .collect();
    let mut cc = CrossCheck {
        checked: n,
        ..Default::default()
    };
    for ((a, c), b) in results.into_iter().zip(&picks) {
        match (a, c) {
            (Answer::Unsat, _) => cc.agreed += 1,
            (Answer::Sat { .. }, Some(c)) => cc.disagreements.push(format!(
                "leaf d in [{}, {}], theta in [{}, {}] was closed by intervals, but z3 found the counterexample {:?} (value {:?})",
                b.d.lo, b.d.hi, b.t.lo, b.t.hi, c.state, c.value
            )),
            (Answer::Sat { .. }, None) => cc.unconfirmed += 1,
            (Answer::Unknown(_), _) => cc.unknown += 1,
        }
    }
    cc
}
