//! Checks the mission section of a certificate (`clfcert mission --certificate`) against
//! the path file (`audit --path`).
//!
//! | claim | re-checked by |
//! |---|---|
//! | the path is the one certified | SHA-256 of the file's bytes |
//! | the start box holds the start pose's (d_e, θ_e) | the foot point at the recorded `start_s` (the path's own evaluation), d, θ and the tangential residual there in inari; the box must contain them widened by the residual's error (below) |
//! | c0 encloses V on the start box | the checker's MPFR evaluation |
//! | ε bounds V's rise over one period from the inner disc | recomputed here (below), in MPFR |
//! | c_m ≥ max(c0, β_in) + ε, c_m < β* | the checked `beta_in`, `beta_star` figures |
//! | the funnel's d- and θ-ranges | the checked `mission.*` figures, at a level ≥ c_m |
//! | the curvature limit | `vehicle`: the vehicle file's range covers the path; `direct`: the checked `curvature.direct.mission` figure on S_cap ⊇ S_{c_m}; `exact`: Prop. 1 recomputed from the checked `u_req.tan.mission` figure and the funnel's d-range |
//! | the path's curvature | the checker's own enclosure of each piece ([`geometry`]) |
//! | the half-widths | the d-range plus the body's reach over the θ-range, recomputed here |
//! | reach, obstacles, corridor | the checker's own geometry ([`geometry`]) on the stated half-widths |
//!
//! What the checker takes from the readers (`clfcert-input`): the parsed path, its cuts and
//! the binary64 poses there (`Segment::chain`, `Segment::pose`), whose distance from the
//! true poses it encloses itself ([`truth`]), and the quadrature rule's nodes with its
//! truncation bound (`GL_X`, `GL_W`, `CLOTHOID_ERR`). Nothing of the prover's path geometry.

mod geometry;
mod truth;

use crate::checker::Checker;
use crate::eval::{pt, span, taylor};
use crate::figures::{decrease_cap, dmax, prop1, sampling_fault};
use crate::problem::{Fault, Place, Problem};
use crate::sets::boxi;
use clfcert_cert::{Certificate, Claim, FigureCert, FigureClaim, MissionCert, Verdict};
use clfcert_input::path::Path;
use inari::Interval;

fn fig<'a>(figs: &'a [FigureCert], name: &str) -> Option<&'a FigureCert> {
    figs.iter().find(|f| f.name == name)
}

/// The least level of the `Above` claims of a figure (the level its set is bounded at).
fn above_level(f: &FigureCert) -> Option<f64> {
    f.proofs
        .iter()
        .map(|p| match p.claim {
            FigureClaim::Above { level, .. } => Some(level),
            _ => None,
        })
        .collect::<Option<Vec<f64>>>()?
        .into_iter()
        .reduce(f64::min)
}

/// The body's lateral reach beyond the rear axle (left, right), re-derived from the
/// footprint: see `mission::body_reach` for the argument (this is its independent copy).
fn body(ch: &Checker, theta: Interval, kmax: f64, d_max: f64) -> (f64, f64) {
    let Some(fp) = ch.p.footprint else {
        return (0.0, 0.0);
    };
    let (s, c) = (theta.sin(), theta.cos());
    let front = pt(ch.p.wheelbase.hi) + pt(fp.front_overhang);
    let rear = pt(fp.rear_overhang);
    let half = pt(fp.width) * pt(0.5);
    let across = (half * c.abs()).sup();
    let left = (front * s).sup().max((-(rear * s)).sup()) + across;
    let right = (-(front * s)).sup().max((rear * s).sup()) + across;
    let (left, right) = (left.max(0.0), right.max(0.0));
    let lp = pt(front.sup().max(rear.sup())) + half;
    let x = pt(d_max) + pt(left.max(right));
    let bend = (pt(kmax) * (lp.sqr() * pt(0.5) + x * lp)).sup();
    ((pt(left) + pt(bend)).sup(), (pt(right) + pt(bend)).sup())
}

