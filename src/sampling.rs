//! Float-only search for extreme points: where a condition is closest to failing. Sampling
//! never decides a verdict; it only proposes points that interval arithmetic then checks
//! (a counterexample, or the attained side of a margin).

#![deny(clippy::disallowed_methods)] // libm refused: clfcert_core::float (docs/determinism.md)

use crate::bnb::Budget;
use clfcert_cert::{Box2, Shape};
use clfcert_core::float;
use clfcert_core::network::Jet;
use clfcert_core::network::batch::{BLOCK, Batch};
use clfcert_core::region::{BoxOps, ShapeOps};
use clfcert_input::network::Network;
use std::borrow::Cow;
use std::sync::OnceLock;

/// A float objective: `f` of a point and of V's jet there, V alone or, with `gradient`,
/// V and ∇V. The searches evaluate the network at many points at once ([`Batch`]: the bits of
/// a point's own evaluation), then `f` at each point.
#[derive(Clone, Copy)]
pub struct Objective<'a> {
    gradient: bool,
    f: &'a (dyn Fn([f64; 2], &Jet<f64>) -> f64 + Sync),
}

impl<'a> Objective<'a> {
    /// `f` of the point and of V and ∇V there.
    pub fn of_gradient(f: &'a (dyn Fn([f64; 2], &Jet<f64>) -> f64 + Sync)) -> Self {
        Objective { gradient: true, f }
    }

    /// `f` of the point and of V there (the jet's gradient entries are zeros).
    pub fn of_value(f: &'a (dyn Fn([f64; 2], &Jet<f64>) -> f64 + Sync)) -> Self {
        Objective { gradient: false, f }
    }
}

/// An objective with its network and its scratch space (one per thread).
struct Eval<'a> {
    net: &'a Network,
    obj: Objective<'a>,
    batch: Batch,
    vals: Vec<f64>,
}

impl<'a> Eval<'a> {
    fn new(net: &'a Network, obj: Objective<'a>) -> Self {
        Eval {
            net,
            obj,
            batch: Batch::new(net),
            vals: Vec::new(),
        }
    }

    /// The objective at each point, in order.
    fn all(&mut self, pts: &[[f64; 2]]) -> &[f64] {
        let jets = self.batch.eval(self.net, pts, self.obj.gradient);
        self.vals.clear();
        let f = self.obj.f;
        self.vals
            .extend(pts.iter().zip(jets).map(|(p, j)| f(*p, j)));
        &self.vals
    }

    fn at(&mut self, p: [f64; 2]) -> f64 {
        self.all(&[p])[0]
    }
}

/// Points of an n×n grid over the shape's root square that lie in the shape (by a float
/// test; candidates only). For a circle: n·4 points on the circle.
pub fn candidates(shape: &Shape, n: usize) -> Vec<[f64; 2]> {
    match *shape {
        Shape::Circle { r } => (0..4 * n)
            .map(|i| {
                let phi = -std::f64::consts::PI
                    + 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / (4 * n) as f64;
                [r * float::cos(phi), r * float::sin(phi)]
            })
            .collect(),
        _ => {
            let root = shape.root();
            let (lo, inner, outer) = match *shape {
                Shape::Annulus { r_in, r_out } => (root.d.lo, r_in, r_out),
                Shape::Disc { r } => (root.d.lo, 0.0, r),
                Shape::Circle { .. } => unreachable!(),
            };
            let w = root.width(0);
            let mut v = Vec::with_capacity(n * n);
            for i in 0..n {
                for k in 0..n {
                    let p = [
                        lo + w * (i as f64 + 0.5) / n as f64,
                        lo + w * (k as f64 + 0.5) / n as f64,
                    ];
                    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
                    if r >= inner && r <= outer {
                        v.push(p);
                    }
                }
            }
            // Extremes often lie on the boundary circles: sample them too.
            for r in [inner, outer] {
                if r > 0.0 {
                    for i in 0..8 * n {
                        let phi = 2.0 * std::f64::consts::PI * (i as f64 + 0.25) / (8 * n) as f64;
                        v.push(project(shape, [r * float::cos(phi), r * float::sin(phi)]));
                    }
                }
            }
            if v.is_empty() {
                v.push([inner.max(0.0), 0.0]);
            }
            v
        }
    }
}

/// Projects a point onto the shape (float; for keeping local search inside it).
pub fn project(shape: &Shape, p: [f64; 2]) -> [f64; 2] {
    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
    let (lo, hi) = match *shape {
        Shape::Annulus { r_in, r_out } => (r_in, r_out),
        Shape::Disc { r } => (0.0, r),
        Shape::Circle { r } => (r, r),
    };
    if r == 0.0 {
        return if lo > 0.0 { [lo, 0.0] } else { p };
    }
    let t = r.clamp(lo, hi) / r;
    [p[0] * t, p[1] * t]
}

/// Moves a point radially, by a relative 1e-9 or less, until [`Shape::contains_point`]
/// proves it inside the shape (boundary points from the projection usually are not).
pub fn settle(shape: &Shape, p: [f64; 2]) -> [f64; 2] {
    if shape.contains_point(p) {
        return p;
    }
    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
    let (lo, hi) = match *shape {
        Shape::Annulus { r_in, r_out } => (r_in, r_out),
        Shape::Disc { r } => (0.0, r),
        Shape::Circle { .. } => return p,
    };
    if r == 0.0 {
        return p;
    }
    for eps in [1e-12, 1e-10, 1e-9, 1e-7] {
        let target = r.clamp(lo * (1.0 + eps), hi * (1.0 - eps));
        let q = [p[0] * target / r, p[1] * target / r];
        if shape.contains_point(q) {
            return q;
        }
    }
    p
}

