//! The independent checker behind `clfcert audit` and `clfcert gate`: re-verifies a
//! certificate without any search (varisat's discipline: the checker depends on the
//! certificate's format and the readers of the input files, never on the prover, so one
//! bug cannot hit both).
//!
//! Its trusted base (docs/soundness.md §10): this crate (including its own fast intervals
//! and elementary enclosures for the network and the leaves, which rest only on IEEE 754
//! round to nearest), inari (outward-rounded basic operations, MPFR-backed elementary
//! functions for the rest), the wire format (`clfcert-cert`) and the
//! readers (`clfcert-input`: the model's weights, the parameters, the path and its binary64
//! evaluation with a stated error). The build enforces it: `cargo tree -p clfcert-check`
//! holds no prover crate and no z3 (checked in CI).
//!
//! It checks, and reports where anything fails ([`Problem`]):
//! 1. the model file's SHA-256, the canonical parameters and the controller match the
//!    certificate's;
//! 2. the claim: every condition it needs is listed once and no other ([`Claim`]);
//! 3. each cover: the root contains the set, the split string rebuilds exactly the listed
//!    leaf boxes, every `outside` leaf is disjoint from the set, every closed leaf's bound
//!    holds (re-evaluated), no leaf is open in a condition claimed certified;
//! 4. margins, witnesses, V(0) and counterexamples, re-evaluated;
//! 5. the overall verdict is the worst of the conditions';
//! 6. the figures of `analyze --certificate` and the mission section (`--path`).

// Checks are written `!(x <= bound)` on purpose, everywhere: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod checker;
mod conditions;
mod eval;
mod exp;
mod figures;
mod ival;
mod layer;
mod memo;
mod mission;
mod problem;
mod sets;
mod smt;
mod tanh;
mod trig;

pub use conditions::ConditionAudit;
pub use problem::{Fault, LeafFault, Place, Problem};
pub use smt::{SmtGoal, SmtReplay};

use checker::Checker;
use clfcert_cert::{Certificate, Claim, ConditionKind, LinearController, Params, Verdict};
use clfcert_input::model::Model;
use clfcert_input::path::Path;
use eval::ZERO;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The result of an audit.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AuditReport {
    /// True when every claim of the certificate was re-verified.
    pub valid: bool,
    /// The verdict the certificate states.
    pub verdict: Verdict,
    /// The claim the certificate states.
    pub claim: Claim,
    /// True when the claim holds: the certificate is valid, whole (not one shard of a
    /// split proof) and certified, with every condition the claim needs.
    pub claim_holds: bool,
    /// A partial certificate (`certify --shard`): its verdicts are about its part.
    pub partial: bool,
    pub conditions: Vec<ConditionAudit>,
    /// Problems not tied to one condition (binding, claim, verdict, V(0), figures, mission).
    pub problems: Vec<Problem>,
    pub leaves_checked: usize,
    /// Figures of `analyze --certificate` checked.
    pub figures_checked: usize,
    /// Leaves closed by z3 that were not re-checked (no z3 replay given); the certificate
    /// is then neither valid nor invalid as far as this audit can tell.
    pub smt_unchecked: usize,
    /// A mission certificate audited without its path file: the mission section was not
    /// re-checked.
    pub mission_unchecked: bool,
    /// The time budget ran out (`audit --timeout`): `leaves_out_of_time` leaves, and the
    /// mission section if it had not begun, were not re-checked. The certificate is then
    /// neither valid nor invalid as far as this audit can tell.
    #[serde(default)]
    pub out_of_time: bool,
    #[serde(default)]
    pub leaves_out_of_time: usize,
    pub seconds: f64,
}

impl AuditReport {
    /// Every problem found, the general ones first.
    pub fn all_problems(&self) -> impl Iterator<Item = &Problem> {
        self.problems
            .iter()
            .chain(self.conditions.iter().flat_map(|c| c.problems.iter()))
    }

    /// True when some check failed (as opposed to some claim not being re-checked).
    pub fn failed(&self) -> bool {
        self.all_problems().next().is_some()
    }
}

