//! The attained side of a certified margin. Since the intervals go first, a certified
//! condition's worst point is searched from the full search's sixteen starts and four more
//! from the proof's closed leaves (`sampling::Grid::maximize_near`). Regression guard (four
//! starts from the leaves alone missed narrow maxima of the retrained models by up to 45 %):
//! on the shipped models that point is at least as bad for the condition as the full
//! search's.
mod common;

use clfcert::bnb::Budget;
use clfcert::conditions::Setup;
use clfcert::conditions::decrease::DecreaseJudge;
use clfcert::sampling::{self, Objective};
use clfcert_cert::ConditionKind;
use clfcert_cert::verdict::Verdict;
use clfcert_core::activation::Order;
use clfcert_core::arith::F64;
use clfcert_core::dynamics::{Frenet, decrease_tilde};
use clfcert_core::network::Jet;

const MODELS: [(&str, &str); 5] = [
    ("paper_car_2x6", "paper_car"),
    ("paper_car_2x16x16", "paper_car"),
    ("trained_2x6_k04", "trained_2x6_k04"),
    ("trained_roa_2x6", "trained_roa_2x6"),
    ("trained_roa_2x6_r12", "trained_roa_2x6_r12"),
];

/// The near search refines the full search's starts among its own, so it is never worse but
/// for [`sampling::settle`]'s last radial nudge into the region (a relative 1e-9 at most).
const SLACK: f64 = 1e-9;

/// D̃ at the worst curvature endpoint (float), as the prover searches it.
fn decrease_f64(setup: &Setup) -> impl Fn([f64; 2], &Jet<f64>) -> f64 + Sync + '_ {
    let auth = setup.tan_max.inf() / setup.params.wheelbase.hi;
    let dist = setup.dist.map(|w| [w[0].sup(), w[1].sup()]);
    move |p, j| {
        let fx = Frenet::new(&mut F64, &p[0], &p[1]);
        (setup.kappas.iter())
            .map(|&k| decrease_tilde(&mut F64, &j.g, &fx, k, &auth, dist.as_ref()))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

#[test]
fn certified_margins_are_no_looser_than_the_full_searchs() {
    for (m, v) in MODELS {
        let model = common::shipped(&format!("{m}.json"));
        let params =
            clfcert_input::vehicle::load_vehicle(&common::path(&format!("certificates/{v}.toml")))
                .unwrap();
        let conds = [ConditionKind::Decrease, ConditionKind::Positivity];
        let out = common::run(&model.network, &params, None, &conds);
        let setup = Setup::new(model.network.clone(), params, None);
        let budget = Budget::default();
        let mut ws = clfcert::conditions::Ws::new(&setup.net);

        let dec = out.get(ConditionKind::Decrease).unwrap();
        assert_eq!(dec.verdict, Verdict::Certified, "{m}");
        let f = decrease_f64(&setup);
        let f = Objective::of_gradient(&f);
        let (p, _) = sampling::maximize(&setup.region, 48, &setup.net, &f, &budget);
        let judge = DecreaseJudge::new(&setup);
        let full = (judge.kappas.iter())
            .map(|&k| judge.at_point(p, k, &mut ws).inf())
            .fold(f64::NEG_INFINITY, f64::max);
        let lo = dec.margin.unwrap()[0];
        let full = setup.scale_by_speed(full, false);
        assert!(
            lo >= full - SLACK * full.abs(),
            "{m}: decrease attained {lo}, the full search's {full}"
        );

        let pos = out.get(ConditionKind::Positivity).unwrap();
        assert_eq!(pos.verdict, Verdict::Certified, "{m}");
        let value = Objective::of_value(&|_, j| -j.v);
        let (p, _) = sampling::maximize(&setup.region, 48, &setup.net, &value, &budget);
        let full = clfcert::conditions::jet(
            &setup.net,
            [
                clfcert::interval::iv(p[0], p[0]),
                clfcert::interval::iv(p[1], p[1]),
            ],
            Order::Value,
            &mut ws,
        )
        .v
        .sup();
        let hi = pos.margin.unwrap()[1];
        assert!(
            hi <= full + SLACK * full.abs(),
            "{m}: positivity attained {hi}, the full search's {full}"
        );
    }
}
