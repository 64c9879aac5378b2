//! Branch and bound over boxes: proves a predicate on every part of a set, or finds a
//! counterexample, or runs out of budget.
//!
//! A [`Judge`] looks at one box and either closes it (the predicate is proved on box ∩ set),
//! drops it (proved disjoint from the set), returns a rigorously checked counterexample, or
//! asks for a split. The engine runs the search level by level (breadth first); each level is
//! judged in parallel (rayon) and its results are consumed in box order, so the tree, the
//! leaves and the first counterexample are the same whatever the thread count. The
//! `--max-boxes` budget is applied in that order too, so it is deterministic; only a
//! wall-clock timeout depends on the machine.
//!
//! The search records a binary tree whose leaves partition the root box exactly (splits at
//! binary64 midpoints, shared boundaries), which is what a certificate stores and the
//! checker re-derives.

#![deny(clippy::disallowed_methods)] // libm refused: clfcert_core::float (docs/determinism.md)

use clfcert_cert::{Box2, Counterexample, Leaf, Method, Shard};
use clfcert_core::region::BoxOps;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What a judge says about one box.
#[derive(Clone, Debug)]
pub enum Judgement {
    Closed {
        by: Method,
        bound: f64,
    },
    Outside,
    /// Boxed: judgements are kept for a whole level, and most are not counterexamples.
    Counterexample(Box<Counterexample>),
    /// Not decided; split along `dim` (0 = d, 1 = θ).
    Split {
        dim: usize,
    },
}

/// A box-level decision procedure for one condition.
pub trait Judge: Sync {
    type Ws: Send;
    /// Per-thread scratch space.
    fn workspace(&self) -> Self::Ws;
    fn judge(&self, b: &Box2, ws: &mut Self::Ws) -> Judgement;
}

/// Limits of a search.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Budget {
    /// Boxes judged at most.
    pub max_boxes: usize,
    /// Boxes narrower than this in the dimension to split are left open.
    pub min_width: f64,
    /// Wall-clock deadline.
    #[serde(skip)]
    pub deadline: Option<Instant>,
    /// Set from another thread to stop early, as at the deadline ([`Stop::Interrupted`]).
    #[serde(skip)]
    pub cancel: crate::cancel::Cancel,
    /// The memory the search tree may take, in bytes ([`BYTES_PER_BOX`] per box kept and
    /// [`BYTES_PER_JUDGED`] per box of the level being judged): a level that would exceed
    /// it is judged only in part and the rest stays open ([`Stop::Memory`]).
    pub max_memory: usize,
}

/// The deadline of a time budget of `seconds` from now (`None` without a budget, or for one
/// past the clock's range); an error unless the budget is a positive number. Every command's
/// `--timeout` and the Python functions' `timeout` go through it.
pub fn deadline_in(seconds: Option<f64>) -> Result<Option<Instant>, String> {
    let Some(s) = seconds else {
        return Ok(None);
    };
    if !(s > 0.0 && s.is_finite()) {
        return Err(format!(
            "the time-out must be a positive number of seconds, not {s}"
        ));
    }
    Ok(std::time::Duration::try_from_secs_f64(s)
        .ok()
        .and_then(|d| Instant::now().checked_add(d)))
}

/// The default memory cap of a search: 1 GiB.
pub const DEFAULT_MAX_MEMORY: usize = 1 << 30;

/// What one box of the tree costs: its box and node, twice (a vector grows by doubling),
/// and its leaf in the certificate when one is written.
pub const BYTES_PER_BOX: usize =
    2 * (std::mem::size_of::<Box2>() + std::mem::size_of::<Node>()) + std::mem::size_of::<Leaf>();

/// What one box of the level being judged costs on top: its judgement and its index.
pub const BYTES_PER_JUDGED: usize =
    std::mem::size_of::<Option<Judgement>>() + 2 * std::mem::size_of::<u32>();

impl Default for Budget {
    fn default() -> Self {
        Budget {
            max_boxes: 20_000_000,
            min_width: 1e-6,
            deadline: None,
            cancel: crate::cancel::Cancel::default(),
            max_memory: DEFAULT_MAX_MEMORY,
        }
    }
}