/// What an audit is given besides the certificate.
#[derive(Clone, Copy)]
pub struct Inputs<'a> {
    /// The model file the certificate claims to be about (its bytes were hashed).
    pub model: &'a Model,
    /// The parameters (the vehicle file with any overrides).
    pub params: &'a Params,
    /// The linear law the controller conditions are checked against.
    pub controller: Option<LinearController>,
    /// The path file of a mission certificate.
    pub path: Option<&'a Path>,
    /// A re-runner of the leaves closed by z3 (without one they are not re-checked).
    pub smt: Option<&'a dyn SmtReplay>,
    /// The time budget: no leaf is checked, and no z3 query runs, after it.
    pub deadline: Option<Instant>,
}

impl<'a> Inputs<'a> {
    /// The inputs of a plain certificate: no path file, no z3 replay.
    pub fn new(
        model: &'a Model,
        params: &'a Params,
        controller: Option<LinearController>,
    ) -> Inputs<'a> {
        Inputs {
            model,
            params,
            controller,
            path: None,
            smt: None,
            deadline: None,
        }
    }

    /// With the path file of a mission certificate.
    pub fn with_path(self, path: &'a Path) -> Inputs<'a> {
        Inputs {
            path: Some(path),
            ..self
        }
    }

    /// With a re-runner of the leaves closed by z3.
    pub fn with_smt(self, smt: &'a dyn SmtReplay) -> Inputs<'a> {
        Inputs {
            smt: Some(smt),
            ..self
        }
    }

    /// With a time budget that ends at `deadline` (`None`: no budget).
    pub fn with_deadline(self, deadline: Option<Instant>) -> Inputs<'a> {
        Inputs { deadline, ..self }
    }
}

fn binding(cert: &Certificate, i: &Inputs) -> Vec<Problem> {
    use problem::Fault as F;
    let mut out = Vec::new();
    if cert.model.sha256 != i.model.sha256 {
        out.push(Problem::new(
            Place::Model,
            F::ModelHash {
                file: i.model.sha256.clone(),
                certified: cert.model.sha256.clone(),
            },
        ));
    }
    if &cert.parameters != i.params || cert.parameters_sha256 != i.params.sha256() {
        out.push(Problem::new(
            Place::Parameters,
            F::Parameters {
                given: i.params.canonical_json(),
                given_sha256: i.params.sha256(),
                certified: cert.parameters.canonical_json(),
                certified_sha256: cert.parameters_sha256.clone(),
            },
        ));
    }
    if cert.controller != i.controller {
        out.push(Problem::new(
            Place::Controller,
            F::Controller {
                certified: cert.controller,
                given: i.controller,
            },
        ));
    }
    out
}

/// The claim against the listed conditions: each needed one present, none twice, no other.
fn claim(cert: &Certificate) -> Vec<Problem> {
    let at = || Place::Claim;
    let needed = cert.claim.required();
    let mut out = Vec::new();
    if needed.is_empty() {
        out.push(Problem::new(at(), Fault::EmptyClaim));
    }
    let listed: Vec<ConditionKind> = cert.conditions.iter().map(|c| c.name).collect();
    for (i, k) in listed.iter().enumerate() {
        if listed[..i].contains(k) {
            out.push(Problem::new(at(), Fault::Duplicate { condition: *k }));
        }
        if !needed.contains(k) {
            out.push(Problem::new(at(), Fault::Unclaimed { condition: *k }));
        }
    }
    for k in needed {
        if !listed.contains(&k) {
            out.push(Problem::new(at(), Fault::Missing { condition: k }));
        }
    }
    if let Some(why) = cert.shard.and_then(|s| s.invalid()) {
        out.push(Problem::new(
            at(),
            Fault::Proof {
                why: format!("shard: {why}"),
            },
        ));
    }
    out
}