/// The eight unit directions at multiples of 45°. (Sixteen were tried before the pattern
/// moves: ridges no direction follows are climbed by those.)
const DIRECTIONS: [[f64; 2]; 8] = {
    const S: f64 = std::f64::consts::FRAC_1_SQRT_2;
    [
        [1.0, 0.0],
        [S, S],
        [0.0, 1.0],
        [-S, S],
        [-1.0, 0.0],
        [-S, -S],
        [0.0, -1.0],
        [S, -S],
    ]
};

/// One start's pattern search: its best point and value so far, its step, and the rounds
/// it has had.
struct Walk {
    best: [f64; 2],
    val: f64,
    step: f64,
    rounds: usize,
}

impl Walk {
    fn new(best: [f64; 2], val: f64, step: f64) -> Walk {
        Walk {
            best,
            val,
            step,
            rounds: 0,
        }
    }
}

/// Rounds of a pattern search.
const ROUNDS: usize = 60;

/// Pattern searches (float), staying in the shape, in lockstep. Each round of a walk tries
/// the eight directions and the point moved onto the shape's circles ([`onto_circles`]),
/// taken in that order, then, after a gain, the pattern moves along it
/// ([`pattern_moves`]). A walk stops when its step is below 1e-8 of the shape's size,
/// after 60 rounds, once the budget has run out, or (with [`Walks::Retiring`]) once it has
/// come near a walk as good ([`retire_duplicates`]). Each round's points of all the walks
/// still going are evaluated together, in whole blocks of the network's batch evaluation,
/// and so are their pattern moves ([`Batch`] gives each point its own bits). On one
/// thread: the conditions' searches run at once and keep the cores busy (the rounds'
/// batches in parallel gave no gain that could be measured, 2026-12-25).
fn walk_all(shape: &Shape, ev: &mut Eval, walks: &mut [Walk], budget: &Budget, retire: Walks) {
    let stop = 1e-8 * shape.root().width(0);
    let (mut pts, mut ends) = (Vec::new(), Vec::new());
    loop {
        if retire == Walks::Retiring {
            retire_duplicates(walks);
        }
        let live = |w: &&mut Walk| w.rounds < ROUNDS && w.step > stop;
        let mut going: Vec<&mut Walk> = walks.iter_mut().filter(live).collect();
        if going.is_empty() || budget.expired().is_some() {
            return;
        }
        pts.clear();
        ends.clear();
        for w in &going {
            let b = w.best;
            let steps =
                DIRECTIONS.map(|d| project(shape, [b[0] + w.step * d[0], b[1] + w.step * d[1]]));
            pts.extend(steps.into_iter().chain(onto_circles(shape, b)));
            ends.push(pts.len());
        }
        let vals = ev.all(&pts);
        let mut moving = Vec::new();
        for (k, w) in going.iter_mut().enumerate() {
            let (base, from) = (w.best, if k == 0 { 0 } else { ends[k - 1] });
            w.rounds += 1;
            for (&q, &fq) in pts[from..ends[k]].iter().zip(&vals[from..ends[k]]) {
                if fq > w.val {
                    (w.best, w.val) = (q, fq);
                }
            }
            if w.best == base {
                w.step *= 0.5;
            } else {
                moving.push((k, [w.best[0] - base[0], w.best[1] - base[1]]));
            }
        }
        pattern_moves(shape, ev, &mut going, moving);
    }
}

/// Ends the walks that have come within a quarter of the smaller step of a better walk (or
/// of an equal one earlier in order) whose value is within a relative 1e-6 of theirs: the
/// two stand on one hill at one height and resolution, and would climb it alike. Most of
/// the witness search's starts end on a few maxima, so most walks end so. Both tests are
/// needed (measured on the shipped models, 2026-12-25): within a whole step, or at any
/// value, walks on neighbouring ridges of D̃'s maximum over κ met too, and decrease
/// witnesses came out up to 1.4 % short; with both, the margins' attained sides moved by at
/// most a relative 6e-14.
fn retire_duplicates(walks: &mut [Walk]) {
    for k in 0..walks.len() {
        let w = &walks[k];
        let beats = |(j, o): (usize, &Walk)| {
            let apart = float::hypot(o.best[0] - w.best[0], o.best[1] - w.best[1]);
            j != k
                && apart <= 0.25 * w.step.min(o.step)
                && o.val - w.val <= 1e-6 * w.val.abs()
                && (o.val > w.val || (o.val == w.val && j < k))
        };
        if w.rounds < ROUNDS && walks.iter().enumerate().any(beats) {
            walks[k].rounds = ROUNDS;
        }
    }
}

/// Whether walks that meet a walk as good stop early ([`retire_duplicates`]): in the
/// witness search, whose point is only reported. The searches whose point decides something
/// (a counterexample to try, the ROA level's estimate, `analyze`'s figures, and through
/// them a training run) take every walk to its end, so their points do not depend on it.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Walks {
    ToTheEnd,
    Retiring,
}