impl Budget {
    /// Why the search must stop now, if it must: this thread's floating-point environment
    /// is not the one every enclosure assumes, the deadline passed or the run was cancelled.
    /// (Searches look at it before every box they judge, on the thread that judges it.)
    pub fn expired(&self) -> Option<Stop> {
        if !clfcert_core::elementary::arithmetic_is_ieee() {
            Some(Stop::Arithmetic)
        } else if self.cancel.is_set() {
            Some(Stop::Interrupted)
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some(Stop::Timeout)
        } else {
            None
        }
    }

    /// How many boxes of a level of `frontier` boxes may be judged with `tree` boxes kept:
    /// each judged box may add two boxes to the tree.
    fn room_in_memory(&self, tree: usize, frontier: usize) -> usize {
        let kept = tree.saturating_mul(BYTES_PER_BOX);
        let left = self.max_memory.saturating_sub(kept);
        frontier.min(left / (2 * BYTES_PER_BOX + BYTES_PER_JUDGED))
    }
}

/// Why a search stopped before deciding everything.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    MaxBoxes,
    Timeout,
    MinWidth,
    /// The memory cap (`--max-memory`) was reached.
    Memory,
    /// The run was cancelled (Ctrl-C in Python).
    Interrupted,
    /// The floating-point environment is not IEEE 754's default (round to nearest,
    /// subnormals kept, fused multiply-adds rounding once), as a fast-math library loaded
    /// into the process may leave it: no enclosure holds under it, so nothing is judged
    /// (docs/soundness.md, conformance).
    Arithmetic,
}

/// A node of the search tree.
#[derive(Clone, Copy, Debug)]
pub enum Node {
    /// Children at `left` and `left + 1`.
    Split {
        dim: u8,
        left: u32,
    },
    Leaf {
        by: Method,
        bound: f64,
    },
}

/// The search tree; node 0 is the root.
#[derive(Clone, Debug)]
pub struct Tree {
    pub boxes: Vec<Box2>,
    pub nodes: Vec<Node>,
    /// The SMT-LIB queries of the leaves closed by [`Method::Smt`], by node index.
    pub smt: std::collections::BTreeMap<u32, Vec<String>>,
}

/// How to replace an open leaf (the result of resolving it further, e.g. with z3).
#[derive(Clone, Debug)]
pub enum Graft {
    Leaf {
        by: Method,
        bound: f64,
        smt: Vec<String>,
    },
    Split {
        dim: usize,
        lo: Box<Graft>,
        hi: Box<Graft>,
    },
}

/// A leaf in pre-order.
#[derive(Clone, Copy, Debug)]
pub struct LeafRef {
    /// The node index.
    pub node: u32,
    pub b: Box2,
    pub by: Method,
    pub bound: f64,
}

impl Tree {
    /// The split directions in pre-order: `d` or `t` for a split, `.` for a leaf.
    pub fn splits(&self) -> String {
        let mut s = String::new();
        self.preorder(|_, node, _| {
            s.push(match node {
                Node::Split { dim: 0, .. } => 'd',
                Node::Split { .. } => 't',
                Node::Leaf { .. } => '.',
            })
        });
        s
    }

    /// The leaves in pre-order.
    pub fn leaves(&self) -> Vec<LeafRef> {
        let mut v = Vec::new();
        self.preorder(|i, node, b| {
            if let Node::Leaf { by, bound } = *node {
                v.push(LeafRef {
                    node: i as u32,
                    b,
                    by,
                    bound,
                });
            }
        });
        v
    }

    /// Replaces the leaf `i` by `g` (its box is split as `g` says).
    pub fn graft(&mut self, i: usize, g: Graft) {
        match g {
            Graft::Leaf { by, bound, smt } => {
                self.nodes[i] = Node::Leaf { by, bound };
                if !smt.is_empty() {
                    self.smt.insert(i as u32, smt);
                }
            }
            Graft::Split { dim, lo, hi } => {
                let (l, r) = self.boxes[i].split(dim);
                let left = self.boxes.len();
                self.boxes.push(l);
                self.boxes.push(r);
                let open = Node::Leaf {
                    by: Method::Open,
                    bound: f64::NAN,
                };
                self.nodes.push(open);
                self.nodes.push(open);
                self.nodes[i] = Node::Split {
                    dim: dim as u8,
                    left: left as u32,
                };
                self.graft(left, *lo);
                self.graft(left + 1, *hi);
            }
        }
    }

