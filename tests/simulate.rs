//! `simulate`: the bicycle against its closed form, equilibria of known controllers, the
//! MPC's bounds, collisions counted unsafe, determinism, and the CLI's typed JSON.
mod common;

use clfcert::controllers::mpc::{Mpc, Weights};
use clfcert::controllers::{Build, Controller, Plant};
use clfcert::simulate::{Row, Scenario, bicycle};
use clfcert::{controllers, simulate};
use clfcert_cert::Pose;
use clfcert_core::network::fast::FastNet;
use clfcert_input::path::files::parse_toml;
use clfcert_input::vehicle::load_vehicle;
use serde::Deserialize;
use std::path::Path as FsPath;

fn line(len: f64, obstacle: Option<[f64; 3]>) -> clfcert_input::path::Path {
    let mut t = format!(
        "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n[[segment]]\ntype = \"line\"\nlength = {len}\n"
    );
    if let Some([x, y, r]) = obstacle {
        t += &format!("[[obstacle]]\ntype = \"circle\"\ncenter = [{x}, {y}]\nradius = {r}\n");
    }
    parse_toml(FsPath::new("line.toml"), &t).unwrap().path
}

fn circle(r: f64) -> clfcert_input::path::Path {
    parse_toml(
        FsPath::new("circle.toml"),
        &format!(
            "closed = true\n[start]\nx = 0.0\ny = {r}\nheading = 3.141592653589793\n[[segment]]\ntype = \"arc\"\nradius = {r}\nangle = 6.283185307179586\n"
        ),
    )
    .unwrap()
    .path
}

struct Fx {
    net: clfcert_input::network::Network,
    learned: Option<clfcert_cert::LinearController>,
    params: clfcert_cert::Params,
}

fn fx() -> Fx {
    let m = common::shipped("paper_car_2x6.json");
    Fx {
        learned: m.controller,
        net: m.network,
        params: load_vehicle(&common::path("certificates/paper_car.toml")).unwrap(),
    }
}

fn quiet(f: &Fx, start: [f64; 2]) -> Scenario {
    let mut sc = Scenario::new(&f.params, start, 0.0);
    sc.init_noise = 0.0;
    sc.dt = 1e-3;
    sc
}

fn ctrl(f: &Fx, sc: &Scenario, name: &str) -> Box<dyn Controller> {
    controllers::by_name(
        name,
        &Build {
            net: &f.net,
            plant: sc.plant(),
            learned: f.learned,
            tan_u_req: Some(0.71),
        },
    )
    .unwrap()
}

#[test]
fn rk4_matches_the_closed_form_arc() {
    let p0 = Pose {
        x: 1.0,
        y: -2.0,
        heading: 0.4,
    };
    for u in [0.0, 0.3, -0.7] {
        let mut p = p0;
        let dt = 1e-3;
        for _ in 0..10_000 {
            p = bicycle::step(p, 0.5, 0.3, u, dt, &bicycle::CALM);
        }
        let e = bicycle::exact(p0, 0.5, 0.3, u, 10.0);
        let err = (p.x - e.x)
            .hypot(p.y - e.y)
            .max((p.heading - e.heading).abs());
        assert!(err < 1e-10, "u = {u}: error {err}");
    }
}

/// From d = 0, θ = 0 on a straight path, the controllers with an equilibrium there stay
/// exactly on the path; Algorithm 1 stays within the chattering of its 31-value grid.
#[test]
fn straight_path_from_the_origin_stays_at_zero() {
    let f = fx();
    let path = line(10.0, None);
    let net = FastNet::new(&f.net);
    let sc = quiet(&f, [0.0, 0.0]);
    for name in ["dlc", "stanley", "pure-pursuit", "mpc-low", "mpc-high"] {
        let r = simulate::run(&sc, &path, &net, ctrl(&f, &sc, name).as_mut(), 1);
        assert!(
            r.completed && r.max_d < 1e-9,
            "{name}: max |d| = {}",
            r.max_d
        );
    }
    let r = simulate::run(&sc, &path, &net, ctrl(&f, &sc, "alg1").as_mut(), 1);
    assert!(r.completed && r.max_d < 0.05, "alg1: max |d| = {}", r.max_d);
}

