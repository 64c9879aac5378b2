//! The runtime monitor: states inside, on the boundary and outside S_{c_m}; a command that
//! would cross the boundary within the step; non-finite, stale and jumping measurements.
//! The circle mission (c_m = β_in: the car starts near the path), built from its image.
mod common;

use clfcert_monitor::{Config, Measurement, Monitor, Proof, Reason, Verdict};
use common::{fx, meas, v};

fn monitor() -> Monitor {
    common::from_image()
}

/// The d > 0 where V(d, 0) crosses `level` (bisection on [0, 0.8]).
fn crossing(level: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 0.8);
    for _ in 0..60 {
        let m = 0.5 * (lo + hi);
        if v(m, 0.0) < level { lo = m } else { hi = m }
    }
    lo
}

#[test]
fn inside_the_set_a_good_command_is_accepted() {
    let mut m = monitor();
    let d = m.check(&meas(0.0, 0.0, 0.0), 0.0747);
    assert_eq!(
        (d.verdict, d.reason, d.proof),
        (Verdict::Accept, Reason::None, Proof::Level)
    );
    assert_eq!(d.steer, 0.0747);
    // Next steps keep accepting nominal commands.
    for k in 1..20 {
        let d = m.check(&meas(0.0, 0.0, k as f64 * 0.01), 0.0747);
        assert_eq!(d.verdict, Verdict::Accept, "step {k}");
    }
}

/// On the boundary V = c_m with no previous proof: the measurement box straddles the level,
/// nothing can be proved, so nothing is accepted; a little inside (more than the error
/// bound and the step's reach), the same command is accepted by the level proof.
#[test]
fn on_the_boundary_nothing_is_accepted_without_induction() {
    let config = Config {
        state_error: [1e-4, 1e-4],
        ..Config::default()
    };
    let mk = || common::with(config);
    let mut m = mk();
    let c = m.level();
    let b = crossing(c);
    assert!(v(b, 0.0) < c && v(b + 1e-12, 0.0) >= c);
    let d = m.check(&meas(b, 0.0, 0.0), -0.1);
    assert_ne!(d.verdict, Verdict::Accept, "{d:?}");
    let mut m = mk();
    let d = m.check(&meas(b - 0.03, 0.0, 0.0), -0.1);
    assert_eq!(
        (d.verdict, d.proof),
        (Verdict::Accept, Proof::Level),
        "{d:?}"
    );
}

/// Regression (review): a command beyond the certified steering limit was answered Accept
/// (the proof covered only the clamped command); now it is a Veto to the clamped one.
#[test]
fn regression_a_command_beyond_the_limit_is_vetoed_to_the_clamped_one() {
    let mut m = monitor();
    let lim = fx().cert.parameters.max_steer;
    let d = m.check(&meas(0.0, 0.0, 0.0), 0.0);
    assert_eq!(d.verdict, Verdict::Accept);
    let d = m.check(&meas(0.0, 0.0, 0.01), lim + 0.5);
    assert_eq!(d.verdict, Verdict::Veto, "{d:?}");
    if d.reason == Reason::SteeringOutOfRange {
        assert_eq!(d.steer, lim);
    } else {
        assert_eq!(d.reason, Reason::WouldLeave);
    }
    assert!(d.steer.abs() <= lim);
}

#[test]
fn outside_the_set_nothing_is_accepted() {
    let mut m = monitor();
    let c = m.level();
    let d_out = crossing(c) + 0.02;
    assert!(v(d_out, 0.0) > c);
    let d = m.check(&meas(d_out, 0.0, 0.0), 0.0);
    assert_eq!(d.verdict, Verdict::Emergency);
    assert_eq!(d.reason, Reason::OutsideCertifiedSet);
    // Far outside the Lyapunov region.
    let mut m = monitor();
    assert_eq!(
        m.check(&meas(0.9, 0.0, 0.0), 0.0).verdict,
        Verdict::Emergency
    );
}