/// Re-verifies `cert` against its inputs (docs/certificate.md, "What audit checks").
pub fn audit(cert: &Certificate, inputs: &Inputs) -> AuditReport {
    let start = Instant::now();
    let mut problems = binding(cert, inputs);
    if !ival::arithmetic_is_ieee() {
        problems.insert(0, Problem::new(Place::Checker, Fault::Arithmetic));
    }
    problems.extend(claim(cert));
    let worst = Verdict::worst(cert.conditions.iter().map(|c| c.verdict));
    if worst != cert.verdict {
        problems.push(Problem::new(
            Place::Verdict,
            Fault::VerdictMismatch {
                claimed: cert.verdict,
                computed: worst,
            },
        ));
    }
    // Only check the proofs when the inputs match: otherwise they are about something else.
    let bound = problems.iter().all(|p| !p.at.is_binding());
    let mut conditions = Vec::new();
    let (mut leaves_out_of_time, mut mission_out_of_time) = (0, false);
    if bound {
        // An invalid shard (a problem above) excuses no leaf.
        let shard = cert.shard.filter(|s| s.invalid().is_none());
        let mut ch = Checker::new(&inputs.model.network, inputs.params, inputs.smt, shard);
        ch.deadline = inputs.deadline;
        let v0_in = |pts| {
            let v0 = ch.value_near([ZERO, ZERO], pts);
            cert.v0[0] <= v0.inf() && v0.sup() <= cert.v0[1]
        };
        if !eval::either(v0_in) {
            let v0 = ch.value_near([ZERO, ZERO], eval::Points::Mpfr);
            problems.push(Problem::new(
                Place::V0,
                Fault::V0 {
                    recorded: cert.v0,
                    computed: [v0.inf(), v0.sup()],
                },
            ));
        }
        conditions = cert
            .conditions
            .iter()
            .map(|c| {
                let t = Instant::now();
                let mut a = conditions::condition(&ch, c, inputs.controller);
                a.seconds = t.elapsed().as_secs_f64();
                a
            })
            .collect();
        if cert.shard.is_some() && !cert.figures.is_empty() {
            problems.push(Problem::new(
                Place::Claim,
                Fault::Proof {
                    why: "a partial certificate (one shard of a split proof) carries no figures"
                        .into(),
                },
            ));
        }
        problems.extend(figures::check(&ch, cert));
        if let (Some(m), Some(path)) = (&cert.mission, inputs.path) {
            // The mission section runs to its end once begun (its work is bounded by the
            // path's pieces and the certificate's level sets).
            mission_out_of_time = ch.out_of_time();
            if !mission_out_of_time {
                problems.extend(mission::check(&ch, cert, m, path));
            }
        }
        leaves_out_of_time = ch.leaves_out_of_time();
    }
    let mission_unchecked = cert.mission.is_some() && inputs.path.is_none();
    let out_of_time = leaves_out_of_time > 0 || mission_out_of_time;
    let valid = bound
        && problems.is_empty()
        && conditions.iter().all(|c: &ConditionAudit| c.ok)
        && !mission_unchecked
        && !out_of_time;
    let partial = cert.shard.is_some();
    AuditReport {
        claim_holds: valid && !partial && cert.verdict == Verdict::Certified,
        claim: cert.claim.clone(),
        partial,
        smt_unchecked: conditions.iter().map(|c| c.smt_unchecked).sum(),
        mission_unchecked,
        out_of_time,
        leaves_out_of_time,
        figures_checked: cert.figures.len(),
        valid,
        verdict: cert.verdict,
        leaves_checked: conditions.iter().map(|c| c.leaves).sum(),
        conditions,
        problems,
        seconds: start.elapsed().as_secs_f64(),
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// Regression (review of 7e2e7da): with flush-to-zero set in the process (as a
    /// fast-math library does when it loads), the audit checks nothing and says why.
    #[test]
    fn regression_an_audit_under_flush_to_zero_checks_nothing() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../certificates");
        let model = clfcert_input::model::load_model(&root.join("paper_car_2x6.json")).unwrap();
        let params = clfcert_input::vehicle::load_vehicle(&root.join("paper_car.toml")).unwrap();
        let cert =
            clfcert_input::certificate::load_certificate(&root.join("paper_car_2x6.cert.json"))
                .unwrap();
        let inputs = Inputs::new(&model, &params, cert.controller);
        let fine = audit(&cert, &inputs);
        assert!(fine.valid && fine.claim_holds && fine.leaves_checked > 0);
        let ftz = ival::tests::with_mxcsr(ival::tests::FLUSH_TO_ZERO, || audit(&cert, &inputs));
        assert!(!ftz.valid && !ftz.claim_holds);
        assert_eq!(ftz.leaves_checked, 0);
        assert_eq!(
            ftz.problems.first(),
            Some(&Problem::new(Place::Checker, Fault::Arithmetic))
        );
    }
}
