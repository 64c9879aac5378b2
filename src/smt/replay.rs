//! The z3 replay the checker asks for (`audit --with-z3`): regenerate a leaf's query from
//! the claim the checker states, compare it with the stored text, ask z3 again.
//!
//! This is the one place where the audit's trusted base includes prover code: the SMT-LIB
//! encoder (docs/soundness.md §10). Without `--with-z3` the checker counts such leaves as
//! not re-checked and the audit is not valid.

use super::encode::{Claim, query};
use super::{Answer, solve};
use crate::conditions::Setup;
use clfcert_cert::{Box2, Shape};
use clfcert_check::{SmtGoal, SmtReplay};

/// Re-runs stored queries with z3, each with its own time-out.
pub struct Z3Replay {
    pub setup: Setup,
    pub timeout_ms: u32,
}

impl Z3Replay {
    /// A replay for certificates of `model` under `params` and `controller`.
    pub fn new(
        model: &clfcert_input::model::Model,
        params: &clfcert_cert::Params,
        controller: Option<clfcert_cert::LinearController>,
        timeout_ms: u32,
    ) -> Z3Replay {
        Z3Replay {
            setup: Setup::new(model.network.clone(), params.clone(), controller),
            timeout_ms,
        }
    }
}

impl SmtReplay for Z3Replay {
    fn replay(&self, set: Shape, b: &Box2, goal: SmtGoal, stored: &str) -> Result<(), String> {
        let claim = match goal {
            SmtGoal::Decrease { kappa } => Claim::Decrease { kappa },
            SmtGoal::Above(l) => Claim::Above(l),
            SmtGoal::Below(l) => Claim::Below(l),
        };
        match query(&self.setup, set, b, claim) {
            None => Err("no query can be made for this leaf".into()),
            Some(text) if text != stored => {
                Err("the stored query is not the one the leaf's claim gives".into())
            }
            Some(text) => match solve(&text, self.timeout_ms) {
                Answer::Unsat => Ok(()),
                other => Err(format!("z3 now answers {other:?}, not unsat")),
            },
        }
    }
}
