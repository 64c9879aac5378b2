//! The computations behind each figure: certified bisections over proofs made by the
//! prover's judges, and attained values at points re-checked with intervals.
//!
//! - β_in ≤ b: V < b on the inner disc (level judge); β* ≥ b: V > b on the outer circle.
//! - tan u_req ≤ t: D̃ < 0 on the region with steering authority t/L_max at κ = 0 (the
//!   sign-aware ratio is below t/L wherever V_θ ≠ 0; docs/math.md, "Minimal required steering").
//! - max of d over S_c ≤ b: V > c on D_out ∩ {d ≥ b} (a cover whose root is that half of the
//!   square); the other three directions likewise.
//! - the direct curvature limit ≥ k: D̃ < 0 on the region for κ = ±k.
//! - max D over S_c ∩ A ≤ −δ: D̃ < −δ/v on A ∩ {V ≤ c} (decrease judge with a level cap).

mod direct;
mod margin;

pub use margin::Margin;

use super::bisect::{bisect, gallop};
use super::{Extent, Figure, FromStart, PaperUReq, Roa, Sound, UReq};
use crate::bnb;
use crate::bnb::{Budget, Search, Silent};
use crate::conditions::cache::JetCache;
use crate::conditions::decrease::DecreaseJudge;
use crate::conditions::level::{LevelJudge, Side};
use crate::conditions::{Setup, Ws, dist_weights, jet, sin_cos};
use crate::interval::iv;
use crate::sampling::{self, Objective};
use clfcert_cert::{Box2, ClaimProof, Disturbance, FigureCert, FigureClaim, Shape};
use clfcert_core::activation::Order;
use clfcert_core::arith::F64;
use clfcert_core::float;
use clfcert_core::network::{Evaluate, Jet, Workspace};
use clfcert_core::region::{BoxOps, Overlap, ShapeOps, circle_point};
use inari::Interval;
use serde::{Deserialize, Serialize};

/// A SIVIA paving of S_c = {x ∈ D_out : V(x) ≤ c}: boxes proved inside, boxes proved
/// outside, and the undecided boundary at the paving's resolution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Paving {
    /// The boxes (for the figures; not in the JSON report, which has their counts).
    #[serde(skip)]
    pub inside: Vec<Box2>,
    #[serde(skip)]
    pub boundary: Vec<Box2>,
    pub inside_boxes: usize,
    pub boundary_boxes: usize,
    /// Area of the inside boxes (a lower bound of S_c's area) and of inside + boundary (an
    /// upper bound), in m·rad.
    pub area: [f64; 2],
}

/// The building blocks of the analysis (public for tests and for other tools that need one
/// figure): each method makes its proofs and records them in `records`.
pub struct Analyzer<'a> {
    pub setup: &'a Setup,
    opts: &'a super::Options,
    budget: Budget,
    pub proofs: usize,
    pub notes: Vec<String>,
    /// The figures with their proofs, for the certificate.
    pub records: Vec<FigureCert>,
    /// The jets its decrease proofs share: they differ in the authority, the curvatures,
    /// the level or the cap, never in the network or the boxes' midpoints.
    jets: JetCache,
}

fn proof(claim: FigureClaim, s: &Search) -> ClaimProof {
    ClaimProof {
        claim,
        cover: crate::certificate::cover_of(s),
    }
}

fn ok(s: Search) -> Option<Search> {
    s.complete().then_some(s)
}

impl<'a> Analyzer<'a> {
    pub fn new(setup: &'a Setup, opts: &'a super::Options) -> Self {
        // Bisection steps near the threshold are the expensive ones: a coarser minimum width
        // than certify's keeps an unprovable step from splitting for long (the tolerance of
        // the figures is far coarser anyway).
        let budget = Budget {
            max_boxes: opts.budget.max_boxes.min(300_000),
            min_width: opts.budget.min_width.max(1e-5),
            ..opts.budget
        };
        Analyzer {
            setup,
            opts,
            budget,
            proofs: 0,
            notes: vec![],
            records: vec![],
            jets: JetCache::new(budget.max_memory / 4),
        }
    }

    fn record(&mut self, name: &str, value: [f64; 2], sound: Sound, proofs: Vec<ClaimProof>) {
        self.records.push(FigureCert {
            name: name.into(),
            value,
            sound,
            proofs,
        });
    }

