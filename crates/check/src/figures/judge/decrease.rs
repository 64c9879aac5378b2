//! The figures proved by a decrease claim (D̃ < 0 with some steering, curvature or
//! disturbance), and Prop. 1's, recomputed from one of them.

use super::{Judge, Judged, fail, need, one, sound, unfit};
use crate::eval::pt;
use crate::figures::{decrease_cap, dmax_at, fig, prop1};
use clfcert_cert::{Box2, ClaimProof, FigureCert, FigureClaim, Shape, Sound};

/// A figure's one decrease proof without a disturbance, set or floor of its own.
struct Plain<'a> {
    tan: Option<f64>,
    kappas: &'a [f64],
    below: f64,
    cap: Option<f64>,
    root: Box2,
}

fn plain(f: &FigureCert) -> Option<Plain<'_>> {
    match one(f)? {
        (
            FigureClaim::Decrease {
                tan_steer,
                kappas,
                below,
                cap,
                disturbance: None,
                set: None,
                floor: None,
            },
            root,
        ) => Some(Plain {
            tan: *tan_steer,
            kappas,
            below: *below,
            cap: *cap,
            root,
        }),
        _ => None,
    }
}

impl Judge<'_> {
    /// `u_req.tan{,.roa,.mission}`: D̃ < 0 at κ = 0 with the authority t / L_max, so
    /// tan u_req ≤ t (on A, the region of attraction, a mission's funnel).
    pub(super) fn u_req(&self, f: &FigureCert) -> Judged {
        let Some(Plain {
            tan: Some(t),
            kappas,
            below,
            cap,
            root,
        }) = plain(f)
        else {
            return unfit();
        };
        let set = f.name.strip_prefix("u_req.tan.").unwrap_or("A");
        need(
            kappas == [0.0]
                && below == 0.0
                && self.cap_fits(set, cap)
                && self.covers(root)
                && f.value[1] >= t,
            "the proof is not D < 0 at kappa = 0 with the stated steering on the region",
        )?;
        sound(f, Sound::Upper)
    }

    /// `curvature.direct.{A,roa,mission,level}`: D̃ < 0 for κ = ±k on the set, where
    /// k·d_max < 1 with d_max from the set's extents at the proof's cap.
    pub(super) fn direct(&self, f: &FigureCert) -> Judged {
        let Some(Plain {
            tan: None,
            kappas,
            below,
            cap,
            root,
        }) = plain(f)
        else {
            return unfit();
        };
        let k = kappas.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let sym = kappas == [0.0] || (kappas.len() == 2 && kappas[0] == -kappas[1]);
        let set = f.name.rsplit('.').next().unwrap_or("");
        let (d_max, cap_ok) = if set == "A" {
            (Some(self.r_out), cap.is_none())
        } else {
            // The d-range of the set the proof covers: its extents at the proof's cap.
            let d_max = cap.and_then(|c| dmax_at(self.figs, set, c));
            (d_max, cap.is_some_and(|c| self.below_star(c)))
        };
        let Some(d_max) = d_max else {
            return fail("the set's d-extents at the level of the proof's cap are missing");
        };
        need(
            sym && below == 0.0
                && cap_ok
                && (pt(k) * pt(d_max)).sup() < 1.0
                && self.covers(root)
                && f.value[0] <= k,
            "the proof is not D < 0 for kappa = +-k on the region",
        )?;
        sound(f, Sound::Lower)
    }

    /// `disturbance.{A,roa}.d`: the robust decrease at the stated disturbance w, so the
    /// lateral margin is at least w.d.
    pub(super) fn disturbance(&self, f: &FigureCert) -> Judged {
        let Some((
            FigureClaim::Decrease {
                tan_steer: None,
                kappas,
                below,
                cap,
                disturbance: Some(w),
                set: None,
                floor: None,
            },
            root,
        )) = one(f)
        else {
            return unfit();
        };
        let mut parts = f.name.split('.').skip(1);
        let set = parts.next().unwrap_or("");
        let lateral = parts.next() == Some("d") && parts.next().is_none();
        need(
            matches!(set, "A" | "roa")
                && lateral
                && kappas == &self.ch.dec.kappas
                && *below == 0.0
                && self.cap_fits(set, *cap)
                && self.covers(root)
                && f.value[0] <= w.d,
            "the proof is not the robust decrease at the stated disturbance on the region",
        )?;
        sound(f, Sound::Lower)
    }

    /// `disturbance.{A,roa}.theta`: the yaw-rate end of the margin whose `.d` figure
    /// carries the proof.
    pub(super) fn disturbance_theta(&self, f: &FigureCert) -> Judged {
        let Some(prefix) = f.name.strip_suffix(".theta") else {
            return unfit();
        };
        let d_name = format!("{prefix}.d");
        let w = fig(self.figs, &d_name).and_then(|d| match d.proofs.as_slice() {
            [
                ClaimProof {
                    claim:
                        FigureClaim::Decrease {
                            disturbance: Some(w),
                            ..
                        },
                    ..
                },
            ] => Some(*w),
            _ => None,
        });
        let Some(w) = w else {
            return fail(&format!("the figure {d_name} that proves it is missing"));
        };
        need(
            f.value[0] <= w.theta,
            "the stated yaw-rate margin exceeds the proved disturbance",
        )?;
        sound(f, Sound::Lower)
    }

    /// `ultimate.level`: the robust decrease with the vehicle's disturbance on the inner
    /// disc ∩ {V ≥ c}, so the state converges into S_c.
    pub(super) fn ultimate_level(&self, f: &FigureCert) -> Judged {
        let Some((
            FigureClaim::Decrease {
                tan_steer: None,
                kappas,
                below,
                cap: None,
                disturbance: None,
                set: Some(Shape::Disc { r }),
                floor: Some(c),
            },
            root,
        )) = one(f)
        else {
            return unfit();
        };
        need(
            *r == self.ch.p.r_in
                && kappas == &self.ch.dec.kappas
                && *below == 0.0
                && self.below_star(*c)
                && crate::sets::covers_square(&root, *r)
                && f.value[1] >= *c,
            "the proof is not the robust decrease on the inner disc above the stated level",
        )?;
        sound(f, Sound::Upper)
    }

    /// `convergence_time_s`: V > m on A and D̃ < −δ on the region of attraction, so the
    /// state enters the inner disc within (c − m)/(v_lo·δ).
    pub(super) fn convergence_time(&self, f: &FigureCert) -> Judged {
        let claims: Vec<&FigureClaim> = f.proofs.iter().map(|p| &p.claim).collect();
        let [
            FigureClaim::Above {
                set: Shape::Annulus { r_in, r_out },
                level: m,
            },
            FigureClaim::Decrease {
                tan_steer: None,
                kappas,
                below,
                cap: Some(c),
                disturbance: None,
                set: None,
                floor: None,
            },
        ] = claims.as_slice()
        else {
            return unfit();
        };
        let delta = -*below;
        let t = ((pt(*c) - pt(*m)) / (pt(self.ch.p.speed.lo) * pt(delta))).sup();
        need(
            *r_in == self.ch.p.r_in
                && *r_out == self.r_out
                && kappas == &self.ch.dec.kappas
                && delta > 0.0
                && self.cap_fits("roa", Some(*c))
                && f.value[1] >= t
                && f.proofs.iter().all(|p| self.covers(p.cover.root)),
            "the proofs do not bound the convergence time as stated",
        )?;
        sound(f, Sound::Upper)
    }

    /// `curvature.{paper,exact}.{A,roa}`: Prop. 1 recomputed from the u_req figure, on the
    /// region of attraction with its d-extents at that figure's cap.
    pub(super) fn prop1(&self, f: &FigureCert) -> Judged {
        if !f.proofs.is_empty() {
            return unfit();
        }
        let roa = f.name.ends_with(".roa");
        let u = fig(self.figs, if roa { "u_req.tan.roa" } else { "u_req.tan" });
        let d_max = match (roa, u) {
            (true, Some(u)) => decrease_cap(u).and_then(|c| dmax_at(self.figs, "roa", c)),
            (true, None) => None,
            (false, _) => Some(self.r_out),
        };
        let (Some(u), Some(d_max)) = (u, d_max) else {
            return fail(
                "the u_req figure, or the ROA's d-extents at the level of its proof's cap, are missing",
            );
        };
        let gap = prop1::gap(pt(self.ch.p.max_steer).tan().inf(), u.value[1]);
        let l = self.ch.p.wheelbase.hi;
        let v = if f.name.contains(".paper.") {
            prop1::paper(gap, l, d_max)
        } else {
            prop1::exact(gap, l, d_max)
        };
        need(
            f.value[0] <= v,
            &format!("recomputed limit {v} is below the stated {}", f.value[0]),
        )?;
        sound(f, Sound::Lower)
    }
}
