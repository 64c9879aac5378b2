//! z3 in the proof: SMT-LIB 2 queries for the boxes interval arithmetic cannot close.
//!
//! A query asks: is there a point of box ∩ set where the condition fails? It states the set
//! exactly (r_in² ≤ d² + θ² ≤ r_out² over the reals), every constant as the exact rational
//! value of its binary64 number, and every transcendental function by sound polynomial
//! enclosures ([`relax`]): `unsat` proves the condition on box ∩ set; `sat` gives a
//! candidate that is re-checked with interval arithmetic at the point; `unknown` or a
//! time-out leaves the box open. The query text is what a certificate stores and what
//! `audit --with-z3` re-runs.
//!
//! Queries are built by running the generic network evaluation on the [`term::Smt`]
//! algebra, whose scalars are SMT terms with interval enclosures, so the encoding of V and
//! ∇V is the same code as every other evaluation.

pub mod encode;
pub mod relax;
pub mod replay;
pub mod term;
mod z3lib;

use std::fmt::Write;
use std::time::Instant;

/// An SMT-LIB 2 script under construction (QF_NRA: polynomial real arithmetic).
#[derive(Clone, Debug, Default)]
pub struct Query {
    decls: String,
    asserts: String,
    fresh: usize,
}

impl Query {
    pub fn new() -> Query {
        Query::default()
    }

    /// A new real variable named `prefix` + a counter.
    pub fn fresh(&mut self, prefix: &str) -> String {
        let name = format!("{prefix}{}", self.fresh);
        self.fresh += 1;
        let _ = writeln!(self.decls, "(declare-const {name} Real)");
        name
    }

    /// A named real variable (the state `d`, `t`).
    pub fn named(&mut self, name: &str) -> String {
        let _ = writeln!(self.decls, "(declare-const {name} Real)");
        name.to_string()
    }

    pub fn assert(&mut self, s: impl AsRef<str>) {
        let _ = writeln!(self.asserts, "(assert {})", s.as_ref());
    }

    /// The whole script, ending with `(check-sat)`.
    pub fn text(&self) -> String {
        format!(
            "(set-logic QF_NRA)\n{}{}(check-sat)\n",
            self.decls, self.asserts
        )
    }
}

/// The exact rational value of a binary64 number as an SMT-LIB term.
pub fn rat(x: f64) -> String {
    assert!(x.is_finite(), "rat of a non-finite number");
    if x == 0.0 {
        return "0.0".into();
    }
    let (m, e) = rug::Float::with_val(53, x)
        .to_integer_exp()
        .expect("finite");
    rat_of(m, e)
}

/// m·2^e as an SMT-LIB term.
fn rat_of(m: rug::Integer, e: i32) -> String {
    let neg = m < 0;
    let mut m = m.abs();
    // Reduce: m odd (shorter text, same value).
    let tz = m.find_one(0).unwrap_or(0);
    m >>= tz;
    let e = e + tz as i32;
    let body = if e >= 0 {
        format!("{}.0", m << (e as u32))
    } else {
        format!("(/ {}.0 {}.0)", m, rug::Integer::from(1) << (-e) as u32)
    };
    if neg { format!("(- {body})") } else { body }
}

/// The exact rational value of an MPFR number as an SMT-LIB term.
pub fn rat_mp(x: &rug::Float) -> String {
    if x.is_zero() {
        return "0.0".into();
    }
    let (m, e) = x.to_integer_exp().expect("finite MPFR value");
    rat_of(m, e)
}

/// What the solver said.
#[derive(Clone, Debug, PartialEq)]
pub enum Answer {
    Unsat,
    /// A model: the values of the state variables `d` and `t` (rounded to binary64).
    Sat {
        d: f64,
        t: f64,
    },
    /// Unknown or timed out, with z3's reason.
    Unknown(String),
}

pub use z3lib::{available, solve};

