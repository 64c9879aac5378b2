//! The check of one condition's record: its verdict against its proof, its margin against
//! the leaves and the witness, its counterexample re-evaluated.

use crate::checker::{Checker, CoverCheck, Goal};
use crate::eval::{Points, either, pt};
use crate::problem::{Fault, Place, Problem};
use crate::sets::{Set, holds_point};
use clfcert_cert::{
    ConditionCert, ConditionKind, Counterexample, LinearController, Proof, Verdict,
};
use inari::Interval;
use serde::{Deserialize, Serialize};

/// The result of checking one condition.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ConditionAudit {
    pub name: ConditionKind,
    pub claimed: Verdict,
    /// True when every part of the record re-verified.
    pub ok: bool,
    pub leaves: usize,
    pub open: usize,
    /// Leaves closed by z3 that were not re-checked (audit without a z3 replay).
    pub smt_unchecked: usize,
    /// Which leaves those are.
    pub smt_unchecked_leaves: Vec<Place>,
    /// Leaves not checked because the audit's time budget ran out (`audit --timeout`).
    #[serde(default)]
    pub out_of_time: usize,
    pub problems: Vec<Problem>,
    /// The time the re-check took (s).
    #[serde(default)]
    pub seconds: f64,
}

impl ConditionAudit {
    fn fault(&mut self, f: Fault) {
        self.problems.push(Problem::new(
            Place::Condition {
                condition: self.name,
            },
            f,
        ));
    }

    fn absorb(&mut self, c: CoverCheck) {
        self.leaves += c.leaves;
        self.open += c.open;
        self.smt_unchecked += c.unchecked.len();
        self.smt_unchecked_leaves.extend(c.unchecked);
        self.out_of_time += c.out_of_time;
        self.problems.extend(c.problems);
    }
}

