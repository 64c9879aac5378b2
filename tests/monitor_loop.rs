//! The monitor in a real control loop (issue 20): the car's error dynamics integrated
//! finely between measurements, the steering actuated as the monitor's configuration says it
//! may be — each command taking effect after a random latency up to `latency_max`, in the
//! order issued, a servo slewing at its rate towards the command in force — measurements
//! taken on a fixed period (exactly `dt_max`, or shorter than the latency), with estimate
//! noise at the configured bound, the steering sensor and the command echo where the
//! configuration has them, and the nominal Algorithm 1 proposing every command.
//!
//! Per configuration it reports the accept / veto / emergency rates and the fraction of runs
//! that end in an Emergency, and asserts that no run leaves S_{c_m} (V ≤ c_m and ‖x‖ < r_out
//! at every integration step) and that the runs stay live. It also measures how close to
//! c_m a start may be for the first check to pass, and checks that every shipped certified
//! mission's start passes it.
mod common;

use clfcert::controllers::Plant as Nominal;
use clfcert::controllers::alg1::Alg1;
use clfcert::mission::{self, Options};
use clfcert::simulate::Rng;
use clfcert_cert::Params;
use clfcert_core::network::fast::FastNet;
use clfcert_input::network::Network;
use clfcert_input::path::files::load;
use clfcert_input::path::track::Track;
use clfcert_monitor::{Config, Guard, Measurement, Monitor, Verdict};
use rayon::prelude::*;

const DURATION: f64 = 3.0;
/// Integration step of the true dynamics (s).
const H: f64 = 1e-4;
/// V is judged in f64; its rounding error is far below this.
const V_TOL: f64 = 1e-9;

/// How the car's loop is run, beyond the monitor's configuration.
#[derive(Clone, Copy, Debug)]
struct Loop {
    name: &'static str,
    config: Config,
    /// The measurement period (s).
    period: f64,
    /// Whether the measurement carries the steering sensor's angle and the command echo.
    feedback: bool,
    /// Proposals from a faulty source (random angles up to 1.5 × the lock, held for 5–45
    /// periods) instead of Algorithm 1.
    faulty: bool,
}

fn loops() -> Vec<Loop> {
    let base = Config::default();
    let servo = Config {
        servo_rate: Some(6.0),
        ..base
    };
    let fast = Config {
        latency_max: 0.005,
        dt_max: 0.001,
        steer_error: 0.002,
        ..base
    };
    vec![
        Loop {
            name: "default, period = dt_max",
            config: base,
            period: base.dt_max,
            feedback: false,
            faulty: false,
        },
        Loop {
            name: "servo 6 rad/s",
            config: servo,
            period: base.dt_max,
            feedback: false,
            faulty: false,
        },
        Loop {
            name: "servo 6 rad/s + feedback",
            config: Config {
                steer_error: 0.002,
                ..servo
            },
            period: base.dt_max,
            feedback: true,
            faulty: false,
        },
        Loop {
            name: "period 1 ms < latency 5 ms + feedback",
            config: fast,
            period: fast.dt_max,
            feedback: true,
            faulty: false,
        },
        Loop {
            name: "period 1 ms < latency 5 ms, no feedback",
            config: Config {
                steer_error: 0.0,
                ..fast
            },
            period: fast.dt_max,
            feedback: false,
            faulty: false,
        },
    ]
}

/// The loops of [`loops`] with a faulty source.
fn faulty_loops() -> Vec<Loop> {
    loops()
        .into_iter()
        .map(|l| Loop { faulty: true, ..l })
        .collect()
}

struct Fx {
    net: Network,
    params: Params,
    missions: Vec<(String, clfcert_input::path::Path, f64, [f64; 2])>,
}

