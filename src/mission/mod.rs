//! `clfcert mission`: certify a proposed path and start pose before the car drives.
//!
//! A mission is certified when every one of these is proved (docs/math.md, "Level sets" and
//! "Curvature limit"; docs/mission.md):
//! 1. the CLF's decrease condition on A and β_in < β* (the base certificate);
//! 2. the start pose, projected onto the path (d_e, θ_e, widened by the projection's error),
//!    lies in D_out with V < β*;
//! 3. the funnel level c_m = max(V(x0), β_in) (+ ε for a sampling period) is below β*, so
//!    S_{c_m} is invariant and its certified d-range [d_lo, d_hi] bounds the deviation;
//! 4. the path's curvature stays strictly below a certified limit on S_{c_m} ∩ A (the direct
//!    limit — D < 0 for every |κ| ≤ k, no feedforward needed — when it is proved; otherwise
//!    the exact Prop. 1 bound, which assumes the curvature feedforward);
//! 5. the funnel — the d-range widened by the car's footprint over the set's θ-range — is
//!    well posed (narrower than the path's reach, so the nearest point is unique);
//! 6. the funnel misses every obstacle and stays inside the track corridor, checked on
//!    rectangles that enclose it piece by piece (`crate::path`), exactly for straight pieces.

// Checks are written `!(x < bound)` on purpose: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod plot;

use crate::analyze::{Analyzer, Extent, Options as AnalyzeOptions};
use crate::bnb::{Budget, Silent};
use crate::cancel::Cancel;
use crate::certify::{Options as CertifyOptions, Outcome, certify};
use crate::conditions::{Setup, Ws, jet};
use crate::interval::iv;
use clfcert_cert::verdict::Verdict;
use clfcert_cert::{
    Box2, Claim, ConditionKind, FigureCert, Footprint, Limit, MissionCert, Pose, Sampling,
};
use clfcert_core::arith::Ivl;
use clfcert_core::path::geometry::{Cell, Tree, bottleneck};
use clfcert_core::path::{Piece, truth};
use clfcert_core::region::BoxOps;
use clfcert_input::path::{Obstacle, PROJECTION_ERR, PROJECTION_RESIDUAL, Path, Projection};
use serde::{Deserialize, Serialize};

/// Options of a mission check.
#[derive(Clone, Debug)]
pub struct Options {
    /// The car's start pose (default: the path file's `[car]`, else the path's start).
    pub start: Option<Pose>,
    /// A sampling period (s): the funnel level then includes the proved ε of one step.
    pub dt: Option<f64>,
    pub tol: f64,
    /// The runtime monitor's configuration (None: no monitor runs): c_m is then chosen so
    /// that the monitor's first check at the start passes (`clfcert_monitor::start_step`).
    pub monitor: Option<clfcert_monitor::Config>,
    /// Stops the check early (its proofs are then inconclusive).
    pub cancel: Cancel,
}

impl Default for Options {
    /// No start override, no sampling period, tolerance 1e-3, the monitor's default
    /// configuration.
    fn default() -> Self {
        Options {
            start: None,
            dt: None,
            tol: 1e-3,
            monitor: Some(clfcert_monitor::Config::default()),
            cancel: Cancel::default(),
        }
    }
}

/// The model-level figures every mission of a model shares (computed once).
pub struct Base {
    pub outcome: Outcome,
    pub beta_star: Option<f64>,
    pub beta_in: Option<f64>,
    pub figures: Vec<FigureCert>,
}

