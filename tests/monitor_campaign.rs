//! The closed-loop campaign of the runtime monitor (issue 7): 10,000 short runs of the
//! kinematic bicycle on the paper's scenarios (straight, circle, avoidance), each with its
//! mission certificate, where the steering comes from a faulty source — random steering,
//! bias, stuck-at, sign flips, NaN bursts, delayed measurements — and every command goes
//! through the monitor. Measurement noise is truncated to the configured hard bound.
//!
//! With the monitor no run may leave the mission funnel S_{c_m} (V ≤ c_m and ‖x‖ < r_out at
//! every control step, d inside the certified deviation at every simulated state) or touch
//! an obstacle. The same seeds without the monitor must leave (else the campaign proves
//! nothing). Nominal runs (Algorithm 1, no fault) report the veto and Emergency rates and
//! must be accepted mostly. An Emergency stops the car (the integrator's stop): such runs
//! end there and are counted apart.
mod common;

use clfcert::conditions::Setup;
use clfcert::controllers::{Build, Controller, Observation};
use clfcert::mission::Options;
use clfcert::simulate::{Funnel, Rng, Scenario};
use clfcert::{controllers, mission, simulate};
use clfcert_cert::Params;
use clfcert_core::network::Evaluate;
use clfcert_core::network::fast::FastNet;
use clfcert_input::network::Network;
use clfcert_input::path::files::load;
use clfcert_input::path::track::Track;
use clfcert_input::vehicle::load_vehicle;
use clfcert_monitor::{Config, Measurement, Monitor, Verdict};
use rayon::prelude::*;

const DT: f64 = 0.01;
const DURATION: f64 = 3.0;
/// The hard bound on the estimate error (the monitor's `state_error`).
const BOUND: f64 = 0.005;
/// Where the simulated noise is truncated.
const TRUNC: f64 = 0.999 * BOUND;
/// V is evaluated in f64 for the judgement; its rounding error is far below this.
const V_TOL: f64 = 1e-9;

struct Mission {
    name: &'static str,
    path: clfcert_input::path::Path,
    /// Built (and the certificate re-verified) once; each run gets a reset clone.
    monitor: Monitor,
    c_m: f64,
    deviation: [f64; 2],
}

struct Fx {
    model: clfcert_input::model::Model,
    params: Params,
    missions: Vec<Mission>,
}

