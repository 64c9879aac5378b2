//! `analyze`: analytic cases, outer bounds against dense sampling, attained inner values,
//! orderings of the curvature limits, the certificate of the figures.
mod common;

use clfcert::analyze::{Analysis, Analyzer, Options, PaperUReq, analyze};
use clfcert::conditions::Setup;
use clfcert_cert::Sound;
use clfcert_cert::verdict::Verdict;
use clfcert_check::{Inputs, audit};
use clfcert_core::activation::Order;
use clfcert_core::arith::F64;
use clfcert_core::network::{Evaluate, Workspace};
use clfcert_input::activation::Activation;
use clfcert_input::network::Network;
use common::*;
use std::process::Command;

/// V = |d| + |θ| (Relu): β* = min on the circle = r_out (on the axes), β_in = max on the inner
/// disc = r_in·√2 (on the diagonals), S_c = {|d| + |θ| ≤ c} for c < r_out with extents ±c.
#[test]
fn l1_norm_network_has_closed_form_level_sets() {
    let net = Network::new(vec![
        layer(
            2,
            vec![1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0],
            vec![0.0; 4],
            Activation::Relu,
        ),
        layer(4, vec![1.0; 4], vec![0.0], Activation::Identity),
    ])
    .unwrap();
    let setup = Setup::new(net, paper(), None);
    let opts = Options {
        tol: 1e-4,
        ..Options::default()
    };
    let mut a = Analyzer::new(&setup, &opts);
    let bs = a.beta_star().unwrap();
    assert_eq!(bs.sound, Sound::Lower);
    assert!(
        bs.value[0] <= 0.8 && 0.8 <= bs.value[1] && bs.value[1] - bs.value[0] < 1e-3,
        "{:?}",
        bs.value
    );
    let bi = a.beta_in().unwrap();
    let exact = 0.2 * 2f64.sqrt();
    assert!(
        bi.value[0] <= exact && exact <= bi.value[1] && bi.value[1] - bi.value[0] < 1e-3,
        "{:?}",
        bi.value
    );
    let (d, t) = a.extents("roa", 0.5, 0.5);
    for e in [d, t] {
        assert!(
            e.outer[0] <= -0.5 && e.outer[1] >= 0.5,
            "outer {:?}",
            e.outer
        );
        assert!(
            e.outer[1] - 0.5 < 1e-3 && -0.5 - e.outer[0] < 1e-3,
            "tight outer {:?}",
            e.outer
        );
        assert!(
            e.inner[0] >= -0.5 && e.inner[1] <= 0.5 && e.inner[1] > 0.49,
            "inner {:?}",
            e.inner
        );
    }
    assert!(!a.records.is_empty());
}

/// V = d + θ + 5: decrease holds (|sin θ| ≤ sin 0.8 < 1/0.3) and the sign-aware
/// tan u_req = L · max sin θ / 1 = 0.3 sin 0.8; V_θ ≡ 1 never vanishes, so the paper's ratio
/// is bounded; β_in > β* (a plane has no bowl): no region of attraction.
#[test]
fn affine_v_u_req_closed_form_and_no_roa() {
    let setup = Setup::new(affine(1.0, 1.0, 5.0), paper(), None);
    let out = analyze(
        &setup,
        &Options {
            tol: 1e-4,
            ..Options::default()
        },
    )
    .analysis;
    assert_eq!(out.decrease, Verdict::Certified);
    let u = out.u_req.sign_aware.as_ref().unwrap();
    let exact = 0.3 * 0.8f64.sin();
    assert!(
        u.tan.value[0] <= exact + 1e-12 && exact <= u.tan.value[1],
        "{:?} vs {exact}",
        u.tan.value
    );
    assert!(u.tan.value[1] - exact < 1e-3);
    assert!(matches!(out.u_req.paper, PaperUReq::Undetermined { .. }));
    assert!(!out.roa_certified && out.roa.is_none());
    assert!(
        out.notes
            .iter()
            .any(|n| n.contains("no region of attraction"))
    );
    // Curvature limits on A, in the order docs/math.md proves (gap ≤ 1 here).
    let cl = &out.curvature_limit;
    let (p, e, d) = (
        cl.paper.a.unwrap(),
        cl.exact.a.unwrap(),
        cl.direct.a.unwrap(),
    );
    assert!(cl.gap.a.unwrap()[1] <= 1.0);
    assert!(
        p[0] <= e[0] && e[0] <= d[0] * (1.0 + cl.tolerance) + 1e-12,
        "{p:?} {e:?} {d:?}"
    );
}