/// Checks one condition's record.
pub(crate) fn condition(
    ch: &Checker,
    cc: &ConditionCert,
    controller: Option<LinearController>,
) -> ConditionAudit {
    let mut a = ConditionAudit {
        name: cc.name,
        claimed: cc.verdict,
        ok: true,
        leaves: 0,
        open: 0,
        smt_unchecked: 0,
        smt_unchecked_leaves: vec![],
        out_of_time: 0,
        problems: vec![],
        seconds: 0.0,
    };
    match &cc.counterexample {
        Some(cex) => {
            if let Some(why) = counterexample(ch, cc.name, cex, controller) {
                a.fault(Fault::Counterexample {
                    state: cex.state,
                    why,
                });
            }
        }
        None if cc.verdict == Verdict::Refuted => a.fault(Fault::NoCounterexample),
        None => {}
    }
    let certified = cc.verdict == Verdict::Certified;
    let name = cc.name.name();
    match (&cc.proof, cc.name) {
        (
            Proof::Cover { cover },
            ConditionKind::Decrease | ConditionKind::ControllerDecrease | ConditionKind::Positivity,
        ) => {
            let goal = match (cc.name, controller) {
                (ConditionKind::Decrease, _) => Goal::Decrease(&ch.dec),
                (ConditionKind::Positivity, _) => Goal::Above(0.0),
                (_, Some(k)) => Goal::Closed(k),
                (_, None) => {
                    a.fault(Fault::NoController);
                    a.ok = false;
                    return a;
                }
            };
            let c = ch.cover(name, Set::Annulus(ch.p.r_in, ch.p.r_out), cover, goal, true);
            let extreme = c.extreme;
            a.absorb(c);
            if certified && a.open > 0 {
                a.fault(Fault::OpenLeaves { open: a.open });
            }
            if certified {
                if let Some(why) = margin(ch, cc, goal, extreme) {
                    a.fault(Fault::Margin { why });
                }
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
            let inner = ch.cover(
                "roa (inner disc)",
                Set::Disc(ch.p.r_in),
                disc,
                Goal::Below(*tau),
                true,
            );
            let outer = ch.cover(
                "roa (outer circle)",
                Set::Circle(ch.p.r_out),
                circle,
                Goal::Above(*tau),
                true,
            );
            let (b_in, b_out) = (inner.extreme, outer.extreme);
            a.absorb(inner);
            a.absorb(outer);
            if certified && a.open > 0 {
                a.fault(Fault::OpenLeaves { open: a.open });
            }
            if certified {
                if let Some(why) = roa_margin(ch, cc, *outer_angle, b_in, b_out) {
                    a.fault(Fault::Margin { why });
                }
            }
        }
        (Proof::Bound { upper }, ConditionKind::ControllerBound) => match controller {
            Some(k) => {
                if let Some(why) = bound(ch, cc, &k, *upper) {
                    a.fault(Fault::Margin { why });
                }
            }
            None => a.fault(Fault::NoController),
        },
        (Proof::None, _) => {
            if certified {
                a.fault(Fault::Proof {
                    why: "claimed certified without a proof".into(),
                });
            }
        }
        (_, _) => a.fault(Fault::Proof {
            why: "the proof's kind does not fit the condition".into(),
        }),
    }
    a.ok = a.problems.is_empty() && a.smt_unchecked == 0 && a.out_of_time == 0;
    a
}

fn within(x: f64, m: [f64; 2], low_side: bool) -> bool {
    if low_side { m[0] <= x } else { x <= m[1] }
}

/// Checks a cover condition's margin: the certified side is implied by the extreme leaf
/// bound, the attained side by the witness (which must lie in A).
fn margin(ch: &Checker, cc: &ConditionCert, goal: Goal, extreme: Option<f64>) -> Option<String> {
    let (Some(m), Some(ext)) = (cc.margin, extreme) else {
        return None;
    };
    let w = cc.witness.unwrap_or([f64::NAN; 2]);
    if !holds_point(Set::Annulus(ch.p.r_in, ch.p.r_out), w) {
        return Some(format!("margin witness {w:?} is not proved to lie in A"));
    }
    // D = v·D̃ with the slowest speed v_lo (the margin's unit).
    let scaled = |x: f64, up: bool| {
        let p = pt(ch.p.speed.lo) * pt(x);
        if up { p.sup() } else { p.inf() }
    };
    // The side the leaves certify, and the side the witness attains.
    let proved = match goal {
        Goal::Decrease(_) | Goal::Closed(_) => within(scaled(ext, true), m, false),
        Goal::Above(_) => within(ext, m, true),
        Goal::Below(_) => true,
    };
    let attained = |pts: Points| match goal {
        Goal::Decrease(_) => within(scaled(ch.decrease_at(w, pts), false), m, true),
        Goal::Closed(k) => within(scaled(ch.closed_at(&k, w, pts), false), m, true),
        Goal::Above(_) => within(ch.value_at(w, pts).sup(), m, false),
        Goal::Below(_) => true,
    };
    (!proved || !either(attained)).then(|| {
        format!(
            "margin [{}, {}] is not confirmed by the leaves and the witness",
            m[0], m[1]
        )
    })
}

/// Checks the ROA margin: its lower end below the proved gap β* − β_in, its upper end
/// attained by the witness on the disc and the circle point.
fn roa_margin(
    ch: &Checker,
    cc: &ConditionCert,
    outer_angle: f64,
    b_in: Option<f64>,
    b_out: Option<f64>,
) -> Option<String> {
    let (Some(bi), Some(bo)) = (b_in, b_out) else {
        return Some("a level cover has no closed leaf".into());
    };
    let [lo, hi] = cc.margin?;
    if !((pt(bo) - pt(bi)).inf() >= lo) {
        return Some(format!(
            "margin lower end {lo} exceeds the proved gap {bo} - {bi}"
        ));
    }
    let w = cc.witness.unwrap_or([f64::NAN; 2]);
    let attained = |pts: Points| {
        let vin = ch.value_at(w, pts);
        let vout = ch.value_near(ch.circle_box(outer_angle), pts);
        (vout - vin).sup() <= hi
    };
    if !holds_point(Set::Disc(ch.p.r_in), w) || !either(attained) {
        return Some(format!(
            "margin upper end {hi} not attained by the witness {w:?}"
        ));
    }
    None
}

/// Checks r_out·|k| ≤ upper ≤ max_steer and the margin u_max − r_out·|k|.
fn bound(ch: &Checker, cc: &ConditionCert, k: &LinearController, upper: f64) -> Option<String> {
    let m = (pt(k.k[0]).sqr() + pt(k.k[1]).sqr()).sqrt() * pt(ch.p.r_out);
    if !(m.sup() <= upper && upper <= ch.p.max_steer) {
        return Some(format!(
            "r_out |k| <= {upper} <= max_steer not confirmed ({})",
            m.sup()
        ));
    }
    let gap = pt(ch.p.max_steer) - m;
    match cc.margin {
        Some([lo, hi]) if !(lo <= gap.inf() && gap.sup() <= hi) => Some(format!(
            "margin [{lo}, {hi}] does not contain [{}, {}]",
            gap.inf(),
            gap.sup()
        )),
        _ => None,
    }
}

/// Re-evaluates a counterexample; `None` when it is confirmed, else why not.
fn counterexample(
    ch: &Checker,
    kind: ConditionKind,
    cex: &Counterexample,
    controller: Option<LinearController>,
) -> Option<String> {
    let p = cex.state;
    let in_a = holds_point(Set::Annulus(ch.p.r_in, ch.p.r_out), p);
    let no_law = || Some("no controller to check against".to_string());
    match kind {
        ConditionKind::Decrease => {
            if !in_a {
                return Some("not proved to lie in A".into());
            }
            if either(|pts| ch.decrease_at(p, pts) >= 0.0) {
                return None;
            }
            let d = ch.decrease_at(p, Points::Mpfr);
            let speed = pt(ch.p.speed.lo).convex_hull(pt(ch.p.speed.hi));
            Some(format!(
                "D is not proved >= 0 there (lower bound {})",
                (speed * pt(d)).inf()
            ))
        }
        ConditionKind::Positivity => {
            if in_a && either(|pts| ch.value_at(p, pts).sup() <= 0.0) {
                return None;
            }
            let v = ch.value_at(p, Points::Mpfr);
            Some(format!(
                "V <= 0 not proved there (V in [{}, {}])",
                v.inf(),
                v.sup()
            ))
        }
        ConditionKind::ControllerDecrease => {
            let Some(k) = controller else { return no_law() };
            (!in_a || !either(|pts| ch.closed_at(&k, p, pts) >= 0.0))
                .then(|| "the closed-loop derivative is not proved >= 0 there".to_string())
        }
        ConditionKind::ControllerBound => {
            let Some(k) = controller else { return no_law() };
            let u = (pt(k.k[0]) * pt(p[0]) + pt(k.k[1]) * pt(p[1])).abs();
            (!in_a || u.inf() <= ch.p.max_steer)
                .then(|| "|k.x| > max_steer not proved there".to_string())
        }
        ConditionKind::Roa => {
            let Some(phi) = cex.circle_angle else {
                return Some("no outer-circle point given".into());
            };
            let ends = |pts: Points| {
                let vin = ch.value_at(p, pts);
                (vin, ch.value_near(ch.circle_box(phi), pts))
            };
            let holds = |(vin, vout): (Interval, Interval)| vin.inf() >= vout.sup();
            if holds_point(Set::Disc(ch.p.r_in), p) && either(|pts| holds(ends(pts))) {
                return None;
            }
            let (vin, vout) = ends(Points::Mpfr);
            Some(format!(
                "V(inner) >= V(circle point) not proved ({} vs {})",
                vin.inf(),
                vout.sup()
            ))
        }
    }
}
