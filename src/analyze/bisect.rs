//! Certified bisection: the best value of a monotone provable statement.
//!
//! `prove(x)` returns a proof (a finished search) when the statement holds at x. If the
//! statement is monotone (true at x implies true at every x' on the safe side), the best
//! value proved is a certified bound; the best value refuted or not proved is the other end
//! of the reported bracket (it may be unproved only for lack of budget: the bracket says
//! "proved here, not proved there", never more).

use crate::bnb::Search;

/// The outcome: `proved` with its proof, and the closest value not proved.
pub struct Bracket {
    pub proved: Option<(f64, Search)>,
    pub unproved: f64,
    pub steps: usize,
}

/// Bisects between `safe` (expected provable) and `unsafe_` (expected not) until they are
/// within `tol`; `prove` is called on midpoints (and first on `safe`).
pub fn bisect(
    safe: f64,
    unsafe_: f64,
    tol: f64,
    prove: impl FnMut(f64) -> Option<Search>,
) -> Bracket {
    bisect_until(safe, unsafe_, |a, b| (b - a).abs() <= tol, prove)
}

/// As [`bisect`] from `safe` = 0 up, until the bracket is within `rel` of the value proved
/// (a tolerance that depends on nothing but the statement, so that any caller proving the
/// same statement gets the same bracket: `analyze --level c_m` reproduces a mission's limit),
/// or within 1e-6 of the range when nothing above 0 is proved.
pub fn bisect_relative(
    unsafe_: f64,
    rel: f64,
    prove: impl FnMut(f64) -> Option<Search>,
) -> Bracket {
    bisect_until(
        0.0,
        unsafe_,
        |a, b| !((b - a) > rel * a && (b - a) > 1e-6 * unsafe_),
        prove,
    )
}

/// The bisection both use: stops when `close(a, b)` holds for the bracket [a proved,
/// b not], after 64 proofs, or when the midpoint no longer moves.
fn bisect_until(
    safe: f64,
    unsafe_: f64,
    close: impl Fn(f64, f64) -> bool,
    mut prove: impl FnMut(f64) -> Option<Search>,
) -> Bracket {
    let mut steps = 1;
    let mut proved = prove(safe).map(|s| (safe, s));
    if proved.is_none() {
        return Bracket {
            proved: None,
            unproved: safe,
            steps,
        };
    }
    let (mut a, mut b) = (safe, unsafe_);
    while !close(a, b) && steps < 64 {
        let m = 0.5 * a + 0.5 * b;
        if m == a || m == b {
            break;
        }
        steps += 1;
        match prove(m) {
            Some(s) => {
                a = m;
                proved = Some((m, s));
            }
            None => b = m,
        }
    }
    Bracket {
        proved,
        unproved: b,
        steps,
    }
}