fn d_tilde(net: &Network, x: [f64; 2], kappa: f64, t: f64) -> f64 {
    let mut ws = Workspace::new(net, 0.0);
    let j = net.eval(&mut F64, x, Order::Gradient, &mut ws);
    j.g[0] * x[1].sin()
        - j.g[1] * kappa * x[1].cos() / (1.0 - x[0] * kappa)
        - t / 0.3 * j.g[1].abs()
}

/// The searches start from the refuted ends (`gallop` in src/analyze/bisect.rs): the 2-6-1's
/// whole analysis took 308 proofs when every figure was bisected from its safe end and 106
/// with the gallop; the brackets still close to the tolerance, and the direct limit on A
/// lies between the proved end and the least critical curvature of a dense grid.
#[test]
fn regression_figures_are_searched_from_their_refuted_ends() {
    let m = shipped("paper_car_2x6.json");
    let setup = Setup::new(m.network.clone(), paper(), None);
    let opts = Options {
        start: Some([0.0, -0.4]),
        ..Options::default()
    };
    let a = analyze(&setup, &opts).analysis;
    assert!(a.proofs <= 115, "{} proofs", a.proofs);
    let tol = opts.tol;
    let u = a.u_req.sign_aware.as_ref().unwrap().tan.value;
    assert!(u[1] - u[0] <= tol * setup.tan_max.sup(), "{u:?}");
    for f in [&a.beta_star, &a.beta_in] {
        let v = f.as_ref().unwrap().value;
        assert!(v[1] - v[0] <= tol * v[1].abs(), "{v:?}");
    }
    for [k, refuted] in
        [a.curvature_limit.direct.a, a.curvature_limit.direct.roa].map(Option::unwrap)
    {
        assert!(
            0.0 < k && k < refuted && refuted - k <= tol * k,
            "[{k}, {refuted}]"
        );
    }
    // On A, against sampling: the critical curvature at each state of a grid (by bisection on
    // D̃ at ±κ) is above the proved end, and its least value is close to the refuted end
    // (found at a state, not the range's end 1/r_out = 1.25).
    let [k, refuted] = a.curvature_limit.direct.a.unwrap();
    let net = &m.network;
    let critical = |x: [f64; 2]| {
        let fails = |kap: f64| d_tilde(net, x, kap, 1.0).max(d_tilde(net, x, -kap, 1.0)) >= 0.0;
        let (mut lo, mut hi) = (0.0, (1.0 / x[0].abs()).min(1e3) * (1.0 - 1e-9));
        if !fails(hi) {
            return hi;
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if fails(mid) { hi = mid } else { lo = mid }
        }
        hi
    };
    let n = 100;
    let least = (0..=n)
        .flat_map(|i| {
            (0..=n).map(move |j| {
                [
                    -0.8 + 1.6 * i as f64 / n as f64,
                    -0.8 + 1.6 * j as f64 / n as f64,
                ]
            })
        })
        .filter(|x| (0.2..=0.8).contains(&x[0].hypot(x[1])))
        .map(critical)
        .fold(f64::INFINITY, f64::min);
    assert!(
        k <= least && least <= refuted * 1.02,
        "proved {k}, refuted {refuted}, sampled {least}"
    );
}

