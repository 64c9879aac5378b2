//! Leaves closed by z3: what the checker asks of whoever can re-run them.
//!
//! The checker does not link z3 (a C++ solver is no part of its trusted base unless the
//! user asks for it). A leaf closed by z3 is re-checked only through a [`SmtReplay`] the
//! caller supplies (`clfcert audit --with-z3` passes the prover's: it regenerates the leaf's
//! query from the claim stated here, compares it with the stored text, and asks z3 again).
//! Without one such leaves are counted as not re-checked, and the audit is not valid.

use clfcert_cert::{Box2, Shape};
use std::time::Instant;

/// What a z3 query of a leaf must refute.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SmtGoal {
    /// D̃(x, κ) < 0 on the leaf ∩ set, at the largest wheelbase, with the vehicle's
    /// steering authority (the query asks for D̃ ≥ 0).
    Decrease { kappa: f64 },
    /// V > level on the leaf ∩ set (the query asks for V ≤ level).
    Above(f64),
    /// V < level on the leaf ∩ set (the query asks for V ≥ level).
    Below(f64),
}

/// Re-runs the stored query of a leaf closed by z3.
pub trait SmtReplay: Sync {
    /// `Ok` when `stored` is the query of `goal` on `b` ∩ `set` for the certificate's model
    /// and parameters and the solver answers `unsat` to it again; otherwise the reason. The
    /// solver must give up by `deadline` (the audit's budget), if there is one.
    fn replay(
        &self,
        set: Shape,
        b: &Box2,
        goal: SmtGoal,
        stored: &str,
        deadline: Option<Instant>,
    ) -> Result<(), String>;
}