    fn preorder(&self, mut f: impl FnMut(usize, &Node, Box2)) {
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let node = &self.nodes[i];
            f(i, node, self.boxes[i]);
            if let Node::Split { left, .. } = *node {
                stack.push(left as usize + 1);
                stack.push(left as usize);
            }
        }
    }
}

/// The result of a search.
#[derive(Clone, Debug)]
pub struct Search {
    pub tree: Tree,
    pub counterexample: Option<Counterexample>,
    /// Boxes judged.
    pub boxes: usize,
    /// Why some boxes were left open, if any were.
    pub stopped: Option<Stop>,
    pub seconds: f64,
}

impl Search {
    pub fn open_boxes(&self) -> Vec<Box2> {
        self.tree
            .leaves()
            .into_iter()
            .filter(|l| l.by == Method::Open)
            .map(|l| l.b)
            .collect()
    }
    /// True when every box is closed or dropped and no counterexample was found.
    pub fn complete(&self) -> bool {
        self.stopped.is_none() && self.counterexample.is_none()
    }
    /// The boxes of at most `n` leaves closed with a proved bound, those with the largest
    /// bounds (`max`) or the smallest, in the tree's order.
    pub fn worst_closed(&self, max: bool, n: usize) -> Vec<Box2> {
        let leaves = self.tree.leaves().into_iter().filter(|l| l.by.closes());
        let mut v: Vec<(usize, f64, Box2)> =
            leaves.enumerate().map(|(i, l)| (i, l.bound, l.b)).collect();
        if v.len() > n {
            let worse = |a: &(usize, f64, Box2), b: &(usize, f64, Box2)| {
                let by = if max {
                    b.1.total_cmp(&a.1)
                } else {
                    a.1.total_cmp(&b.1)
                };
                by.then(a.0.cmp(&b.0))
            };
            v.sort_by(worse);
            v.truncate(n);
            v.sort_by_key(|e| e.0);
        }
        v.into_iter().map(|e| e.2).collect()
    }
    /// The largest (`max = true`) or smallest bound over the closed leaves.
    pub fn extreme_bound(&self, max: bool) -> Option<f64> {
        let closed = self.tree.leaves().into_iter().filter(|l| l.by.closes());
        let bounds = closed.map(|l| l.bound);
        if max {
            bounds.reduce(f64::max)
        } else {
            bounds.reduce(f64::min)
        }
    }
}

/// Observes running searches (progress display). Searches may run at once (`certify` proves
/// its conditions so): a search that knows its name reports through [`Named`].
pub trait Progress: Sync {
    /// A level of a search starts.
    fn level(&self, judged: usize, frontier: usize);
    /// The z3 pass of a search has resolved `done` of `total` boxes.
    fn smt(&self, _done: usize, _total: usize) {}
    /// [`Progress::level`] of the search named `what`.
    fn level_of(&self, _what: &str, judged: usize, frontier: usize) {
        self.level(judged, frontier)
    }
    /// [`Progress::smt`] of the search named `what`.
    fn smt_of(&self, _what: &str, done: usize, total: usize) {
        self.smt(done, total)
    }
}

/// A search's reports under its name.
pub struct Named<'a> {
    pub what: &'a str,
    pub to: &'a dyn Progress,
}

impl Progress for Named<'_> {
    fn level(&self, judged: usize, frontier: usize) {
        self.to.level_of(self.what, judged, frontier)
    }
    fn smt(&self, done: usize, total: usize) {
        self.to.smt_of(self.what, done, total)
    }
}

/// No progress display.
pub struct Silent;

impl Progress for Silent {
    fn level(&self, _: usize, _: usize) {}
}

/// The tree of the initial cover of a sharded proof: the root split `depth` times
/// (alternating d, θ); returns the tree and its 2^depth leaves in pre-order.
pub fn initial_cover(root: Box2, depth: u32) -> (Tree, Vec<u32>) {
    let open = || Graft::Leaf {
        by: Method::Open,
        bound: f64::NAN,
        smt: vec![],
    };
    fn build(k: u32, depth: u32, open: &dyn Fn() -> Graft) -> Graft {
        if k == depth {
            return open();
        }
        Graft::Split {
            dim: (k % 2) as usize,
            lo: Box::new(build(k + 1, depth, open)),
            hi: Box::new(build(k + 1, depth, open)),
        }
    }
    let mut tree = Tree {
        boxes: vec![root],
        nodes: vec![Node::Leaf {
            by: Method::Open,
            bound: f64::NAN,
        }],
        smt: Default::default(),
    };
    tree.graft(0, build(0, depth, &open));
    let leaves = tree.leaves().into_iter().map(|l| l.node).collect();
    (tree, leaves)
}

