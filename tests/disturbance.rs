//! The certified disturbance margin (docs/math.md, "Disturbance"): both ends of `analyze`'s
//! margin reproduced by `certify` (certified just below the proved end, refuted just above
//! the other with a counterexample the checker re-checks), the margin against dense
//! sampling, the checker's figures, the vehicle file's section, and the closed loop under
//! adversarial disturbances.
mod common;

use clfcert::analyze::{Analyzer, Options};
use clfcert::conditions::{Setup, dist_weights};
use clfcert::simulate::{self, DisturbanceMode, Funnel, Scenario, SimDisturbance};
use clfcert::{controllers, mission};
use clfcert_cert::{ConditionKind, Disturbance};
use clfcert_core::activation::Order;
use clfcert_core::arith::F64;
use clfcert_core::dynamics::{Frenet, decrease_tilde};
use clfcert_core::network::fast::FastNet;
use clfcert_core::network::{Evaluate, Workspace};
use clfcert_input::vehicle::load_vehicle;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clfcert-disturbance-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// The shipped vehicle file of `model` with a `[disturbance]` section.
fn vehicle_with(model: &str, w: Disturbance, name: &str) -> PathBuf {
    let base =
        std::fs::read_to_string(common::path(&format!("certificates/{model}.toml"))).unwrap();
    let p = tmp(name);
    std::fs::write(
        &p,
        format!(
            "{base}\n[disturbance]\nd = {:?}\ntheta = {:?}\n",
            w.d, w.theta
        ),
    )
    .unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `analyze --json`'s margin on A of a shipped model: (direction, fraction ends, refuted).
fn margin(model: &str) -> (Disturbance, [f64; 2], bool) {
    let o = common::clfcert(&[
        "analyze",
        &format!("certificates/{model}.json"),
        "--vehicle",
        &format!("certificates/{model}.toml"),
        "--no-direct",
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    let d = &j["disturbance"];
    let dir: Disturbance = serde_json::from_value(d["direction"].clone()).unwrap();
    let f: [f64; 2] = serde_json::from_value(d["A"]["fraction"].clone()).unwrap();
    (dir, f, !d["A"]["counterexample"].is_null())
}

fn certify(model: &str, vehicle: &Path, cert: &Path) -> (i32, Value) {
    let o = common::clfcert(&[
        "certify",
        &format!("certificates/{model}.json"),
        "--vehicle",
        s(vehicle),
        "--claim",
        "invariance",
        "--json",
        "--certificate",
        s(cert),
    ]);
    (
        o.status.code().unwrap(),
        serde_json::from_slice(&o.stdout).unwrap(),
    )
}

fn audit(model: &str, vehicle: &Path, cert: &Path) -> (i32, String) {
    let o = common::clfcert(&[
        "audit",
        s(cert),
        "--model",
        &format!("certificates/{model}.json"),
        "--vehicle",
        s(vehicle),
        "--with-z3",
    ]);
    (
        o.status.code().unwrap(),
        String::from_utf8_lossy(&o.stdout).into(),
    )
}

fn decrease_verdict(j: &Value) -> &str {
    j["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "decrease")
        .unwrap()["verdict"]
        .as_str()
        .unwrap()
}

/// Both ends of the margin, for the shipped 2-6-1 and 2-16-16-1: `certify` with the
/// disturbance 0.1 % below the proved end is certified (and audits valid with z3); 0.1 %
/// above the refuted end it is refuted with a counterexample the checker re-evaluates.
#[test]
fn certify_reproduces_both_ends_of_the_margin() {
    for model in ["trained_2x6", "trained_2x16x16"] {
        let (dir, f, refuted) = margin(model);
        assert!(f[0] > 0.01 && f[0] <= f[1] && f[1] < 1.0, "{model}: {f:?}");
        assert!(
            refuted,
            "{model}: the upper end must carry a counterexample"
        );
        assert!(
            (f[1] - f[0]) <= 2e-3 * f[0],
            "{model}: bracket {f:?} too wide"
        );
        let below = vehicle_with(
            model,
            dir.scaled(f[0] * 0.999),
            &format!("{model}-below.toml"),
        );
        let cert = tmp(&format!("{model}-below.cert.json"));
        let (code, j) = certify(model, &below, &cert);
        assert_eq!(
            (code, decrease_verdict(&j)),
            (0, "certified"),
            "{model} below"
        );
        let (code, out) = audit(model, &below, &cert);
        assert_eq!(code, 0, "{model} below: {out}");
        let above = vehicle_with(
            model,
            dir.scaled(f[1] * 1.001),
            &format!("{model}-above.toml"),
        );
        let cert = tmp(&format!("{model}-above.cert.json"));
        let (code, j) = certify(model, &above, &cert);
        assert_eq!(
            (code, decrease_verdict(&j)),
            (1, "refuted"),
            "{model} above"
        );
        // The refutation carries its counterexample, a state of A.
        let dec = j["conditions"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == "decrease")
            .unwrap();
        let x: [f64; 2] = serde_json::from_value(dec["counterexample"]["state"].clone())
            .unwrap_or_else(|e| panic!("{model} above: no counterexample state ({e}): {dec}"));
        let r = x[0].hypot(x[1]);
        assert!((0.2..=0.8).contains(&r), "{model} above: {x:?}");
        // The audit's exit status is the certificate's validity (0): the refutation re-checks.
        let (code, out) = audit(model, &above, &cert);
        assert_eq!(code, 0, "{model} above: {out}");
        assert!(
            out.contains("re-verifies, but the claim invariance is refuted"),
            "{model} above: {out}"
        );
        // The same certificate against the vehicle without the disturbance is not valid: the
        // parameters it is bound to differ.
        let plain = common::path(&format!("certificates/{model}.toml"));
        let (code, _) = audit(model, &plain, &cert);
        assert_ne!(code, 0);
    }
}

/// Dense sampling agrees with the proved end: at the proved disturbance the robust D̃ is
/// negative at every point of a fine grid of A, and at the refuted end it is not.
#[test]
fn the_margin_holds_under_dense_sampling() {
    let m = common::shipped("trained_2x6.json");
    let p = load_vehicle(&common::path("certificates/trained_2x6.toml")).unwrap();
    let setup = Setup::new(m.network.clone(), p.clone(), None);
    let opts = Options::default();
    let mut a = Analyzer::new(&setup, &opts);
    let dir = a.default_direction();
    let margin = a.disturbance_margin("A", None, dir, &[]).unwrap();
    let auth = p.max_steer.tan() / p.wheelbase.hi;
    let worst = |scale: f64| {
        let w = dir.scaled(scale);
        let wt = [w.d / p.speed.lo, w.theta / p.speed.lo];
        let mut ws = Workspace::new(&m.network, 0.0);
        let mut worst = f64::NEG_INFINITY;
        let n = 800;
        for i in 0..=n {
            for k in 0..=n {
                let x = [
                    -0.8 + 1.6 * i as f64 / n as f64,
                    -0.8 + 1.6 * k as f64 / n as f64,
                ];
                let r = x[0].hypot(x[1]);
                if !(0.2..=0.8).contains(&r) {
                    continue;
                }
                let j = m.network.eval(&mut F64, x, Order::Gradient, &mut ws);
                let fx = Frenet::new(&mut F64, &x[0], &x[1]);
                worst = worst.max(decrease_tilde(&mut F64, &j.g, &fx, 0.0, &auth, Some(&wt)));
            }
        }
        worst
    };
    assert!(
        worst(margin.fraction[0]) < 0.0,
        "sampled violation below the proved end"
    );
    let x = margin.counterexample.expect("a refuting state");
    let w = dir.scaled(margin.fraction[1]);
    let wt = [w.d / p.speed.lo, w.theta / p.speed.lo];
    let mut ws = Workspace::new(&m.network, 0.0);
    let j = m.network.eval(&mut F64, x, Order::Gradient, &mut ws);
    let fx = Frenet::new(&mut F64, &x[0], &x[1]);
    assert!(decrease_tilde(&mut F64, &j.g, &fx, 0.0, &auth, Some(&wt)) > -1e-12);
    // Ten times the margin is refuted on a coarse grid already.
    assert!(worst(10.0 * margin.fraction[1]) > 0.0);
}

/// `analyze --certificate` records the margin's figures; the checker accepts them and
/// rejects a margin stated above what its proof shows.
#[test]
fn the_checker_verifies_the_margin_figures() {
    let cert = tmp("analyze.cert.json");
    let o = common::clfcert(&[
        "analyze",
        "certificates/trained_2x6.json",
        "--vehicle",
        "certificates/trained_2x6.toml",
        "--no-direct",
        "--certificate",
        s(&cert),
    ]);
    assert_eq!(o.status.code(), Some(0));
    let args = |c: &Path| {
        common::clfcert(&[
            "audit",
            s(c),
            "--model",
            "certificates/trained_2x6.json",
            "--vehicle",
            "certificates/trained_2x6.toml",
        ])
    };
    assert_eq!(args(&cert).status.code(), Some(0));
    let mut j: Value = serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    let names: Vec<String> = j["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap().to_string())
        .collect();
    for n in [
        "disturbance.A.d",
        "disturbance.A.theta",
        "disturbance.roa.d",
        "disturbance.roa.theta",
    ] {
        assert!(names.iter().any(|x| x == n), "{n} missing");
    }
    for (name, bump) in [("disturbance.A.d", 1.01), ("disturbance.roa.theta", 1.01)] {
        let mut k = j.clone();
        let f = k["figures"]
            .as_array_mut()
            .unwrap()
            .iter_mut()
            .find(|f| f["name"] == name)
            .unwrap();
        let v = f["value"][0].as_f64().unwrap();
        f["value"][0] = Value::from(v * bump);
        let bad = tmp("tampered.cert.json");
        std::fs::write(&bad, serde_json::to_string(&k).unwrap()).unwrap();
        let o = args(&bad);
        assert_eq!(o.status.code(), Some(1), "{name} raised must be invalid");
        assert!(String::from_utf8_lossy(&o.stdout).contains(name));
    }
    // The yaw-rate figure without the `.d` figure that proves it.
    j["figures"]
        .as_array_mut()
        .unwrap()
        .retain(|f| f["name"] != "disturbance.A.d");
    let bad = tmp("orphan.cert.json");
    std::fs::write(&bad, serde_json::to_string(&j).unwrap()).unwrap();
    assert_eq!(args(&bad).status.code(), Some(1));
}

/// The section: a zero disturbance is no disturbance (the parameters' SHA-256 is
/// unchanged), bad bounds name the key and line, and a yaw-rate bound above the steering
/// authority refutes the decrease (the mean-value form's other branch) with a certificate
/// that audits valid.
#[test]
fn the_vehicle_files_disturbance_section() {
    let plain = load_vehicle(&common::path("certificates/trained_2x6.toml")).unwrap();
    let zero = vehicle_with(
        "trained_2x6",
        Disturbance { d: 0.0, theta: 0.0 },
        "zero.toml",
    );
    let z = load_vehicle(&zero).unwrap();
    assert_eq!(z.disturbance, None);
    assert_eq!(z.sha256(), plain.sha256());
    // Today's behaviour byte for byte: the certificate is the same but for the timings.
    let plain_file = common::path("certificates/trained_2x6.toml");
    let strip = |p: &Path| -> String {
        let t = std::fs::read_to_string(p).unwrap();
        t.lines().filter(|l| !l.contains("\"seconds\"")).collect()
    };
    let (c1, c2) = (tmp("plain.cert.json"), tmp("zero.cert.json"));
    assert_eq!(certify("trained_2x6", &plain_file, &c1).0, 0);
    assert_eq!(certify("trained_2x6", &zero, &c2).0, 0);
    assert_eq!(strip(&c1), strip(&c2));
    assert!(
        !std::fs::read_to_string(&c2)
            .unwrap()
            .contains("disturbance")
    );
    let base = std::fs::read_to_string(common::path("certificates/trained_2x6.toml")).unwrap();
    for (section, want) in [
        ("d = -0.01\ntheta = 0.0", "disturbance.d"),
        ("d = 0.01\ntheta = nan", "disturbance.theta"),
        ("d = 0.01", "theta"),
        ("d = 0.01\ntheta = 0.0\nyaw = 1.0", "yaw"),
    ] {
        let p = tmp("bad.toml");
        std::fs::write(&p, format!("{base}\n[disturbance]\n{section}\n")).unwrap();
        let e = load_vehicle(&p).unwrap_err().to_string();
        assert!(e.contains(want) && e.contains("line"), "{section:?}: {e}");
    }
    let strong = vehicle_with(
        "trained_2x6",
        Disturbance { d: 0.0, theta: 2.0 },
        "strong.toml",
    );
    let cert = tmp("strong.cert.json");
    let (code, j) = certify("trained_2x6", &strong, &cert);
    assert_eq!((code, decrease_verdict(&j)), (1, "refuted"));
    let (code, out) = audit("trained_2x6", &strong, &cert);
    assert!(
        code == 0 && out.contains("but the claim invariance is refuted"),
        "{out}"
    );
}

/// The mission's funnel is proved under the vehicle's disturbance: a small one certifies
/// the circle scenario, and beyond the margin the mission is rejected.
#[test]
fn missions_are_proved_under_the_disturbance() {
    let (dir, f, _) = margin("trained_2x6");
    let run = |scale: f64, name: &str| {
        let v = vehicle_with("trained_2x6", dir.scaled(scale), name);
        let cert = tmp(&format!("{name}.cert.json"));
        let o = common::clfcert(&[
            "mission",
            "paths/circle.toml",
            "--model",
            "certificates/trained_2x6.json",
            "--vehicle",
            s(&v),
            "--no-monitor",
            "--certificate",
            s(&cert),
        ]);
        (
            o.status.code().unwrap(),
            v,
            cert,
            String::from_utf8_lossy(&o.stdout).to_string(),
        )
    };
    let (code, v, cert, out) = run(0.2 * f[0], "mission-small");
    assert_eq!(code, 0, "{out}");
    let a = common::clfcert(&[
        "audit",
        s(&cert),
        "--model",
        "certificates/trained_2x6.json",
        "--vehicle",
        s(&v),
        "--path",
        "paths/circle.toml",
    ]);
    assert_eq!(
        a.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&a.stdout)
    );
    let (code, _, _, out) = run(2.0 * f[1], "mission-large");
    assert_ne!(code, 0, "{out}");
}

/// The closed loop under an adversarial disturbance (the corner that increases V fastest):
/// at the certified margin on S_c ∩ A no run started inside the ROA leaves its certified
/// d-range in 1,000 runs; at four times the margin some do. (At twice the margin none do:
/// the margin is set near the inner circle r_in, where V is far below the funnel's level,
/// and the funnel's boundary has more slack; docs/math.md, "Disturbance".)
#[test]
fn adversarial_runs_stay_in_the_funnel_at_the_margin() {
    let m = common::shipped("trained_2x6.json");
    let p = load_vehicle(&common::path("certificates/trained_2x6.toml")).unwrap();
    let setup = Setup::new(m.network.clone(), p.clone(), None);
    let base = mission::base(&setup, Default::default());
    assert_eq!(
        base.outcome.get(ConditionKind::Decrease).map(|c| c.verdict),
        Some(clfcert_cert::verdict::Verdict::Certified)
    );
    let opts = Options::default();
    let mut an = Analyzer::new(&setup, &opts);
    let c = base.beta_star.unwrap().next_down();
    let (d, _) = an.extents("roa", c, c);
    let dir = an.default_direction();
    let margin = an.disturbance_margin("roa", Some(c), dir, &[]).unwrap();
    let path = clfcert_input::path::files::parse_toml(
        Path::new("line.toml"),
        "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n[[segment]]\ntype = \"line\"\nlength = 6.0\n",
    )
    .unwrap()
    .path;
    let net = FastNet::new(&m.network);
    let exits = |scale: f64, runs: usize| {
        let w = dir.scaled(scale);
        let mut sc = Scenario::new(&p, [0.0, 0.0], 0.0);
        sc.dt = 1e-3;
        sc.init_noise = 0.15;
        sc.funnel = Some(Funnel {
            d: d.outer,
            level: c,
            r_out: p.r_out,
        });
        sc.disturbance = Some(SimDisturbance {
            d: w.d,
            theta: w.theta,
            mode: DisturbanceMode::Adversarial,
        });
        let b = controllers::Build {
            net: &m.network,
            plant: sc.plant(),
            learned: None,
            tan_u_req: None,
        };
        let names = vec!["alg1".to_string()];
        let make = |n: &str| controllers::by_name(n, &b).unwrap();
        let seeds = simulate::Seeds { runs, seed: 7 };
        let (_, rs) = simulate::batch(&sc, &path, &net, &names, make, seeds, &|| {})
            .pop()
            .unwrap();
        let inside = rs.iter().filter(|r| r.started_inside).count();
        (rs.iter().filter(|r| r.left_funnel).count(), inside)
    };
    let (out, inside) = exits(margin.fraction[0], 1000);
    println!(
        "at the margin f = {}: {out} of {inside} runs started inside left",
        margin.fraction[0]
    );
    assert!(inside > 500, "only {inside} runs started inside");
    assert_eq!(
        out, 0,
        "{out} of {inside} runs left the funnel at the certified margin"
    );
    for k in [2.0, 4.0] {
        let (out, inside) = exits(k * margin.fraction[1], 200);
        println!("at {k} x the margin: {out} of {inside} runs started inside left");
        if k == 4.0 {
            assert!(out > 0, "no run left the funnel at four times the margin");
        }
    }
    // The weights the prover uses are the disturbance over the slowest speed.
    let w = dist_weights(Some(dir), p.speed.lo).unwrap();
    assert!(w[0].inf() <= dir.d / p.speed.lo && dir.d / p.speed.lo <= w[0].sup());
}

/// The ultimate bound under the vehicle's disturbance: `analyze` proves the state converges
/// into S_c with c ≤ β_in; the checker accepts the figure and rejects it stated below its
/// proof; and the error dynamics under the minimising input and the adversarial disturbance,
/// integrated from starts across the ROA, end inside S_c (up to the integration step's
/// chattering) and close to its boundary (the bound is tight).
#[test]
fn the_ultimate_bound_holds_under_the_adversary() {
    let w = Disturbance {
        d: 0.015,
        theta: 0.05,
    };
    let v = vehicle_with("trained_2x6", w, "ultimate.toml");
    let cert = tmp("ultimate.cert.json");
    let o = common::clfcert(&[
        "analyze",
        "certificates/trained_2x6.json",
        "--vehicle",
        s(&v),
        "--no-direct",
        "--json",
        "--certificate",
        s(&cert),
    ]);
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    let u: [f64; 2] =
        serde_json::from_value(j["ultimate_bound"]["level"]["value"].clone()).unwrap();
    let bi = j["beta_in"]["value"][1].as_f64().unwrap();
    assert!(
        0.0 < u[0] && u[0] <= u[1] && u[1] <= bi,
        "{u:?} vs beta_in {bi}"
    );
    let audit = |c: &Path| {
        common::clfcert(&[
            "audit",
            s(c),
            "--model",
            "certificates/trained_2x6.json",
            "--vehicle",
            s(&v),
        ])
    };
    let ok = audit(&cert);
    assert!(String::from_utf8_lossy(&ok.stdout).contains("valid: the certificate re-verifies"));
    let mut k: Value = serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    let f = k["figures"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|f| f["name"] == "ultimate.level")
        .unwrap();
    f["value"][1] = Value::from(u[1] * 0.99);
    let bad = tmp("ultimate-tampered.json");
    std::fs::write(&bad, serde_json::to_string(&k).unwrap()).unwrap();
    let o = audit(&bad);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("ultimate.level"));
    // The reviewer's report states the disturbance as an assumption and links the spec.
    let html = tmp("ultimate.html");
    let o = common::clfcert(&[
        "report",
        s(&cert),
        "--model",
        "certificates/trained_2x6.json",
        "--vehicle",
        s(&v),
        "--no-monitor",
        "-o",
        s(&html),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("Disturbances are covered up to the stated bounds"));
    assert!(page.contains("ultimate bound: the level") && page.contains("id=\"math-disturbance\""));
    // The closed loop in the error coordinates (κ = 0), Euler at 0.1 ms for 40 s.
    let m = common::shipped("trained_2x6.json");
    let mut net = FastNet::new(&m.network);
    let (vel, l, t) = (0.5, 0.3, std::f64::consts::FRAC_PI_4.tan());
    let h = 1e-4;
    for start in [
        [0.3, 0.2],
        [-0.3, -0.2],
        [0.0, 0.6],
        [0.0, -0.6],
        [0.35, -0.3],
    ] {
        let mut x = start;
        let mut tail = f64::NEG_INFINITY;
        let steps = 400_000;
        for i in 0..steps {
            let e = 1e-6;
            let gd = net.value([x[0] + e, x[1]]) - net.value([x[0] - e, x[1]]);
            let gt = net.value([x[0], x[1] + e]) - net.value([x[0], x[1] - e]);
            let tan_u = -t * gt.signum();
            let dd = vel * x[1].sin() + w.d * gd.signum();
            let dt = vel * tan_u / l + w.theta * gt.signum();
            x = [x[0] + h * dd, x[1] + h * dt];
            if i > steps * 3 / 4 {
                tail = tail.max(net.value(x));
            }
        }
        assert!(
            tail <= u[1] + 1e-3,
            "from {start:?}: V reaches {tail} late, bound {}",
            u[1]
        );
        // And the bound is tight: the adversary holds the state near its boundary (measured:
        // V ≈ 0.1689–0.1691 against c ∈ [0.16899, 0.16921]).
        assert!(tail >= 0.95 * u[0], "from {start:?}: V only reaches {tail}");
    }
}
