//! The z3 replay the checker asks for (`audit --with-z3`): regenerate a leaf's query from
//! the claim the checker states, compare it with the stored text, ask z3 again.
//!
//! This is the one place where the audit's trusted base includes prover code: the SMT-LIB
//! encoder (docs/soundness.md §10). Without `--with-z3` the checker counts such leaves as
//! not re-checked and the audit is not valid.

use super::encode::{Claim, query};
use super::{Answer, solve, timeout_before};
use crate::conditions::Setup;
use clfcert_cert::{Box2, Shape};
use clfcert_check::{SmtGoal, SmtReplay};
use std::time::Instant;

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

    /// The time-out of the next query: the per-query one, cut to the time left.
    fn query_timeout(&self, deadline: Option<Instant>) -> Result<u32, String> {
        timeout_before(self.timeout_ms, deadline)
            .ok_or_else(|| "the audit's time budget ran out".into())
    }
}

impl SmtReplay for Z3Replay {
    fn replay(
        &self,
        set: Shape,
        b: &Box2,
        goal: SmtGoal,
        stored: &str,
        deadline: Option<Instant>,
    ) -> Result<(), String> {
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
            Some(text) => match solve(&text, self.query_timeout(deadline)?) {
                Answer::Unsat => Ok(()),
                other => Err(format!("z3 now answers {other:?}, not unsat")),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_query_gets_at_most_the_time_left() {
        let m = clfcert_input::model::load_model(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("certificates/paper_car_2x6.json"),
        )
        .unwrap();
        let p = clfcert_input::vehicle::load_vehicle(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("certificates/paper_car.toml"),
        )
        .unwrap();
        let r = Z3Replay::new(&m, &p, None, 20_000);
        assert_eq!(r.query_timeout(None), Ok(20_000));
        let soon = Instant::now() + Duration::from_millis(500);
        assert!(matches!(r.query_timeout(Some(soon)), Ok(t) if (1..=500).contains(&t)));
        let later = Instant::now() + Duration::from_secs(3600);
        assert_eq!(r.query_timeout(Some(later)), Ok(20_000));
        assert!(r.query_timeout(Some(Instant::now())).is_err());
    }
}