/// Hooke and Jeeves's pattern moves of the walks that gained in a round, `(walk,
/// displacement)`: on along the round's displacement, doubling it while that gains (the
/// way along a ridge no pattern direction follows), at most 30 times; all the walks' moves
/// evaluated together.
fn pattern_moves(
    shape: &Shape,
    ev: &mut Eval,
    walks: &mut [&mut Walk],
    mut moving: Vec<(usize, [f64; 2])>,
) {
    let mut qs = Vec::with_capacity(moving.len());
    for _ in 0..30 {
        if moving.is_empty() {
            return;
        }
        qs.clear();
        qs.extend(moving.iter().map(|&(k, d)| {
            let b = walks[k].best;
            project(shape, [b[0] + d[0], b[1] + d[1]])
        }));
        let vals = ev.all(&qs);
        let mut at = (qs.iter()).zip(vals);
        moving.retain_mut(|(k, d)| {
            let (&q, &fq) = at.next().expect("one point per moving walk");
            let w = &mut walks[*k];
            let gains = fq > w.val;
            if gains {
                (w.best, w.val, *d) = (q, fq, [2.0 * d[0], 2.0 * d[1]]);
            }
            gains
        });
    }
}

/// The point moved radially onto each circle bounding the shape (none for a circle, whose
/// points are on it): extremes often lie on them, at the end of a radial ridge that the
/// pattern steps climb slowly.
fn onto_circles(shape: &Shape, p: [f64; 2]) -> impl Iterator<Item = [f64; 2]> {
    let r = float::hypot(p[0], p[1]);
    let radii = match *shape {
        Shape::Annulus { r_in, r_out } => [r_in, r_out],
        Shape::Disc { r } => [r, r],
        Shape::Circle { .. } => [0.0, 0.0],
    };
    let on = move |rad: f64| {
        (rad > 0.0 && r > 0.0 && rad != r).then(|| [p[0] * rad / r, p[1] * rad / r])
    };
    let (a, b) = (on(radii[0]), on(radii[1]).filter(|_| radii[1] != radii[0]));
    a.into_iter().chain(b)
}

/// A candidate start of a search: a point, and the size of the cell it stands for. Starts
/// are kept more than twice the larger of their two sizes apart.
type Candidate = ([f64; 2], f64);

/// The candidates of one search, numbered in order: the grid's points, each standing for a
/// cell of size `cell`, then the `extra` ones.
struct Pool<'a> {
    grid: &'a [[f64; 2]],
    cell: f64,
    extra: &'a [Candidate],
}

impl Pool<'_> {
    fn get(&self, i: usize) -> Candidate {
        match self.grid.get(i) {
            Some(&p) => (p, self.cell),
            None => self.extra[i - self.grid.len()],
        }
    }
}

/// The candidates of an n×n grid over a shape and of its boundary circles ([`candidates`],
/// each standing for two grid steps), with V's float jets there, computed on first use and
/// kept: the searches over one grid evaluate the network at its points once. In a certify
/// run the witness searches of decrease, positivity and controller_decrease (and their full
/// searches, where a condition is not closed) share the region's grid. A kept jet is the
/// one a search would compute itself (each point's own bits, [`Batch`]), so a search over a
/// shared grid returns what it would over its own (unless its budget runs out: where it
/// stops may then differ). The kept jets, 48 bytes a candidate (≈ 0.15 MB at n = 48), are
/// outside the memory budget, as each search's own were.
pub struct Grid<'a> {
    shape: Shape,
    net: &'a Network,
    /// The candidates, each standing for two grid steps.
    pts: Vec<[f64; 2]>,
    step: f64,
    /// Every candidate's jet, V alone and V with ∇V, once computed in full.
    value: OnceLock<Vec<Jet<f64>>>,
    gradient: OnceLock<Vec<Jet<f64>>>,
}

