//! Certified bisection: the best value of a monotone provable statement.
//!
//! `prove(x)` returns a proof (a finished search) when the statement holds at x. If the
//! statement is monotone (true at x implies true at every x' on the safe side), the best
//! value proved is a certified bound; the best value refuted or not proved is the other end
//! of the reported bracket (it may be unproved only for lack of budget: the bracket says
//! "proved here, not proved there", never more).
//!
//! Two ways in, one narrowing loop:
//! - [`bisect`] / [`bisect_relative`] start from the safe end, for statements with no
//!   estimate of where they stop holding;
//! - [`gallop`] / [`gallop_relative`] start from a tight *refuted* end (an attained value, or
//!   one refuted at a state) and step toward the safe end by the tolerance, doubling the step
//!   after each failure. The enclosures being tight, the proved end usually lies within a few
//!   tolerances of the refuted one: one to three proofs instead of log2(range/tol), and no
//!   proof at the safe end at all (docs/analyze.md, "How the bounds are searched").

use crate::bnb::Search;

/// At most this many proofs per search.
const MAX_PROOFS: usize = 64;

/// The first step of a gallop is a hair under the tolerance, so that rounding `refuted ±
/// step` cannot leave the bracket of a first proof open.
const HAIR: f64 = 1.0 - 1e-9;

/// The outcome: `proved` with its proof, and the closest value not proved.
/// `P` is the proof: a finished search.
pub struct Bracket<P = Search> {
    pub proved: Option<(f64, P)>,
    pub unproved: f64,
    pub steps: usize,
}

/// Bisects between `safe` (expected provable) and `unsafe_` (expected not) until they are
/// within `tol`; `prove` is called on midpoints (and first on `safe`).
pub fn bisect<P>(
    safe: f64,
    unsafe_: f64,
    tol: f64,
    prove: impl FnMut(f64) -> Option<P>,
) -> Bracket<P> {
    bisect_until(safe, unsafe_, |a, b| (b - a).abs() <= tol, prove)
}

/// As [`bisect`] from `safe` = 0 up, until the bracket is within `rel` of the value proved
/// (a tolerance that depends on nothing but the statement, so that any caller proving the
/// same statement gets the same bracket: `analyze --level c_m` reproduces a mission's limit),
/// or within 1e-6 of the range when nothing above 0 is proved.
pub fn bisect_relative<P>(
    unsafe_: f64,
    rel: f64,
    prove: impl FnMut(f64) -> Option<P>,
) -> Bracket<P> {
    bisect_until(0.0, unsafe_, relative(rel, unsafe_), prove)
}

/// From a tight `refuted` end toward `safe`: tries `refuted` moved by `tol`, then each try
/// a step further from the last failure, the step doubling (offsets tol, 3·tol, 7·tol, …;
/// the last try is `safe` itself), until one is proved, then bisects the bracket left to
/// `tol`. `None` proved only when `safe` itself failed (or after 64 failed proofs). Falls
/// back to [`bisect`] when `tol` or `refuted` is not a positive / finite number.
pub fn gallop<P>(
    refuted: f64,
    safe: f64,
    tol: f64,
    prove: impl FnMut(f64) -> Option<P>,
) -> Bracket<P> {
    let close = move |a: f64, b: f64| (b - a).abs() <= tol;
    gallop_until(refuted, safe, tol * HAIR, close, prove)
}

/// As [`gallop`] from `refuted` > 0 down toward 0, to the relative tolerance of
/// [`bisect_relative`] (with `refuted` as the range): the first try, refuted/(1 + rel),
/// closes the bracket at once when it is proved.
pub fn gallop_relative<P>(
    refuted: f64,
    rel: f64,
    prove: impl FnMut(f64) -> Option<P>,
) -> Bracket<P> {
    let first = (refuted - refuted / (1.0 + rel)) * HAIR;
    gallop_until(refuted, 0.0, first, relative(rel, refuted), prove)
}

/// The refuted end of a search from a float estimate: the least value just above
/// `estimate` (rounded up by 1e-9 relative and an ulp, then in steps of 1e-6, at most 8
/// tries, below `limit`) at which `refutes` holds, an interval check at a state. `None`
/// when no try is refuted.
pub fn refuted_above(
    estimate: f64,
    limit: f64,
    mut refutes: impl FnMut(f64) -> bool,
) -> Option<f64> {
    let mut x = estimate;
    for _ in 0..8 {
        x = (x * (1.0 + 1e-9)).max(f64::MIN_POSITIVE).next_up();
        if !(x < limit) {
            return None;
        }
        if refutes(x) {
            return Some(x);
        }
        x *= 1.0 + 1e-6;
    }
    None
}