/// The start state at the recorded foot point `s` (docs/mission.md, "The start"): d and θ
/// of the start pose in the path's frame at arc length s, each with its error bound, and
/// the tangential residual r = |(q − p(s))·t(s)| (upper bound).
///
/// The true foot point s* is a zero of g(σ) = (q − p(σ))·t(σ), whose derivative is
/// −(1 − κ(σ) d(σ)); with |κ d| ≤ κ_max (|d| + |σ − s|) < 1 near s, |s − s*| ≤ Δ = r/(1 −
/// κ_max(|d| + 1e-6)) when that is below 1e-6 (a consistent bound). Then θ moves by at most
/// κ_max Δ (the path's heading turns at rate κ) and d by at most κ_max Δ (r + 2Δ) (d′ =
/// −κ g). The pose p(s) is the path's own binary64 evaluation; its distance from the true
/// point and its heading's from the true one are measured (`truth`).
fn start_state(
    path: &Path,
    starts: &[truth::Start],
    m: &MissionCert,
    kmax: f64,
) -> Result<[Interval; 2], String> {
    let s = m.start_s;
    let i = (path.segments.iter())
        .position(|g| g.s0 <= s && s <= g.s0 + g.length)
        .ok_or_else(|| format!("start_s = {s} is not on the path"))?;
    let seg = &path.segments[i];
    let u = (s - seg.s0).clamp(0.0, seg.length);
    let foot = seg.pose(u);
    let off = truth::at(seg, &starts[i], u).offset(&foot);
    let (err, dh) = (off.pos, off.heading());
    let q = m.start_pose;
    // Outward: a dh below half an ulp of the heading must not round away.
    let h = pt(foot.heading) + span(-dh, dh);
    let (dx, dy) = (pt(q.x) - pt(foot.x), pt(q.y) - pt(foot.y));
    let d = dy * h.cos() - dx * h.sin();
    let g = (dx * h.cos() + dy * h.sin()).abs();
    let r = (g + pt(err)).sup();
    let den = (pt(1.0) - pt(kmax) * (pt(d.mag()) + pt(err) + pt(1e-6))).inf();
    let delta = if den > 0.0 {
        (pt(r) / pt(den)).sup()
    } else {
        f64::INFINITY
    };
    if !(delta <= 1e-6) {
        return Err(format!(
            "the recorded foot point s = {s} is not one: tangential residual up to {r:.3e} m"
        ));
    }
    let k = pt(kmax);
    let e_d = (k * pt(delta) * (pt(r) + pt(2.0) * pt(delta))).sup();
    let e_t = (k * pt(delta)).sup();
    // θ_e = heading − h, wrapped into (−π, π].
    let raw = pt(q.heading) - h;
    let turns = (raw.mid() / std::f64::consts::TAU).round();
    let theta = raw - Interval::PI * pt(2.0 * turns);
    let widen = |x: Interval, e: f64| x + span(-e, e);
    Ok([widen(d + span(-err, err), e_d), widen(theta, e_t)])
}