impl<'a> Grid<'a> {
    /// The candidates of an n×n grid (at least 1×1) and of the shape's circles, none
    /// evaluated yet.
    pub fn new(shape: &Shape, n: usize, net: &'a Network) -> Grid<'a> {
        let n = n.max(1);
        let step = shape.root().width(0) / n as f64;
        Grid {
            shape: *shape,
            net,
            pts: candidates(shape, n),
            step,
            value: OnceLock::new(),
            gradient: OnceLock::new(),
        }
    }

    /// The point maximizing `f` (float): the best `FULL_STARTS` candidates of the grid, at
    /// least four grid steps apart, as starting points, each refined by a pattern search, the
    /// best kept; finally [`settle`]d into the shape. Returns the point and its float value.
    pub fn maximize(&self, f: &Objective, budget: &Budget) -> ([f64; 2], f64) {
        let pools = [(self.pts.len(), FULL_STARTS)];
        search(self, f, &[], &pools, budget, Walks::ToTheEnd)
    }

    /// [`Grid::maximize`] for the attained side of a margin a proof has already bounded: its
    /// starts, and the best `NEAR_STARTS` of the grid's candidates and, from each given box
    /// (the proof's closed leaves), its centre and the centre's radial projection onto each
    /// boundary circle the box meets. The leaves are finest where the bound was hardest to
    /// prove. With [`Grid::maximize`]'s starts among its own it never returns a worse point
    /// (`tests/margins.rs`): four starts from the leaves alone missed narrow maxima by up to
    /// 45 % on retrained models.
    pub fn maximize_near(&self, f: &Objective, boxes: &[Box2], budget: &Budget) -> ([f64; 2], f64) {
        let size = |b: &Box2| b.width(0).max(b.width(1));
        let near = |b| {
            near_points(&self.shape, b)
                .into_iter()
                .map(move |p| (p, size(b)))
        };
        let extra: Vec<Candidate> = boxes.iter().flat_map(near).collect();
        let all = self.pts.len() + extra.len();
        let pools = [(self.pts.len(), FULL_STARTS), (all, NEAR_STARTS)];
        search(self, f, &extra, &pools, budget, Walks::Retiring)
    }

    /// The jets of the candidates for `f`, V alone or with ∇V; a value objective also takes
    /// the gradient's jets if they are kept (V has the same bits either way), and then the
    /// second result says so: [`Objective::of_value`] sees their gradient entries zeroed.
    /// Computed if not kept, and kept if the budget let them all be: computed outside any
    /// lock, for a rayon worker must never wait on another here (a worker waiting in a join
    /// may run the task of another search over this grid). Two searches that start at once
    /// may both compute them; the first is kept.
    fn jets(&self, f: &Objective, budget: &Budget) -> (Cow<'_, [Jet<f64>]>, bool) {
        let lock = if f.gradient {
            &self.gradient
        } else {
            &self.value
        };
        if let Some(j) = lock.get() {
            return (Cow::Borrowed(j), false);
        }
        if let (false, Some(j)) = (f.gradient, self.gradient.get()) {
            return (Cow::Borrowed(j), true);
        }
        let j = jets_of(self.net, f.gradient, &self.pts, budget);
        if j.len() < self.pts.len() {
            return (Cow::Owned(j), false);
        }
        (Cow::Borrowed(lock.get_or_init(|| j)), false)
    }
}

/// [`Grid::maximize`] over a grid of its own.
pub fn maximize(
    shape: &Shape,
    n: usize,
    net: &Network,
    f: &Objective,
    budget: &Budget,
) -> ([f64; 2], f64) {
    Grid::new(shape, n, net).maximize(f, budget)
}

/// Starts of [`Grid::maximize`].
const FULL_STARTS: usize = 16;

/// Starts of [`Grid::maximize_near`] beyond [`Grid::maximize`]'s.
const NEAR_STARTS: usize = 4;

/// Candidates evaluated (their jets, then `f`) between two looks at the budget.
const CHUNK: usize = 1024;

/// Candidates per parallel task: whole blocks of the network's batch evaluation.
const GRAIN: usize = 8 * BLOCK;

/// V's float jets at the points, in order (V alone, or with ∇V), in chunks of [`CHUNK`],
/// each in parallel by [`GRAIN`] points written in place, the budget looked at before each
/// chunk: once it has run out, those of the chunks before.
fn jets_of(net: &Network, gradient: bool, pts: &[[f64; 2]], budget: &Budget) -> Vec<Jet<f64>> {
    use rayon::prelude::*;
    let zero = Jet {
        v: 0.0,
        g: [0.0; 2],
        h: [0.0; 3],
    };
    let mut jets = vec![zero; pts.len()];
    for (k, chunk) in pts.chunks(CHUNK).enumerate() {
        if budget.expired().is_some() {
            jets.truncate(k * CHUNK);
            break;
        }
        let out = &mut jets[k * CHUNK..k * CHUNK + chunk.len()];
        let parts = out.par_chunks_mut(GRAIN).zip(chunk.par_chunks(GRAIN));
        parts.for_each_init(
            || Batch::new(net),
            |b, (out, p)| out.clone_from_slice(b.eval(net, p, gradient)),
        );
    }
    jets
}

/// `f` at the candidates that have jets (`jets`: the grid's, then the extra ones', each in
/// order), as `(index, value)` in order, NaNs left out; with `zeroed`, `f` sees the jets'
/// gradient entries zeroed ([`Grid::jets`]). In chunks of [`CHUNK`], each in parallel by
/// [`GRAIN`], the budget looked at before each chunk.
fn values(
    pool: &Pool,
    f: &Objective,
    jets: (&[Jet<f64>], &[Jet<f64>]),
    zeroed: bool,
    budget: &Budget,
) -> Vec<(usize, f64)> {
    use rayon::prelude::*;
    let (on_grid, n) = (jets.0.len(), jets.0.len() + jets.1.len());
    let jet = |i: usize| (jets.0.get(i)).unwrap_or_else(|| &jets.1[i - on_grid]);
    let zero = |j: &Jet<f64>| Jet {
        g: [0.0; 2],
        ..j.clone()
    };
    let value = |i: usize| {
        let (p, j) = (pool.get(i).0, jet(i));
        let v = if zeroed {
            (f.f)(p, &zero(j))
        } else {
            (f.f)(p, j)
        };
        (i, v)
    };
    let mut vals = Vec::with_capacity(n);
    for start in (0..n).step_by(CHUNK) {
        if budget.expired().is_some() {
            break;
        }
        let part = (start..n.min(start + CHUNK))
            .into_par_iter()
            .with_min_len(GRAIN);
        vals.par_extend(part.map(value).filter(|(_, v)| !v.is_nan()));
    }
    vals
}

/// The float values of `f` at the grid's candidates, then at the `extra` ones; for each
/// pool `(first, n)`, the best `n` of the first `first` candidates, apart as [`Candidate`]
/// says, all refined by [`polish`] from the grid's step, its walks as `walks` says. Once the
/// budget has run out, `f` at the first candidate: the search only proposes, and a proof
/// past its budget stops at once anyway.
fn search(
    grid: &Grid,
    f: &Objective,
    extra: &[Candidate],
    pools: &[(usize, usize)],
    budget: &Budget,
    walks: Walks,
) -> ([f64; 2], f64) {
    let (shape, net) = (&grid.shape, grid.net);
    let first = || (grid.pts[0], Eval::new(net, *f).at(grid.pts[0]));
    if budget.expired().is_some() {
        return first();
    }
    let (on_grid, zeroed) = grid.jets(f, budget);
    let more = if on_grid.len() < grid.pts.len() {
        Vec::new() // the budget has run out
    } else {
        let at: Vec<[f64; 2]> = extra.iter().map(|c| c.0).collect();
        jets_of(net, f.gradient, &at, budget)
    };
    let pool = Pool {
        grid: &grid.pts,
        cell: 2.0 * grid.step,
        extra,
    };
    let vals = values(&pool, f, (&on_grid, &more), zeroed, budget);
    if vals.is_empty() {
        return first();
    }
    let starts = starts_of(&pool, vals, pools, SORTED);
    polish(shape, net, f, &starts, grid.step, budget, walks)
}

/// The candidates' values sorted before the starts are chosen: the best this many, or all
/// of them when a pool runs out of these.
const SORTED: usize = 1024;

/// The starts of the pools (`(first, n)`: [`choose`]'s `n` from the candidates before
/// `first`), without repeats, from the candidates' values best first (ties in candidate
/// order). Only the best `sorted` values are put in order, all of them if a pool runs
/// out of those before it has its `n`: the starts are those of a sort of all, at the
/// cost of a selection where a sort of thousands was 1.5 % of a certify.
fn starts_of(
    pts: &Pool,
    mut vals: Vec<(usize, f64)>,
    pools: &[(usize, usize)],
    sorted: usize,
) -> Vec<[f64; 2]> {
    let order = |a: &(usize, f64), b: &(usize, f64)| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0));
    let k = sorted.min(vals.len());
    if k < vals.len() {
        vals.select_nth_unstable_by(k, order); // the best k before k, in no order
    }
    vals[..k].sort_unstable_by(order); // a total order: as a stable sort would
    let mut starts: Vec<[f64; 2]> = Vec::new();
    for &(first, n) in pools {
        let chosen = choose(pts, vals[..k].iter().filter(|v| v.0 < first), n);
        if chosen.len() < n && k < vals.len() {
            return starts_of(pts, vals, pools, usize::MAX);
        }
        for c in chosen {
            if !starts.contains(&c) {
                starts.push(c);
            }
        }
    }
    starts
}