/// The shipped missions that are certified with the monitor's default configuration:
/// (name, path, c_m, start state).
/// Also the monitors without the mission's start step.
fn fx(config: &Config) -> (Fx, Vec<Monitor>, Vec<Monitor>) {
    let mut model = common::shipped("paper_car_2x6.json");
    model.controller = None; // as in the shared mission base
    let b = common::mission_base("certificates/paper_car.toml");
    let opts = Options {
        monitor: Some(*config),
        ..Options::default()
    };
    let mut missions = Vec::new();
    let mut monitors = Vec::new();
    let mut bare = Vec::new();
    for name in ["circle", "avoidance"] {
        let l = load(&common::path(&format!("paths/{name}.toml"))).unwrap();
        let c = mission::check(&b.setup, &b.base, &l.path, l.car, &opts);
        let cert = c
            .certificate(&model, &b.setup, &b.base)
            .unwrap_or_else(|| panic!("{name}: {:?}", c.report.reasons));
        let m = cert.mission.as_ref().unwrap();
        let start = c.report.projection.state;
        let monitor =
            clfcert::monitor::build(&cert, &model, &b.setup.params, Some(&l.path), *config)
                .unwrap();
        missions.push((name.to_string(), l.path, m.c_m, start));
        monitors.push(monitor);
        let guard = Guard {
            start: None,
            ..Guard::from_audited(&cert).unwrap()
        };
        bare.push(Monitor::new(model.network.clone(), guard, *config).unwrap());
    }
    let f = Fx {
        net: model.network.clone(),
        params: b.setup.params.clone(),
        missions,
    };
    (f, monitors, bare)
}

/// The steering actuator: commands in force after their latency, in order, and the servo.
struct Actuator {
    /// (time it takes effect, angle, command number), in order.
    queue: Vec<(f64, f64, u64)>,
    /// The command in force and its number.
    target: f64,
    applied: u64,
    /// The steering angle now.
    angle: f64,
    rate: Option<f64>,
}

impl Actuator {
    fn issue(&mut self, at: f64, u: f64, command: u64) {
        // In order: never before the previous command's effect.
        let at = self.queue.last().map_or(at, |q| q.0.max(at));
        self.queue.push((at, u, command));
    }

    /// The commands due by time `t` take effect.
    fn apply(&mut self, t: f64) {
        while let Some(&(at, u, c)) = self.queue.first() {
            if at > t {
                break;
            }
            self.target = u;
            self.applied = c;
            self.queue.remove(0);
        }
        if self.rate.is_none() {
            self.angle = self.target;
        }
    }

    /// At time `t`, the angle moves for `h`.
    fn step(&mut self, t: f64, h: f64) {
        self.apply(t);
        self.angle = match self.rate {
            None => self.target,
            Some(r) => {
                let step = r * h;
                self.angle + (self.target - self.angle).clamp(-step, step)
            }
        };
    }
}

/// The Frenet error dynamics (d, θ, s) at speed v, wheelbase l, steering δ.
fn field(x: [f64; 3], v: f64, l: f64, delta: f64, track: &Track) -> [f64; 3] {
    let k = track.at(x[2]).1;
    let along = v * x[1].cos() / (1.0 - x[0] * k);
    [v * x[1].sin(), v * delta.tan() / l - k * along, along]
}

