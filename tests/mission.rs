//! `mission`: every shipped path gets its expected verdict (point car and car with a body),
//! the funnel holds in closed-loop simulation, the CLI's exit codes and typed JSON, the
//! mission certificate's round trip through `audit --path`, and edits of it are caught.
mod common;

use clfcert::mission;
use clfcert::mission::{MissionVerdict, Options, Report};
use clfcert_cert::Certificate;
use clfcert_check::{AuditReport, Inputs, audit as audit_cert};
use clfcert_input::path::files::load;
use serde::Deserialize;
use std::process::Output;

const M6: &str = "certificates/paper_car_2x6.json";
const CAR: &str = "certificates/paper_car.toml";
const BODY: &str = "certificates/paper_car_body.toml";

/// The expected verdicts: (path, point car, car with its body), with the runtime monitor's
/// default configuration (c_m covers the monitor's first step), and for the point car with
/// no monitor. The straight path's start is the paper's, at the edge of the region of
/// attraction: the monitor's first step from it does not fit below β* (rejected), and
/// without a monitor its cone is 5 cm outside the point car's funnel, as in the paper.
const EXPECTED: [(&str, MissionVerdict, MissionVerdict, MissionVerdict); 9] = {
    use MissionVerdict::{Certified as C, Rejected as R};
    [
        ("paths/straight.toml", R, R, C),
        ("paths/circle.toml", C, C, C),
        ("paths/avoidance.toml", C, C, C),
        ("paths/waypoints_s_curve.csv", C, C, C),
        ("paths/track_oval.csv", C, C, C),
        ("paths/reject_tight_curve.toml", R, R, R),
        ("paths/reject_obstacle.toml", R, R, R),
        ("paths/reject_start.toml", R, R, R),
        ("paths/reject_track_narrow.csv", R, R, R),
    ]
};

/// No runtime monitor: c_m is max(V(x0), β_in).
fn no_monitor() -> Options {
    Options {
        monitor: None,
        ..Options::default()
    }
}

fn fixture(vehicle: &str) -> &'static common::MissionBase {
    common::mission_base(vehicle)
}

fn check(vehicle: &str, file: &str, opts: &Options) -> mission::Checked {
    let f = fixture(vehicle);
    let l = load(&common::path(file)).unwrap();
    mission::check(&f.setup, &f.base, &l.path, l.car, opts)
}

#[test]
fn every_shipped_path_gets_its_expected_verdict() {
    let mut seen = 0;
    for entry in std::fs::read_dir(common::path("paths")).unwrap() {
        let name = format!("paths/{}", entry.unwrap().file_name().to_string_lossy());
        assert!(
            EXPECTED.iter().any(|e| e.0 == name),
            "{name} is shipped without an expected verdict"
        );
        seen += 1;
    }
    assert_eq!(seen, EXPECTED.len());
    for (file, point, body, bare) in EXPECTED {
        for (vehicle, want, opts) in [
            (CAR, point, Options::default()),
            (BODY, body, Options::default()),
            (CAR, bare, no_monitor()),
        ] {
            let c = check(vehicle, file, &opts);
            let r = &c.report;
            assert_eq!(r.verdict, want, "{file} with {vehicle}: {:?}", r.reasons);
            assert_eq!(r.reasons.is_empty(), want == MissionVerdict::Certified);
            assert_eq!(c.cert.is_some(), want == MissionVerdict::Certified);
            assert_eq!(
                r.warnings.iter().any(|w| w.contains("POINT")),
                vehicle == CAR && r.funnel.is_some(),
                "{file}: {:?}",
                r.warnings
            );
        }
    }
}

/// Each rejected example is rejected for the reason it was written for.
#[test]
fn rejections_name_their_reason() {
    let why = |file: &str| {
        check(CAR, file, &Options::default())
            .report
            .reasons
            .join("; ")
    };
    assert!(why("paths/reject_tight_curve.toml").contains("curvature"));
    assert!(why("paths/reject_obstacle.toml").contains("obstacle 1"));
    assert!(why("paths/reject_start.toml").contains("region of attraction"));
    assert!(why("paths/reject_track_narrow.csv").contains("corridor"));
    assert!(why("paths/straight.toml").contains("the monitor's first step"));
    assert!(
        check(BODY, "paths/straight.toml", &no_monitor())
            .report
            .reasons
            .join(" ")
            .contains("obstacle 1")
    );
}