/// Runs the search from `root` under `budget`.
pub fn search<J: Judge>(judge: &J, root: Box2, budget: &Budget, progress: &dyn Progress) -> Search {
    search_part(judge, root, None, budget, progress)
}

/// Runs the search from `root`, or, for a shard, from the part of the initial cover it owns
/// (the other initial boxes become [`Method::Shard`] leaves).
pub fn search_part<J: Judge>(
    judge: &J,
    root: Box2,
    shard: Option<Shard>,
    budget: &Budget,
    progress: &dyn Progress,
) -> Search {
    let start = Instant::now();
    let (mut tree, mut frontier) = match shard {
        None => (
            Tree {
                boxes: vec![root],
                nodes: vec![Node::Leaf {
                    by: Method::Open,
                    bound: f64::NAN,
                }],
                smt: Default::default(),
            },
            vec![0u32],
        ),
        Some(sh) => {
            let (mut tree, initial) = initial_cover(root, sh.depth);
            let mut mine = Vec::new();
            for (i, node) in initial.into_iter().enumerate() {
                if sh.owns(i) {
                    mine.push(node);
                } else {
                    tree.nodes[node as usize] = Node::Leaf {
                        by: Method::Shard,
                        bound: f64::NAN,
                    };
                }
            }
            (tree, mine)
        }
    };
    let mut boxes = 0usize;
    let mut stopped = None;
    let mut cex = None;
    while !frontier.is_empty() {
        progress.level(boxes, frontier.len());
        let expired = budget.expired();
        let room = budget.max_boxes.saturating_sub(boxes);
        if expired.is_some() || room == 0 {
            stopped = Some(expired.unwrap_or(Stop::MaxBoxes));
            break; // the frontier stays open
        }
        let fits = budget.room_in_memory(tree.boxes.len(), frontier.len());
        if fits == 0 {
            stopped = Some(Stop::Memory);
            break; // the frontier stays open
        }
        let take = frontier.len().min(room).min(fits);
        if take < frontier.len() {
            stopped = Some(if fits < room.min(frontier.len()) {
                Stop::Memory
            } else {
                Stop::MaxBoxes
            });
        }
        let verdicts: Vec<Option<Judgement>> = frontier[..take]
            .par_iter()
            .map_init(
                || judge.workspace(),
                |ws, &i| {
                    if budget.expired().is_some() {
                        None
                    } else {
                        Some(judge.judge(&tree.boxes[i as usize], ws))
                    }
                },
            )
            .collect();
        boxes += take;
        let mut next = Vec::new();
        for (&i, v) in frontier[..take].iter().zip(verdicts) {
            let i = i as usize;
            let node = match v {
                None => {
                    stopped = Some(budget.expired().unwrap_or(Stop::Timeout));
                    Node::Leaf {
                        by: Method::Open,
                        bound: f64::NAN,
                    }
                }
                Some(Judgement::Closed { by, bound }) => Node::Leaf { by, bound },
                Some(Judgement::Outside) => Node::Leaf {
                    by: Method::Outside,
                    bound: f64::NAN,
                },
                Some(Judgement::Counterexample(c)) => {
                    if cex.is_none() {
                        cex = Some(*c);
                    }
                    Node::Leaf {
                        by: Method::Open,
                        bound: f64::NAN,
                    }
                }
                Some(Judgement::Split { dim }) => {
                    let b = tree.boxes[i];
                    // Split the asked dimension, or the other one if it is too narrow.
                    let ok = |k: usize| b.width(k) >= budget.min_width && b.splittable(k);
                    let dim = if ok(dim) {
                        Some(dim)
                    } else if ok(1 - dim) {
                        Some(1 - dim)
                    } else {
                        None
                    };
                    match dim {
                        Some(dim) if cex.is_none() => {
                            let (l, r) = b.split(dim);
                            let left = tree.boxes.len() as u32;
                            tree.boxes.push(l);
                            tree.boxes.push(r);
                            tree.nodes.push(Node::Leaf {
                                by: Method::Open,
                                bound: f64::NAN,
                            });
                            tree.nodes.push(Node::Leaf {
                                by: Method::Open,
                                bound: f64::NAN,
                            });
                            next.push(left);
                            next.push(left + 1);
                            Node::Split {
                                dim: dim as u8,
                                left,
                            }
                        }
                        Some(_) => Node::Leaf {
                            by: Method::Open,
                            bound: f64::NAN,
                        },
                        None => {
                            stopped.get_or_insert(Stop::MinWidth);
                            Node::Leaf {
                                by: Method::Open,
                                bound: f64::NAN,
                            }
                        }
                    }
                }
            };
            tree.nodes[i] = node;
        }
        if cex.is_some() {
            break;
        }
        frontier = next;
    }
    if cex.is_some() {
        stopped = None;
    }
    Search {
        tree,
        counterexample: cex,
        boxes,
        stopped,
        seconds: start.elapsed().as_secs_f64(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closes boxes that lie in x > 0.3 or x < 0.25, splits the rest.
    struct Strip;
    impl Judge for Strip {
        type Ws = ();
        fn workspace(&self) {}
        fn judge(&self, b: &Box2, _: &mut ()) -> Judgement {
            if b.d.lo > 0.3 {
                Judgement::Closed {
                    by: Method::Interval,
                    bound: -b.d.lo,
                }
            } else if b.d.hi < 0.25 {
                Judgement::Outside
            } else {
                Judgement::Split { dim: 0 }
            }
        }
    }

    #[test]
    fn leaves_partition_the_root_and_are_deterministic() {
        let root = Box2::square(1.0);
        let budget = Budget {
            min_width: 1e-3,
            ..Budget::default()
        };
        let s = search(&Strip, root, &budget, &Silent);
        let leaves = s.tree.leaves();
        let area: f64 = leaves.iter().map(|l| l.b.width(0) * l.b.width(1)).sum();
        assert!((area - 4.0).abs() < 1e-12);
        assert_eq!(s.stopped, Some(Stop::MinWidth));
        assert!(leaves.iter().any(|l| l.by == Method::Open));
        let s2 = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| search(&Strip, root, &budget, &Silent));
        assert_eq!(s.tree.splits(), s2.tree.splits());
        assert_eq!(s.tree.splits().matches('.').count(), leaves.len());
    }

    /// The worst-bounded closed leaves, in the tree's order: Strip's bounds are −d_lo, so
    /// the largest bounds are the leftmost closed leaves, the smallest the rightmost.
    #[test]
    fn worst_closed_leaves_are_the_extreme_bounds_in_tree_order() {
        let budget = Budget {
            min_width: 1e-3,
            ..Budget::default()
        };
        let s = search(&Strip, Box2::square(1.0), &budget, &Silent);
        let closed: Vec<(f64, Box2)> = (s.tree.leaves().into_iter())
            .filter(|l| l.by.closes())
            .map(|l| (l.bound, l.b))
            .collect();
        assert!(closed.len() > 3, "{}", closed.len());
        assert_eq!(s.worst_closed(true, usize::MAX).len(), closed.len());
        for max in [true, false] {
            let worst = s.worst_closed(max, 2);
            let mut bounds: Vec<f64> = closed.iter().map(|c| c.0).collect();
            bounds.sort_by(|a, b| if max { b.total_cmp(a) } else { a.total_cmp(b) });
            let cut = bounds[1];
            let want: Vec<Box2> = (closed.iter())
                .filter(|c| if max { c.0 >= cut } else { c.0 <= cut })
                .map(|c| c.1)
                .collect();
            assert_eq!(worst.len(), 2);
            assert_eq!(worst, want, "max = {max}");
        }
    }

    #[test]
    fn max_boxes_leaves_the_rest_open() {
        let s = search(
            &Strip,
            Box2::square(1.0),
            &Budget {
                max_boxes: 5,
                ..Budget::default()
            },
            &Silent,
        );
        assert_eq!(s.boxes, 5);
        assert_eq!(s.stopped, Some(Stop::MaxBoxes));
        assert!(!s.open_boxes().is_empty());
    }
}