fn rk4(x: [f64; 3], v: f64, l: f64, delta: f64, track: &Track) -> [f64; 3] {
    let add =
        |a: [f64; 3], b: [f64; 3], s: f64| [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]];
    let k1 = field(x, v, l, delta, track);
    let k2 = field(add(x, k1, H / 2.0), v, l, delta, track);
    let k3 = field(add(x, k2, H / 2.0), v, l, delta, track);
    let k4 = field(add(x, k3, H), v, l, delta, track);
    std::array::from_fn(|i| x[i] + H / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

#[derive(Clone, Copy, Debug, Default)]
struct Tally {
    accept: usize,
    veto: usize,
    emergency: usize,
    runs: usize,
    ended_in_emergency: usize,
    left: usize,
    why: [usize; 16],
}

impl Tally {
    fn add(&mut self, o: &Tally) {
        self.accept += o.accept;
        self.veto += o.veto;
        self.emergency += o.emergency;
        self.runs += o.runs;
        self.ended_in_emergency += o.ended_in_emergency;
        self.left += o.left;
        for (a, b) in self.why.iter_mut().zip(o.why) {
            *a += b;
        }
    }

    fn rates(&self) -> [f64; 3] {
        let n = (self.accept + self.veto + self.emergency).max(1) as f64;
        [self.accept, self.veto, self.emergency].map(|c| c as f64 / n)
    }
}

/// A bound-hugging noise sample in [−0.999 e, 0.999 e]: the extremes half of the time.
fn noise(rng: &mut Rng, e: f64) -> f64 {
    let x = if rng.uniform() < 0.5 {
        if rng.uniform() < 0.5 { -1.0 } else { 1.0 }
    } else {
        2.0 * rng.uniform() - 1.0
    };
    0.999 * e * x
}

/// One run of loop `lp` on mission `mi` from `start` (d, θ).
fn run(f: &Fx, monitor: &Monitor, lp: &Loop, mi: usize, start: [f64; 2], seed: u64) -> Tally {
    let (_, path, c_m, _) = &f.missions[mi];
    let track = Track::new(path);
    let p = &f.params;
    let (v, l) = (p.speed.lo, p.wheelbase.lo);
    let mut fast = FastNet::new(&f.net);
    let mut rng = Rng::new(seed);
    let mut mon = monitor.clone();
    mon.reset();
    let mut nominal = Alg1::new(
        &f.net,
        Nominal {
            wheelbase: l,
            max_steer: p.max_steer,
            speed: v,
            dt: lp.period,
        },
        None,
    );
    // The angle at the start is unknown to the monitor; the car starts with its wheels
    // within 0.05 rad of straight (an integrator centres them before a run).
    let a0 = 0.05 * (2.0 * rng.uniform() - 1.0);
    let mut act = Actuator {
        queue: Vec::new(),
        target: a0,
        applied: 0,
        angle: a0,
        // The configured rate is the servo's guaranteed one: the real servo is a little
        // faster (the simulation's rounding must not make it slower).
        rate: lp.config.servo_rate.map(|r| r * 1.001),
    };
    let mut x = [start[0], start[1], 0.0];
    let mut tally = Tally {
        runs: 1,
        ..Tally::default()
    };
    let steps = (DURATION / lp.period).round() as u64;
    let sub = (lp.period / H).round() as u64;
    let [ed, et] = lp.config.state_error;
    let (mut held, mut hold) = (0.0, 0usize);
    for k in 0..steps {
        // Times as an integrator makes them: k times the period.
        let t = k as f64 * lp.period;
        act.apply(t);
        let k_here = track.at(x[2]).1;
        let mut m = Measurement::new(
            x[0] + noise(&mut rng, ed),
            x[1] + noise(&mut rng, et),
            v,
            k_here,
            t,
        );
        if lp.feedback {
            m.steer = act.angle + noise(&mut rng, lp.config.steer_error);
            m.applied = act.applied;
        }
        let u = if lp.faulty {
            if hold == 0 {
                held = p.max_steer * (3.0 * rng.uniform() - 1.5);
                hold = 5 + (rng.uniform() * 40.0) as usize;
            }
            hold -= 1;
            held
        } else {
            nominal.choose(m.d, m.theta, m.kappa, v).atan()
        };
        let d = mon.check(&m, u);
        match d.verdict {
            Verdict::Accept => tally.accept += 1,
            Verdict::Veto => tally.veto += 1,
            Verdict::Emergency => {
                tally.emergency += 1;
                tally.why[d.reason as usize] += 1;
                tally.ended_in_emergency = 1;
                break; // the car stops
            }
        }
        let lag = lp.config.latency_max * rng.uniform();
        act.issue(t + lag, d.steer, d.command);
        for j in 0..sub {
            let now = t + j as f64 * H;
            act.step(now, H);
            x = rk4(x, v, l, act.angle, &track);
            if fast.value([x[0], x[1]]) > c_m + V_TOL || x[0].hypot(x[1]) >= p.r_out {
                tally.left = 1;
            }
        }
    }
    tally
}

/// Random starts with V ≤ 0.6 c_m (a start closer to c_m needs more than the first step's
/// margin, see `start_margin_is_close_to_the_unavoidable_one`), and the mission's own start.
fn starts(f: &Fx, mi: usize, n: usize, seed: u64) -> Vec<[f64; 2]> {
    let mut fast = FastNet::new(&f.net);
    let (_, _, c_m, start) = &f.missions[mi];
    let mut rng = Rng::new(seed);
    let mut out = vec![*start];
    while out.len() < n {
        let x = [
            0.6 * (2.0 * rng.uniform() - 1.0),
            0.8 * (2.0 * rng.uniform() - 1.0),
        ];
        if fast.value(x) <= 0.6 * c_m {
            out.push(x);
        }
    }
    out
}

fn campaign(lp: &Loop, runs_per_mission: usize) -> Tally {
    let (f, monitors, _) = fx(&lp.config);
    let jobs: Vec<(usize, [f64; 2], u64)> = (0..f.missions.len())
        .flat_map(|mi| {
            starts(&f, mi, runs_per_mission, 0x5EED + mi as u64)
                .into_iter()
                .enumerate()
                .map(move |(i, s)| (mi, s, (mi * 100_003 + i) as u64))
        })
        .collect();
    let tallies: Vec<Tally> = jobs
        .par_iter()
        .map(|&(mi, s, seed)| run(&f, &monitors[mi], lp, mi, s, seed))
        .collect();
    let mut total = Tally::default();
    for t in &tallies {
        total.add(t);
    }
    let [a, v, e] = total.rates();
    eprintln!(
        "{}{:40} runs {:4} left {} ended in emergency {:4} ({:.2} %) accept {:.4} veto {:.4} emergency {:.5} emergencies by reason {:?}",
        if lp.faulty { "faulty: " } else { "" },
        lp.name,
        total.runs,
        total.left,
        total.ended_in_emergency,
        100.0 * total.ended_in_emergency as f64 / total.runs as f64,
        a,
        v,
        e,
        total.why
    );
    total
}

/// Every configuration: no exit; the nominal loop never stops; the 6 rad/s servo and the
/// period shorter than the latency stay live (< 1 % of runs end in an Emergency).
#[test]
fn nominal_loops_stay_in_the_set_and_live() {
    for lp in loops() {
        let t = campaign(&lp, 150);
        assert_eq!(t.left, 0, "{}: a run left S_c_m", lp.name);
        assert!(
            t.ended_in_emergency * 100 < t.runs,
            "{}: {} of {} runs ended in an Emergency ({:?})",
            lp.name,
            t.ended_in_emergency,
            t.runs,
            t.why
        );
    }
}

/// The level at which a start passes the monitor's first check, measured: along 16 rays from
/// the origin, the largest start x0 whose first check (no history: the steering acting is
/// unknown) passes, as the margin 1 − V(x0)/c_m; against the margin no sound monitor can
/// avoid, that of the largest x0 with V ≤ c_m on the measurement box x0 ± state_error grown
/// by what the car can reach within latency_max under any steering (sampled densely). Without a mission start box (the mission's own start is covered by
/// its c_m, see below).
#[test]
fn start_margin_is_close_to_the_unavoidable_one() {
    let config = Config::default();
    let (f, _, bare) = fx(&config);
    let mut fast = FastNet::new(&f.net);
    // What the car can reach within the latency under a steering the monitor cannot know.
    let p = &f.params;
    let lat = config.latency_max;
    let [ed, et] = config.state_error;
    let (ed, et) = (
        ed + p.speed.hi * lat,
        et + p.speed.hi * lat * (p.max_steer.tan() / p.wheelbase.lo + p.curvature.mag() * 1.01),
    );
    for (mi, (name, _, c_m, _)) in f.missions.iter().enumerate() {
        let mut guard_mon = bare[mi].clone();
        let mut margins = Vec::new();
        for k in 0..16 {
            let a = k as f64 * std::f64::consts::PI / 8.0;
            let dir = [a.cos(), a.sin()];
            let at = |r: f64| [r * dir[0], r * dir[1]];
            let passes = |r: f64, mon: &mut Monitor| {
                let x = at(r);
                let mut m = mon.clone();
                m.reset();
                let kappa = m.plant().kappa.lo;
                let meas = Measurement::new(x[0], x[1], f.params.speed.lo, kappa, 0.0);
                m.check(&meas, 0.0).verdict != Verdict::Emergency
            };
            let mut sound = |r: f64| {
                let x = at(r);
                (0..=20).all(|i| {
                    (0..=20).all(|j| {
                        let p = [
                            x[0] + ed * (i as f64 / 10.0 - 1.0),
                            x[1] + et * (j as f64 / 10.0 - 1.0),
                        ];
                        fast.value(p) <= *c_m
                    })
                })
            };
            let bisect = |ok: &mut dyn FnMut(f64) -> bool| {
                let (mut lo, mut hi) = (0.0, f.params.r_out);
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if ok(mid) { lo = mid } else { hi = mid }
                }
                lo
            };
            let r_mon = bisect(&mut |r| passes(r, &mut guard_mon));
            let r_sound = bisect(&mut sound);
            let mut fv = FastNet::new(&f.net);
            let m_mon = 1.0 - fv.value(at(r_mon)) / c_m;
            let m_sound = 1.0 - fv.value(at(r_sound)) / c_m;
            margins.push((m_mon, m_sound));
        }
        let worst = margins.iter().map(|m| m.0).fold(0.0, f64::max);
        let worst_sound = margins.iter().map(|m| m.1).fold(0.0, f64::max);
        let overhead = margins.iter().map(|m| m.0 - m.1).fold(0.0, f64::max);
        eprintln!(
            "{name}: c_m {c_m:.5}: start margin of the monitor's first check up to {:.2} % (the unavoidable one up to {:.2} %, overhead up to {:.2} points)",
            100.0 * worst,
            100.0 * worst_sound,
            100.0 * overhead
        );
        assert!(overhead < 0.025, "{name}: overhead {overhead}");
        assert!(worst < 0.15, "{name}: margin {worst}");
    }
}