/// A source that always steers hard left (u = +u_max) from a state heading left: the
/// monitor accepts while the reach box stays in S_{c_m}, then vetoes the command though
/// the state is still inside, and its fallback keeps the true state (integrated finely in
/// the Frenet model with the applied steering) inside S_{c_m} throughout.
#[test]
fn a_command_that_would_cross_within_the_step_is_vetoed() {
    let mut m = monitor();
    let c = m.level();
    let (vel, l, kap) = (0.5, 0.3, 0.25);
    let mut x = [0.0f64, 0.1f64];
    let mut vetoes = 0;
    let mut accepts = 0;
    for k in 0..400 {
        let t = k as f64 * 0.01;
        let d = m.check(&meas(x[0], x[1], t), 0.785);
        assert_ne!(d.verdict, Verdict::Emergency, "step {k}: {d:?} at {x:?}");
        if d.verdict == Verdict::Veto {
            assert_eq!(d.reason, Reason::WouldLeave);
            assert!(v(x[0], x[1]) < c, "vetoed while still inside");
            vetoes += 1;
        } else {
            accepts += 1;
        }
        // 10 ms with the applied steering, in 100 Euler substeps.
        for _ in 0..100 {
            let h = 1e-4;
            let dd = vel * x[1].sin();
            let dt = vel * (d.steer.tan() / l - kap * x[1].cos() / (1.0 - x[0] * kap));
            x = [x[0] + h * dd, x[1] + h * dt];
            assert!(v(x[0], x[1]) <= c, "left S_c_m at {x:?} (step {k})");
        }
    }
    assert!(
        accepts > 0 && vetoes > 0,
        "accepts {accepts}, vetoes {vetoes}"
    );
}