/// The stopping rule of the relative searches: the bracket [a proved, b not] is within `rel`
/// of a, or within 1e-6 of `range`.
fn relative(rel: f64, range: f64) -> impl Fn(f64, f64) -> bool {
    move |a, b| !((b - a).abs() > rel * a.abs() && (b - a).abs() > 1e-6 * range.abs())
}

/// The bisection from the safe end: stops when `close(a, b)` holds for the bracket [a proved,
/// b not], after [`MAX_PROOFS`] proofs, or when the midpoint no longer moves.
fn bisect_until<P>(
    safe: f64,
    unsafe_: f64,
    close: impl Fn(f64, f64) -> bool,
    mut prove: impl FnMut(f64) -> Option<P>,
) -> Bracket<P> {
    match prove(safe) {
        Some(s) => narrow((safe, s), unsafe_, 1, &close, &mut prove),
        None => Bracket {
            proved: None,
            unproved: safe,
            steps: 1,
        },
    }
}

/// The gallop from the refuted end (see [`gallop`]).
fn gallop_until<P>(
    refuted: f64,
    safe: f64,
    first: f64,
    close: impl Fn(f64, f64) -> bool,
    mut prove: impl FnMut(f64) -> Option<P>,
) -> Bracket<P> {
    if !(first > 0.0 && first.is_finite() && refuted.is_finite() && safe.is_finite()) {
        return bisect_until(safe, refuted, close, prove);
    }
    let dir = if safe >= refuted { 1.0 } else { -1.0 };
    // `tried`: whether `b` is a value a proof failed at (the refuted end itself is not tried).
    let (mut b, mut step, mut steps, mut tried) = (refuted, first, 0, false);
    loop {
        let mut m = b + dir * step;
        if !(dir * (safe - m) > 0.0) {
            m = safe;
        }
        if m == b && (tried || b != safe) {
            if b == safe {
                // The safe end itself failed.
                return Bracket {
                    proved: None,
                    unproved: b,
                    steps,
                };
            }
            // The step is below half an ulp of b: a larger one (it reaches `safe` at last).
            step *= 2.0;
            continue;
        }
        if steps == MAX_PROOFS {
            return Bracket {
                proved: None,
                unproved: b,
                steps,
            };
        }
        steps += 1;
        if let Some(s) = prove(m) {
            return narrow((m, s), b, steps, &close, &mut prove);
        }
        (b, tried) = (m, true);
        step *= 2.0;
    }
}