/// The straight scenario's figures: the car starts on the path at theta = 0.77, so the
/// funnel is almost the maximal ROA; its d-range is the certified deviation.
#[test]
fn straight_funnel_is_the_level_set_of_the_start() {
    let r = check(CAR, "paths/straight.toml", &no_monitor()).report;
    let f = r.funnel.unwrap();
    assert!(f.c0[0] <= f.c_m && f.c_m < f.beta_star && f.c_m > f.beta_in);
    let [lo, hi] = f.deviation.outer;
    assert!(
        lo < -0.55 && lo > -0.58 && hi > 0.44 && hi < 0.46,
        "{lo} {hi}"
    );
    assert!(f.deviation.inner[0] >= lo && f.deviation.inner[1] <= hi);
    assert!((f.left - hi).abs() < 1e-12 && (f.right + lo).abs() < 1e-12);
    let clear = r.obstacles[0].clearance.unwrap();
    assert!(clear > 0.04 && clear < 0.051, "{clear}");
    assert_eq!(r.curvature.limit.unwrap().kind, "vehicle");
}

/// A sampling period raises the funnel level by the proved epsilon.
#[test]
fn sampling_period_widens_the_funnel() {
    let a = check(CAR, "paths/circle.toml", &Options::default()).report;
    let opts = Options {
        dt: Some(0.01),
        ..Options::default()
    };
    let b = check(CAR, "paths/circle.toml", &opts).report;
    let (fa, fb) = (a.funnel.unwrap(), b.funnel.unwrap());
    let eps = fb.epsilon.unwrap();
    assert!(
        eps > 0.0 && fb.c_m >= fa.c_m + eps * 0.999,
        "{} {} {eps}",
        fa.c_m,
        fb.c_m
    );
    assert!(fb.deviation.outer[1] >= fa.deviation.outer[1]);
}

/// Closed loop on the circle, in the Frenet model with the path's curvature, under the
/// steering that minimises dV/dt (integrated with small RK4 steps in MPFR-evaluated
/// gradients): from random starts in the funnel's start set, d stays inside the certified
/// deviation and V at most c_m (plus the integration's slack).
#[test]
fn the_funnel_holds_in_closed_loop_simulation() {
    let c = check(CAR, "paths/circle.toml", &Options::default());
    let f = c.report.funnel.unwrap();
    let net = &fixture(CAR).setup.net;
    let (v, l, k, umax) = (0.5, 0.3, 0.25, std::f64::consts::FRAC_PI_4);
    let vf = |x: [f64; 2]| common::mp::value_grad(net, x);
    let rhs = |x: [f64; 2], u: f64| {
        [
            v * x[1].sin(),
            v * (u.tan() / l - k * x[1].cos() / (1.0 - x[0] * k)),
        ]
    };
    let mut rng = common::Rng::new(7);
    let mut starts = vec![[-0.1, 0.2]];
    while starts.len() < 6 {
        let x = [rng.uniform() * 0.6 - 0.3, rng.uniform() * 0.6 - 0.3];
        if vf(x).0.to_f64() <= f.c0[1] {
            starts.push(x);
        }
    }
    for x0 in starts {
        let mut x = x0;
        let h = 2e-3;
        for _ in 0..5000 {
            // Zero-order hold of the minimising input over each step.
            let (_, g) = vf(x);
            let u = if g[1].to_f64() > 0.0 { -umax } else { umax };
            let k1 = rhs(x, u);
            let k2 = rhs([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]], u);
            let k3 = rhs([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]], u);
            let k4 = rhs([x[0] + h * k3[0], x[1] + h * k3[1]], u);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            let vx = vf(x).0.to_f64();
            assert!(
                vx <= f.c_m + 2e-3,
                "V = {vx} > c_m = {} at {x:?} from {x0:?}",
                f.c_m
            );
            assert!(
                f.deviation.outer[0] - 1e-3 <= x[0] && x[0] <= f.deviation.outer[1] + 1e-3,
                "d = {} outside {:?} from {x0:?}",
                x[0],
                f.deviation.outer
            );
        }
    }
}

// ---- The binary.