/// A query's time-out: `timeout_ms`, cut to the time left before `deadline`; `None` once
/// the deadline has passed.
pub fn timeout_before(timeout_ms: u32, deadline: Option<Instant>) -> Option<u32> {
    let Some(d) = deadline else {
        return Some(timeout_ms);
    };
    let left = d.saturating_duration_since(Instant::now()).as_millis();
    (left > 0).then(|| (left.min(u128::from(timeout_ms)) as u32).max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rationals_are_exact() {
        assert_eq!(rat(0.5), "(/ 1.0 2.0)");
        assert_eq!(rat(-3.0), "(- 3.0)");
        assert_eq!(rat(0.1), "(/ 3602879701896397.0 36028797018963968.0)");
        let mut q = Query::new();
        let x = q.named("d");
        q.assert(format!("(= {x} {})", rat(0.1)));
        q.assert(format!("(not (= {x} (/ 1.0 10.0)))"));
        // The binary64 number 0.1 is not 1/10: the query must be satisfiable.
        assert!(matches!(solve(&q.text(), 1000), Answer::Sat { d, .. } if d == 0.1));
    }

    #[test]
    fn solver_answers() {
        let mut q = Query::new();
        let d = q.named("d");
        let t = q.named("t");
        q.assert(format!("(> (* {d} {d}) 2.0)"));
        q.assert(format!("(< {d} 1.0)"));
        q.assert(format!("(= {t} 0.0)"));
        match solve(&q.text(), 2000) {
            Answer::Sat { d, .. } => assert!(d * d > 1.99 && d < 1.0),
            a => panic!("{a:?}"),
        }
        q.assert(format!("(> {d} 0.0)"));
        assert_eq!(solve(&q.text(), 2000), Answer::Unsat);
    }

    /// A script z3 cannot parse is no verdict: with the error ignored, the assertions read
    /// before the error (or none) would be checked alone.
    #[test]
    fn regression_a_query_that_does_not_parse_is_unknown() {
        let bad =
            "(declare-const d Real)\n(assert (< d 0.0))\n(assert (> d (oops 1.0)))\n(check-sat)\n";
        match solve(bad, 2000) {
            Answer::Unknown(why) => assert!(why.contains("parsing"), "{why}"),
            a => panic!("a query that does not parse gave {a:?}"),
        }
        assert!(matches!(solve("(assert false", 2000), Answer::Unknown(_)));
        assert!(matches!(
            solve("(check-sat)\0(assert false)", 2000),
            Answer::Unknown(_)
        ));
        // The context is still usable after an error.
        let ok = "(declare-const d Real)\n(assert (< d 0.0))\n(assert (> d 0.0))\n(check-sat)\n";
        assert_eq!(solve(ok, 2000), Answer::Unsat);
    }

    /// z3's `unknown` is never `unsat`: a query it cannot decide in its time (x³ + y³ = z³
    /// over the positive integers, which has no solution z3 can find or refute) comes back
    /// unknown, within its time-out.
    #[test]
    fn a_query_z3_cannot_decide_in_time_is_unknown() {
        let fermat = "(declare-const x Int)\n(declare-const y Int)\n(declare-const z Int)\n\
                      (assert (> x 0))\n(assert (> y 0))\n(assert (> z 0))\n\
                      (assert (= (+ (* x x x) (* y y y)) (* z z z)))\n(check-sat)\n";
        let t = std::time::Instant::now();
        match solve(fermat, 300) {
            Answer::Unknown(why) => assert!(!why.is_empty()),
            a => panic!("{a:?}"),
        }
        assert!(
            t.elapsed() < std::time::Duration::from_secs(10),
            "{:?}",
            t.elapsed()
        );
    }

    /// Queries from several threads at once, each on its own context, each answered right.
    #[test]
    fn threads_solve_at_once() {
        let answers: Vec<Vec<Answer>> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..8)
                .map(|i| {
                    s.spawn(move || {
                        let mut q = Query::new();
                        let d = q.named("d");
                        let t = q.named("t");
                        q.assert(format!("(= (* {d} {d}) {}.0)", i + 1));
                        q.assert(format!("(> {d} 0.0)"));
                        q.assert(format!("(= {t} {i}.0)"));
                        (0..5).map(|_| solve(&q.text(), 5000)).collect::<Vec<_>>()
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (i, a) in answers
            .iter()
            .enumerate()
            .flat_map(|(i, r)| r.iter().map(move |a| (i, a)))
        {
            match *a {
                Answer::Sat { d, t } => {
                    assert!(
                        (d * d - (i + 1) as f64).abs() < 1e-12 && t == i as f64,
                        "{i}: {d} {t}"
                    );
                }
                ref a => panic!("{i}: {a:?}"),
            }
        }
    }

    #[test]
    fn the_loaded_z3_is_4_8_or_later() {
        let v = available().expect("libz3 opens");
        let n: Vec<u32> = v.split('.').map(|x| x.parse().unwrap()).collect();
        assert!(n[0] > 4 || (n[0] == 4 && n[1] >= 8), "{v}");
    }
}