    fn disc(&self) -> Shape {
        Shape::Disc {
            r: self.setup.params.r_out,
        }
    }

    /// A figure's float worst-point search ([`sampling::maximize`]) within the run's budget:
    /// once it has run out, the search evaluates `f` at one point only (every proof stops at
    /// once then, so the figure cannot be proved anyway, and the searches, dozens of them, one
    /// per figure and step, would run past the deadline). A point from the search only
    /// proposes; it never proves.
    pub(super) fn maximize(
        &self,
        shape: &Shape,
        n: usize,
        f: &sampling::Objective,
    ) -> ([f64; 2], f64) {
        sampling::maximize(shape, n, &self.setup.net, f, &self.budget)
    }

    /// V > level (Above) or V < level (Below) on root ∩ shape.
    fn level_proof(&mut self, shape: Shape, root: Box2, side: Side, level: f64) -> Option<Search> {
        self.proofs += 1;
        // A point of the region on the wrong side ends a failing proof at once.
        let j = LevelJudge {
            setup: self.setup,
            shape,
            side,
            level,
            refute: true,
        };
        ok(bnb::search(&j, root, &self.budget, &Silent))
    }

    /// D̃ < below on A (∩ {V ≤ cap}) with steering authority tan_steer/L_max (`None`: the
    /// vehicle's), the given curvatures and disturbance (`None`: the vehicle's).
    fn decrease_proof(
        &mut self,
        tan_steer: Option<f64>,
        kappas: Vec<f64>,
        below: f64,
        cap: Option<f64>,
        dist: Option<Disturbance>,
    ) -> Option<Search> {
        self.proofs += 1;
        let j = self.decrease_judge(tan_steer, kappas, below, cap, dist);
        ok(bnb::search(
            &j,
            self.setup.region.root(),
            &self.budget,
            &Silent,
        ))
    }