fn fx() -> Fx {
    let model = common::shipped("paper_car_2x6.json");
    let params = load_vehicle(&common::path("certificates/paper_car.toml")).unwrap();
    let setup = Setup::new(model.network.clone(), params.clone(), model.controller);
    let base = mission::base(&setup, Default::default());
    let missions = ["straight", "circle", "avoidance"]
        .into_iter()
        .map(|name| {
            let l = load(&common::path(&format!("paths/{name}.toml"))).unwrap();
            let config = Config {
                state_error: [BOUND, BOUND],
                latency_max: 0.001,
                dt_max: 1.2 * DT,
                ..Config::default()
            };
            // The straight scenario's start (the paper's, at the edge of the region of
            // attraction) leaves no room for the monitor's first step: its funnel is the
            // level set of the start, and the runs start well inside it.
            let opts = Options {
                monitor: (name != "straight").then_some(config),
                ..Options::default()
            };
            let c = mission::check(&setup, &base, &l.path, l.car, &opts);
            let funnel = c
                .report
                .funnel
                .clone()
                .expect("a certified mission has a funnel");
            let cert = c
                .certificate(&model, &setup, &base)
                .expect("mission certified");
            let c_m = cert.mission.as_ref().expect("mission certified").c_m;
            let monitor =
                clfcert::monitor::build(&cert, &model, &params, Some(&l.path), config).unwrap();
            Mission {
                name,
                c_m,
                deviation: [funnel.deviation.outer[0], funnel.deviation.outer[1]],
                path: l.path,
                monitor,
            }
        })
        .collect();
    Fx {
        model,
        params,
        missions,
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    None,
    Random,
    Bias,
    StuckAt,
    SignFlip,
    NanBurst,
    Delayed,
}

const FAULTS: [Fault; 6] = [
    Fault::Random,
    Fault::Bias,
    Fault::StuckAt,
    Fault::SignFlip,
    Fault::NanBurst,
    Fault::Delayed,
];

/// A steering source: Algorithm 1 with a fault.
struct Faulty {
    nominal: Box<dyn Controller>,
    fault: Fault,
    rng: Rng,
    max_steer: f64,
    k: usize,
    held: f64,
    hold: usize,
    bias: f64,
    stuck_from: usize,
    burst: usize,
    lag: usize,
    history: Vec<Observation>,
}

impl Faulty {
    fn steer(&mut self, obs: &Observation, track: &Track) -> f64 {
        self.k += 1;
        let m = self.max_steer;
        match self.fault {
            Fault::None => self.nominal.steer(obs, track),
            Fault::Random => {
                if self.hold == 0 {
                    self.held = m * (3.0 * self.rng.uniform() - 1.5);
                    self.hold = 5 + (self.rng.uniform() * 40.0) as usize;
                }
                self.hold -= 1;
                self.held
            }
            Fault::Bias => self.nominal.steer(obs, track) + self.bias,
            Fault::StuckAt => {
                let u = self.nominal.steer(obs, track);
                if self.k >= self.stuck_from {
                    self.held
                } else {
                    u
                }
            }
            Fault::SignFlip => -self.nominal.steer(obs, track),
            Fault::NanBurst => {
                if self.burst == 0 && self.rng.uniform() < 0.03 {
                    self.burst = 5 + (self.rng.uniform() * 25.0) as usize;
                }
                if self.burst > 0 {
                    self.burst -= 1;
                    return f64::NAN;
                }
                // Between bursts the source steers hard away from the path.
                m * obs.d.signum()
            }
            Fault::Delayed => {
                self.history.push(*obs);
                let i = self.history.len().saturating_sub(1 + self.lag);
                let old = self.history[i];
                1.5 * self.nominal.steer(&old, track)
            }
        }
    }
}

/// Counts of one run.
#[derive(Clone, Copy, Debug, Default)]
struct Tally {
    accept: usize,
    veto: usize,
    emergency: usize,
    /// V > c_m or ‖x‖ ≥ r_out at a control step.
    left_set: bool,
    /// The simulated estimate error exceeded the bound (never, by truncation; counted).
    over_bound: bool,
    start_emergency: bool,
    /// Emergencies by reason (the `Reason` numbers).
    why: [usize; 16],
}

/// The source, the monitor (or none) and the judge, as one controller of the simulator.
struct Harness<'a> {
    source: Faulty,
    monitor: Option<Monitor>,
    net: &'a Network,
    level: f64,
    r_out: f64,
    noise: Rng,
    t: f64,
    /// The last measurement handed to the monitor (replayed by the delayed fault).
    last: Option<Measurement>,
    tally: Tally,
    stop: bool,
}

impl Controller for Harness<'_> {
    fn name(&self) -> &str {
        "harness"
    }

    fn steer(&mut self, obs: &Observation, track: &Track) -> f64 {
        // The judge sees the true state (the simulator's measurement noise is off).
        let x = [obs.d, obs.theta];
        if self.net.value_f64(x) > self.level + V_TOL || x[0].hypot(x[1]) >= self.r_out {
            self.tally.left_set = true;
        }
        let mut noisy = *obs;
        let (nd, nt) = (0.002 * self.noise.normal(), 0.002 * self.noise.normal());
        // Truncated a little inside the bound: fl(d + n) − d can exceed |n| by an ulp of d.
        noisy.d += nd.clamp(-TRUNC, TRUNC);
        noisy.theta += nt.clamp(-TRUNC, TRUNC);
        if (noisy.d - obs.d).abs() > BOUND || (noisy.theta - obs.theta).abs() > BOUND {
            self.tally.over_bound = true;
        }
        let u = self.source.steer(&noisy, track);
        self.t += DT;
        let Some(mon) = self.monitor.as_mut() else {
            return u;
        };
        let mut m = Measurement {
            err_d: BOUND,
            err_theta: BOUND,
            ..Measurement::new(noisy.d, noisy.theta, obs.speed, obs.kappa, self.t)
        };
        if self.source.fault == Fault::Delayed && self.noise.uniform() < 0.002 {
            if let Some(old) = self.last {
                m = old; // a measurement delivered again, late
            }
        }
        self.last = Some(m);
        let d = mon.check(&m, u);
        match d.verdict {
            Verdict::Accept => self.tally.accept += 1,
            Verdict::Veto => self.tally.veto += 1,
            Verdict::Emergency => {
                self.tally.emergency += 1;
                self.tally.why[d.reason as usize] += 1;
                self.tally.start_emergency |= self.t <= 1.5 * DT;
                self.stop = true;
            }
        }
        d.steer
    }

    fn stopped(&self) -> bool {
        self.stop
    }
}