#[test]
fn non_finite_stale_and_jumping_measurements() {
    let mut m = monitor();
    for (i, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
        .into_iter()
        .enumerate()
    {
        let d = m.check(&meas(bad, 0.0, 0.0), 0.0);
        assert_eq!(
            (d.verdict, d.reason),
            (Verdict::Emergency, Reason::NonFiniteInput)
        );
        // The Emergency latches until a reset.
        let d = m.check(&meas(0.0, 0.0, i as f64 * 0.01 - 1.0), 0.0);
        assert_eq!((d.verdict, d.reason), (Verdict::Emergency, Reason::Latched));
        m.reset();
    }
    // A non-finite proposal for a sound measurement: a certified fallback.
    for (k, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
        .into_iter()
        .enumerate()
    {
        let d = m.check(&meas(0.0, 0.0, k as f64 * 0.01), bad);
        assert_eq!(
            (d.verdict, d.reason),
            (Verdict::Veto, Reason::NonFiniteInput)
        );
        assert!(d.steer.is_finite() && d.proof != Proof::None);
    }
    let mut m = monitor();
    assert_eq!(m.check(&meas(0.0, 0.0, 1.0), 0.07).verdict, Verdict::Accept);
    // Not newer than the previous measurement.
    let d = m.check(&meas(0.0, 0.0, 1.0), 0.07);
    assert_eq!(
        (d.verdict, d.reason),
        (Verdict::Emergency, Reason::StaleMeasurement)
    );
    let mut m = monitor();
    assert_eq!(m.check(&meas(0.0, 0.0, 1.0), 0.07).verdict, Verdict::Accept);
    // 5 cm sideways in 10 ms at 0.5 m/s: impossible, a jump.
    let d = m.check(&meas(0.05, 0.0, 1.01), 0.07);
    assert_eq!(
        (d.verdict, d.reason),
        (Verdict::Emergency, Reason::MeasurementJump)
    );
    // Speed and curvature outside the certified ranges.
    let mut m = monitor();
    let mut x = meas(0.0, 0.0, 0.0);
    x.speed = 0.8;
    assert_eq!(m.check(&x, 0.0).reason, Reason::SpeedOutOfRange);
    m.reset();
    let mut x = meas(0.0, 0.0, 0.1);
    x.kappa = 0.4;
    assert_eq!(m.check(&x, 0.0).reason, Reason::CurvatureOutOfRange);
    // A measurement too late for the previous proof: no induction, but V ≤ c_m well inside
    // still proves the step.
    let mut m = monitor();
    m.check(&meas(0.0, 0.0, 1.0), 0.07);
    assert_eq!(m.check(&meas(0.0, 0.0, 1.5), 0.07).verdict, Verdict::Accept);
}

/// Regression (campaign): stepping t by exactly dt_max (12 ms) ended 528 of 600 runs in
/// `stale_measurement`; times made by repeated addition now keep the induction, and a gap a
/// little longer than dt_max still loses it.
#[test]
fn regression_a_period_of_exactly_dt_max_keeps_the_induction() {
    let mut m = monitor();
    let dt = m.config().dt_max;
    let mut t = 3.0;
    for k in 0..600 {
        let d = m.check(&meas(0.0, 0.0, t), 0.0747);
        assert_eq!(d.verdict, Verdict::Accept, "step {k}: {d:?}");
        t += dt;
    }
    // 1e-6 s late: no induction, but V ≤ c_m well inside still proves the step...
    let d = m.check(&meas(0.0, 0.0, t - dt + dt * 1.0001), 0.0747);
    assert_eq!(d.verdict, Verdict::Accept, "{d:?}");
}

/// The speed and curvature as the car sees them: a measured speed must lie in the certified
/// range with its error bound; the curvature may be off the certified one by float noise
/// (`kappa_tolerance`), never more.
#[test]
fn speed_error_and_curvature_tolerance() {
    // The circle's certificate is for v = 0.5 exactly.
    let mut m = monitor();
    let mut x = meas(0.0, 0.0, 0.0);
    x.speed = 0.5000000001;
    assert_eq!(m.check(&x, 0.0).reason, Reason::SpeedOutOfRange);
    let mut m = monitor();
    let mut x = meas(0.0, 0.0, 0.0);
    x.err_speed = 0.01; // a true 0.51 reported as 0.5: refused, not silently accepted
    assert_eq!(m.check(&x, 0.0).reason, Reason::SpeedOutOfRange);
    let mut m = common::with(Config {
        speed_error: 0.01,
        ..Config::default()
    });
    assert_eq!(
        m.check(&meas(0.0, 0.0, 0.0), 0.0).reason,
        Reason::SpeedOutOfRange
    );
    // κ = 0.2500001 on the circle (κ = 0.25): within the tolerance; 0.2501 is another path.
    let mut m = monitor();
    let mut x = meas(0.0, 0.0, 0.0);
    x.kappa = 0.2500001;
    assert_eq!(m.check(&x, 0.07).verdict, Verdict::Accept);
    let mut m = monitor();
    x.kappa = 0.2501;
    assert_eq!(m.check(&x, 0.07).reason, Reason::CurvatureOutOfRange);
}

/// A certified speed interval: a measured speed inside it with its error is accepted. (The
/// guard is made up for the test of the speed check: the fixture is certified for v = 0.5.)
#[test]
fn a_certified_speed_interval_admits_measured_speeds_with_their_error() {
    let f = fx();
    let guard = clfcert_monitor::Guard {
        speed: clfcert_core::arith::Ivl::new(0.45, 0.55),
        ..f.guard
    };
    let config = Config {
        speed_error: 0.02,
        ..Config::default()
    };
    let mk = || Monitor::new(f.network.clone(), guard, config).unwrap();
    let at = |v: f64| {
        let mut x = meas(0.0, 0.0, 0.0);
        x.speed = v;
        mk().check(&x, 0.0).reason
    };
    assert_ne!(at(0.50), Reason::SpeedOutOfRange);
    assert_ne!(at(0.475), Reason::SpeedOutOfRange);
    assert_ne!(at(0.525), Reason::SpeedOutOfRange);
    assert_eq!(at(0.46), Reason::SpeedOutOfRange);
    assert_eq!(at(0.54), Reason::SpeedOutOfRange);
}

/// The configuration's disturbance: by default the certificate's; a smaller one is used as
/// stated; one above the certificate's is refused, naming the key (the funnel is proved under
/// the certificate's only).
#[test]
fn the_disturbance_is_the_certificates_or_a_smaller_one() {
    let f = fx();
    let plain = Monitor::new(f.network.clone(), f.guard, Config::default()).unwrap();
    assert_eq!(plain.summary().disturbance, None);
    let more = Config {
        disturbance: Some([0.01, 0.0]),
        ..Config::default()
    };
    let e = Monitor::new(f.network.clone(), f.guard, more)
        .err()
        .unwrap();
    assert!(e.to_string().contains("disturbance"), "{e}");
    let guard = clfcert_monitor::Guard {
        disturbance: [0.02, 0.05],
        ..f.guard
    };
    let m = Monitor::new(f.network.clone(), guard, Config::default()).unwrap();
    assert_eq!(m.summary().disturbance, Some([0.02, 0.05]));
    let less = Config {
        disturbance: Some([0.01, 0.0]),
        ..Config::default()
    };
    let m = Monitor::new(f.network.clone(), guard, less).unwrap();
    assert_eq!(m.summary().disturbance, Some([0.01, 0.0]));
    // The disturbed monitor proves less: a step it accepts the undisturbed one accepts.
    let x = meas(0.05, 0.02, 0.0);
    let d = Monitor::new(f.network.clone(), guard, Config::default())
        .unwrap()
        .check(&x, 0.0);
    let n = Monitor::new(f.network.clone(), f.guard, Config::default())
        .unwrap()
        .check(&x, 0.0);
    if d.verdict == Verdict::Accept {
        assert_eq!(n.verdict, Verdict::Accept);
    }
}

/// Regression (issue 15): a request that is not UTF-8 and one longer than 64 KiB each get an
/// answer with their own message, and so does an empty line: answers and requests match one
/// to one.
#[test]
fn regression_unreadable_lines_get_their_own_messages() {
    let f = fx();
    let m = Monitor::new(f.network.clone(), f.guard, Config::default()).unwrap();
    let mut s = clfcert_monitor::serve::Server::new(m, None);
    let mut input = b"{\"d\": 0.0, \xff}\n".to_vec();
    input.extend(std::iter::repeat_n(b' ', 70_000));
    input.extend_from_slice(b"\n\n");
    let mut out = Vec::new();
    s.stdio(std::io::Cursor::new(input), &mut out).unwrap();
    let answers: Vec<serde_json::Value> = std::str::from_utf8(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(answers.len(), 3);
    let err = |i: usize| answers[i]["error"].as_str().unwrap_or("").to_string();
    assert!(err(0).contains("not UTF-8"), "{}", err(0));
    assert!(err(1).contains("64 KiB"), "{}", err(1));
    assert!(!err(2).is_empty());
    assert!(answers.iter().all(|a| a["verdict"] == "emergency"));
}

/// The Frenet error dynamics at curvature k, steering u, RK4 over `dt` in `n` steps.
fn integrate(mut x: [f64; 2], u: f64, k: f64, dt: f64, n: usize) -> [f64; 2] {
    let (v, l) = (0.5, 0.3);
    let f = |x: [f64; 2]| {
        [
            v * x[1].sin(),
            v * (u.tan() / l - k * x[1].cos() / (1.0 - x[0] * k)),
        ]
    };
    let h = dt / n as f64;
    for _ in 0..n {
        let k1 = f(x);
        let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]]);
        let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]]);
        let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
        for i in 0..2 {
            x[i] += h / 6.0
                * ([k1, k2, k3, k4]
                    .iter()
                    .enumerate()
                    .map(|(j, kk)| [1.0, 2.0, 2.0, 1.0][j] * kk[i])
                    .sum::<f64>());
        }
    }
    x
}