/// The learned linear law u = k₁d + k₂θ has no curvature feedforward, so on a circle its
/// equilibrium is off the path: θ* = 0 and tan(k₁d*) = Lκ/(1 − d*κ). Started there, the
/// simulated car stays there for the whole lap (bicycle, projection and controller agree
/// with the analysis).
#[test]
fn circle_steady_state_matches_the_analytic_one() {
    let f = fx();
    let k1 = f.learned.expect("the model stores its controller").k[0];
    let path = circle(4.0);
    let net = FastNet::new(&f.net);
    let (l, kap): (f64, f64) = (0.3, 0.25);
    let g = |d: f64| (k1 * d).tan() - l * kap / (1.0 - d * kap);
    let (mut lo, mut hi): (f64, f64) = (-1.0, 1.0);
    while g(lo) * g(hi) > 0.0 {
        lo *= 0.5;
        hi *= 0.5;
    }
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if g(lo) * g(m) <= 0.0 { hi = m } else { lo = m }
    }
    let d_star = 0.5 * (lo + hi);
    assert!(
        d_star.abs() > 1e-2,
        "the test needs a visible offset: {d_star}"
    );
    let sc = quiet(&f, [d_star, 0.0]);
    let r = simulate::run(&sc, &path, &net, ctrl(&f, &sc, "dlc").as_mut(), 1);
    assert!(r.completed);
    assert!(
        (r.max_d - d_star.abs()).abs() < 1e-6,
        "max {} vs d* {d_star}",
        r.max_d
    );
    assert!((r.steady_l1.unwrap() - d_star.abs()).abs() < 1e-6);
}

#[test]
fn mpc_respects_its_steering_bounds() {
    let plant = Plant {
        wheelbase: 0.3,
        max_steer: 0.5,
        speed: 0.5,
        dt: 1e-3,
    };
    for w in [Weights::low(), Weights::high()] {
        let mut m = Mpc::new(plant, w, "mpc");
        for (d, t) in [(2.0, 1.0), (-2.0, -1.0), (0.5, -0.3)] {
            let plan = m.solve(d, t, &[0.3; 20], 0.5).unwrap();
            assert_eq!(plan.len(), 20);
            assert!(
                plan.iter().all(|w| w.abs() <= 0.5f64.tan() + 1e-12),
                "{plan:?}"
            );
        }
    }
    // Heavy state weights from far off: the bound is active, and held.
    let mut m = Mpc::new(
        plant,
        Weights {
            q_d: 100.0,
            q_theta: 10.0,
            r: 1e-4,
        },
        "mpc",
    );
    let plan = m.solve(2.0, 1.0, &[0.0; 20], 0.5).unwrap();
    assert!(
        plan[0] < -0.5f64.tan() * 0.99 && plan[0] >= -0.5f64.tan() - 1e-12,
        "{plan:?}"
    );
}

#[test]
fn a_run_that_hits_an_obstacle_is_unsafe() {
    let f = fx();
    let net = FastNet::new(&f.net);
    let sc = quiet(&f, [0.0, 0.0]);
    let path = line(10.0, Some([5.0, 0.0, 0.2]));
    let r = simulate::run(&sc, &path, &net, ctrl(&f, &sc, "stanley").as_mut(), 1);
    assert!(r.collided && !r.safe());
    let clear = line(10.0, Some([5.0, 1.0, 0.2]));
    let r = simulate::run(&sc, &clear, &net, ctrl(&f, &sc, "stanley").as_mut(), 1);
    assert!(!r.collided && r.safe());
    // With a body, an obstacle beside the axle's path but within the car's width is hit.
    let mut sc = sc;
    sc.footprint = Some(clfcert_cert::Footprint {
        width: 0.3,
        front_overhang: 0.05,
        rear_overhang: 0.05,
    });
    let side = line(10.0, Some([5.0, 0.25, 0.12]));
    assert!(simulate::run(&sc, &side, &net, ctrl(&f, &sc, "stanley").as_mut(), 1).collided);
}