/// Halves the bracket [proved, `b`] until `close` holds, after [`MAX_PROOFS`] proofs in all,
/// or when the midpoint no longer moves.
fn narrow<P>(
    proved: (f64, P),
    mut b: f64,
    mut steps: usize,
    close: &impl Fn(f64, f64) -> bool,
    prove: &mut impl FnMut(f64) -> Option<P>,
) -> Bracket<P> {
    let (mut a, mut proved) = (proved.0, proved);
    while !close(a, b) && steps < MAX_PROOFS {
        let m = 0.5 * a + 0.5 * b;
        if m == a || m == b {
            break;
        }
        steps += 1;
        match prove(m) {
            Some(s) => {
                a = m;
                proved = (m, s);
            }
            None => b = m,
        }
    }
    Bracket {
        proved: Some(proved),
        unproved: b,
        steps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// A statement "x ≤ t" (safe side below t) or "x ≥ t", counting the proofs asked for.
    fn below(t: f64, n: &Cell<usize>) -> impl FnMut(f64) -> Option<()> + '_ {
        move |x| {
            n.set(n.get() + 1);
            (x <= t).then_some(())
        }
    }

    #[test]
    fn gallop_from_a_tight_refuted_end_takes_one_proof() {
        let n = Cell::new(0);
        // Provable up to 0.5004; refuted (attained) at 0.5005, safe end 0.
        let br = gallop(0.5005, 0.0, 1e-3, below(0.5004, &n));
        let (a, ()) = br.proved.unwrap();
        assert_eq!(n.get(), 1);
        assert!(
            a <= 0.5004 && br.unproved - a <= 1e-3,
            "{a} {}",
            br.unproved
        );
    }

    #[test]
    fn gallop_doubles_past_failures_then_bisects_to_the_tolerance() {
        for t in [0.05, 0.3, 0.4999, 0.7, 0.999] {
            let n = Cell::new(0);
            let br = gallop(1.0, 0.0, 1e-3, below(t, &n));
            let (a, ()) = br.proved.unwrap();
            assert!(a <= t && t < br.unproved, "t {t}: [{a}, {}]", br.unproved);
            assert!(br.unproved - a <= 1e-3, "t {t}: [{a}, {}]", br.unproved);
            assert_eq!(br.steps, n.get());
            // Doubling out to the bracket, then halving back: at most 2·log2(range/tol) + 2.
            assert!(n.get() <= 22, "t {t}: {} proofs", n.get());
        }
    }

    #[test]
    fn gallop_upward_and_with_an_unprovable_safe_end() {
        let n = Cell::new(0);
        // "x ≥ 2.5" provable from 2.5 up; refuted at 2.0, safe end 4.
        let br = gallop(2.0, 4.0, 1e-2, |x: f64| {
            n.set(n.get() + 1);
            (x >= 2.5).then_some(())
        });
        let (a, ()) = br.proved.unwrap();
        assert!(a >= 2.5 && a - br.unproved <= 1e-2 && br.unproved < 2.5);
        let m = Cell::new(0);
        let none = gallop(2.0, 4.0, 1e-2, below(-1.0, &m));
        assert!(none.proved.is_none());
        assert_eq!(none.unproved, 4.0, "the safe end is the last try");
        assert!(m.get() <= 9, "{} proofs", m.get());
    }

    #[test]
    fn gallop_relative_closes_on_its_first_proof() {
        let n = Cell::new(0);
        let br = gallop_relative(1.108, 1e-3, below(1.1078, &n));
        let (a, ()) = br.proved.unwrap();
        assert_eq!(n.get(), 1);
        assert!(br.unproved - a <= 1e-3 * a && a < 1.108);
        // Far below the refuted end: the same stopping rule as bisect_relative.
        let m = Cell::new(0);
        let br = gallop_relative(1.0, 1e-3, below(0.2, &m));
        let (a, ()) = br.proved.unwrap();
        assert!(a <= 0.2 && 0.2 < br.unproved && br.unproved - a <= 1e-3 * a);
    }

    /// Review findings: a step below half an ulp of the refuted end grows until it moves
    /// (it once returned "nothing proved" after no proof at all), and a refuted end equal to
    /// the safe one still tries the safe end.
    #[test]
    fn regression_gallop_with_a_step_below_an_ulp_or_at_the_safe_end() {
        let n = Cell::new(0);
        let br = gallop(1e17, 0.0, 1.0, below(5e16, &n));
        let (a, ()) = br.proved.expect("5e16 and below are provable");
        assert!(a <= 5e16 && br.steps <= MAX_PROOFS);
        let m = Cell::new(0);
        let br = gallop(2.0, 2.0, 0.1, below(3.0, &m));
        assert_eq!(br.proved.map(|p| p.0), Some(2.0));
        assert_eq!(m.get(), 1);
        let k = Cell::new(0);
        let none = gallop(2.0, 2.0, 0.1, below(1.0, &k));
        assert!(none.proved.is_none() && k.get() == 1);
    }

    #[test]
    fn gallop_without_a_usable_step_falls_back_to_bisection() {
        for tol in [0.0, f64::NAN, -1.0] {
            let n = Cell::new(0);
            let br = gallop(1.0, 0.0, tol, below(0.25, &n));
            let (a, ()) = br.proved.unwrap();
            assert!(a <= 0.25 && br.steps <= MAX_PROOFS);
        }
        let n = Cell::new(0);
        let br = gallop(f64::NAN, 0.0, 1e-3, below(0.25, &n));
        assert!(
            br.proved.is_some(),
            "a NaN refuted end bisects from the safe one"
        );
    }

    #[test]
    fn bisect_is_unchanged_by_the_shared_loop() {
        let n = Cell::new(0);
        let br = bisect(0.0, 1.0, 1e-3, below(0.3, &n));
        let (a, ()) = br.proved.unwrap();
        assert!(a <= 0.3 && br.unproved > 0.3 && br.unproved - a <= 1e-3);
        assert_eq!(
            n.get(),
            11,
            "1 at the safe end + 10 halvings of [0, 1] to 1e-3"
        );
        let m = Cell::new(0);
        assert!(bisect(0.0, 1.0, 1e-3, below(-0.1, &m)).proved.is_none());
        assert_eq!(m.get(), 1);
    }
}