/// Every shipped mission certified with the monitor's default configuration (point car and
/// car with its body): the monitor's first check at the start passes — for measurements
/// anywhere within the state error of the start and any proposal — by the start step
/// its c_m was chosen for.
#[test]
fn every_shipped_certified_missions_start_passes_the_first_check() {
    let config = Config::default();
    let mut model = common::shipped("paper_car_2x6.json");
    model.controller = None;
    let mut certified = 0;
    for vehicle in [
        "certificates/paper_car.toml",
        "certificates/paper_car_body.toml",
    ] {
        let b = common::mission_base(vehicle);
        for entry in std::fs::read_dir(common::path("paths")).unwrap() {
            let file = entry.unwrap().path();
            let l = load(&file).unwrap();
            let c = mission::check(&b.setup, &b.base, &l.path, l.car, &Options::default());
            let Some(cert) = c.certificate(&model, &b.setup, &b.base) else {
                continue;
            };
            certified += 1;
            let mon =
                clfcert::monitor::build(&cert, &model, &b.setup.params, Some(&l.path), config)
                    .unwrap();
            assert!(mon.summary().start_covered, "{}", file.display());
            let x0 = c.report.projection.state;
            let [ed, et] = config.state_error;
            let kappa = c.report.projection.kappa;
            for (sd, st) in [
                (0.0, 0.0),
                (1.0, 1.0),
                (-1.0, 1.0),
                (1.0, -1.0),
                (-1.0, -1.0),
            ] {
                for u in [-0.78, 0.0, 0.5] {
                    let mut m = mon.clone();
                    let meas = Measurement::new(
                        x0[0] + 0.999 * ed * sd,
                        x0[1] + 0.999 * et * st,
                        b.setup.params.speed.lo,
                        kappa.clamp(m.plant().kappa.lo, m.plant().kappa.hi),
                        0.0,
                    );
                    let d = m.check(&meas, u);
                    assert_ne!(d.verdict, Verdict::Emergency, "{}: {d:?}", file.display());
                }
            }
        }
    }
    assert!(certified >= 8, "{certified} certified missions");
}

/// Faulty proposals through the same loops: the monitor keeps every run in S_{c_m} (runs end
/// at an Emergency, the car's stop), and the faults are real: it vetoes.
#[test]
fn faulty_proposals_never_leave_the_set() {
    for lp in faulty_loops() {
        let t = campaign(&lp, 100);
        assert_eq!(t.left, 0, "{}: a run left S_c_m", lp.name);
        assert!(t.veto > 0, "{}: nothing vetoed", lp.name);
    }
}