/// The shipped 2-6-1: every certified side contains what dense sampling sees.
#[test]
fn shipped_figures_contain_dense_samples() {
    let m = shipped("paper_car_2x6.json");
    let net = &m.network;
    let setup = Setup::new(net.clone(), paper(), None);
    let done = analyze(
        &setup,
        &Options {
            start: Some([0.0, -0.4]),
            ..Options::default()
        },
    );
    let a = &done.analysis;
    assert!(a.roa_certified && a.decrease == Verdict::Certified);
    let (bs, bi) = (a.beta_star.as_ref().unwrap(), a.beta_in.as_ref().unwrap());
    let circle_min = (0..20_000).map(|i| {
        let p = 2.0 * std::f64::consts::PI * i as f64 / 20_000.0;
        net.value_f64([0.8 * p.cos(), 0.8 * p.sin()])
    });
    assert!(circle_min.fold(f64::INFINITY, f64::min) >= bs.value[0]);
    let mut grid = Vec::new();
    for i in 0..=320 {
        for k in 0..=320 {
            let x = [-0.8 + 1.6 * i as f64 / 320.0, -0.8 + 1.6 * k as f64 / 320.0];
            if x[0].hypot(x[1]) <= 0.8 {
                grid.push((x, net.value_f64(x)));
            }
        }
    }
    let disc_max = grid
        .iter()
        .filter(|(x, _)| x[0].hypot(x[1]) <= 0.2)
        .map(|g| g.1)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(disc_max <= bi.value[1]);
    // Extents: sampled points of a set lie within its outer bounds; inner ⊆ outer.
    let check = |c: f64, d: &clfcert::analyze::Extent, t: &clfcert::analyze::Extent| {
        for (x, v) in &grid {
            if *v <= c {
                assert!(
                    d.outer[0] <= x[0] && x[0] <= d.outer[1],
                    "{x:?} outside d {:?}",
                    d.outer
                );
                assert!(
                    t.outer[0] <= x[1] && x[1] <= t.outer[1],
                    "{x:?} outside theta {:?}",
                    t.outer
                );
            }
        }
        for e in [d, t] {
            assert!(
                e.outer[0] <= e.inner[0] && e.inner[1] <= e.outer[1] && e.inner[0] < e.inner[1]
            );
        }
    };
    let roa = a.roa.as_ref().unwrap();
    check(roa.c, &roa.d, &roa.theta);
    let fs = a.from_start.as_ref().unwrap();
    assert!(fs.inside && fs.level[0] >= fs.c0[0]);
    check(
        fs.level[1],
        fs.deviation.as_ref().unwrap(),
        fs.theta.as_ref().unwrap(),
    );
    // u_req: the sampled sign-aware ratio never exceeds the certified tan u_req / L.
    let u = a.u_req.sign_aware.as_ref().unwrap();
    let mut ws = Workspace::new(net, 0.0);
    for (x, _) in grid.iter().filter(|(x, _)| x[0].hypot(x[1]) >= 0.2) {
        let g = net.eval(&mut F64, *x, Order::Gradient, &mut ws).g;
        let ratio = (g[0] * x[1].sin()).max(0.0) / g[1].abs();
        assert!(
            0.3 * ratio <= u.tan.value[1] * (1.0 + 1e-12),
            "ratio at {x:?}"
        );
    }
    assert!(
        matches!(a.u_req.paper, PaperUReq::Unbounded { .. }),
        "docs/math.md: unbounded for a useful CLF"
    );
    // Curvature limits: paper ≤ exact ≤ direct on the same region (gap ≤ 1), and the smaller
    // d_max of the region of attraction gives larger limits.
    let cl = &a.curvature_limit;
    for (p, e, d) in [
        (cl.paper.a, cl.exact.a, cl.direct.a),
        (cl.paper.roa, cl.exact.roa, cl.direct.roa),
    ] {
        let (p, e, d) = (p.unwrap(), e.unwrap(), d.unwrap());
        assert!(
            p[0] <= e[0] && e[0] <= d[0] * (1.0 + cl.tolerance),
            "{p:?} {e:?} {d:?}"
        );
    }
    assert!(cl.d_max.roa.unwrap() < 0.8);
    assert!(
        cl.exact.roa.unwrap()[0] > cl.exact.a.unwrap()[0]
            && cl.direct.roa.unwrap()[0] > cl.direct.a.unwrap()[0]
    );
    // The direct limit on A holds at the sampled points for κ = ±k.
    let k = cl.direct.a.unwrap()[0];
    for (x, _) in grid
        .iter()
        .filter(|(x, _)| x[0].hypot(x[1]) >= 0.2)
        .step_by(7)
    {
        for kap in [-k, k] {
            assert!(d_tilde(net, *x, kap, std::f64::consts::FRAC_PI_4.tan()) < 0.0);
        }
    }
    assert!(a.convergence_time_s.as_ref().unwrap().value[1] > 0.0);
    let st = a.steady_state_deviation.as_ref().unwrap();
    let sm = st.sampled.as_ref().unwrap();
    assert!(sm.epsilon > 0.0 && sm.deviation.outer[1] >= st.continuous.outer[1]);
    // The figures' certificate audits.
    let mut cert = clfcert::certificate::build(&m, &setup, &done.base);
    done.attach(&mut cert);
    let r = audit(&cert, &Inputs::new(&m, &setup.params, None));
    assert!(r.valid && r.figures_checked > 20, "{:?}", r.problems);
    // A figure claimed beyond its proof is caught.
    let f = cert
        .figures
        .iter_mut()
        .find(|f| f.name == "roa.d.max")
        .unwrap();
    f.value[1] -= 1e-3;
    assert!(!audit(&cert, &Inputs::new(&m, &setup.params, None)).valid);
}