#[test]
fn batches_are_deterministic_for_a_seed() {
    let f = fx();
    let net = FastNet::new(&f.net);
    let mut sc = Scenario::new(&f.params, [0.0, 0.3], 0.0);
    sc.dt = 2e-3;
    let path = line(6.0, None);
    let names = vec!["alg1".to_string(), "dlc".to_string()];
    let make = |n: &str| ctrl(&f, &sc, n);
    let a = simulate::batch(
        &sc,
        &path,
        &net,
        &names,
        make,
        simulate::Seeds { runs: 6, seed: 42 },
        &|| (),
    );
    let b = simulate::batch(
        &sc,
        &path,
        &net,
        &names,
        make,
        simulate::Seeds { runs: 6, seed: 42 },
        &|| (),
    );
    let strip = |v: &Vec<(String, Vec<simulate::Run>)>| {
        v.iter()
            .map(|(n, rs)| {
                (
                    n.clone(),
                    rs.iter()
                        .map(|r| (r.start, r.max_d, r.steps))
                        .collect::<Vec<_>>(),
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&a), strip(&b));
    let c = simulate::batch(
        &sc,
        &path,
        &net,
        &names,
        make,
        simulate::Seeds { runs: 6, seed: 43 },
        &|| (),
    );
    assert_ne!(strip(&a), strip(&c));
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SimulateJson {
    scenarios: Vec<ScenarioJson>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioJson {
    path: String,
    start: [f64; 2],
    funnel: Option<simulate::Funnel>,
    dt: f64,
    runs: usize,
    seed: u64,
    rows: Vec<Row>,
}

use common::clfcert;

#[test]
fn cli_prints_table1_as_typed_json_and_counts_unsafe_runs() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("straight.svg");
    let o = clfcert(&[
        "simulate",
        "--path",
        "paths/straight.toml",
        "--model",
        "certificates/paper_car_2x6.json",
        "--vehicle",
        "certificates/paper_car.toml",
        "--controllers",
        "dlc,mpc-high",
        "--runs",
        "4",
        "--dt",
        "0.002",
        "--json",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let j: SimulateJson = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stdout)));
    let s = &j.scenarios[0];
    assert!(s.path.ends_with("straight.toml") && s.runs == 4 && s.seed == 1 && s.dt == 0.002);
    assert!((s.start[1] - 0.77).abs() < 1e-6 && s.start[0].abs() < 1e-9);
    let f = s.funnel.unwrap();
    assert!(f.d[0] < -0.5 && f.d[1] > 0.4);
    assert_eq!(s.rows.len(), 2);
    let high = &s.rows[1];
    assert_eq!(high.controller, "mpc-high");
    // MPCH leaves the certified funnel from the adversarial start, as in the paper.
    assert!(high.funnel_exits > 0 && high.safe < 4, "{high:?}");
    assert_eq!(o.status.code(), Some(1), "an unsafe run makes exit 1");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("mpc-high"));
    // All safe: exit 0.
    let o = clfcert(&[
        "simulate",
        "--path",
        "paths/circle.toml",
        "--model",
        "certificates/paper_car_2x6.json",
        "--vehicle",
        "certificates/paper_car.toml",
        "--controllers",
        "stanley",
        "--runs",
        "2",
        "--dt",
        "0.002",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("stanley"));
    // Unknown controller: usage error.
    let o = clfcert(&[
        "simulate",
        "--path",
        "paths/circle.toml",
        "--model",
        "certificates/paper_car_2x6.json",
        "--vehicle",
        "certificates/paper_car.toml",
        "--controllers",
        "lqr",
    ]);
    assert_eq!(o.status.code(), Some(64));
}