/// Regression (a review, 2026-12-25): the plausibility check admits a measured curvature
/// up to `kappa_tolerance` outside the certified range, and every step proof used the
/// certified range only. With a tolerance of 0.5 and a car truly on κ = 0.74 (the range is
/// [0.25, 0.25]), an exact measurement missed the reach box of the step accepted before it.
#[test]
fn regression_a_curvature_within_the_tolerance_is_in_the_proof() {
    let config = Config {
        state_error: [1e-4, 1e-4],
        kappa_tolerance: 0.5,
        ..Config::default()
    };
    let mut m: Monitor = common::with(config);
    let k_true = common::fx().guard.kappa.hi + 0.49; // passes `curvature_out_of_range`
    let mut x = [0.0, 0.0];
    let mut log = Vec::new();
    for k in 0..20 {
        let t = k as f64 * 0.012;
        // Truthful measurement: the exact state, the exact curvature.
        let d = m.check(&Measurement::new(x[0], x[1], 0.5, k_true, t), 0.0);
        log.push((k, d.verdict, d.reason, x));
        if d.verdict == Verdict::Emergency {
            break;
        }
        // The command acts at once (latency 0 <= latency_max) for the period.
        x = integrate(x, d.steer, k_true, 0.012, 1200);
    }
    assert!(
        !log.iter().any(|l| l.2 == Reason::MeasurementJump),
        "a truthful measurement missed the previous accepted step's reach box: {log:?}"
    );
    // Not vacuous: the car drove the 20 steps, on accepted commands.
    assert!(
        log.len() == 20 && log.iter().all(|l| l.1 == Verdict::Accept),
        "{log:?}"
    );
}
