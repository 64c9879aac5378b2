//! The z3 queries are stored in certificates (`"by": "smt"` leaves) and an audit's replay
//! rebuilds each one and compares the text byte for byte. The text must therefore not
//! change with the evaluator's schedule: a regression test named after the bug where
//! forming several sums at once (d7fe331) renumbered the z3 terms, so that older
//! certificates' z3 leaves no longer replayed. The expected values are those of f5451b7.
mod common;

use clfcert::conditions::Setup;
use clfcert::smt::encode::{Claim, query};
use clfcert_cert::{Box2, Range};
use common::*;

/// FNV-1a of the text: a digest to compare against, with the length.
fn digest(q: &str) -> (usize, u64) {
    let h = q.bytes().fold(1469598103934665603_u64, |h, c| {
        (h ^ u64::from(c)).wrapping_mul(1099511628211)
    });
    (q.len(), h)
}

#[test]
fn regression_z3_query_text_does_not_depend_on_the_evaluation_schedule() {
    let b = Box2 {
        d: Range { lo: 0.5, hi: 0.51 },
        t: Range { lo: 0.3, hi: 0.31 },
    };
    let mut got = Vec::new();
    for name in ["paper_car_2x6.json", "paper_car_2x16x16.json"] {
        let m = shipped(name);
        let s = Setup::new(m.network.clone(), paper().validated().unwrap(), None);
        for claim in [Claim::Above(0.1), Claim::Decrease { kappa: 0.0 }] {
            let q = query(&s, s.region, &b, claim).expect("the box meets the region");
            got.push(digest(&q));
        }
    }
    // 2-6-1 above, 2-6-1 decrease, 2-16-16-1 above, 2-16-16-1 decrease.
    let want = [
        (9408, 0x8f6c198de65e0c96),
        (32709, 0xe0a1c47f7b19dac7),
        (49480, 0x6da879b908f18a4f),
        (169255, 0xf29cd73c6eb5b24b),
    ];
    assert_eq!(got, want, "(length, FNV-1a) of the four queries");
}