/// Proves the invariance claim (decrease, positivity, roa) and computes β*, β_in; `cancel`
/// stops it early (Python's Ctrl-C; the results are then inconclusive).
pub fn base(setup: &Setup, cancel: Cancel) -> Base {
    let d = AnalyzeOptions::default();
    let opts = AnalyzeOptions {
        budget: Budget { cancel, ..d.budget },
        ..d
    };
    let outcome = certify(
        setup,
        &CertifyOptions {
            budget: Budget {
                cancel,
                ..Budget::default()
            },
            ..CertifyOptions::new(Claim::Invariance)
        },
        &Silent,
    );
    let mut a = Analyzer::new(setup, &opts);
    let bs = a.beta_star().map(|f| f.value[0]);
    let bi = a.beta_in().map(|f| f.value[1]);
    Base {
        outcome,
        beta_star: bs,
        beta_in: bi,
        figures: a.records,
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curvature {
    /// Enclosure of the path's curvature over all of it (1/m).
    pub path: [f64; 2],
    pub limit: Option<Limit>,
    pub ok: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Funnel {
    /// The level c_m of the invariant set guarded (upper bound).
    pub c_m: f64,
    /// V(x0) enclosed, β_in (upper), ε (for `dt`), β* (lower).
    pub c0: [f64; 2],
    /// The level the runtime monitor's first step from the start needs (upper; None: no
    /// monitor configuration given).
    pub monitor_start: Option<f64>,
    pub beta_in: f64,
    pub epsilon: Option<f64>,
    pub beta_star: f64,
    /// d- and θ-ranges of S_{c_m} (outer: certified).
    pub deviation: Extent,
    pub theta: Extent,
    /// The car's body (None: treated as a point).
    pub footprint: Option<Footprint>,
    /// The funnel's certified half-widths, to the left and to the right of the path (m).
    pub left: f64,
    pub right: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reach {
    /// 1/max|κ| (m).
    pub min_radius: f64,
    /// Lower bound of the closest approach of parts of the path at least π·min_radius apart.
    pub bottleneck: f64,
    /// min(min_radius, bottleneck / 2): the funnel's half-width must stay below it.
    pub reach: f64,
    pub ok: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstacleCheck {
    pub index: usize,
    pub obstacle: Obstacle,
    /// Circles: a certified lower bound of the distance from the funnel (m; negative: may
    /// overlap). Polygons: none (separation is proved by separating axes, not measured).
    pub clearance: Option<f64>,
    pub ok: bool,
}

/// A mission's verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionVerdict {
    Certified,
    /// Something could not be decided (the model's own conditions are open).
    Inconclusive,
    /// At least one requirement fails; `reasons` says which.
    Rejected,
}

impl MissionVerdict {
    pub fn exit_code(self) -> i32 {
        match self {
            MissionVerdict::Certified => 0,
            MissionVerdict::Rejected => 1,
            MissionVerdict::Inconclusive => 2,
        }
    }
}

/// A section of the path where the mission fails one check: consecutive pieces failing the
/// same check are one section, reported with its worst place.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Offence {
    /// Arc-length range of the section [s0, s1] (m).
    pub s: [f64; 2],
    /// The worst place of the section (world frame).
    pub at: [f64; 2],
    /// Which check: `curvature`, `corridor` or `obstacle N`.
    pub check: String,
    /// The worst place, in words: its value and the bound it breaks.
    pub what: String,
    /// By how much the worst place breaks its bound (1/m for curvature, m otherwise);
    /// `None` where the check does not measure (a polygon obstacle is separated or not).
    pub excess: Option<f64>,
    /// How many path pieces the section spans.
    pub pieces: usize,
}

impl Offence {
    /// One failing piece.
    fn piece(q: &Piece, check: &str, what: String, excess: Option<f64>) -> Offence {
        Offence {
            s: q.s,
            at: q.a,
            check: check.into(),
            what,
            excess,
            pieces: 1,
        }
    }
}

/// The path's curvature as a mission records it: the hull of the pieces' enclosures, the
/// spline pieces' hull widened by 1e-6 of its magnitude (and 1e-12) so that the checker,
/// subdividing its own enclosures, can prove the spline's curvature strictly inside it
/// (docs/mission.md, "Curvature"). Lines, arcs and clothoids are exact and not widened.
pub fn recorded_curvature(path: &Path, pieces: &[Piece]) -> Ivl {
    let empty = Ivl::new(f64::INFINITY, f64::NEG_INFINITY);
    let hull = |a: Ivl, k: Ivl| Ivl::new(a.lo.min(k.lo), a.hi.max(k.hi));
    let spline = |q: &&Piece| {
        matches!(
            path.segments[q.segment].kind,
            clfcert_input::path::Kind::Cubic { .. }
        )
    };
    let exact = pieces
        .iter()
        .filter(|q| !spline(q))
        .fold(empty, |a, q| hull(a, q.kappa));
    let k = pieces
        .iter()
        .filter(spline)
        .fold(empty, |a, q| hull(a, q.kappa));
    if !(k.lo.is_finite() && k.hi.is_finite()) {
        return hull(exact, k);
    }
    let w = (iv(k.mag(), k.mag()) * iv(1e-6, 1e-6)).sup() + 1e-12;
    let widened = Ivl::new(
        (iv(k.lo, k.lo) - iv(w, w)).inf(),
        (iv(k.hi, k.hi) + iv(w, w)).sup(),
    );
    hull(exact, widened)
}

/// Joins consecutive failing pieces of the same check into sections (each with its worst
/// place), then orders them by severity: the largest excess first, unmeasured last.
pub fn sections(mut raw: Vec<Offence>) -> Vec<Offence> {
    raw.sort_by(|a, b| a.check.cmp(&b.check).then(a.s[0].total_cmp(&b.s[0])));
    let mut out: Vec<Offence> = Vec::new();
    for o in raw {
        if let Some(last) = out.last_mut() {
            if last.check == o.check && o.s[0] <= last.s[1] + 1e-9 {
                last.s[1] = last.s[1].max(o.s[1]);
                last.pieces += o.pieces;
                if o.excess.unwrap_or(f64::NEG_INFINITY) > last.excess.unwrap_or(f64::NEG_INFINITY)
                {
                    last.at = o.at;
                    last.what = o.what;
                    last.excess = o.excess;
                }
                continue;
            }
        }
        out.push(o);
    }
    out.sort_by(|a, b| {
        let key = |o: &Offence| o.excess.unwrap_or(f64::NEG_INFINITY);
        key(b).total_cmp(&key(a)).then(a.s[0].total_cmp(&b.s[0]))
    });
    out
}

/// The result of one mission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub path: String,
    pub path_file: String,
    pub path_sha256: String,
    pub length: f64,
    pub closed: bool,
    pub verdict: MissionVerdict,
    pub reasons: Vec<String>,
    pub warnings: Vec<String>,
    pub start_pose: Pose,
    pub projection: Projection,
    /// (d_e, θ_e) of the start, enclosed.
    pub start_state: [[f64; 2]; 2],
    pub start_inside: bool,
    pub funnel: Option<Funnel>,
    pub curvature: Curvature,
    pub reach: Option<Reach>,
    pub obstacles: Vec<ObstacleCheck>,
    pub corridor_ok: Option<bool>,
    /// Open paths: the funnel is also checked along straight extensions this long behind
    /// the start and past the end, [before, after] (m): the body reaches past the ends. The
    /// guarantee ends when the rear axle's projection reaches the end: the car must stop or
    /// hand over there.
    pub end_extension: Option<[f64; 2]>,
    pub offences: Vec<Offence>,
    pub seconds: f64,
}

/// The lateral reach of the body beyond the rear-axle point for θ in `theta`: (left, right),
/// for a rear-axle deviation of at most `d_max` from the path.
///
/// A body point sits at (a, b) in the car's frame, a ∈ [−rear, L + front] along the heading,
/// b ∈ [−w/2, w/2] across it. Relative to the path's frame at the rear axle's foot point s
/// it is at along L' = a cos θ − b sin θ, across X = d + a sin θ + b cos θ. The path at
/// s + L' departs from its tangent line at s by at most κ L'²/2, and its normal turns by at
/// most κ|L'|, so the body point lies within |X| + κ (L'²/2 + |X||L'|) of the path's
/// normal line at s + L': that excess is the `bend` added to both sides.
pub fn body_reach(
    fp: &Footprint,
    wheelbase: f64,
    theta: Ivl,
    kappa_max: f64,
    d_max: f64,
) -> (f64, f64) {
    let (s, c) = (theta.sin(), theta.cos());
    let front = iv(wheelbase, wheelbase) + iv(fp.front_overhang, fp.front_overhang);
    let rear = iv(fp.rear_overhang, fp.rear_overhang);
    let half = iv(fp.width, fp.width) * iv(0.5, 0.5);
    let (s, c) = (iv(s.lo, s.hi), iv(c.lo, c.hi));
    // Lateral offset of a body point (a, b): a·sin θ + b·cos θ, a ∈ [−rear, front], b ∈ [±half].
    let left = (front * s).sup().max((-(rear * s)).sup()) + (half * c.abs()).sup();
    let right = (-(front * s)).sup().max((rear * s).sup()) + (half * c.abs()).sup();
    let (left, right) = (left.max(0.0), right.max(0.0));
    // |L'| ≤ max(front, rear) + w/2 and |X| ≤ d_max + max(left, right).
    let lp = iv(front.sup().max(rear.sup()), front.sup().max(rear.sup())) + half;
    let x = iv(d_max, d_max) + iv(left.max(right), left.max(right));
    let bend = (iv(kappa_max, kappa_max) * (lp.sqr() * iv(0.5, 0.5) + x * lp)).sup();
    (
        (iv(left, left) + iv(bend, bend)).sup(),
        (iv(right, right) + iv(bend, bend)).sup(),
    )
}

/// The straight extensions of an open path: `before` metres behind its start and `after`
/// past its end, along the end tangents (the body reaches past the ends). Their ends are
/// binary64; their offsets from the true rays are enclosed ([`truth`]).
fn extension(path: &Path, starts: &[truth::Start], before: f64, after: f64) -> Vec<Piece> {
    let (first, last) = (&path.segments[0], path.segments.last().expect("segments"));
    let ray = |p: Pose, len: f64| Pose {
        x: p.x + len * p.heading.cos(),
        y: p.y + len * p.heading.sin(),
        ..p
    };
    // A straight piece from a to b (binary64) of length `len`, ta and tb the true poses.
    let piece =
        |(a, ta): (Pose, truth::TruePose), (b, tb): (Pose, truth::TruePose), len, s, segment| {
            let off = ta.offset(&a).max(tb.offset(&b));
            Piece {
                a: a.pos(),
                b: b.pos(),
                ha: a.heading,
                hb: b.heading,
                len,
                kappa_mag: 0.0,
                kappa: Ivl::ZERO,
                err: off.pos,
                dir_err: off.dir,
                s,
                segment,
                corridor: None,
            }
        };
    let total = path.length();
    let (start, end) = (
        (first.start, truth::at(first, &starts[0], 0.0)),
        (
            last.end(),
            truth::at(last, &starts[starts.len() - 1], last.length),
        ),
    );
    vec![
        piece(
            (ray(start.0, -before), start.1.ahead(-before)),
            start,
            before,
            [-before, 0.0],
            0,
        ),
        piece(
            end,
            (ray(end.0, after), end.1.ahead(after)),
            after,
            [total, total + after],
            path.segments.len() - 1,
        ),
    ]
}

/// What the funnel's geometry gives against the path: its reach, the obstacles and the
/// corridor (also re-run by `audit` on a mission certificate).
pub struct Clearances {
    pub reach: Reach,
    pub end_extension: Option<[f64; 2]>,
    pub obstacles: Vec<ObstacleCheck>,
    pub corridor_ok: Option<bool>,
    pub offences: Vec<Offence>,
    pub reasons: Vec<String>,
}

/// Checks a funnel of half-widths `left`, `right` (m, the body included) around `path`.
/// `kappa_max`: the bound of |κ| the mission records (the checker bounds the reach with it).
pub fn clearances(
    path: &Path,
    starts: &[truth::Start],
    pieces: &[Piece],
    p: &clfcert_cert::Params,
    left: f64,
    right: f64,
    kappa_max: f64,
) -> Clearances {
    let mut reasons = Vec::new();
    let mut offences = Vec::new();
    let min_radius = if kappa_max > 0.0 {
        (iv(1.0, 1.0) / iv(kappa_max, kappa_max)).inf()
    } else {
        f64::INFINITY
    };
    let sep = if kappa_max > 0.0 {
        (iv(std::f64::consts::PI, std::f64::consts::PI) / iv(kappa_max, kappa_max)).inf()
    } else {
        f64::INFINITY
    };
    let bneck = if sep.is_finite() {
        bottleneck(pieces, sep, path.closed)
    } else {
        f64::INFINITY
    };
    let reach = min_radius.min(bneck * 0.5);
    let wide = left.max(right);
    let reach_ok = wide < reach;
    if !reach_ok {
        reasons.push(format!("the funnel (half-width {wide:.4} m) is not narrower than the path's reach {reach:.4} m: the nearest point is not unique"));
    }
    // Obstacles, along the path and past the ends of an open one.
    let mut all = pieces.to_vec();
    let mut end_extension = None;
    if !path.closed {
        // Past the end the body reaches L + front overhang (+ the funnel's width for the
        // tilt); behind the start, the rear overhang (+ the width).
        let fo = p.footprint.map_or(0.0, |f| f.front_overhang);
        let ro = p.footprint.map_or(0.0, |f| f.rear_overhang);
        let after = (iv(p.wheelbase.hi, p.wheelbase.hi) + iv(wide, wide) + iv(fo, fo)).sup();
        let before = (iv(ro, ro) + iv(wide, wide)).sup();
        end_extension = Some([before, after]);
        all.extend(extension(path, starts, before, after));
    }
    // A piece whose cell is `None` (the funnel reaches its centre of curvature) is never
    // proved clear; the reach check has rejected the mission already.
    let cells: Vec<Option<Cell>> = all.iter().map(|q| Cell::of(q, left, right)).collect();
    // The cells in a bounding-volume tree: an obstacle is compared only with the cells whose
    // boxes it may reach (a circle: nearer than the best clearance so far or touching; a
    // polygon: boxes that meet its box), so a track costs O(log n) per obstacle and hit.
    let idx: Vec<usize> = (0..all.len()).filter(|&i| cells[i].is_some()).collect();
    let boxes: Vec<[f64; 4]> = idx
        .iter()
        .map(|&i| cells[i].expect("a cell").bbox())
        .collect();
    let srange: Vec<[f64; 2]> = idx.iter().map(|&i| all[i].s).collect();
    let tree = Tree::new(&boxes, &srange);
    let no_cell: Vec<usize> = (0..all.len()).filter(|&i| cells[i].is_none()).collect();
    let mut obstacles = Vec::new();
    for (i, o) in path.obstacles.iter().enumerate() {
        let mut clearance: Option<f64> = None;
        let mut ok = true;
        let mut hit_at = |q: &Piece, excess: Option<f64>, what: String, ok: &mut bool| {
            *ok = false;
            offences.push(Offence::piece(
                q,
                &format!("obstacle {}", i + 1),
                what,
                excess,
            ));
        };
        for &k in &no_cell {
            let what = format!(
                "obstacle {}: the funnel reaches the centre of curvature here",
                i + 1
            );
            hit_at(&all[k], None, what, &mut ok);
        }
        match o {
            Obstacle::Circle { center, radius } => {
                let best = std::cell::Cell::new(f64::INFINITY);
                let mut found = Vec::new();
                tree.search(
                    &mut |b| {
                        let lb = (iv(Tree::point_gap(b, *center), Tree::point_gap(b, *center))
                            - iv(*radius, *radius))
                        .inf();
                        lb < best.get() || !(lb > 0.0)
                    },
                    &mut |j| {
                        let r = cells[idx[j]].expect("a cell");
                        let d = (iv(r.distance_lb(*center), r.distance_lb(*center))
                            - iv(*radius, *radius))
                        .inf();
                        best.set(best.get().min(d));
                        found.push((idx[j], d));
                    },
                );
                if best.get().is_finite() {
                    clearance = Some(best.get());
                }
                for (k, d) in found {
                    if !(d > 0.0) {
                        let what = format!(
                            "obstacle {} may reach {:.4} m into the funnel (its clearance must be > 0)",
                            i + 1,
                            -d
                        );
                        hit_at(&all[k], Some(-d), what, &mut ok);
                    }
                }
            }
            Obstacle::Polygon { vertices } => {
                let pb = vertices.iter().fold(
                    [
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                    ],
                    |b, v| {
                        [
                            b[0].min(v[0]),
                            b[1].max(v[0]),
                            b[2].min(v[1]),
                            b[3].max(v[1]),
                        ]
                    },
                );
                let mut found = Vec::new();
                tree.search(
                    &mut |b| !(b[1] < pb[0] || pb[1] < b[0] || b[3] < pb[2] || pb[3] < b[2]),
                    &mut |j| found.push(idx[j]),
                );
                for k in found {
                    if !cells[k].expect("a cell").misses_polygon(vertices) {
                        let what = format!("obstacle {} not separated from the funnel", i + 1);
                        hit_at(&all[k], None, what, &mut ok);
                    }
                }
            }
        }
        if !ok {
            reasons.push(format!(
                "obstacle {} is not proved outside the funnel",
                i + 1
            ));
        }
        obstacles.push(ObstacleCheck {
            index: i + 1,
            obstacle: o.clone(),
            clearance,
            ok,
        });
    }
    // The corridor is given in the path's own frame (half-widths along the normal), like the
    // funnel: with both below the reach, the funnel lies in the corridor exactly when its
    // half-widths are below the corridor's on every piece (the least of its end widths,
    // the widths being linear in between).
    let mut corridor_ok = None;
    if path.corridor.is_some() {
        let mut ok = true;
        for q in pieces {
            if let Some((wr, wl)) = q.corridor {
                if !(left < wl && right < wr) {
                    ok = false;
                    let excess = (left - wl).max(right - wr).max(0.0);
                    offences.push(Offence::piece(
                        q,
                        "corridor",
                        format!("funnel [-{right:.3}, {left:.3}] m leaves the track [-{wr:.3}, {wl:.3}] m by {excess:.4} m"),
                        Some(excess),
                    ));
                }
            }
        }
        if !ok {
            reasons.push("the funnel leaves the track corridor".into());
        }
        corridor_ok = Some(ok);
    }
    Clearances {
        reach: Reach {
            min_radius,
            bottleneck: bneck,
            reach,
            ok: reach_ok,
        },
        end_extension,
        obstacles,
        corridor_ok,
        offences,
        reasons,
    }
}

/// The outcome of one mission check.
pub struct Checked {
    pub report: Report,
    /// The figures the mission's proofs computed (the funnel's extents, the limit).
    pub figures: Vec<FigureCert>,
    /// The mission section of its certificate (certified missions only).
    pub cert: Option<MissionCert>,
}

impl Checked {
    /// The mission certificate (the base conditions, every figure, the mission section) of
    /// a certified mission of `model`; None when the mission is not certified.
    pub fn certificate(
        &self,
        model: &clfcert_input::model::Model,
        setup: &Setup,
        base: &Base,
    ) -> Option<clfcert_cert::Certificate> {
        let mission = self.cert.clone()?;
        let mut cert = crate::certificate::build(model, setup, &base.outcome);
        cert.figures = base.figures.iter().chain(&self.figures).cloned().collect();
        cert.mission = Some(mission);
        Some(cert)
    }
}

/// Checks one mission.
pub fn check(
    setup: &Setup,
    base: &Base,
    path: &Path,
    car: Option<Pose>,
    opts: &Options,
) -> Checked {
    let t0 = std::time::Instant::now();
    let p = &setup.params;
    let mut reasons = Vec::new();
    let mut warnings = Vec::new();
    let start_pose = opts.start.or(car).unwrap_or(path.start);
    let proj = path.project(start_pose.pos(), start_pose.heading);
    let pieces = clfcert_core::path::pieces(path);
    let kappa_path = pieces.iter().map(|q| q.kappa_mag).fold(0.0, f64::max);
    if proj.residual > PROJECTION_RESIDUAL {
        reasons.push(format!(
            "the start's projection onto the path did not converge (tangential residual {:.1e} m)",
            proj.residual
        ));
    }
    // Widen by the projection's error (clfcert_input::path::PROJECTION_ERR explains the
    // bound) and twice the error of the path's own evaluation at the foot point (the audit
    // evaluates it again), in position and in heading.
    let seg = &path.segments[proj.segment];
    let u = (proj.s - seg.s0).clamp(0.0, seg.length);
    // The segments' true starts, once for the start state and the extensions.
    let starts = truth::starts(path);
    let off = truth::at(seg, &starts[proj.segment], u).offset(&seg.pose(u));
    let (eval, turn) = (2.0 * off.pos, 2.0 * off.heading());
    let (e, et) = (
        PROJECTION_ERR + eval,
        PROJECTION_ERR.max(4.0 * proj.residual * kappa_path) + turn,
    );
    let sb = [
        [proj.state[0] - e, proj.state[0] + e],
        [proj.state[1] - et, proj.state[1] + et],
    ];
    let mut ws = Ws::new(&setup.net);
    let c0v = jet(
        &setup.net,
        [iv(sb[0][0], sb[0][1]), iv(sb[1][0], sb[1][1])],
        clfcert_core::activation::Order::Value,
        &mut ws,
    )
    .v;
    let c0 = [c0v.inf(), c0v.sup()];
    let sbox = Box2::new(sb[0][0], sb[0][1], sb[1][0], sb[1][1]);
    let in_disc = sbox.norm2().hi <= Ivl::point(p.r_out).sqr().lo;
    let kappa = recorded_curvature(path, &pieces);
    let kappa_max = kappa.mag();
    let mut report = Report {
        path: path.name.clone(),
        path_file: path.file.to_string_lossy().into_owned(),
        path_sha256: path.sha256.clone(),
        length: path.length(),
        closed: path.closed,
        verdict: MissionVerdict::Inconclusive,
        reasons: vec![],
        warnings: vec![],
        start_pose,
        projection: proj,
        start_state: sb,
        start_inside: false,
        funnel: None,
        curvature: Curvature {
            path: [kappa.lo, kappa.hi],
            limit: None,
            ok: false,
        },
        reach: None,
        obstacles: vec![],
        corridor_ok: None,
        end_extension: None,
        offences: vec![],
        seconds: 0.0,
    };
    let dec = base
        .outcome
        .get(ConditionKind::Decrease)
        .map_or(Verdict::Inconclusive, |c| c.verdict);
    let roa = base
        .outcome
        .get(ConditionKind::Roa)
        .map_or(Verdict::Inconclusive, |c| c.verdict);
    let (Some(bs), Some(bi)) = (base.beta_star, base.beta_in) else {
        report
            .reasons
            .push("beta* or beta_in could not be bounded".into());
        return Checked {
            report,
            figures: vec![],
            cert: None,
        };
    };
    let model_open = dec == Verdict::Inconclusive || roa == Verdict::Inconclusive;
    if dec != Verdict::Certified {
        reasons.push(format!("the CLF's decrease condition is {dec} on A"));
    }
    if roa != Verdict::Certified || bi >= bs {
        reasons.push(
            "beta_in < beta* is not proved: the CLF has no certified region of attraction".into(),
        );
    }
    if proj.at_end {
        reasons.push("the start pose projects beyond an end of the open path".into());
    }
    report.start_inside = in_disc && c0[1] < bs;
    if !report.start_inside {
        reasons.push(format!(
            "the start state (d_e, theta_e) = ({:.4}, {:.4}) is not in the region of attraction (V in [{:.5}, {:.5}], beta* >= {:.5}{})",
            proj.state[0],
            proj.state[1],
            c0[0],
            c0[1],
            bs,
            if in_disc { "" } else { ", |x| > r_out" }
        ));
    }
    let mut figures = Vec::new();
    let d = AnalyzeOptions::default();
    let aopts = AnalyzeOptions {
        tol: opts.tol,
        budget: Budget {
            cancel: opts.cancel,
            ..d.budget
        },
        ..d
    };
    let mut a = Analyzer::new(setup, &aopts);
    let eps = opts
        .dt
        .and_then(|dt| a.epsilon_for(dt, kappa_max.max(p.curvature.mag())));
    if opts.dt.is_some() && eps.is_none() {
        reasons.push("the sampling margin epsilon could not be bounded".into());
    }
    let first = opts.monitor.as_ref().map(|config| {
        // The monitor's step proofs include the disturbance its configuration states (by
        // default the vehicle's), as the monitor built from this certificate will.
        let cert_w = p.disturbance.map_or([0.0, 0.0], |w| [w.d, w.theta]);
        let w = clfcert_monitor::disturbance(config, cert_w).unwrap_or_else(|e| {
            reasons.push(format!("the monitor configuration: {e}"));
            cert_w
        });
        let plant = clfcert_monitor::Plant::new(
            kappa,
            p.speed.into(),
            p.wheelbase.into(),
            p.max_steer,
            p.r_out,
        )
        .with_disturbance(w)
        .with_kappa_tolerance(config.kappa_tolerance);
        clfcert_monitor::start_step(&setup.net, &plant, config, [sbox.d.into(), sbox.t.into()])
            .map(|s| s.level)
    });
    if first == Some(None) {
        reasons.push("the runtime monitor's first step from the start (the start box widened by twice the monitor's state_error, latency_max + dt_max under any steering) leaves the Lyapunov region or cannot be enclosed".into());
    }
    let monitor_start = first.flatten();
    let need = c0[1]
        .max(bi)
        .max(monitor_start.unwrap_or(f64::NEG_INFINITY));
    let c_m = (iv(need, need) + iv(eps.unwrap_or(0.0), eps.unwrap_or(0.0))).sup();
    if reasons.is_empty() && c_m >= bs {
        reasons.push(format!(
            "the funnel level max(V(x0), beta_in{}){} <= {c_m:.6} is not below beta* >= {bs:.6}",
            if monitor_start.is_some() {
                ", the monitor's first step"
            } else {
                ""
            },
            if eps.is_some() { " + epsilon" } else { "" }
        ));
    }
    if !reasons.is_empty() {
        report.verdict = if model_open {
            MissionVerdict::Inconclusive
        } else {
            MissionVerdict::Rejected
        };
        report.reasons = reasons;
        report.seconds = t0.elapsed().as_secs_f64();
        return Checked {
            report,
            figures,
            cert: None,
        };
    }
    // The funnel: S_{c_m} and its extents (inner ends: attained by points of S_{c_m}), as
    // `analyze --level c_m` computes them, so that the limit below can be reproduced.
    let (dev, th) = a.extents("mission", c_m, c_m);
    let d_max = dev.outer[0].abs().max(dev.outer[1].abs());
    // The curvature limit on S_{c_m} ∩ A.
    let path_mag = kappa.mag();
    let vehicle_covers = p.curvature.lo <= kappa.lo && kappa.hi <= p.curvature.hi;
    let limit = if vehicle_covers {
        Some(Limit {
            kind: "vehicle".into(),
            value: p.curvature.mag(),
            controller: "any input achieving D < 0 (e.g. the pointwise minimiser)".into(),
        })
    } else if let Some([k, _]) = a.direct_limit("mission", Some(c_m), d_max) {
        Some(Limit { kind: "direct".into(), value: k, controller: "any input achieving D < 0 for the path's curvature (e.g. the pointwise minimiser); no feedforward needed".into() })
    } else {
        a.u_req(Some(("mission", c_m))).map(|u| {
            let gap = crate::analyze::limits::gap(setup.tan_max.inf(), u.tan.value[1]);
            Limit {
                kind: "exact".into(),
                value: crate::analyze::limits::exact(gap, p.wheelbase.hi, d_max),
                controller: "Algorithm 1 with the exact curvature feedforward tan u = tan u0 + L kappa cos theta/(1 - d kappa), u0 in [-u_req, u_req]".into(),
            }
        })
    };
    let kappa_ok = match &limit {
        Some(l) if l.kind == "vehicle" => true,
        Some(l) => path_mag < l.value,
        None => false,
    };
    report.curvature = Curvature {
        path: [kappa.lo, kappa.hi],
        limit: limit.clone(),
        ok: kappa_ok,
    };
    if !kappa_ok {
        reasons.push(format!(
            "the path's curvature reaches {path_mag:.4} 1/m, not below the certified limit {}",
            limit
                .as_ref()
                .map_or("(none proved)".to_string(), |l| format!(
                    "{:.4} 1/m ({})",
                    l.value, l.kind
                ))
        ));
        for q in &pieces {
            let bound = limit.as_ref().map_or(0.0, |l| l.value);
            if limit.is_none() || q.kappa_mag >= bound {
                report.offences.push(Offence::piece(
                    q,
                    "curvature",
                    format!(
                        "curvature up to {:.4} 1/m, not below the limit {bound:.4} 1/m",
                        q.kappa_mag
                    ),
                    Some(q.kappa_mag - bound),
                ));
            }
        }
    }
    // Widths with the footprint.
    let (bl, br) = match &p.footprint {
        Some(fp) => body_reach(
            fp,
            p.wheelbase.hi,
            Ivl::new(th.outer[0], th.outer[1]),
            kappa_max,
            d_max,
        ),
        None => {
            warnings.push("no footprint in the vehicle file (width, front_overhang, rear_overhang): the car is treated as a POINT at its rear axle".into());
            (0.0, 0.0)
        }
    };
    let left = (iv(dev.outer[1].max(0.0), dev.outer[1].max(0.0)) + iv(bl, bl)).sup();
    let right = (iv((-dev.outer[0]).max(0.0), (-dev.outer[0]).max(0.0)) + iv(br, br)).sup();
    report.funnel = Some(Funnel {
        c_m,
        c0,
        monitor_start,
        beta_in: bi,
        epsilon: eps,
        beta_star: bs,
        deviation: dev,
        theta: th,
        footprint: p.footprint,
        left,
        right,
    });
    let g = clearances(path, &starts, &pieces, p, left, right, kappa_max);
    report.reach = Some(g.reach);
    report.end_extension = g.end_extension;
    report.obstacles = g.obstacles;
    report.corridor_ok = g.corridor_ok;
    report.offences.extend(g.offences);
    report.offences = sections(std::mem::take(&mut report.offences));
    reasons.extend(g.reasons);
    report.verdict = if reasons.is_empty() {
        MissionVerdict::Certified
    } else {
        MissionVerdict::Rejected
    };
    report.reasons = reasons;
    report.warnings = warnings;
    report.seconds = t0.elapsed().as_secs_f64();
    figures.append(&mut a.records);
    let cert = (report.verdict == MissionVerdict::Certified).then(|| MissionCert {
        path_file: report.path_file.clone(),
        path_sha256: path.sha256.clone(),
        start_pose,
        start_s: proj.s,
        start_state: sbox,
        c0,
        sampling: opts
            .dt
            .zip(eps)
            .map(|(dt, epsilon)| Sampling { dt, epsilon }),
        c_m,
        curvature: [kappa.lo, kappa.hi],
        limit: limit.clone().expect("a certified mission has a limit"),
        left,
        right,
    });
    Checked {
        report,
        figures,
        cert,
    }
}