/// Checks the mission section against the parsed path file.
pub(crate) fn check(
    ch: &Checker,
    cert: &Certificate,
    m: &MissionCert,
    path: &Path,
) -> Vec<Problem> {
    let mut problems = Vec::new();
    let mut bad = |why: String| problems.push(Problem::new(Place::Mission, Fault::Mission { why }));
    let figs = &cert.figures;
    // Every guarantee of a mission rests on the invariance claim (decrease and roa certified,
    // for the whole region): a certificate for less, or one shard of a split proof, carries
    // no mission.
    if !cert.claim.includes(&Claim::Invariance) || cert.verdict != Verdict::Certified {
        bad(format!(
            "a mission needs the invariance claim certified; the certificate claims {} with verdict {}",
            cert.claim, cert.verdict
        ));
        return problems;
    }
    if cert.shard.is_some() {
        bad("a partial certificate (one shard of a split proof) carries no mission".into());
        return problems;
    }
    if path.sha256 != m.path_sha256 {
        bad(format!(
            "path: the file's SHA-256 {} differs from the certificate's {} (a different or edited path)",
            path.sha256, m.path_sha256
        ));
        return problems;
    }
    let mut pieces = geometry::pieces(path);
    // The segments' true starts, once for the start state and the extensions.
    let starts = truth::starts(path);
    // The path's curvature: proved inside the recorded range (subdividing the checker's own
    // enclosures), which then bounds it everywhere below, as the prover used it.
    let (klo, khi) = (m.curvature[0], m.curvature[1]);
    let kmag = match geometry::curvature_inside(path, klo, khi) {
        Ok(()) => {
            let rec = klo.abs().max(khi.abs());
            for q in &mut pieces {
                q.kmag = q.kmag.min(rec);
            }
            pieces.iter().map(|q| q.kmag).fold(0.0, f64::max)
        }
        Err(e) => {
            bad(format!("curvature: {e}"));
            pieces.iter().map(|q| q.kmag).fold(0.0, f64::max)
        }
    };
    // The start.
    let b = &m.start_state;
    match start_state(path, &starts, m, kmag) {
        Ok([d, t]) => {
            let inside = |x: Interval, lo: f64, hi: f64| lo <= x.inf() && x.sup() <= hi;
            if !inside(d, b.d.lo, b.d.hi) || !inside(t, b.t.lo, b.t.hi) {
                bad(format!(
                    "start: the pose's (d, theta) at the recorded foot point, in [{}, {}] x [{}, {}], is not inside the recorded box {b:?}",
                    d.inf(),
                    d.sup(),
                    t.inf(),
                    t.sup()
                ));
            }
        }
        Err(e) => bad(format!("start: {e}")),
    }
    let r2 = pt(b.d.lo).sqr().max(pt(b.d.hi).sqr()) + pt(b.t.lo).sqr().max(pt(b.t.hi).sqr());
    if !(r2.sup() <= pt(ch.p.r_out).sqr().inf()) {
        bad("start: the start box is not inside |x| <= r_out".into());
    }
    let v = taylor(ch.net, boxi(b), 0).v;
    if !(m.c0[0] <= v.inf() && v.sup() <= m.c0[1]) {
        bad(format!(
            "start: c0 = [{}, {}] does not enclose V on the start box ([{}, {}])",
            m.c0[0],
            m.c0[1],
            v.inf(),
            v.sup()
        ));
    }
    // The level.
    let beta_star = fig(figs, "beta_star").map(|f| f.value[0]);
    let beta_in = fig(figs, "beta_in").map(|f| f.value[1]);
    let (Some(bs), Some(bi)) = (beta_star, beta_in) else {
        bad("level: the beta* and beta_in figures are missing".into());
        return problems;
    };
    let eps = match m.sampling {
        None => 0.0,
        Some(s) => {
            if let Some(why) = sampling_fault(ch, s, kmag.max(ch.p.curvature.mag())) {
                bad(format!("level: {why}"));
            }
            s.epsilon
        }
    };
    let need = (pt(m.c0[1].max(bi)) + pt(eps)).sup();
    if !(need <= m.c_m && m.c_m < bs) {
        bad(format!(
            "level: c_m = {} must lie in [max(c0, beta_in) + eps, beta*) = [{need}, {bs})",
            m.c_m
        ));
    }
    // The funnel's extents.
    let ext = |name: &str| -> Option<&FigureCert> {
        fig(figs, name).filter(|f| above_level(f).is_some_and(|l| l >= m.c_m))
    };
    let names = [
        "mission.d.min",
        "mission.d.max",
        "mission.theta.min",
        "mission.theta.max",
    ];
    let exts: Vec<Option<&FigureCert>> = names.iter().map(|n| ext(n)).collect();
    let [Some(dlo), Some(dhi), Some(tlo), Some(thi)] = exts[..] else {
        bad("funnel: a mission.{d,theta}.{min,max} figure at a level >= c_m is missing".into());
        return problems;
    };
    let (dlo, dhi, tlo, thi) = (dlo.value[0], dhi.value[1], tlo.value[0], thi.value[1]);
    let Some(d_max) = dmax(figs, "mission") else {
        bad("funnel: no d-range".into());
        return problems;
    };
    // The limit.
    let lim = &m.limit;
    let ok = match lim.kind.as_str() {
        "vehicle" => ch.p.curvature.lo <= klo && khi <= ch.p.curvature.hi,
        "direct" => fig(figs, "curvature.direct.mission").is_some_and(|f| {
            decrease_cap(f).is_some_and(|c| c >= m.c_m) && f.value[0] >= lim.value
        }),
        "exact" => fig(figs, "u_req.tan.mission").is_some_and(|u| {
            let gap = prop1::gap(pt(ch.p.max_steer).tan().inf(), u.value[1]);
            decrease_cap(u).is_some_and(|c| c >= m.c_m)
                && gap > 0.0
                && prop1::exact(gap, ch.p.wheelbase.hi, d_max) >= lim.value
                && (pt(lim.value) * pt(d_max)).sup() < 1.0
        }),
        _ => false,
    };
    if !ok {
        bad(format!(
            "curvature: the {} limit {} does not follow from the certificate's figures",
            lim.kind, lim.value
        ));
    }
    if lim.kind != "vehicle" && !(kmag < lim.value) {
        bad(format!(
            "curvature: the path reaches |kappa| = {kmag}, not below the limit {}",
            lim.value
        ));
    }
    // The half-widths.
    let kmax_body = kmag;
    let (bl, br) = body(ch, span(tlo, thi), kmax_body, d_max);
    let left = (pt(dhi.max(0.0)) + pt(bl)).sup();
    let right = (pt((-dlo).max(0.0)) + pt(br)).sup();
    if !(left <= m.left && right <= m.right) {
        bad(format!(
            "funnel: the half-widths (left {}, right {}) are below the recomputed ({left}, {right})",
            m.left, m.right
        ));
    }
    // Reach, obstacles, corridor.
    for r in geometry::clearances(path, &starts, &pieces, ch.p, m.left, m.right) {
        bad(format!("geometry: {r}"));
    }
    problems
}