#[derive(Debug, Default)]
struct Outcome {
    runs: usize,
    left: usize,
    collided: usize,
    stopped: usize,
    over_bound: usize,
    start_emergency: usize,
    accept: usize,
    veto: usize,
    emergency: usize,
    why: [usize; 16],
}

impl Outcome {
    fn add(&mut self, r: &simulate::Run, t: &Tally) {
        self.runs += 1;
        self.left += usize::from(t.left_set || r.left_funnel || r.lost);
        self.collided += usize::from(r.collided);
        self.stopped += usize::from(r.stopped);
        self.over_bound += usize::from(t.over_bound);
        self.start_emergency += usize::from(t.start_emergency);
        self.accept += t.accept;
        self.veto += t.veto;
        self.emergency += t.emergency;
        for (a, b) in self.why.iter_mut().zip(t.why) {
            *a += b;
        }
    }

    fn rates(&self) -> (f64, f64) {
        let n = (self.accept + self.veto + self.emergency).max(1) as f64;
        (self.veto as f64 / n, self.emergency as f64 / n)
    }
}

/// One run: mission `mi`, fault, seed; with or without the monitor.
fn one(f: &Fx, mi: usize, fault: Fault, seed: u64, monitored: bool) -> (simulate::Run, Tally) {
    let mission = &f.missions[mi];
    let mut rng = Rng::new(seed);
    let net = &f.model.network;
    let mut fast = FastNet::new(net);
    // A start inside S_{c_m}, well inside (V ≤ 0.8 c_m), at a random place on the path.
    let start = loop {
        let d =
            mission.deviation[0] + rng.uniform() * (mission.deviation[1] - mission.deviation[0]);
        let th = 0.6 * (2.0 * rng.uniform() - 1.0);
        if fast.value([d, th]) <= 0.8 * mission.c_m && d.hypot(th) < f.params.r_out {
            break [d, th];
        }
    };
    let length = Track::new(&mission.path).length();
    let start_s = rng.uniform() * (length - DURATION * 0.5 - 0.2).max(0.0);
    let mut sc = Scenario::new(&f.params, start, start_s);
    sc.dt = DT;
    sc.init_noise = 0.0;
    sc.duration = Some(DURATION);
    sc.funnel = Some(Funnel {
        d: mission.deviation,
        level: mission.c_m,
        r_out: f.params.r_out,
    });
    let nominal = controllers::by_name(
        "alg1",
        &Build {
            net,
            plant: sc.plant(),
            learned: None,
            tan_u_req: None,
        },
    )
    .unwrap();
    let max_steer = f.params.max_steer;
    let source = Faulty {
        nominal,
        fault,
        max_steer,
        k: 0,
        held: max_steer
            * (0.3 + 0.7 * rng.uniform())
            * if rng.uniform() < 0.5 { -1.0 } else { 1.0 },
        hold: 0,
        bias: (0.2 + 0.6 * rng.uniform()) * if rng.uniform() < 0.5 { -1.0 } else { 1.0 },
        stuck_from: (rng.uniform() * 100.0) as usize,
        burst: 0,
        lag: 20 + (rng.uniform() * 40.0) as usize,
        history: Vec::new(),
        rng: Rng::new(rng.next_u64()),
    };
    let monitor = monitored.then(|| {
        let mut m = mission.monitor.clone();
        m.reset();
        m
    });
    let mut h = Harness {
        source,
        monitor,
        net,
        level: mission.c_m,
        r_out: f.params.r_out,
        noise: Rng::new(rng.next_u64()),
        t: 0.0,
        last: None,
        tally: Tally::default(),
        stop: false,
    };
    let run = simulate::run(&sc, &mission.path, &fast, &mut h, seed);
    (run, h.tally)
}

