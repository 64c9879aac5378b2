//! Fast, local path lookups for the simulator and the controllers (not rigorous: the
//! mission check uses [`Path::project`] and the pieces instead).
//!
//! A [`Track`] samples the path every 5 cm once; [`Track::follow`] projects a pose near
//! the previous foot point (a local search over the samples, then Newton on the
//! tangential offset), and [`Track::at`] gives the pose and curvature at an arc length.

use super::{Kind, Path, Pose, wrap};

/// One sample of the path.
#[derive(Clone, Copy, Debug)]
struct Node {
    s: f64,
    seg: usize,
    u: f64,
    pose: Pose,
}

/// The nearest point of the path as the simulator tracks it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Foot {
    /// Arc length (for a closed path in [0, length)).
    pub s: f64,
    /// d_e (> 0 left) and θ_e.
    pub d: f64,
    pub theta: f64,
    pub kappa: f64,
    /// The foot point is an end of an open path (the pose is beyond it).
    pub at_end: bool,
}

/// A sampled path.
pub struct Track<'p> {
    path: &'p Path,
    nodes: Vec<Node>,
    length: f64,
}

const STEP: f64 = 0.05;

impl<'p> Track<'p> {
    pub fn new(path: &'p Path) -> Track<'p> {
        let mut nodes = Vec::new();
        for (i, seg) in path.segments.iter().enumerate() {
            let n = (seg.length / STEP).ceil().max(1.0) as usize;
            let h = seg.length / n as f64;
            let mut at = seg.start;
            for k in 0..n {
                let u = k as f64 * h;
                if k > 0 {
                    at = match seg.kind {
                        Kind::Clothoid { .. } => seg.clothoid_step(at, u - h, u),
                        _ => seg.pose(u),
                    };
                }
                nodes.push(Node {
                    s: seg.s0 + u,
                    seg: i,
                    u,
                    pose: at,
                });
            }
        }
        let last = path.segments.len() - 1;
        let seg = &path.segments[last];
        nodes.push(Node {
            s: path.length(),
            seg: last,
            u: seg.length,
            pose: seg.end(),
        });
        Track {
            path,
            nodes,
            length: path.length(),
        }
    }

    pub fn path(&self) -> &Path {
        self.path
    }

    pub fn length(&self) -> f64 {
        self.length
    }

    /// The pose at local arc length `u` of the node's segment, from the node.
    fn pose_from(&self, n: &Node, u: f64) -> Pose {
        let seg = &self.path.segments[n.seg];
        match seg.kind {
            Kind::Clothoid { .. } => {
                let m = ((u - n.u).abs() / STEP).ceil().max(1.0) as usize;
                let h = (u - n.u) / m as f64;
                (0..m).fold(n.pose, |p, j| {
                    seg.clothoid_step(p, n.u + j as f64 * h, n.u + (j + 1) as f64 * h)
                })
            }
            _ => seg.pose(u),
        }
    }

    fn index_of(&self, s: f64) -> usize {
        let s = if self.path.closed {
            s.rem_euclid(self.length)
        } else {
            s.clamp(0.0, self.length)
        };
        let i = self.nodes.partition_point(|n| n.s <= s);
        i.saturating_sub(1).min(self.nodes.len() - 1)
    }

    /// Pose and curvature at arc length `s` (wrapped on a closed path, clamped on an open
    /// one).
    pub fn at(&self, s: f64) -> (Pose, f64) {
        let s = if self.path.closed {
            s.rem_euclid(self.length)
        } else {
            s.clamp(0.0, self.length)
        };
        let n = &self.nodes[self.index_of(s)];
        let seg = &self.path.segments[n.seg];
        // A cubic's parameter (scaled to its length) stands in for its arc length.
        let u = (s - seg.s0).clamp(0.0, seg.length);
        (self.pose_from(n, u), seg.curvature(u))
    }

    /// The foot point of (q, heading), searched within `window` metres of `hint` (the
    /// previous foot point's arc length), or over the whole path when `hint` is `None`.
    pub fn follow(&self, q: [f64; 2], heading: f64, hint: Option<f64>, window: f64) -> Foot {
        let n = self.nodes.len();
        let (lo, hi) = match hint {
            None => (0isize, n as isize - 1),
            Some(s) => {
                let i = self.index_of(s) as isize;
                let w = (window / STEP).ceil() as isize;
                (i - w, i + w)
            }
        };
        let closed = self.path.closed;
        let get = |i: isize| -> usize {
            if closed {
                i.rem_euclid(n as isize - 1) as usize
            } else {
                i.clamp(0, n as isize - 1) as usize
            }
        };
        let mut best = (f64::INFINITY, 0usize);
        for i in lo..=hi {
            let k = get(i);
            let p = self.nodes[k].pose;
            let d2 = (p.x - q[0]).powi(2) + (p.y - q[1]).powi(2);
            if d2 < best.0 {
                best = (d2, k);
            }
        }
        // Refine around the best node: Newton on the tangential offset; when the foot lies
        // past the node's segment, continue in the neighbour segment (clamping to the
        // segment instead measured d and θ against its end point, off by up to κ·2·STEP
        // in θ — regression: `follow_crosses_segment_joins`).
        let mut k = best.1;
        let mut u = self.newton(k, q);
        for _ in 0..3 {
            let node = self.nodes[k];
            let seg = &self.path.segments[node.seg];
            let next = if u > seg.length {
                self.neighbour(k, true)
            } else if u < 0.0 {
                self.neighbour(k, false)
            } else {
                None
            };
            match next {
                Some(j) => {
                    k = j;
                    u = self.newton(k, q);
                }
                None => break,
            }
        }
        let node = self.nodes[k];
        let seg = &self.path.segments[node.seg];
        let last = node.seg + 1 == self.path.segments.len();
        let at_end = !closed && ((node.seg == 0 && u < 0.0) || (last && u > seg.length));
        let u = u.clamp(0.0, seg.length);
        let p = self.pose_from(&node, u);
        let nrm = [-p.heading.sin(), p.heading.cos()];
        let d = (q[0] - p.x) * nrm[0] + (q[1] - p.y) * nrm[1];
        let s = seg.s0 + u;
        Foot {
            s: if closed { s.rem_euclid(self.length) } else { s },
            d,
            theta: wrap(heading - p.heading),
            kappa: seg.curvature(u),
            at_end,
        }
    }

    /// Newton on the tangential offset of q from the segment of node k, from the node.
    fn newton(&self, k: usize, q: [f64; 2]) -> f64 {
        let node = self.nodes[k];
        let tang = |u: f64| {
            let p = self.pose_from(&node, u);
            (q[0] - p.x) * p.heading.cos() + (q[1] - p.y) * p.heading.sin()
        };
        let mut u = node.u;
        for _ in 0..6 {
            let f = tang(u);
            if f.abs() < 1e-12 {
                break;
            }
            let h = 1e-7;
            let df = (tang(u + h) - tang(u - h)) / (2.0 * h);
            if df.abs() < 1e-9 {
                break;
            }
            let next = u - f / df;
            if (next - node.u).abs() > 2.0 * STEP {
                return node.u + (next - node.u).signum() * 2.0 * STEP;
            }
            u = next;
        }
        u
    }

    /// The node nearest to node k in the next (`forward`) or previous segment, if there is
    /// one (a closed path wraps).
    fn neighbour(&self, k: usize, forward: bool) -> Option<usize> {
        let n = self.nodes.len();
        let seg = self.nodes[k].seg;
        let segs = self.path.segments.len();
        let closed = self.path.closed;
        if forward {
            if seg + 1 < segs {
                (k..n).find(|&j| self.nodes[j].seg == seg + 1)
            } else if closed && segs > 1 {
                Some(0)
            } else {
                None
            }
        } else if seg > 0 {
            (0..k).rev().find(|&j| self.nodes[j].seg == seg - 1)
        } else if closed && segs > 1 {
            // The last sample of the last segment (the final node is the end point).
            Some(n - 2)
        } else {
            None
        }
    }
}
