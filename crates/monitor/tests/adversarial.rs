//! An adversarial review of the monitor's acting / check / proof / time logic (a helper
//! session's soundness attack, kept as tests): an adversarial but assumption-respecting car (estimate noise at the bound, latencies at 0 / λ / random, in
//! order, a servo at its guaranteed rate (+0.1 %) or instant, steering sensor and echo where
//! configured, random resets with commands still pending, non-latched Emergencies) driven by
//! a hostile source, the true Frenet state integrated finely and judged (V ≤ c_m, ‖x‖ < r_out)
//! on every interval that follows an Accept or a Veto; and deterministic regression tests of
//! the findings.
mod common;

use clfcert_monitor::{Config, Measurement, Monitor, Verdict};
use common::v;
use std::collections::VecDeque;

const V_TOL: f64 = 1e-9;
const VEL: f64 = 0.5;
const L: f64 = 0.3;
const KAP: f64 = 0.25;
/// Integration substep of the true dynamics (s).
const H: f64 = 2e-5;

/// The workspace's seeded stream (`clfcert_core::rng`) with the draws this test takes.
struct Rng(clfcert_core::rng::Rng);
impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(clfcert_core::rng::Rng::new(seed))
    }
    fn next(&mut self) -> u64 {
        self.0.next_u64()
    }
    fn f(&mut self) -> f64 {
        self.0.uniform()
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.f()
    }
    fn chance(&mut self, p: f64) -> bool {
        self.f() < p
    }
    fn sign(&mut self) -> f64 {
        if self.chance(0.5) { 1.0 } else { -1.0 }
    }
}

fn field(x: [f64; 2], delta: f64) -> [f64; 2] {
    [
        VEL * x[1].sin(),
        VEL * (delta.tan() / L - KAP * x[1].cos() / (1.0 - KAP * x[0])),
    ]
}

/// Moves `a` towards `target` by at most `s` (never past it).
fn towards(a: f64, target: f64, s: f64) -> f64 {
    if (target - a).abs() <= s {
        target
    } else {
        a + s * (target - a).signum()
    }
}

/// The drive controller and the steering: commands take effect at chosen instants, in order;
/// the servo slews towards the command in force at `speed` ≥ the guaranteed rate.
struct Act {
    /// (instant it takes effect, angle, number; 0: an Emergency's steering, unnumbered)
    queue: VecDeque<(f64, f64, u64)>,
    last_eff: f64,
    target: f64,
    angle: f64,
    applied: u64,
    servo: Option<f64>,
    speed: f64,
}

