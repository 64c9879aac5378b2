//! The machine-readable output of `clfcert certify --json`: one JSON object on stdout.
//! Keys are stable (other tools and CI depend on them); `tests/cli.rs` deserializes the
//! output into these types.
//!
//! ```json
//! { "tool": "clfcert 0.1.0", "claim": "closed_loop", "verdict": "certified",
//!   "conditions": [ { "name": "decrease", "verdict": "certified", "margin": [-0.05, -0.002],
//!                     "open_end": null, "margin_meaning": "...", "boxes": 441, "leaves": 221, ... } ],
//!   "counterexample": null, "V0": [0.0006, 0.0006], "boxes": 1355, "seconds": 0.008,
//!   "model": "...", "model_sha256": "...", "network": "2-6-1 tanh",
//!   "parameters": { "speed": {"lo": 0.5, "hi": 0.5}, ... }, "parameters_sha256": "...",
//!   "controller": {"k": [-0.46, -0.86]}, "budget": {...}, "certificate": null }
//! ```
//! Margins are enclosures `[lo, hi]` of the condition's extreme value; what it means and
//! which sign is needed is in `margin_meaning`. When z3 closed the leaves that decide the
//! certified end, that end is the condition's level itself, proved strictly (D < 0, not
//! D ≤ 0): `open_end` names it (`"hi"` or `"lo"`), and the value there is not attained.

use crate::bnb::Stop;
use crate::certify::{ConditionResult, Evidence, Outcome};
use crate::residual::{CrossCheck, Z3Stats};
use clfcert_cert::verdict::Verdict;
use clfcert_cert::{Box2, Claim, ConditionKind, Counterexample, LinearController, Params};
use serde::{Deserialize, Serialize};

/// At most this many open boxes are listed per condition (all are counted).
pub const MAX_LISTED_BOXES: usize = 100;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CounterexampleReport {
    pub condition: ConditionKind,
    /// [d_e, theta_e].
    pub state: [f64; 2],
    /// Enclosure of the violated quantity at the state.
    pub value: [f64; 2],
    pub at: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionReport {
    pub name: ConditionKind,
    pub verdict: Verdict,
    pub statement: String,
    pub margin: Option<[f64; 2]>,
    /// The end of `margin` that is the condition's level, proved strictly by z3 (the
    /// extreme value lies strictly beyond it: `hi` for decrease, `lo` for positivity).
    pub open_end: Option<End>,
    pub margin_meaning: String,
    /// The point attaining the margin's attained side.
    pub witness: Option<[f64; 2]>,
    pub boxes: usize,
    pub leaves: usize,
    pub seconds: f64,
    /// Why the search stopped early, if it did.
    pub stopped: Option<Stop>,
    pub unresolved_count: usize,
    /// The first [`MAX_LISTED_BOXES`] open boxes, `[d_lo, d_hi, theta_lo, theta_hi]`.
    pub unresolved: Vec<Box2>,
    pub counterexample: Option<Counterexample>,
    pub note: Option<String>,
    /// What z3 did on the boxes intervals left open at the minimum width.
    pub z3: Z3Stats,
    /// `--cross-check`: interval-closed leaves re-proved with z3.
    pub cross_check: Option<CrossCheck>,
}

/// An end of an interval.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum End {
    Lo,
    Hi,
}

/// The end of a certified margin that is the condition's level itself: a strict inequality
/// that only z3 closed (intervals always close a leaf with a bound strictly past the level).
pub fn open_end(kind: ConditionKind, margin: Option<[f64; 2]>) -> Option<End> {
    let [lo, hi] = margin?;
    match kind {
        ConditionKind::Decrease | ConditionKind::ControllerDecrease if hi == 0.0 => Some(End::Hi),
        ConditionKind::Positivity | ConditionKind::Roa if lo == 0.0 => Some(End::Lo),
        _ => None,
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetReport {
    pub max_boxes: usize,
    pub min_width: f64,
    pub timeout_s: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CertifyReport {
    pub tool: String,
    /// What was certified: `invariance`, `closed_loop`, or `{"conditions": [...]}`.
    pub claim: Claim,
    /// The claim's verdict: the worst of its conditions'.
    pub verdict: Verdict,
    pub conditions: Vec<ConditionReport>,
    /// The first counterexample, in condition order.
    pub counterexample: Option<CounterexampleReport>,
    #[serde(rename = "V0")]
    pub v0: [f64; 2],
    pub boxes: usize,
    pub seconds: f64,
    pub model: String,
    pub model_sha256: String,
    pub network: String,
    pub parameters: Params,
    pub parameters_sha256: String,
    pub controller: Option<LinearController>,
    pub budget: BudgetReport,
    /// The certificate file written, if any.
    pub certificate: Option<String>,
}

fn leaves(r: &ConditionResult) -> usize {
    match &r.evidence {
        Evidence::Cover(s) => s.tree.leaves().len(),
        Evidence::Levels { disc, circle, .. } => {
            disc.tree.leaves().len() + circle.tree.leaves().len()
        }
        _ => 0,
    }
}

impl ConditionReport {
    pub fn new(r: &ConditionResult) -> ConditionReport {
        let open = r.open_boxes();
        ConditionReport {
            name: r.kind,
            verdict: r.verdict,
            statement: r.kind.statement().into(),
            margin: r.margin,
            open_end: open_end(r.kind, r.margin),
            margin_meaning: r.kind.margin_meaning().into(),
            witness: r.witness,
            boxes: r.boxes,
            leaves: leaves(r),
            seconds: r.seconds,
            stopped: r.stopped,
            unresolved_count: open.len(),
            unresolved: open.into_iter().take(MAX_LISTED_BOXES).collect(),
            counterexample: r.counterexample.clone(),
            note: r.note.clone(),
            z3: r.z3,
            cross_check: r.cross_check.clone(),
        }
    }
}

/// Everything about the run that is not in the [`Outcome`].
pub struct RunInfo<'a> {
    pub model_path: &'a str,
    pub model_sha256: &'a str,
    pub network: String,
    pub params: &'a Params,
    pub controller: Option<LinearController>,
    pub budget: BudgetReport,
    pub certificate: Option<String>,
}

impl CertifyReport {
    pub fn new(o: &Outcome, info: RunInfo) -> CertifyReport {
        let counterexample = o.conditions.iter().find_map(|c| {
            c.counterexample.as_ref().map(|x| CounterexampleReport {
                condition: c.kind,
                state: x.state,
                value: x.value,
                at: x.at.clone(),
            })
        });
        CertifyReport {
            tool: format!("clfcert {}", env!("CARGO_PKG_VERSION")),
            claim: o.claim.clone(),
            verdict: o.verdict,
            conditions: o.conditions.iter().map(ConditionReport::new).collect(),
            counterexample,
            v0: o.v0,
            boxes: o.boxes(),
            seconds: o.seconds,
            model: info.model_path.into(),
            model_sha256: info.model_sha256.into(),
            network: info.network,
            parameters: info.params.clone(),
            parameters_sha256: info.params.sha256(),
            controller: info.controller,
            budget: info.budget,
            certificate: info.certificate,
        }
    }
}