/// The best `n` candidates of `vals` (best first), apart as [`Candidate`] says.
fn choose<'a>(pts: &Pool, vals: impl Iterator<Item = &'a (usize, f64)>, n: usize) -> Vec<[f64; 2]> {
    let mut chosen: Vec<Candidate> = Vec::new();
    for &(i, _) in vals {
        if chosen.len() == n {
            break;
        }
        let (p, w) = pts.get(i);
        let apart = |&(q, v): &Candidate| float::hypot(p[0] - q[0], p[1] - q[1]) > 2.0 * w.max(v);
        if chosen.iter().all(apart) {
            chosen.push((p, w));
        }
    }
    chosen.into_iter().map(|c| c.0).collect()
}

/// The candidates of [`Grid::maximize_near`] in one box: its centre (projected into the shape),
/// and the centre's radial projection onto each of the shape's circles that passes through
/// the box (float tests; candidates only).
fn near_points(shape: &Shape, b: &Box2) -> Vec<[f64; 2]> {
    let c = b.center();
    let radii = match *shape {
        Shape::Annulus { r_in, r_out } => vec![r_in, r_out],
        Shape::Disc { r } | Shape::Circle { r } => vec![r],
    };
    // The least and greatest |x| over the box.
    let near = |k: usize| {
        let d = b.dim(k);
        if d.lo > 0.0 {
            d.lo
        } else if d.hi < 0.0 {
            d.hi
        } else {
            0.0
        }
    };
    let far = |k: usize| b.dim(k).lo.abs().max(b.dim(k).hi.abs());
    let (lo, hi, r) = (
        float::hypot(near(0), near(1)),
        float::hypot(far(0), far(1)),
        float::hypot(c[0], c[1]),
    );
    let meets = |&rad: &f64| rad > 0.0 && r > 0.0 && lo <= rad && rad <= hi;
    let on = radii
        .into_iter()
        .filter(meets)
        .map(|rad| [c[0] * rad / r, c[1] * rad / r]);
    std::iter::once(project(shape, c)).chain(on).collect()
}

