//! Every shipped model has a certificate that audits against the current model and vehicle
//! files (what `clfcert gate` will enforce in CI).
mod common;

use clfcert::certificate::Certificate;
use clfcert::checker::audit;
use clfcert::vehicle::load_vehicle;
use clfcert::verdict::Verdict;
use common::*;

#[test]
fn shipped_certificates_audit() {
    let car = load_vehicle(&path("certificates/paper_car.toml")).unwrap();
    for stem in ["paper_car_2x6", "paper_car_2x16x16", "paper_car_2x64x64"] {
        let cert = Certificate::load(&path(&format!("certificates/{stem}.cert.json"))).unwrap();
        let m = shipped(&format!("{stem}.json"));
        let r = audit(&cert, &m, &car, m.controller, None);
        assert!(
            r.valid,
            "{stem}: {:?} {:?}",
            r.problems,
            r.conditions
                .iter()
                .flat_map(|c| c.problems.clone())
                .collect::<Vec<_>>()
        );
        assert_eq!(r.verdict, Verdict::Certified, "{stem}");
    }
}