    /// The judge of [`Self::decrease_proof`] (its counterexample check confirms refuted ends).
    fn decrease_judge(
        &self,
        tan_steer: Option<f64>,
        kappas: Vec<f64>,
        below: f64,
        cap: Option<f64>,
        dist: Option<Disturbance>,
    ) -> DecreaseJudge<'_> {
        let l = self.setup.params.wheelbase.hi;
        let authority = tan_steer.map_or(self.setup.authority, |t| iv(t, t) / iv(l, l));
        let v_lo = self.setup.params.speed.lo;
        DecreaseJudge {
            authority,
            kappas,
            below,
            cap,
            dist: dist.map_or(self.setup.dist, |w| dist_weights(Some(w), v_lo)),
            jets: Some(&self.jets),
            ..DecreaseJudge::new(self.setup)
        }
    }

    pub fn value_at(&self, p: [f64; 2]) -> [f64; 2] {
        let mut ws = Ws::new(&self.setup.net);
        let v = jet(
            &self.setup.net,
            [iv(p[0], p[0]), iv(p[1], p[1])],
            Order::Value,
            &mut ws,
        )
        .v;
        [v.inf(), v.sup()]
    }

    fn value_f64(&self, ws: &mut Workspace<f64>, p: [f64; 2]) -> f64 {
        self.setup.net.eval(&mut F64, p, Order::Value, ws).v
    }

    fn tol(&self, scale: f64) -> f64 {
        self.opts.tol * scale.abs().max(1e-9)
    }

    /// β_in = max V on ‖x‖ ≤ r_in: [attained, certified upper].
    pub fn beta_in(&mut self) -> Option<Figure> {
        let r = self.setup.params.r_in;
        let disc = Shape::Disc { r };
        let net = &self.setup.net;
        let (p, _) = self.maximize(&disc, 48, &Objective::of_value(&|_, j| j.v));
        let att = self.value_at(p)[0];
        let mut ws = Ws::new(net);
        let top = jet(net, [iv(-r, r), iv(-r, r)], Order::Value, &mut ws)
            .v
            .sup();
        let br = gallop(att, top.max(att).next_up(), self.tol(att), |b| {
            self.level_proof(disc, disc.root(), Side::Below, b)
        });
        let (b, s) = br.proved?;
        let value = [att.min(b), b];
        self.record(
            "beta_in",
            value,
            Sound::Upper,
            vec![proof(
                FigureClaim::Below {
                    set: disc,
                    level: b,
                },
                &s,
            )],
        );
        Some(Figure {
            value,
            sound: Sound::Upper,
            witness: Some(p),
        })
    }

    /// β* = min V on ‖x‖ = r_out: [certified lower, attained].
    pub fn beta_star(&mut self) -> Option<Figure> {
        let r = self.setup.params.r_out;
        let circle = Shape::Circle { r };
        let net = &self.setup.net;
        let mut ws = Workspace::new(net, 0.0);
        let n = 2048;
        let (mut phi, mut best) = (0.0, f64::INFINITY);
        for i in 0..n {
            let a =
                -std::f64::consts::PI + 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / n as f64;
            let v = self.value_f64(&mut ws, [r * float::cos(a), r * float::sin(a)]);
            if v < best {
                (phi, best) = (a, v);
            }
        }
        let mut step = std::f64::consts::PI / n as f64;
        for _ in 0..60 {
            for s in [-step, step] {
                let v = self.value_f64(&mut ws, [r * float::cos(phi + s), r * float::sin(phi + s)]);
                if v < best {
                    (phi, best) = (phi + s, v);
                }
            }
            step *= 0.6;
        }
        let b = circle_point(r, phi)?;
        let mut iws = Ws::new(net);
        let att = jet(
            net,
            [iv(b.d.lo, b.d.hi), iv(b.t.lo, b.t.hi)],
            Order::Value,
            &mut iws,
        )
        .v
        .sup();
        let bottom = jet(net, [iv(-r, r), iv(-r, r)], Order::Value, &mut iws)
            .v
            .inf();
        let br = gallop(att, bottom.min(att).next_down(), self.tol(att), |lv| {
            self.level_proof(circle, circle.root(), Side::Above, lv)
        });
        let w = [r * float::cos(phi), r * float::sin(phi)];
        let (lv, s) = br.proved?;
        let value = [lv, att.max(lv)];
        self.record(
            "beta_star",
            value,
            Sound::Lower,
            vec![proof(
                FigureClaim::Above {
                    set: circle,
                    level: lv,
                },
                &s,
            )],
        );
        Some(Figure {
            value,
            sound: Sound::Lower,
            witness: Some(w),
        })
    }

    /// The sign-aware u_req on A, or with `on = Some((set, c))` on S_c ∩ A, recorded as
    /// `u_req.tan.{set}` (`roa`, or a mission's funnel `mission`).
    pub fn u_req(&mut self, on: Option<(&str, f64)>) -> Option<UReq> {
        let cap = on.map(|(_, c)| c);
        let s = self.setup;
        let l = s.params.wheelbase.hi;
        let region = s.region;
        let net = &s.net;
        // Attained: the largest sign-aware ratio at a point (float search, then intervals);
        // with a disturbance, (V_d sin θ + w_d |V_d|)/|V_θ| + w_θ.
        let w = s.dist.unwrap_or([iv(0.0, 0.0); 2]);
        let wf = [w[0].sup(), w[1].sup()];
        let f = |x: [f64; 2], j: &Jet<f64>| {
            if cap.is_some_and(|c| j.v > c) {
                return f64::NEG_INFINITY;
            }
            (j.g[0] * float::sin(x[1]) + wf[0] * j.g[0].abs()).max(0.0) / j.g[1].abs() + wf[1]
        };
        let (p, _) = self.maximize(&region, 48, &Objective::of_gradient(&f));
        let mut ws = Ws::new(net);
        let x = [iv(p[0], p[0]), iv(p[1], p[1])];
        let j = jet(net, x, Order::Gradient, &mut ws);
        let (st, _) = sin_cos(x[1]);
        let num = (j.g[0] * st + w[0] * j.g[0].abs()).inf();
        let den = j.g[1].abs().sup();
        let inside = region.contains_point(p) && cap.is_none_or(|c| j.v.sup() <= c);
        let t_lo = if inside && num > 0.0 && den > 0.0 {
            let ratio = iv(num, num) / iv(den, den);
            let ratio = if s.dist.is_some() {
                ratio + w[1]
            } else {
                ratio
            };
            (ratio * iv(l, l)).inf()
        } else {
            0.0
        };
        let t_max = s.tan_max.sup();
        let tol = self.tol(t_max);
        let br = gallop(t_lo, t_max, tol, |t| {
            self.decrease_proof(Some(t), vec![0.0], 0.0, cap, None)
        });
        let (t_hi, search) = br.proved?;
        let name = match on {
            Some((set, _)) => format!("u_req.tan.{set}"),
            None => "u_req.tan".to_string(),
        };
        let claim = FigureClaim::Decrease {
            tan_steer: Some(t_hi),
            kappas: vec![0.0],
            below: 0.0,
            cap,
            disturbance: None,
            set: None,
            floor: None,
        };
        self.record(
            &name,
            [t_lo.min(t_hi), t_hi],
            Sound::Upper,
            vec![proof(claim, &search)],
        );
        let atan = |t: f64| iv(t, t).atan();
        let rad = [atan(t_lo).inf(), atan(t_hi).sup()];
        let deg = [
            (atan(t_lo) * iv(180.0, 180.0) / Interval::PI).inf(),
            (atan(t_hi) * iv(180.0, 180.0) / Interval::PI).sup(),
        ];
        let tan_over_l = [
            (iv(t_lo, t_lo) / iv(l, l)).inf(),
            (iv(t_hi, t_hi) / iv(l, l)).sup(),
        ];
        Some(UReq {
            tan: Figure {
                value: [t_lo.min(t_hi), t_hi],
                sound: Sound::Upper,
                witness: (t_lo > 0.0).then_some(p),
            },
            rad,
            deg,
            tan_over_l,
        })
    }

    /// The paper's Eq. (4): a segment d = d0 in A on which V_θ changes sign while V_d sin θ
    /// stays away from 0 shows the ratio |V_d sin θ / V_θ| is unbounded.
    pub fn paper_u_req(&mut self) -> PaperUReq {
        let s = self.setup;
        let (r_in, r_out) = (s.params.r_in, s.params.r_out);
        let net = &s.net;
        let mut ws = Workspace::new(net, 0.0);
        let vt = |ws: &mut Workspace<f64>, d: f64, t: f64| {
            net.eval(&mut F64, [d, t], Order::Gradient, ws).g[1]
        };
        let mut iws = Ws::new(net);
        for i in 1..40 {
            for sign in [1.0, -1.0] {
                let d0 = sign * (r_in + (r_out - r_in) * i as f64 / 40.0);
                let tmax = (r_out * r_out - d0 * d0).max(0.0).sqrt() * (1.0 - 1e-9);
                let n = 400;
                let ts: Vec<f64> = (0..=n)
                    .map(|k| -tmax + 2.0 * tmax * k as f64 / n as f64)
                    .collect();
                for w in ts.windows(2) {
                    let (mut a, mut b) = (w[0], w[1]);
                    let (fa, fb) = (vt(&mut ws, d0, a), vt(&mut ws, d0, b));
                    if !(fa * fb < 0.0) || (a <= 0.0 && b >= 0.0) {
                        continue;
                    }
                    // Narrow the bracket, but not below where V_θ's sign stays provable at the ends.
                    for _ in 0..12 {
                        let m = 0.5 * (a + b);
                        if vt(&mut ws, d0, m) * fa > 0.0 {
                            a = m
                        } else {
                            b = m
                        }
                    }
                    // Rigorous: opposite signs at the ends, V_d sin θ ≠ 0 on the segment, the
                    // segment inside A.
                    let ga = jet(net, [iv(d0, d0), iv(a, a)], Order::Gradient, &mut iws).g[1];
                    let gb = jet(net, [iv(d0, d0), iv(b, b)], Order::Gradient, &mut iws).g[1];
                    let seg = [iv(d0, d0), iv(a, b)];
                    let js = jet(net, seg, Order::Gradient, &mut iws);
                    let (st, _) = sin_cos(seg[1]);
                    let num = js.g[0] * st;
                    let opposite =
                        (ga.sup() < 0.0 && gb.inf() > 0.0) || (ga.inf() > 0.0 && gb.sup() < 0.0);
                    let seg_box = Box2::new(d0, d0, a, b);
                    let n2 = seg_box.norm2();
                    let in_a = n2.lo >= (clfcert_core::arith::Ivl::point(r_in).sqr()).hi
                        && n2.hi <= (clfcert_core::arith::Ivl::point(r_out).sqr()).lo;
                    if opposite && !num.contains(0.0) && in_a {
                        return PaperUReq::Unbounded {
                            d: d0,
                            theta: [a, b],
                            note: format!(
                                "V_theta changes sign between theta = {a} and {b} at d = {d0} while |V_d sin theta| >= {}: the paper's ratio is unbounded there",
                                num.mig()
                            ),
                        };
                    }
                }
            }
        }
        PaperUReq::Undetermined { note: "no sign change of V_theta with V_d sin theta away from 0 was found on the scanned segments".into() }
    }

    /// The extremes of d and θ over S_c: outer (proved with level `c_out`) and inner
    /// (attained by points with V ≤ `c_in`).
    pub fn extents(&mut self, prefix: &str, c_out: f64, c_in: f64) -> (Extent, Extent) {
        let r = self.setup.params.r_out;
        let disc = self.disc();
        // Inner: the extreme coordinates of grid points of S_{c_in}, pushed outward.
        let net = &self.setup.net;
        let mut ws = Workspace::new(net, 0.0);
        let n = 160;
        let mut inner = [[f64::INFINITY, f64::NEG_INFINITY]; 2];
        let mut wit = [[[0.0; 2]; 2]; 2];
        let mut iws = Ws::new(net);
        let certified_in = |p: [f64; 2], iws: &mut Ws| {
            disc.contains_point(p)
                && jet(net, [iv(p[0], p[0]), iv(p[1], p[1])], Order::Value, iws)
                    .v
                    .sup()
                    <= c_in
        };
        for i in 0..=n {
            for k in 0..=n {
                let p = [
                    -r + 2.0 * r * i as f64 / n as f64,
                    -r + 2.0 * r * k as f64 / n as f64,
                ];
                if float::hypot(p[0], p[1]) > r || self.value_f64(&mut ws, p) > c_in {
                    continue;
                }
                for dim in 0..2 {
                    if p[dim] < inner[dim][0] {
                        inner[dim][0] = p[dim];
                        wit[dim][0] = p;
                    }
                    if p[dim] > inner[dim][1] {
                        inner[dim][1] = p[dim];
                        wit[dim][1] = p;
                    }
                }
            }
        }
        // Push each extreme point outward along its coordinate (float bisection), then keep
        // the farthest point the intervals certify.
        for dim in 0..2 {
            for side in 0..2 {
                let p0 = wit[dim][side];
                if !p0[0].is_finite() {
                    inner[dim][side] = f64::NAN;
                    continue;
                }
                let dir = if side == 1 { 1.0 } else { -1.0 };
                let (mut a, mut b) = (0.0, 2.0 * r / n as f64);
                let at = |t: f64| {
                    let mut p = p0;
                    p[dim] += dir * t;
                    p
                };
                for _ in 0..40 {
                    let m = 0.5 * (a + b);
                    let q = at(m);
                    if float::hypot(q[0], q[1]) <= r && self.value_f64(&mut ws, q) <= c_in {
                        a = m
                    } else {
                        b = m
                    }
                }
                // The farthest candidate the intervals certify (boundary points may need a
                // step back inside, when V equals the level there up to rounding).
                let h = 2.0 * r / n as f64;
                let candidates = [
                    a,
                    a * (1.0 - 1e-9),
                    a - 1e-9 * r,
                    a - 1e-7 * r,
                    a - 1e-5 * r,
                    a - 1e-3 * r,
                    a - 0.1 * h,
                    a - h,
                ];
                inner[dim][side] = candidates
                    .iter()
                    .map(|&t| at(t))
                    .find(|q| certified_in(*q, &mut iws))
                    .map_or(f64::NAN, |q| q[dim]);
            }
        }
        // Outer: bisection on the bound b of each coordinate.
        let mut outer = [[-r, r]; 2];
        let tol = self.tol(r);
        for dim in 0..2 {
            for side in 0..2 {
                let inner_v = inner[dim][side];
                // The inner extent is attained (a point of S_c): the outer one starts there.
                let start = if inner_v.is_finite() { inner_v } else { 0.0 };
                let root_for = |b: f64| {
                    let mut root = Box2::square(r);
                    if side == 1 {
                        if dim == 0 {
                            root.d.lo = b
                        } else {
                            root.t.lo = b
                        }
                    } else if dim == 0 {
                        root.d.hi = b
                    } else {
                        root.t.hi = b
                    }
                    root
                };
                let safe = if side == 1 { r } else { -r };
                let prove =
                    |a: &mut Self, b: f64| a.level_proof(disc, root_for(b), Side::Above, c_out);
                let br = if inner_v.is_finite() {
                    gallop(start, safe, tol, |b| prove(self, b))
                } else {
                    bisect(safe, start, tol, |b| prove(self, b))
                };
                if let Some((b, s)) = br.proved {
                    outer[dim][side] = b;
                    let name = format!("{prefix}.{}.{}", ["d", "theta"][dim], ["min", "max"][side]);
                    let (value, sound) = if side == 1 {
                        ([inner[dim][1], b], Sound::Upper)
                    } else {
                        ([b, inner[dim][0]], Sound::Lower)
                    };
                    self.record(
                        &name,
                        value,
                        sound,
                        vec![proof(
                            FigureClaim::Above {
                                set: disc,
                                level: c_out,
                            },
                            &s,
                        )],
                    );
                } else {
                    self.notes.push(format!(
                        "the set S_{c_out} is not proved inside the outer disc"
                    ));
                }
            }
        }
        let ext = |dim: usize| Extent {
            outer: outer[dim],
            inner: inner[dim],
        };
        (ext(0), ext(1))
    }

    /// The maximal region of attraction at level `c`.
    pub fn region(&mut self, c: f64, c_in: f64) -> Roa {
        let (d, theta) = self.extents("roa", c, c_in);
        Roa {
            c,
            d,
            theta,
            paving: self.paving(c),
        }
    }

    /// SIVIA paving of S_c to a resolution of r_out/64; when the budget runs out the boxes
    /// not yet decided are boundary boxes.
    pub fn paving(&self, c: f64) -> Paving {
        let r = self.setup.params.r_out;
        let disc = self.disc();
        let net = &self.setup.net;
        let mut ws = Ws::new(net);
        let mut stack = vec![Box2::square(r)];
        let (mut inside, mut boundary) = (Vec::new(), Vec::new());
        let min = r / 64.0;
        let r2 = clfcert_core::arith::Ivl::point(r).sqr();
        while let Some(b) = stack.pop() {
            if self.budget.expired().is_some() {
                // Out of budget: what is left is undecided (still a paving: the inside
                // boxes are proved inside, and the rest covers what may be).
                boundary.push(b);
                boundary.append(&mut stack);
                break;
            }
            if disc.overlap(&b) == Overlap::Disjoint {
                continue;
            }
            // Natural enclosure intersected with the mean-value form around the centre.
            let x = [iv(b.d.lo, b.d.hi), iv(b.t.lo, b.t.hi)];
            let j = jet(net, x, Order::Gradient, &mut ws);
            let cp = b.center();
            let vc = jet(
                net,
                [iv(cp[0], cp[0]), iv(cp[1], cp[1])],
                Order::Value,
                &mut ws,
            )
            .v;
            let mvf = vc + j.g[0] * (x[0] - iv(cp[0], cp[0])) + j.g[1] * (x[1] - iv(cp[1], cp[1]));
            let v = j.v.intersection(mvf);
            if v.inf() > c {
                continue;
            }
            if v.sup() <= c && b.norm2().hi <= r2.lo {
                inside.push(b);
            } else if b.max_width() <= min {
                boundary.push(b);
            } else {
                let (l, h) = b.split(b.widest());
                stack.push(h);
                stack.push(l);
            }
        }
        let area = |v: &[Box2]| v.iter().map(|b| b.width(0) * b.width(1)).sum::<f64>();
        let (a_in, a_b) = (area(&inside), area(&boundary));
        Paving {
            inside_boxes: inside.len(),
            boundary_boxes: boundary.len(),
            inside,
            boundary,
            area: [a_in, a_in + a_b],
        }
    }

    /// The largest certified |θ| of start states on the path: {0} × [θ_neg, θ_pos] ⊂ S_c
    /// for every c with V < c on it and c < β* (V < β*_lo proved on the segment).
    pub fn on_path(&mut self, beta_star_lo: f64) -> Option<[f64; 2]> {
        let r = self.setup.params.r_out;
        let disc = self.disc();
        let tol = self.tol(r);
        let pos = bisect(0.0, r, tol, |t| {
            self.level_proof(disc, Box2::new(0.0, 0.0, 0.0, t), Side::Below, beta_star_lo)
        });
        let neg = bisect(0.0, -r, tol, |t| {
            self.level_proof(disc, Box2::new(0.0, 0.0, t, 0.0), Side::Below, beta_star_lo)
        });
        let ((tp, sp), (tn, sn)) = (pos.proved?, neg.proved?);
        let claim = FigureClaim::Below {
            set: disc,
            level: beta_star_lo,
        };
        self.record(
            "on_path.theta.max",
            [tp, pos.unproved],
            Sound::Lower,
            vec![proof(claim.clone(), &sp)],
        );
        self.record(
            "on_path.theta.min",
            [neg.unproved, tn],
            Sound::Upper,
            vec![proof(claim, &sn)],
        );
        Some([tn, tp])
    }

    /// Upper bound of the time to enter the inner disc from S_c under the minimising input:
    /// (c − min V on A) / (v_lo · δ) with D̃ < −δ proved on A ∩ S_c.
    pub fn convergence_time(&mut self, c: f64) -> Option<Figure> {
        let s = self.setup;
        let net = &s.net;
        let shape = s.region;
        // m: a proved lower bound of V on A.
        let (pm, _) = self.maximize(&shape, 48, &Objective::of_value(&|_, j| -j.v));
        let att = self.value_at(pm)[1];
        let mut ws = Ws::new(net);
        let r = s.params.r_out;
        let bottom = jet(net, [iv(-r, r), iv(-r, r)], Order::Value, &mut ws)
            .v
            .inf();
        let (m, sm) = gallop(att, bottom.min(att).next_down(), self.tol(att), |b| {
            self.level_proof(shape, shape.root(), Side::Above, b)
        })
        .proved?;
        // δ: the largest proved margin of D̃ on A ∩ S_c.
        let kappas = s.kappas.clone();
        let auth = s.authority;
        let f = |x: [f64; 2], j: &Jet<f64>| {
            if j.v > c {
                return f64::NEG_INFINITY;
            }
            let t = auth.inf();
            kappas
                .iter()
                .map(|&k| {
                    j.g[0] * float::sin(x[1])
                        - j.g[1] * k * float::cos(x[1]) / (1.0 - x[0] * k)
                        - t * j.g[1].abs()
                })
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let (_, worst) = self.maximize(&shape, 48, &Objective::of_gradient(&f));
        if !(worst < 0.0) {
            return None;
        }
        let (delta, sd) = gallop(-worst, 0.0, self.tol(worst), |dl| {
            self.decrease_proof(None, s.kappas.clone(), -dl, Some(c), None)
        })
        .proved?;
        if !(delta > 0.0) {
            return None;
        }
        let v_lo = s.params.speed.lo;
        let t = ((iv(c, c) - iv(m, m)) / (iv(v_lo, v_lo) * iv(delta, delta))).sup();
        let value = [0.0, t.max(0.0)];
        self.record(
            "convergence_time_s",
            value,
            Sound::Upper,
            vec![
                proof(
                    FigureClaim::Above {
                        set: shape,
                        level: m,
                    },
                    &sm,
                ),
                proof(
                    FigureClaim::Decrease {
                        tan_steer: None,
                        kappas: s.kappas.clone(),
                        below: -delta,
                        cap: Some(c),
                        disturbance: None,
                        set: None,
                        floor: None,
                    },
                    &sd,
                ),
            ],
        );
        Some(Figure {
            value,
            sound: Sound::Upper,
            witness: None,
        })
    }

    /// ε: V rises by at most ε in one sampling period `dt` from inside the inner disc, under
    /// any admissible steering and the vehicle's disturbance: ε = dt · sup(∇V·f) over the
    /// disc grown by dt·|f|, padded by 10⁻¹² (1 + ε) for the audit's own bound.
    pub fn epsilon(&mut self, dt: f64) -> Option<f64> {
        self.epsilon_for(dt, self.setup.params.curvature.mag())
    }

    /// ε for paths of curvature |κ| ≤ `kmax` (a mission's path may exceed the vehicle
    /// file's range when a curvature limit covers it).
    pub fn epsilon_for(&mut self, dt: f64, kmax: f64) -> Option<f64> {
        let p = &self.setup.params;
        let (a, b) = p.disturbance.map_or((0.0, 0.0), |w| (w.d, w.theta));
        let v_max = p.speed.hi;
        // |ḋ| ≤ v_max + a.
        let v = (iv(v_max, v_max) + iv(a, a)).sup();
        let grow = (iv(dt, dt) * iv(v, v)).sup();
        let rr = (iv(p.r_in, p.r_in) + iv(grow, grow)).sup();
        if kmax * rr >= 1.0 {
            return None;
        }
        let omega = (iv(v_max, v_max)
            * (self.setup.tan_max / iv(p.wheelbase.lo, p.wheelbase.lo)
                + iv(kmax, kmax) / (iv(1.0, 1.0) - iv(kmax, kmax) * iv(rr, rr)))
            + iv(b, b))
        .sup();
        let reach_t = (iv(p.r_in, p.r_in) + iv(dt, dt) * iv(omega, omega)).sup();
        let net = &self.setup.net;
        let mut ws = Ws::new(net);
        let n = 16;
        let mut sup = 0.0f64;
        for i in 0..n {
            for k in 0..n {
                let d = [
                    -rr + 2.0 * rr * i as f64 / n as f64,
                    -rr + 2.0 * rr * (i + 1) as f64 / n as f64,
                ];
                let t = [
                    -reach_t + 2.0 * reach_t * k as f64 / n as f64,
                    -reach_t + 2.0 * reach_t * (k + 1) as f64 / n as f64,
                ];
                let j = jet(
                    net,
                    [iv(d[0], d[1]), iv(t[0], t[1])],
                    Order::Gradient,
                    &mut ws,
                );
                let rate = j.g[0].abs() * iv(v, v) + j.g[1].abs() * iv(omega, omega);
                sup = sup.max(rate.sup());
            }
        }
        let eps = (iv(dt, dt) * iv(sup, sup)).sup();
        Some(crate::conditions::pad(eps, true, f64::INFINITY))
    }

    pub fn from_start(&mut self, x0: [f64; 2], bi: &Figure, bs: &Figure) -> FromStart {
        let c0 = self.value_at(x0);
        let inside = self.disc().contains_point(x0) && c0[1] < bs.value[0];
        let c = self.start_level(x0, c0);
        let level = [c0[0].max(bi.value[0]), c.max(bi.value[1])];
        let (deviation, theta) = if level[1] < bs.value[0] {
            let (d, t) = self.extents("start", level[1], level[0]);
            (Some(d), Some(t))
        } else {
            self.notes.push(format!(
                "from the start state: the level max(c0, beta_in) <= {} is not below beta* >= {}: its set is not proved invariant",
                level[1], bs.value[0]
            ));
            (None, None)
        };
        FromStart {
            state: x0,
            c0,
            inside,
            level,
            deviation,
            theta,
        }
    }

    /// A level c > V(x0), proved on the point box {x0} and recorded as `start.level`, so
    /// that the audit re-derives the start set's level; +∞ when x0 is outside D_out or the
    /// proof fails. c is V's upper enclosure at x0 with 10⁻¹²(1 + |·|) of room, which the
    /// audit's own enclosure may need.
    fn start_level(&mut self, x0: [f64; 2], c0: [f64; 2]) -> f64 {
        let disc = self.disc();
        if !disc.contains_point(x0) {
            return f64::INFINITY;
        }
        let c =
            (iv(c0[1], c0[1]) + iv(1e-12, 1e-12) * (iv(1.0, 1.0) + iv(c0[1], c0[1]).abs())).sup();
        let root = Box2::new(x0[0], x0[0], x0[1], x0[1]);
        let Some(search) = self.level_proof(disc, root, Side::Below, c) else {
            return f64::INFINITY;
        };
        let claim = FigureClaim::Below {
            set: disc,
            level: c,
        };
        self.record(
            "start.level",
            [c0[0], c],
            Sound::Upper,
            vec![proof(claim, &search)],
        );
        c
    }
}