impl Act {
    fn issue(&mut self, t: f64, lat: f64, u: f64, seq: u64) {
        let eff = (t + lat).max(self.last_eff);
        self.last_eff = eff;
        self.queue.push_back((eff, u, seq));
    }
    fn apply_due(&mut self, t: f64) {
        while let Some(&(eff, u, seq)) = self.queue.front() {
            if eff > t {
                break;
            }
            self.target = u;
            if seq > 0 {
                self.applied = seq;
            }
            self.queue.pop_front();
        }
        if self.servo.is_none() {
            self.angle = self.target;
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Scenario {
    name: &'static str,
    config: Config,
    sensor: bool,
    echo: bool,
    runs: u64,
    duration: f64,
    /// Probability per step of a reset by the integrator (commands still pending).
    p_reset: f64,
    /// Jittered periods (else exactly dt_max).
    jitter: bool,
    /// Latencies up to exactly λ (float t + λ), else up to λ (1 − 1e-9).
    exact_latency: bool,
    /// 1 for the assumptions; > 1 breaks them (latency × this, servo rate ÷ this): the
    /// judge's sensitivity check.
    violate: f64,
}

#[derive(Default, Debug)]
struct Stats {
    accept: u64,
    veto: u64,
    emergency: u64,
    resets: u64,
    left: u64,
    worst: f64,
    reasons: std::collections::BTreeMap<String, u64>,
}

fn run(sc: &Scenario, seed: u64, st: &mut Stats, mk: &dyn Fn() -> Monitor) {
    let mut rng = Rng::new(seed);
    let mut m = mk();
    let c = m.level();
    let lim = m.plant().max_steer;
    let r_out = m.plant().r_out;
    let cfg = sc.config;
    let lat = cfg.latency_max;
    let dt = cfg.dt_max;
    // Start: the mission's start, or a random state well inside.
    let mut x = if rng.chance(0.3) {
        [-0.1, 0.2]
    } else {
        loop {
            let p = [rng.range(-0.35, 0.35), rng.range(-0.35, 0.35)];
            if v(p[0], p[1]) <= 0.9 * c {
                break p;
            }
        }
    };
    let a0 = rng.range(-lim, lim);
    let mut act = Act {
        queue: VecDeque::new(),
        last_eff: f64::NEG_INFINITY,
        target: a0,
        angle: a0,
        applied: 0,
        servo: cfg.servo_rate,
        speed: 0.0,
    };
    let mut t = 100.0 + rng.range(0.0, 1.0);
    let t_end = t + sc.duration;
    let mut held = 0.0;
    let mut hold = 0u32;
    while t < t_end {
        act.apply_due(t);
        // The measurement.
        let noise = |e: f64, rng: &mut Rng| {
            let k = if rng.chance(0.6) { 1.0 - 1e-9 } else { rng.f() };
            rng.sign() * e * k
        };
        let [ed, et] = cfg.state_error;
        let mut meas = Measurement::new(
            x[0] + noise(ed, &mut rng),
            x[1] + noise(et, &mut rng),
            VEL,
            KAP,
            t,
        );
        if sc.sensor {
            meas.steer = act.angle + noise(cfg.steer_error, &mut rng);
        }
        if sc.echo {
            meas.applied = act.applied;
        }
        // The source: hard towards larger V, random, beyond the limit, or NaN; held a while.
        if hold == 0 {
            hold = 1 + (rng.next() % 40) as u32;
            let r = rng.f();
            held = if r < 0.4 {
                let e = 1e-4;
                let s = (v(meas.d, meas.theta + e) - v(meas.d, meas.theta - e)).signum();
                s * lim * if rng.chance(0.3) { 1.3 } else { 1.0 }
            } else if r < 0.95 {
                rng.range(-1.2 * lim, 1.2 * lim)
            } else {
                f64::NAN
            };
        }
        hold -= 1;
        let d = m.check(&meas, held);
        match d.verdict {
            Verdict::Accept => st.accept += 1,
            Verdict::Veto => st.veto += 1,
            Verdict::Emergency => {
                st.emergency += 1;
                *st.reasons.entry(format!("{:?}", d.reason)).or_default() += 1;
            }
        }
        let covered = d.verdict != Verdict::Emergency;
        // Latency: 0, λ or in between (a little below λ: float sums of t + λ).
        let lmax = sc.violate
            * if sc.exact_latency {
                lat
            } else {
                lat * (1.0 - 1e-9)
            };
        let l = match rng.next() % 3 {
            0 => 0.0,
            1 => lmax,
            _ => rng.range(0.0, lmax),
        };
        if d.verdict == Verdict::Emergency {
            // Whether the car applies an Emergency's steering is unknown.
            if rng.chance(0.5) {
                act.issue(t, l, d.steer, 0);
            }
            if cfg.latch_emergency {
                if rng.chance(0.5) {
                    m.reset();
                    st.resets += 1;
                } else {
                    return;
                }
            }
        } else {
            act.issue(t, l, d.steer, d.command);
        }
        if sc.p_reset > 0.0 && rng.chance(sc.p_reset) {
            m.reset();
            st.resets += 1;
        }
        // The servo's speed for this period: the guaranteed rate (+0.1 %), faster, or instant.
        if let Some(r) = cfg.servo_rate {
            act.speed = match rng.next() % 4 {
                _ if sc.violate > 1.0 => r / sc.violate,
                0 | 1 => r * 1.001,
                2 => r * rng.range(1.001, 5.0),
                _ => f64::INFINITY,
            };
        }
        // The next measurement.
        let gap = if sc.jitter && rng.chance(0.5) {
            dt * rng.range(0.2, 1.0)
        } else {
            dt
        };
        let t_next = t + gap;
        // Integrate [t, t_next], splitting at the instants commands take effect.
        let mut s = t;
        while s < t_next {
            act.apply_due(s);
            let ev = act.queue.front().map_or(t_next, |q| q.0.min(t_next)).max(s);
            let mut seg = ev;
            if seg <= s {
                seg = t_next.min(s + H);
            }
            let n = (((seg - s) / H).ceil() as usize).max(1);
            let h = (seg - s) / n as f64;
            for _ in 0..n {
                let a0 = act.angle;
                let sp = act.speed;
                let tg = act.target;
                let ang = |tau: f64| match act.servo {
                    None => tg,
                    Some(_) if sp.is_infinite() => tg,
                    Some(_) => towards(a0, tg, sp * tau),
                };
                let k1 = field(x, ang(0.0));
                let k2 = field(
                    [x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]],
                    ang(0.5 * h),
                );
                let k3 = field(
                    [x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]],
                    ang(0.5 * h),
                );
                let k4 = field([x[0] + h * k3[0], x[1] + h * k3[1]], ang(h));
                x = [
                    x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
                    x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
                ];
                act.angle = ang(h);
                assert!(x[0].is_finite() && x[1].is_finite() && act.angle.is_finite());
                if covered {
                    let vx = v(x[0], x[1]);
                    st.worst = st.worst.max(vx - c);
                    if vx > c + V_TOL || x[0] * x[0] + x[1] * x[1] >= r_out * r_out {
                        st.left += 1;
                        eprintln!(
                            "{}: seed {seed}: left S_c_m at t={:.6} x={x:?} V-c={:e}",
                            sc.name,
                            s - 100.0,
                            vx - c
                        );
                        return;
                    }
                }
            }
            s = seg;
        }
        t = t_next;
    }
}

fn campaign(sc: Scenario) -> Stats {
    let mut st = Stats {
        worst: f64::NEG_INFINITY,
        ..Stats::default()
    };
    let mk = || common::with(sc.config);
    for seed in 1..=sc.runs {
        run(&sc, seed, &mut st, &mk);
    }
    eprintln!("{}: {st:?}", sc.name);
    st
}

fn base() -> Config {
    Config::default()
}

// The simulations take seconds natively, minutes under qemu: not on the aarch64 run.
macro_rules! scenario_test {
    ($name:ident, $sc:expr) => {
        #[test]
        #[cfg_attr(target_arch = "aarch64", ignore)]
        fn $name() {
            let st = campaign($sc);
            assert_eq!(st.left, 0, "{st:?}");
            assert!(st.accept + st.veto > 0, "{st:?}");
        }
    };
}

scenario_test!(
    sim_default_no_servo,
    Scenario {
        name: "default",
        config: base(),
        sensor: false,
        echo: false,
        runs: 150,
        duration: 2.0,
        p_reset: 0.01,
        jitter: true,
        exact_latency: false,
        violate: 1.0,
    }
);

scenario_test!(
    sim_servo_sensor_echo,
    Scenario {
        name: "servo 6 + sensor + echo",
        config: Config {
            servo_rate: Some(6.0),
            steer_error: 0.002,
            ..base()
        },
        sensor: true,
        echo: true,
        runs: 150,
        duration: 2.0,
        p_reset: 0.01,
        jitter: true,
        exact_latency: false,
        violate: 1.0,
    }
);

scenario_test!(
    sim_servo_no_feedback_latency_above_period,
    Scenario {
        name: "servo 6, λ 20 ms > dt 12 ms, no feedback",
        config: Config {
            servo_rate: Some(6.0),
            latency_max: 0.02,
            ..base()
        },
        sensor: false,
        echo: false,
        runs: 150,
        duration: 2.0,
        p_reset: 0.01,
        jitter: true,
        exact_latency: false,
        violate: 1.0,
    }
);

scenario_test!(
    sim_short_period_window_echo,
    Scenario {
        name: "λ 5 ms, dt 1 ms, echo",
        config: Config {
            latency_max: 0.005,
            dt_max: 0.001,
            ..base()
        },
        sensor: false,
        echo: true,
        runs: 60,
        duration: 1.0,
        p_reset: 0.002,
        jitter: true,
        exact_latency: false,
        violate: 1.0,
    }
);

scenario_test!(
    sim_ring_overflow_no_echo,
    Scenario {
        name: "λ 5 ms, dt 0.1 ms (50 in flight > 32), no echo",
        config: Config {
            latency_max: 0.005,
            dt_max: 0.0001,
            ..base()
        },
        sensor: false,
        echo: false,
        runs: 24,
        duration: 0.4,
        p_reset: 0.0005,
        jitter: true,
        exact_latency: false,
        violate: 1.0,
    }
);

scenario_test!(
    sim_ring_overflow_echo_sensor,
    Scenario {
        name: "λ 5 ms, dt 0.1 ms, echo + sensor",
        config: Config {
            latency_max: 0.005,
            dt_max: 0.0001,
            steer_error: 0.002,
            ..base()
        },
        sensor: true,
        echo: true,
        runs: 24,
        duration: 0.4,
        p_reset: 0.0005,
        jitter: true,
        exact_latency: false,
        violate: 1.0,
    }
);

scenario_test!(
    sim_ring_overflow_servo_sensor,
    Scenario {
        name: "λ 5 ms, dt 0.2 ms, servo 6, sensor",
        config: Config {
            latency_max: 0.005,
            dt_max: 0.0002,
            servo_rate: Some(6.0),
            steer_error: 0.002,
            ..base()
        },
        sensor: true,
        echo: false,
        runs: 24,
        duration: 0.4,
        p_reset: 0.0005,
        jitter: true,
        exact_latency: false,
        violate: 1.0,
    }
);

scenario_test!(
    sim_not_latched,
    Scenario {
        name: "latch off, servo 6, no feedback",
        config: Config {
            latch_emergency: false,
            servo_rate: Some(6.0),
            ..base()
        },
        sensor: false,
        echo: false,
        runs: 150,
        duration: 2.0,
        p_reset: 0.005,
        jitter: true,
        exact_latency: false,
        violate: 1.0,
    }
);

scenario_test!(
    sim_zero_latency,
    Scenario {
        name: "λ = 0, servo 6, sensor",
        config: Config {
            latency_max: 0.0,
            servo_rate: Some(6.0),
            steer_error: 0.002,
            ..base()
        },
        sensor: true,
        echo: true,
        runs: 100,
        duration: 2.0,
        p_reset: 0.01,
        jitter: true,
        exact_latency: false,
        violate: 1.0,
    }
);

scenario_test!(
    sim_period_equals_latency_exact_edges,
    Scenario {
        name: "dt = λ = 2 ms, latencies exactly λ, echo + sensor, servo",
        config: Config {
            latency_max: 0.002,
            dt_max: 0.002,
            servo_rate: Some(6.0),
            steer_error: 0.001,
            ..base()
        },
        sensor: true,
        echo: true,
        runs: 60,
        duration: 1.0,
        p_reset: 0.005,
        jitter: false,
        exact_latency: true,
        violate: 1.0,
    }
);

scenario_test!(
    sim_period_equals_latency_exact_edges_no_servo,
    Scenario {
        name: "dt = λ = 2 ms, latencies exactly λ, echo, no servo",
        config: Config {
            latency_max: 0.002,
            dt_max: 0.002,
            ..base()
        },
        sensor: false,
        echo: true,
        runs: 60,
        duration: 1.0,
        p_reset: 0.005,
        jitter: false,
        exact_latency: true,
        violate: 1.0,
    }
);

/// The judge is sensitive: with the assumptions broken (latency 15 × λ, servo at a fifth of
/// its guaranteed rate) the same hostile loop leaves S_{c_m}.
#[test]
#[cfg_attr(target_arch = "aarch64", ignore)]
fn sim_judge_detects_broken_assumptions() {
    let mut st = Stats::default();
    for sc in [
        Scenario {
            name: "BROKEN: latency 15 λ",
            config: base(),
            sensor: false,
            echo: false,
            runs: 150,
            duration: 2.0,
            p_reset: 0.0,
            jitter: false,
            exact_latency: false,
            violate: 15.0,
        },
        Scenario {
            name: "BROKEN: servo at rate / 5, no feedback",
            config: Config {
                servo_rate: Some(6.0),
                ..base()
            },
            sensor: false,
            echo: false,
            runs: 150,
            duration: 2.0,
            p_reset: 0.0,
            jitter: false,
            exact_latency: false,
            violate: 5.0,
        },
    ] {
        st.left += campaign(sc).left;
    }
    assert!(
        st.left > 0,
        "the judge never saw a run leave with the assumptions broken"
    );
}

// ---------------------------------------------------------------------------------------
// Deterministic tests of the findings.

/// The circle's equilibrium steering (κ L = 0.075): the car stays at (0, 0).
const EQ: f64 = 0.07485984;

fn at(t: f64) -> Measurement {
    Measurement::new(0.0, 0.0, VEL, KAP, t)
}

/// Regression (review, finding 1): with `latch_emergency = false` and the echo, one
/// Emergency made every later measurement `latency_exceeded`, for ever: the Emergency's
/// unknown command had a sequence number the drive controller could never echo. Unknown
/// commands are no longer counted as late, and an echo older than an Emergency pins nothing.
#[test]
fn regression_an_unlatched_emergency_with_the_echo_recovers() {
    let mut m = common::with(Config {
        latch_emergency: false,
        ..Config::default()
    });
    let d = m.check(&at(1.0), EQ);
    assert_eq!((d.verdict, d.command), (Verdict::Accept, 1));
    // One measurement out of the certified speed range: Emergency, command 0.
    let mut bad = at(1.012);
    bad.speed = 0.6;
    bad.applied = 1;
    let d = m.check(&bad, EQ);
    assert_eq!((d.verdict, d.command), (Verdict::Emergency, 0));
    // The car is fine again; the drive controller truthfully echoes command 1 (the last
    // numbered command it applied; it may or may not have applied the Emergency's steering,
    // which has no number it could echo).
    // From then on it echoes each command as it applies it (within the latency).
    let mut reasons = Vec::new();
    let mut last = 1;
    for k in 2..12 {
        let mut x = at(1.0 + 0.012 * k as f64);
        x.applied = last;
        let d = m.check(&x, EQ);
        if d.command > 0 {
            last = d.command;
        }
        reasons.push(d.reason);
    }
    assert!(
        !reasons.contains(&clfcert_monitor::Reason::LatencyExceeded),
        "{reasons:?}"
    );
    assert_eq!(
        reasons.last(),
        Some(&clfcert_monitor::Reason::None),
        "{reasons:?}"
    );
}

/// Regression (review, finding 2): measurements answered `latched` did not advance the
/// clock, so after a reset a replay of one of them was used.
#[test]
fn regression_latched_measurements_advance_the_clock() {
    let mut m = common::from_image();
    assert_eq!(m.check(&at(1.0), EQ).verdict, Verdict::Accept);
    let mut bad = at(1.012);
    bad.speed = 0.6;
    assert_eq!(m.check(&bad, EQ).verdict, Verdict::Emergency);
    for k in 2..10 {
        let d = m.check(&at(1.0 + 0.012 * k as f64), EQ);
        assert_eq!(d.reason, clfcert_monitor::Reason::Latched);
    }
    m.reset();
    // A replay of the measurement of t = 1.048 (answered `latched` above) is stale.
    let d = m.check(&at(1.048), EQ);
    assert_eq!(d.reason, clfcert_monitor::Reason::StaleMeasurement, "{d:?}");
}

/// Runs `steps` measurements at the equilibrium with period `dt` (the configured dt_max),
/// steering sensor at EQ, the echo of the last command when `echo` (with 5 ms latency, the
/// command two periods old has surely been applied), proposing EQ; then a measurement whose
/// sensor reads 0.5 rad — an angle no servo can be at (it starts at EQ, every command is EQ).
fn impossible_angle_after(config: Config, steps: usize, echo: bool) -> clfcert_monitor::Reason {
    let mut m = common::with(config);
    let dt = config.dt_max;
    let mut t = 10.0;
    let mut last = 0;
    for k in 0..steps {
        let mut x = at(t);
        x.steer = EQ;
        if echo {
            x.applied = last;
        }
        let d = m.check(&x, EQ);
        assert_eq!(d.verdict, Verdict::Accept, "step {k}: {d:?}");
        last = d.command;
        t += dt;
    }
    let mut x = at(t);
    x.steer = 0.5;
    if echo {
        x.applied = last;
    }
    m.check(&x, EQ).reason
}

/// Regression (review, finding 3): with more than 31 commands within one latency (period <
/// λ/31) the ring holds no command surely in effect: without the echo the acting set is the
/// whole range (a stated limit), but with the echo it narrows — also with a servo, whose
/// targets now come from the echo (they came from the ring alone, so never narrowed).
#[test]
fn regression_with_the_echo_the_acting_set_narrows_at_any_period() {
    use clfcert_monitor::Reason;
    let c = |dt: f64, servo: Option<f64>| Config {
        latency_max: 0.005,
        dt_max: dt,
        steer_error: 0.002,
        servo_rate: servo,
        ..Config::default()
    };
    // 25 commands per latency: caught, with and without a servo, with and without the echo.
    assert_eq!(
        impossible_angle_after(c(0.0002, None), 2000, false),
        Reason::SteeringFeedback
    );
    assert_eq!(
        impossible_angle_after(c(0.0002, Some(6.0)), 2000, false),
        Reason::SteeringFeedback
    );
    // 50 commands per latency, no servo: only the echo narrows it.
    assert_ne!(
        impossible_angle_after(c(0.0001, None), 4000, false),
        Reason::SteeringFeedback
    );
    assert_eq!(
        impossible_angle_after(c(0.0001, None), 4000, true),
        Reason::SteeringFeedback
    );
    // 50 commands per latency with the servo: without the echo the ring cannot narrow it
    // (the stated limit), with the echo it does.
    assert_ne!(
        impossible_angle_after(c(0.0001, Some(6.0)), 4000, false),
        Reason::SteeringFeedback
    );
    assert_eq!(
        impossible_angle_after(c(0.0001, Some(6.0)), 4000, true),
        Reason::SteeringFeedback
    );
}

/// Regression (review, finding 4): `new_session` refused only the current id, so an older
/// session's id (and its old clock) was accepted again. Session ids now increase.
#[test]
fn regression_an_old_session_id_is_refused() {
    let mut m = common::from_image();
    assert_eq!(m.check(&at(5.0), EQ).verdict, Verdict::Accept);
    m.new_session(1).unwrap();
    assert_eq!(m.check(&at(0.1), EQ).verdict, Verdict::Accept);
    // Session 0 again: refused, and the clock of session 1 still holds.
    assert!(m.new_session(0).is_err());
    assert!(m.new_session(1).is_err());
    assert_eq!(
        m.check(&at(0.05), EQ).reason,
        clfcert_monitor::Reason::StaleMeasurement
    );
}