#[test]
fn cli_json_plots_and_certificate() {
    let dir = tempfile::tempdir().unwrap();
    let cert = dir.path().join("a.json");
    let plots = dir.path().join("plots");
    let o = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .args([
            "analyze",
            "certificates/paper_car_2x6.json",
            "--vehicle",
            "certificates/paper_car.toml",
            "--start",
            "0,-0.4",
            "--json",
        ])
        .args([
            "--plot",
            plots.to_str().unwrap(),
            "--certificate",
            cert.to_str().unwrap(),
        ])
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let a: Analysis = serde_json::from_slice(&o.stdout).unwrap();
    assert!(a.roa_certified);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "/u_req/sign_aware",
        "/u_req/paper",
        "/curvature_limit/paper",
        "/curvature_limit/exact",
        "/curvature_limit/direct",
        "/beta_star",
        "/beta_in",
        "/roa/c",
        "/roa/d",
        "/roa/theta",
        "/from_start/c0",
        "/from_start/inside",
        "/from_start/deviation/outer",
        "/from_start/deviation/inner",
        "/from_start/theta/outer",
        "/from_start/theta/inner",
        "/convergence_time_s",
        "/steady_state_deviation",
    ] {
        assert!(
            v.pointer(key).is_some_and(|x| !x.is_null()),
            "missing {key}"
        );
    }
    for f in ["levels.svg", "roa.svg", "start.svg"] {
        let text = std::fs::read_to_string(plots.join(f)).unwrap();
        assert!(text.starts_with("<svg") && text.contains("d_e (m)"), "{f}");
    }
    let au = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .args([
            "audit",
            cert.to_str().unwrap(),
            "--model",
            "certificates/paper_car_2x6.json",
            "--vehicle",
            "certificates/paper_car.toml",
        ])
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(
        au.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&au.stdout)
    );
    assert!(String::from_utf8_lossy(&au.stdout).contains("figures of the analysis checked"));
    // The start state's level is re-derived (regression, a review of 2026-12-25: it was
    // only checked against beta_in and beta*, so the start set could be any set above
    // beta_in): its figure dropped, its level below V(x0), its state outside D_out.
    let c = clfcert_input::certificate::load_certificate(&cert).unwrap();
    let m =
        clfcert_input::model::load_model(&root().join("certificates/paper_car_2x6.json")).unwrap();
    let p =
        clfcert_input::vehicle::load_vehicle(&root().join("certificates/paper_car.toml")).unwrap();
    let inputs = clfcert_check::Inputs::new(&m, &p, m.controller);
    assert!(clfcert_check::audit(&c, &inputs).valid);
    let at = |c: &clfcert_cert::Certificate| {
        c.figures
            .iter()
            .position(|f| f.name == "start.level")
            .unwrap()
    };
    let mut no_level = c.clone();
    no_level.figures.remove(at(&c));
    let mut low = c.clone();
    let i = at(&low);
    let v0 = low.figures[i].value[0];
    low.figures[i].value = [v0 * 0.5, v0 * 0.5];
    if let clfcert_cert::FigureClaim::Below { level, .. } = &mut low.figures[i].proofs[0].claim {
        *level = v0 * 0.5;
    }
    let mut outside = c.clone();
    let i = at(&outside);
    let cover = &mut outside.figures[i].proofs[0].cover;
    cover.root.d = clfcert_cert::Range { lo: 0.9, hi: 0.9 };
    cover.leaves[0].b = cover.root;
    // The reviewer's report names the start state the figures are about.
    let html = dir.path().join("a.html");
    let o = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .args([
            "report",
            cert.to_str().unwrap(),
            "--model",
            "certificates/paper_car_2x6.json",
        ])
        .args([
            "--vehicle",
            "certificates/paper_car.toml",
            "-o",
            html.to_str().unwrap(),
        ])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(
        page.contains("(the set from the start state (0, -0.4))"),
        "no start state in the report"
    );
    // A true start.level above the level the start set's extents are proved at.
    let mut above = c.clone();
    let set_level = above
        .figures
        .iter()
        .find(|f| f.name == "start.d.max")
        .and_then(|f| match f.proofs[0].claim {
            clfcert_cert::FigureClaim::Above { level, .. } => Some(level),
            _ => None,
        })
        .unwrap();
    let i = at(&above);
    let high = set_level + 0.01;
    above.figures[i].value[1] = high;
    if let clfcert_cert::FigureClaim::Below { level, .. } = &mut above.figures[i].proofs[0].claim {
        *level = high;
    }
    let mut alone = above.clone();
    alone
        .figures
        .retain(|f| !f.name.starts_with("start.") || f.name == "start.level");
    assert!(
        clfcert_check::audit(&alone, &inputs).valid,
        "a true start.level alone"
    );
    for (what, bad) in [
        ("start.level above the start set", above),
        ("no start.level", no_level),
        ("a level below V(x0)", low),
        ("x0 outside", outside),
    ] {
        let r = clfcert_check::audit(&bad, &inputs);
        assert!(!r.valid, "{what} audited valid");
    }
}