use common::clfcert;

fn code(o: &Output) -> i32 {
    o.status.code().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `mission --json`, deserialized into the library's types (unknown keys are refused).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MissionsJson {
    verdict: MissionVerdict,
    missions: Vec<Report>,
    certificates: Vec<String>,
}

fn missions(o: &Output) -> MissionsJson {
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stdout)))
}

#[test]
fn many_missions_give_one_table_and_the_worst_exit_code() {
    let o = clfcert(&[
        "mission",
        "paths/circle.toml",
        "paths/avoidance.toml",
        "--model",
        M6,
        "--vehicle",
        CAR,
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.matches("┌").count(), 1, "{out}");
    assert!(out.contains("circle") && out.contains("avoidance") && out.contains("POINT"));
    let o = clfcert(&[
        "mission",
        "paths/circle.toml",
        "paths/reject_start.toml",
        "--model",
        M6,
        "--vehicle",
        CAR,
        "--json",
    ]);
    assert_eq!(code(&o), 1);
    let j = missions(&o);
    assert_eq!(j.verdict, MissionVerdict::Rejected);
    assert_eq!(j.missions.len(), 2);
    assert_eq!(j.missions[0].verdict, MissionVerdict::Certified);
    assert_eq!(j.missions[1].verdict, MissionVerdict::Rejected);
    assert!(j.certificates.is_empty());
}

#[test]
fn start_flag_overrides_the_path_file() {
    let run = |start: &str| {
        let o = clfcert(&[
            "mission",
            "paths/circle.toml",
            "--model",
            M6,
            "--vehicle",
            CAR,
            "--json",
            "--start",
            start,
        ]);
        (code(&o), missions(&o))
    };
    // On the circle at (4, 0) heading north (pi/2): d = 0, theta = 0.
    let (c, j) = run("4,0,1.5707963267948966");
    assert_eq!(c, 0);
    let s = j.missions[0].start_state;
    assert!(s[0][0] <= 0.0 && 0.0 <= s[0][1] && s[1][0] <= 0.0 && 0.0 <= s[1][1]);
    // 0.7 m outside the circle: beyond the ROA.
    let (c, j) = run("4.7,0,1.5707963267948966");
    assert_eq!(c, 1);
    assert!(!j.missions[0].start_inside);
    // Bad --start: exit 65 naming the flag.
    let o = clfcert(&[
        "mission",
        "paths/circle.toml",
        "--model",
        M6,
        "--vehicle",
        CAR,
        "--start",
        "1,2",
    ]);
    assert_eq!(code(&o), 65);
    assert!(stderr(&o).contains("--start"));
}

#[test]
fn bad_path_exits_65_with_file_and_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n[[segment]]\ntype = \"arc\"\nradius = 0.0\nangle = 1.0\n",
    )
    .unwrap();
    let certs = dir.path().join("certs");
    let plots = dir.path().join("plots");
    let o = clfcert(&[
        "mission",
        "paths/circle.toml",
        bad.to_str().unwrap(),
        "--model",
        M6,
        "--vehicle",
        CAR,
        "--certificate",
        certs.to_str().unwrap(),
        "--plot",
        plots.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 65);
    let e = stderr(&o);
    assert!(
        e.contains("bad.toml") && e.contains("line 5") && e.contains("radius"),
        "{e}"
    );
    assert!(
        !certs.exists() && !plots.exists(),
        "nothing is written on bad input"
    );
    // A missing file, and a model that is not one.
    let o = clfcert(&[
        "mission",
        "paths/nope.toml",
        "--model",
        M6,
        "--vehicle",
        CAR,
    ]);
    assert_eq!(code(&o), 65);
    let o = clfcert(&[
        "mission",
        "paths/circle.toml",
        "--model",
        "paths/circle.toml",
        "--vehicle",
        CAR,
    ]);
    assert_eq!(code(&o), 65);
}