/// Refines the starts by pattern searches ([`walk_all`], initial step `step`, retiring
/// duplicates or not as `retire` says) and returns the first best point, [`settle`]d into
/// the shape, with its float value.
fn polish(
    shape: &Shape,
    net: &Network,
    f: &Objective,
    starts: &[[f64; 2]],
    step: f64,
    budget: &Budget,
    retire: Walks,
) -> ([f64; 2], f64) {
    let ps: Vec<[f64; 2]> = starts.iter().map(|&p| project(shape, p)).collect();
    let mut ev = Eval::new(net, *f);
    let vals = ev.all(&ps).to_vec();
    let mut walks: Vec<Walk> = (ps.iter().zip(vals))
        .map(|(&p, v)| Walk::new(p, v, step))
        .collect();
    walk_all(shape, &mut ev, &mut walks, budget, retire);
    // The first best, in the starts' order.
    let (best, _) =
        (walks.iter().filter(|w| !w.val.is_nan())).fold((starts[0], f64::NEG_INFINITY), |a, w| {
            if w.val > a.1 { (w.best, w.val) } else { a }
        });
    let best = settle(shape, best);
    (best, ev.at(best))
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // libm is the reference here
mod tests {
    use super::*;
    use crate::cancel::CancelGuard;
    use clfcert_cert::Range;
    use clfcert_input::activation::Activation;
    use clfcert_input::network::Layer;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Instant;

    const ANNULUS: Shape = Shape::Annulus {
        r_in: 0.2,
        r_out: 0.8,
    };

    /// The searches' objectives here do not read the network; it only sizes the workspace.
    fn net() -> Network {
        let layer = Layer {
            inputs: 2,
            outputs: 1,
            weight: vec![0.0, 0.0],
            bias: vec![0.0],
            activation: Activation::Identity,
        };
        Network::new(vec![layer]).unwrap()
    }

    /// One walk of the pattern search over [`ANNULUS`] from `p0`, initial step `step`.
    fn refine(f: &Objective, p0: [f64; 2], step: f64) -> ([f64; 2], f64) {
        let net = net();
        let mut ev = Eval::new(&net, *f);
        let mut walk = [Walk::new(p0, ev.at(p0), step)];
        walk_all(
            &ANNULUS,
            &mut ev,
            &mut walk,
            &Budget::default(),
            Walks::ToTheEnd,
        );
        (walk[0].best, walk[0].val)
    }

    /// The root square cut into n×n boxes (a stand-in for a proof's leaves).
    fn boxes(n: usize) -> Vec<Box2> {
        let root = ANNULUS.root();
        let w = root.width(0) / n as f64;
        let at = |i: usize| root.d.lo + w * i as f64;
        let range = |i: usize| Range {
            lo: at(i),
            hi: at(i + 1),
        };
        let square = |i, k| Box2 {
            d: range(i),
            t: range(k),
        };
        (0..n * n).map(|j| square(j / n, j % n)).collect()
    }

    /// Largest on the inner circle, at the angle 1 rad: −|x| with a tilt along the circle.
    fn inner_ridge(p: [f64; 2], _: &Jet<f64>) -> f64 {
        -p[0].hypot(p[1]) + 0.05 * (p[1].atan2(p[0]) - 1.0).cos()
    }

    #[test]
    fn the_search_near_the_leaves_finds_a_maximum_on_the_inner_circle() {
        let budget = Budget::default();
        let f = Objective::of_value(&inner_ridge);
        let network = net();
        let grid = Grid::new(&ANNULUS, 48, &network);
        let (p, v) = grid.maximize_near(&f, &boxes(16), &budget);
        assert!(ANNULUS.contains_point(p), "{p:?}");
        let best = [0.2 * 1f64.cos(), 0.2 * 1f64.sin()];
        assert!((p[0] - best[0]).hypot(p[1] - best[1]) < 1e-5, "{p:?}");
        let (_, full) = maximize(&ANNULUS, 48, &net(), &f, &budget);
        assert!(v >= full - 1e-9, "near {v}, full search {full}");
    }

    /// Regression (trained_roa_2x6_r12's decrease witness was 60 % short of the maximum): a
    /// ridge narrower than any pattern step, running radially at 5.7° (no pattern direction),
    /// rising towards the inner circle. The pattern steps alone stall on it; the move onto the
    /// circle reaches its end.
    #[test]
    fn regression_a_narrow_radial_ridge_is_climbed_to_the_inner_circle() {
        let ridge =
            |p: [f64; 2], _: &Jet<f64>| -1e3 * (p[1] - 0.1 * p[0]).abs() - float::hypot(p[0], p[1]);
        let (p0, step) = ([0.5, 0.05], 0.8 / 48.0);
        let (p, v) = refine(&Objective::of_value(&ridge), p0, step);
        let end = [0.2 / 0.1f64.hypot(1.0), 0.02 / 0.1f64.hypot(1.0)];
        assert!((p[0] - end[0]).hypot(p[1] - end[1]) < 1e-6, "{p:?}, {v}");
    }

    /// Three hills, at (0.5, 0), (−0.3, 0.45) and (0, −0.6), the last the highest.
    fn hills(p: [f64; 2], _: &Jet<f64>) -> f64 {
        let hill = |c: [f64; 2], h: f64| h - 10.0 * ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2));
        [
            hill([0.5, 0.0], 1.0),
            hill([-0.3, 0.45], 1.1),
            hill([0.0, -0.6], 1.2),
        ]
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Walks on different hills never meet: in lockstep each ends where it ends alone, to the
    /// bit, and the polish returns the highest hill's top.
    #[test]
    fn walks_in_lockstep_end_where_each_ends_alone() {
        let f = Objective::of_value(&hills);
        let starts = [[0.45, 0.05], [-0.25, 0.4], [0.05, -0.55]];
        let net = net();
        let mut ev = Eval::new(&net, f);
        let mut walks: Vec<Walk> = (starts.iter())
            .map(|&p| Walk::new(p, ev.at(p), 0.01))
            .collect();
        walk_all(
            &ANNULUS,
            &mut ev,
            &mut walks,
            &Budget::default(),
            Walks::ToTheEnd,
        );
        for (w, &p) in walks.iter().zip(&starts) {
            assert_eq!((w.best, w.val), refine(&f, p, 0.01), "from {p:?}");
        }
        let (p, v) = polish(
            &ANNULUS,
            &net,
            &f,
            &starts,
            0.01,
            &Budget::default(),
            Walks::Retiring,
        );
        assert!(
            (p[0] - 0.0).hypot(p[1] + 0.6) < 1e-6 && (v - 1.2).abs() < 1e-10,
            "{p:?} {v}"
        );
    }

    /// Walks on one hill: those that meet a better one within a quarter of the smaller step
    /// and a relative 1e-6 of its value stop (of equals, the later); the others go on, and
    /// the polish still reaches the top.
    #[test]
    fn a_walk_near_a_better_one_stops_and_the_top_is_still_reached() {
        let walk = |p: [f64; 2], val: f64, step: f64| Walk::new(p, val, step);
        let just_below = 0.9 - 1e-8;
        let mut walks = [
            walk([0.5, 0.0], 0.9, 0.1),
            walk([0.52, 0.0], just_below, 0.1), // 0.02 ≤ 0.025 from the first: stops
            walk([0.51, 0.0], 0.8, 0.1),        // as near, but 11 % lower (another ridge?): goes on
            walk([0.5, 0.03], just_below, 0.1), // 0.03 from the first, 0.036 from the second
            walk([0.5, 0.001], 0.9, 0.1),       // as good as the first, later: stops
            walk([0.501, 0.0], just_below, 0.002), // within 0.025 but not 0.0005 of the first
        ];
        retire_duplicates(&mut walks);
        let stopped: Vec<bool> = walks.iter().map(|w| w.rounds == ROUNDS).collect();
        assert_eq!(stopped, [false, true, false, false, true, false]);
        let starts: Vec<[f64; 2]> = (0..8).map(|i| [0.4 + 0.02 * i as f64, 0.01]).collect();
        let f = Objective::of_value(&hills);
        let (p, v) = polish(
            &ANNULUS,
            &net(),
            &f,
            &starts,
            0.05,
            &Budget::default(),
            Walks::Retiring,
        );
        assert!(
            (p[0] - 0.5).hypot(p[1]) < 1e-6 && (v - 1.0).abs() < 1e-10,
            "{p:?} {v}"
        );
    }

    /// Choosing from the best few values sorted gives the starts of a sort of all: with a
    /// prefix long enough, and with one so short that the pools run out of it.
    #[test]
    fn starts_from_the_best_values_are_those_of_a_full_sort() {
        let mut s = 3_u64;
        let mut r = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        // A grid part and an extra part of the candidates, as a search has them.
        let grid: Vec<[f64; 2]> = (0..1200).map(|_| [r() - 0.5, r() - 0.5]).collect();
        let extra: Vec<Candidate> = (0..800).map(|_| ([r() - 0.5, r() - 0.5], 0.02)).collect();
        let pts = Pool {
            grid: &grid,
            cell: 0.01,
            extra: &extra,
        };
        // Coarse values, so that many tie and the candidate order decides.
        let vals: Vec<(usize, f64)> = (0..2000).map(|i| (i, (8.0 * r()).floor())).collect();
        let pools = [(1500, 16), (2000, 4)];
        let all = starts_of(&pts, vals.clone(), &pools, usize::MAX);
        assert!(all.len() >= 16, "{}", all.len());
        for sorted in [0, 1, 5, 40, 1024] {
            assert_eq!(
                starts_of(&pts, vals.clone(), &pools, sorted),
                all,
                "{sorted}"
            );
        }
    }

    /// A ridge at 20° (between the pattern directions) falling off twice as fast across it as
    /// along it, its peak 500 initial steps away: the pattern moves follow it there within the
    /// 60 rounds (the pattern steps alone get a tenth of the way).
    #[test]
    fn a_ridge_between_the_pattern_directions_is_followed_to_its_peak() {
        let (t, peak) = (
            [20f64.to_radians().cos(), 20f64.to_radians().sin()],
            [0.6, 0.4],
        );
        let ridge = |p: [f64; 2], _: &Jet<f64>| {
            let q = [p[0] - peak[0], p[1] - peak[1]];
            -2.0 * (q[1] * t[0] - q[0] * t[1]).abs() - (q[0] * t[0] + q[1] * t[1]).abs()
        };
        let p0 = [peak[0] - 0.5 * t[0], peak[1] - 0.5 * t[1]];
        let (p, v) = refine(&Objective::of_value(&ridge), p0, 1e-3);
        assert!((p[0] - peak[0]).hypot(p[1] - peak[1]) < 1e-6, "{p:?}, {v}");
    }

    #[test]
    fn a_box_across_a_boundary_circle_adds_the_centres_projection_onto_it() {
        let b = |d: [f64; 2], t: [f64; 2]| Box2 {
            d: Range { lo: d[0], hi: d[1] },
            t: Range { lo: t[0], hi: t[1] },
        };
        // Across the inner circle, near the d axis: the centre (≈ (0.2, 0.01), just outside
        // the circle) and its radial projection onto the circle.
        let bx = b([0.15, 0.25], [-0.03, 0.05]);
        let (c, r) = (bx.center(), bx.center()[0].hypot(bx.center()[1]));
        let on = [c[0] * 0.2 / r, c[1] * 0.2 / r];
        assert_eq!(near_points(&ANNULUS, &bx), vec![c, on]);
        // Inside A, no circle passes through the box: the centre alone.
        assert_eq!(near_points(&ANNULUS, &b([0.4, 0.5], [0.0, 0.1])).len(), 1);
        // Across both circles: both projections; centred at the origin: none.
        assert_eq!(
            near_points(&ANNULUS, &b([0.1, 0.9], [-0.05, 0.05])).len(),
            3
        );
        assert_eq!(near_points(&ANNULUS, &ANNULUS.root()).len(), 1);
    }

    #[test]
    fn an_expired_budget_evaluates_once() {
        let calls = AtomicUsize::new(0);
        let f = |p: [f64; 2], j: &Jet<f64>| {
            calls.fetch_add(1, Ordering::Relaxed);
            inner_ridge(p, j)
        };
        let f = Objective::of_value(&f);
        let budget = Budget {
            deadline: Some(Instant::now()),
            ..Budget::default()
        };
        maximize(&ANNULUS, 48, &net(), &f, &budget);
        assert_eq!(calls.swap(0, Ordering::Relaxed), 1);
        let network = net();
        let grid = Grid::new(&ANNULUS, 48, &network);
        grid.maximize_near(&f, &boxes(8), &budget);
        assert_eq!(calls.load(Ordering::Relaxed), 1);
    }

    /// Cancelled once the grid is evaluated, each start may finish the round it is in (16
    /// points) and no more; uncancelled, the refinement takes thousands of points.
    #[test]
    fn a_budget_running_out_stops_the_refinement() {
        let grid = candidates(&ANNULUS, 48).len();
        let run = |cancel_after: usize| {
            let guard = CancelGuard::new();
            let calls = AtomicUsize::new(0);
            let f = |p: [f64; 2], j: &Jet<f64>| {
                if calls.fetch_add(1, Ordering::Relaxed) + 1 == cancel_after {
                    guard.cancel();
                }
                inner_ridge(p, j)
            };
            let f = Objective::of_value(&f);
            let budget = Budget {
                cancel: guard.token(),
                ..Budget::default()
            };
            maximize(&ANNULUS, 48, &net(), &f, &budget);
            calls.into_inner()
        };
        let stopped = run(grid);
        assert!(
            stopped <= grid + 16 * (1 + 16) + 1,
            "{stopped} after {grid}"
        );
        let full = run(usize::MAX);
        assert!(full > grid + 1000, "{full}");
    }

    /// A search over a grid another search has evaluated returns the bits it returns over a
    /// grid of its own: a gradient objective after another, the search near leaves, and a
    /// value objective on the gradient's jets (whose gradient it sees zeroed). Jets
    /// computed past the budget are not kept.
    #[test]
    fn searches_over_a_shared_grid_return_what_they_return_over_their_own() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("certificates");
        let model = clfcert_input::model::load_model(&dir.join("paper_car_2x16x16.json"));
        let net = model.expect("a shipped model").network;
        let budget = Budget::default();
        let steep = |p: [f64; 2], j: &Jet<f64>| j.g[0] * p[0] + j.g[1] * p[1] - j.v;
        let flat = |_: [f64; 2], j: &Jet<f64>| j.g[0].abs() - j.g[1];
        let low = |_: [f64; 2], j: &Jet<f64>| if j.g == [0.0; 2] { -j.v } else { f64::NAN };
        let (steep, flat) = (
            Objective::of_gradient(&steep),
            Objective::of_gradient(&flat),
        );
        let low = Objective::of_value(&low);
        let shared = Grid::new(&ANNULUS, 48, &net);
        let own = || Grid::new(&ANNULUS, 48, &net);
        let expired = Budget {
            deadline: Some(Instant::now()),
            ..Budget::default()
        };
        assert!(shared.jets(&steep, &expired).0.is_empty());
        assert!(shared.gradient.get().is_none(), "kept past the budget");
        let first = shared.maximize(&steep, &budget);
        assert!(shared.gradient.get().is_some());
        assert_eq!(first, own().maximize(&steep, &budget));
        assert_eq!(
            shared.maximize(&flat, &budget),
            own().maximize(&flat, &budget)
        );
        let near = |g: &Grid| g.maximize_near(&flat, &boxes(8), &budget);
        assert_eq!(near(&shared), near(&own()));
        assert_eq!(
            shared.maximize(&low, &budget),
            own().maximize(&low, &budget)
        );
        assert!(shared.value.get().is_none(), "the gradient's jets serve V");
        assert!(own().maximize(&low, &budget).1.is_finite());
        // Searches that start at once on a fresh grid (each may compute the jets, one set
        // is kept) return the same bits.
        let fresh = Grid::new(&ANNULUS, 48, &net);
        let (fresh, own, budget) = (&fresh, &own, &budget);
        let at_once: Vec<_> = std::thread::scope(|s| {
            let runs = [&steep, &flat, &steep, &flat]
                .map(|f| s.spawn(move || (fresh.maximize(f, budget), own().maximize(f, budget))));
            runs.into_iter()
                .map(|h| h.join().expect("no panic"))
                .collect()
        });
        for (shared, alone) in at_once {
            assert_eq!(shared, alone);
        }
        assert!(fresh.gradient.get().is_some());
    }
}