fn campaign(
    f: &Fx,
    faults: &[Fault],
    runs: usize,
    monitored: bool,
) -> Vec<(usize, Fault, Outcome)> {
    let mut cells = Vec::new();
    for mi in 0..f.missions.len() {
        for &fault in faults {
            cells.push((mi, fault));
        }
    }
    let per = runs.div_ceil(cells.len());
    cells
        .into_par_iter()
        .map(|(mi, fault)| {
            let mut o = Outcome::default();
            for i in 0..per {
                let seed = simulate::run_seed(0xC1F, mi * 16 + fault as usize, i);
                let (r, t) = one(f, mi, fault, seed, monitored);
                o.add(&r, &t);
            }
            (mi, fault, o)
        })
        .collect()
}

fn report(f: &Fx, what: &str, cells: &[(usize, Fault, Outcome)]) -> Outcome {
    let mut total = Outcome::default();
    eprintln!("{what}:");
    for (mi, fault, o) in cells {
        let (veto, emergency) = o.rates();
        eprintln!(
            "  {:10} {:9} runs {:5} left {:5} collided {:4} stopped {:5} start-emergency {:3} over-bound {} veto {:.3} emergency {:.4} by reason {:?}",
            f.missions[*mi].name,
            format!("{fault:?}"),
            o.runs,
            o.left,
            o.collided,
            o.stopped,
            o.start_emergency,
            o.over_bound,
            veto,
            emergency,
            o.why
        );
        total.runs += o.runs;
        total.left += o.left;
        total.collided += o.collided;
        total.stopped += o.stopped;
        total.over_bound += o.over_bound;
        total.start_emergency += o.start_emergency;
        total.accept += o.accept;
        total.veto += o.veto;
        total.emergency += o.emergency;
        for (a, b) in total.why.iter_mut().zip(o.why) {
            *a += b;
        }
    }
    eprintln!("  total {total:?}");
    total
}

#[test]
fn faulty_sources_never_leave_the_funnel_with_the_monitor() {
    let f = fx();
    let with = campaign(&f, &FAULTS, 10_000, true);
    let without = campaign(&f, &FAULTS, 10_000, false);
    let w = report(&f, "with the monitor", &with);
    let wo = report(&f, "without the monitor (same seeds)", &without);
    assert!(w.runs >= 10_000);
    // A guard on the harness itself (the monitor's assumption): fails if the truncation of
    // the simulated noise is ever loosened.
    assert_eq!(w.over_bound, 0, "the noise is truncated to the bound");
    assert_eq!(w.left, 0, "a monitored run left the funnel");
    assert_eq!(w.collided, 0, "a monitored run touched an obstacle");
    // The faults are real: without the monitor many runs leave, for every kind of fault.
    assert!(wo.left + wo.collided > wo.runs / 4, "{wo:?}");
    for fault in FAULTS {
        let left: usize = without
            .iter()
            .filter(|c| c.1 == fault)
            .map(|c| c.2.left + c.2.collided)
            .sum();
        assert!(
            left > 0,
            "{fault:?}: no unmonitored run left; the fault proves nothing"
        );
    }
    // Emergencies stop the car; they must stay the exception (delayed measurements and the
    // first step are the expected causes).
    assert!(w.stopped * 5 < w.runs, "{w:?}");
}

#[test]
fn nominal_runs_are_mostly_accepted() {
    let f = fx();
    let cells = campaign(&f, &[Fault::None], 600, true);
    let o = report(&f, "nominal (Algorithm 1, no fault)", &cells);
    let (veto, emergency) = o.rates();
    assert_eq!(o.left, 0);
    assert_eq!(o.collided, 0);
    assert!(veto < 0.05, "veto rate {veto}");
    assert!(emergency < 1e-3, "emergency rate {emergency}");
    assert!(o.accept > 0);
}