#[test]
fn plots_are_written_for_each_mission() {
    let dir = tempfile::tempdir().unwrap();
    let o = clfcert(&[
        "mission",
        "paths/avoidance.toml",
        "paths/reject_obstacle.toml",
        "--model",
        M6,
        "--vehicle",
        BODY,
        "--plot",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    for n in ["avoidance.svg", "reject_obstacle.svg"] {
        let svg = std::fs::read_to_string(dir.path().join(n)).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("funnel"), "{n}");
    }
    let svg = std::fs::read_to_string(dir.path().join("reject_obstacle.svg")).unwrap();
    assert!(svg.contains("offending"));
}

// ---- The mission certificate.

fn audit_json(cert: &str, vehicle: &str, path: Option<&str>) -> (i32, AuditReport) {
    let mut args = vec!["audit", cert, "--model", M6, "--vehicle", vehicle, "--json"];
    if let Some(p) = path {
        args.extend(["--path", p]);
    }
    let o = clfcert(&args);
    let r: AuditReport = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{e}: {} {}", String::from_utf8_lossy(&o.stdout), stderr(&o)));
    (code(&o), r)
}

#[test]
fn mission_certificate_round_trips_through_audit() {
    let dir = tempfile::tempdir().unwrap();
    let cert = dir.path().join("avoidance.mission.json");
    let c = cert.to_str().unwrap();
    let o = clfcert(&[
        "mission",
        "paths/avoidance.toml",
        "--model",
        M6,
        "--vehicle",
        BODY,
        "--dt",
        "0.00015",
        "--certificate",
        c,
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(missions(&o).certificates, vec![c.to_string()]);
    let (code0, r) = audit_json(c, BODY, Some("paths/avoidance.toml"));
    assert_eq!(code0, 0, "{:?}", r.problems);
    assert!(r.valid && !r.mission_unchecked);
    // Without the path: not re-checked, exit 2.
    let (code2, r) = audit_json(c, BODY, None);
    assert_eq!(code2, 2);
    assert!(!r.valid && r.mission_unchecked && r.problems.is_empty());
    // Another path: invalid, exit 1.
    let (code1, r) = audit_json(c, BODY, Some("paths/circle.toml"));
    assert_eq!(code1, 1);
    assert!(
        r.problems.iter().any(|p| p.to_string().contains("SHA-256")),
        "{:?}",
        r.problems
    );
    // The point car's vehicle file: a different parameter hash.
    let (code1, _) = audit_json(c, CAR, Some("paths/avoidance.toml"));
    assert_eq!(code1, 1);
}

/// Each edit of the mission section that would overstate the guarantee is caught.
#[test]
fn edited_mission_certificates_are_caught() {
    let f = fixture(BODY);
    let m = common::shipped("paper_car_2x6.json");
    let file = "paths/avoidance.toml";
    let l = load(&common::path(file)).unwrap();
    let opts = Options {
        dt: Some(0.00015),
        ..Options::default()
    };
    let c = mission::check(&f.setup, &f.base, &l.path, l.car, &opts);
    let cert = c
        .certificate(&m, &f.setup, &f.base)
        .expect("certified mission");
    let audit = |cert: &Certificate| {
        audit_cert(
            cert,
            &Inputs::new(&m, &f.setup.params, None).with_path(&l.path),
        )
    };
    assert!(audit(&cert).valid, "{:?}", audit(&cert).problems);
    type Edit = (&'static str, fn(&mut clfcert_cert::MissionCert));
    let edits: [Edit; 10] = [
        ("c_m above beta*", |m| m.c_m = 0.6),
        ("c_m below V(x0)", |m| m.c_m = m.c0[1] * 0.5),
        ("c0 too low", |m| m.c0 = [0.0, m.c0[0] * 0.5]),
        ("narrower left", |m| m.left *= 0.9),
        ("narrower right", |m| m.right *= 0.9),
        ("larger limit", |m| m.limit.value *= 1.5),
        ("vehicle limit", |m| m.limit.kind = "vehicle".into()),
        ("smaller epsilon", |m| {
            if let Some(s) = &mut m.sampling {
                s.epsilon *= 0.1
            }
        }),
        ("start moved", |m| m.start_pose.y += 0.3),
        ("curvature range", |m| m.curvature = [-0.1, 0.1]),
    ];
    for (what, edit) in edits {
        let mut e = cert.clone();
        edit(e.mission.as_mut().unwrap());
        let r = audit(&e);
        assert!(!r.valid && !r.problems.is_empty(), "{what} not caught");
        assert!(
            r.problems
                .iter()
                .all(|p| p.to_string().starts_with("mission: ")),
            "{what}: {:?}",
            r.problems
        );
    }
    // A figure the mission rests on, weakened: the funnel's level.
    let mut e = cert.clone();
    let i = e
        .figures
        .iter()
        .position(|f| f.name == "mission.d.max")
        .unwrap();
    e.figures[i].value[1] *= 0.8;
    assert!(!audit(&e).valid);
    // Another obstacle in the path file: the path's hash no longer matches.
    let text = std::fs::read_to_string(common::path(file)).unwrap()
        + "\n[[obstacle]]\ntype = \"circle\"\ncenter = [12.0, 1.73]\nradius = 0.1\n";
    let p2 = clfcert_input::path::files::parse_toml(std::path::Path::new("edited.toml"), &text)
        .unwrap()
        .path;
    let r = audit_cert(
        &cert,
        &Inputs::new(&m, &f.setup.params, None).with_path(&p2),
    );
    assert!(!r.valid && r.problems.iter().any(|p| p.to_string().contains("SHA-256")));
}

/// The `exact` limit (Prop. 1 from u_req on the funnel), which `mission` falls back to when
/// no direct limit is proved: the mission's own u_req figure, `u_req.tan.mission` capped at
/// c_m, carries it, and audits; under the name of the region of attraction's u_req, whose
/// cap is the level just below β* (2026-12-25), it does not.
#[test]
fn a_mission_on_the_exact_limit_rests_on_the_funnels_u_req() {
    let f = fixture(CAR);
    let m = common::shipped("paper_car_2x6.json");
    let l = load(&common::path("paths/avoidance.toml")).unwrap();
    let c = mission::check(&f.setup, &f.base, &l.path, l.car, &Options::default());
    let mut cert = c
        .certificate(&m, &f.setup, &f.base)
        .expect("certified mission");
    let inputs = Inputs::new(&m, &f.setup.params, None).with_path(&l.path);
    assert!(audit_cert(&cert, &inputs).valid);
    let c_m = cert.mission.as_ref().unwrap().c_m;
    let opts = clfcert::analyze::Options::default();
    let mut a = clfcert::analyze::Analyzer::new(&f.setup, &opts);
    let u = a
        .u_req(Some(("mission", c_m)))
        .expect("u_req on the funnel");
    let d_max = cert
        .figures
        .iter()
        .filter(|g| g.name == "mission.d.min" || g.name == "mission.d.max")
        .map(|g| g.value[0].abs().max(g.value[1].abs()))
        .fold(0.0f64, f64::max);
    let gap = clfcert::analyze::limits::gap(f.setup.tan_max.inf(), u.tan.value[1]);
    let exact = clfcert::analyze::limits::exact(gap, f.setup.params.wheelbase.hi, d_max);
    let mc = cert.mission.as_mut().unwrap();
    assert!(
        exact > mc.curvature[0].abs().max(mc.curvature[1].abs()),
        "{exact}"
    );
    mc.limit.kind = "exact".into();
    mc.limit.value = exact;
    cert.figures.extend(a.records);
    let r = audit_cert(&cert, &inputs);
    assert!(
        r.valid,
        "{:?}",
        r.all_problems().map(|p| p.to_string()).collect::<Vec<_>>()
    );
    let mut renamed = cert.clone();
    let g = renamed.figures.last_mut().unwrap();
    assert_eq!(g.name, "u_req.tan.mission");
    g.name = "u_req.tan.roa".into();
    assert!(!audit_cert(&renamed, &inputs).valid);
}

// ---- Tracks: every offence, small plots, input limits.

#[test]
fn every_offence_is_a_section_ordered_by_severity() {
    // A curve too tight for the limit and two circles in the funnel, one larger than the
    // other: three sections, the worst first, each with its range, worst place and excess.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("offences.toml");
    std::fs::write(
        &file,
        "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n\
         [[segment]]\ntype = \"line\"\nlength = 4.0\n\
         [[segment]]\ntype = \"arc\"\nradius = 0.4\nangle = 1.0\n\
         [[segment]]\ntype = \"line\"\nlength = 4.0\n\
         [[obstacle]]\ntype = \"circle\"\ncenter = [1.0, 0.1]\nradius = 0.15\n\
         [[obstacle]]\ntype = \"circle\"\ncenter = [2.5, 0.3]\nradius = 0.05\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let o = clfcert(&["mission", f, "--model", M6, "--vehicle", BODY, "--json"]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let r = &missions(&o).missions[0];
    let checks: Vec<&str> = r.offences.iter().map(|x| x.check.as_str()).collect();
    for c in ["curvature", "obstacle 1", "obstacle 2"] {
        assert_eq!(
            checks.iter().filter(|x| **x == c).count(),
            1,
            "{c}: {checks:?}"
        );
    }
    let excess: Vec<f64> = r.offences.iter().map(|x| x.excess.unwrap()).collect();
    assert!(excess.windows(2).all(|w| w[0] >= w[1]), "{excess:?}");
    assert!(excess.iter().all(|e| *e >= 0.0));
    let ob = |n: &str| r.offences.iter().find(|x| x.check == n).unwrap();
    // The larger circle reaches deeper into the funnel (both centres lie in it).
    assert!(ob("obstacle 1").excess > ob("obstacle 2").excess);
    let k = ob("curvature");
    assert!(
        k.s[0] >= 4.0 - 1e-9 && k.s[1] <= 4.4 + 1e-9 && k.pieces > 1,
        "{k:?}"
    );
    assert!((k.excess.unwrap() - (2.5 - r.curvature.limit.as_ref().unwrap().value)).abs() < 1e-6);
    // The table names all three, worst first.
    let o = clfcert(&["mission", f, "--model", M6, "--vehicle", BODY]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.matches(" at s in [").count(), 3, "{text}");
}

#[test]
fn the_plot_of_a_400_m_track_is_small_and_marks_every_offence() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("t.svg");
    let o = clfcert(&[
        "mission",
        "tests/data/track_400m.csv",
        "--model",
        "certificates/trained_2x6.json",
        "--vehicle",
        "certificates/trained_2x6.toml",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.len() < 200_000, "{} bytes", text.len());
    for part in [
        "fig-funnel",
        "fig-curvature",
        "track edges",
        "<style>",
        "start pose",
    ] {
        assert!(text.contains(part), "{part}");
    }
    assert!(
        !text
            .replace("http://www.w3.org/2000/svg", "")
            .contains("http")
    );
    // A rejected mission: one mark per offending section.
    let narrow = dir.path().join("n.svg");
    let o = clfcert(&[
        "mission",
        "paths/reject_track_narrow.csv",
        "--model",
        M6,
        "--vehicle",
        BODY,
        "--plot",
        narrow.to_str().unwrap(),
        "--json",
    ]);
    let n = missions(&o).missions[0].offences.len();
    let text = std::fs::read_to_string(&narrow).unwrap();
    assert!(n >= 1);
    assert_eq!(text.matches("r=\"6\"><title>").count(), n);
}

#[test]
fn paths_beyond_the_input_limits_are_refused_by_name() {
    use clfcert_input::path::files::{MAX_PATH_LENGTH, MAX_POINTS, parse_csv};
    let many: String = (0..=MAX_POINTS)
        .map(|i| {
            let a = i as f64 * 2.0 * std::f64::consts::PI / (MAX_POINTS + 1) as f64;
            format!("{},{}\n", 100.0 * a.cos(), 100.0 * a.sin())
        })
        .collect();
    let e = parse_csv(std::path::Path::new("big.csv"), &many)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains(&format!("at most {MAX_POINTS}")), "{e}");
    let long = "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n[[segment]]\ntype = \"line\"\nlength = 90000.0\n";
    let e = clfcert_input::path::files::parse_toml(std::path::Path::new("long.toml"), long)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains(&format!("at most {MAX_PATH_LENGTH} m")), "{e}");
}

#[test]
fn analyze_at_the_funnel_level_reproduces_the_missions_limit() {
    // The mission prints the analyze command for its direct limit; run it: the same
    // certified number, to the bit.
    let o = clfcert(&[
        "mission",
        "paths/circle.toml",
        "--model",
        M6,
        "--vehicle",
        CAR,
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let cmd = text
        .lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("the limit is reproduced by: clfcert ")
        })
        .unwrap_or_else(|| panic!("no reproduce line:\n{text}"));
    let mut args: Vec<&str> = cmd.split(' ').collect();
    args.push("--json");
    let a = clfcert(&args);
    assert_eq!(code(&a), 0, "{}", stderr(&a));
    let analysis: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    let o = clfcert(&[
        "mission",
        "paths/circle.toml",
        "--model",
        M6,
        "--vehicle",
        CAR,
        "--json",
    ]);
    let r = &missions(&o).missions[0];
    let limit = r.curvature.limit.as_ref().unwrap();
    assert_eq!(limit.kind, "direct");
    let level = &analysis["level"];
    assert_eq!(level["c"].as_f64().unwrap(), r.funnel.as_ref().unwrap().c_m);
    assert_eq!(level["direct"][0].as_f64().unwrap(), limit.value, "{level}");
    assert_eq!(
        level["d"]["outer"][1].as_f64().unwrap(),
        r.funnel.as_ref().unwrap().deviation.outer[1]
    );
}

#[test]
fn a_recorded_curvature_below_the_splines_own_is_caught() {
    // The record is 0.5 % above the spline's maximum on the oval; one just below the sampled
    // maximum must fail the checker's subdivision, one with the prover's margin pass it.
    let f = fixture(BODY);
    let m = common::shipped("paper_car_2x6.json");
    let l = load(&common::path("paths/track_oval.csv")).unwrap();
    let c = mission::check(&f.setup, &f.base, &l.path, l.car, &Options::default());
    let cert = c
        .certificate(&m, &f.setup, &f.base)
        .expect("certified mission");
    let audit = |cert: &Certificate| {
        audit_cert(
            cert,
            &Inputs::new(&m, &f.setup.params, None).with_path(&l.path),
        )
    };
    assert!(audit(&cert).valid, "{:?}", audit(&cert).problems);
    let track = clfcert_input::path::track::Track::new(&l.path);
    let sampled = (0..=20_000)
        .map(|i| track.at(track.length() * i as f64 / 20_000.0).1)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut e = cert.clone();
    e.mission.as_mut().unwrap().curvature[1] = sampled * 0.999;
    let r = audit(&e);
    assert!(!r.valid, "a record below the spline's maximum was accepted");
    assert!(
        r.problems
            .iter()
            .any(|p| p.to_string().contains("curvature")),
        "{:?}",
        r.problems
    );
}

#[test]
fn the_pruned_obstacle_search_reports_the_clearance_of_all_cells() {
    // Circles around the 4 m circle path at several distances: the tree search's clearance
    // is a lower bound no smaller than the all-cells minimum and within 1 mm of it.
    let text = std::fs::read_to_string(common::path("paths/circle.toml")).unwrap();
    let mut extra = String::new();
    for (x, y, r) in [
        (0.0, 4.0, 0.5),
        (5.2, 4.0, 0.3),
        (0.0, -0.7, 0.2),
        (-3.1, 7.3, 0.1),
        (0.0, 9.0, 0.4),
    ] {
        extra += &format!("\n[[obstacle]]\ntype = \"circle\"\ncenter = [{x}, {y}]\nradius = {r}\n");
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("circle_obstacles.toml");
    std::fs::write(&file, text + &extra).unwrap();
    let o = clfcert(&[
        "mission",
        file.to_str().unwrap(),
        "--model",
        M6,
        "--vehicle",
        BODY,
        "--json",
    ]);
    let r = &missions(&o).missions[0];
    let f = r.funnel.as_ref().expect("a funnel");
    let l = load(&file).unwrap();
    let pieces = clfcert_core::path::pieces(&l.path);
    for (i, ob) in l.path.obstacles.iter().enumerate() {
        let clfcert_input::path::Obstacle::Circle { center, radius } = ob else {
            unreachable!()
        };
        let all = pieces
            .iter()
            .filter_map(|q| clfcert_core::path::geometry::Cell::of(q, f.left, f.right))
            .map(|c| c.distance_lb(*center) - radius)
            .fold(f64::INFINITY, f64::min);
        let got = r.obstacles[i].clearance.unwrap();
        assert!(
            all - 1e-12 <= got && got <= all + 1e-3,
            "obstacle {}: {got} vs all cells {all}",
            i + 1
        );
    }
    assert!(r.obstacles.iter().any(|o| o.ok) && r.obstacles.iter().any(|o| !o.ok));
}
