//! `clfcert simulate`: the closed loop of a controller and the kinematic bicycle on a path,
//! in batches of seeded runs, with the metrics of the paper's Table 1.
//!
//! A run: the car starts at the scenario's start state (d₀, θ₀) — the path file's car pose
//! projected onto the path — plus Gaussian noise (σ on d and θ, paper: 0.1), in the world
//! frame; each control period dt (paper: 150 µs) the state is measured (projection onto
//! the path, optional measurement noise), the controller proposes a steering angle, which
//! is clamped to ±u_max and optionally rate-limited, and held for one RK4 step of the
//! bicycle ([`bicycle`]). A run ends when the foot point reaches the end of an open path or
//! has gone once round a closed one (or after 2·length/v + 20 s, or when |d| > 5 m: lost).
//!
//! Metrics per run: max |d|, the mean |d| after 10 m (the paper's steady-state L1 error),
//! a collision of the body (or the rear-axle point without a footprint) with an obstacle,
//! whether d left the certified funnel (the maximal ROA's certified d-range; only counted
//! for runs that start inside the ROA, others are counted apart), and the controller's
//! computation time. With a disturbance (`SimDisturbance`) each period also draws w, at
//! random or adversarially (the corner that increases V fastest). Runs are independent and seeded by (seed, controller, run), so a batch
//! is deterministic and parallel (rayon).

pub mod bicycle;
pub mod plot;

use crate::controllers::{Controller, Observation, Plant};
use clfcert_cert::{Footprint, Params, Pose};
use clfcert_core::network::fast::FastNet;
use clfcert_input::path::track::Track;
use clfcert_input::path::{Obstacle, Path};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How the disturbance of a run is chosen each control period (held over the period).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceMode {
    /// Uniform in [−a, a] × [−b, b].
    Random,
    /// The corner that increases V fastest: (a·sign V_d, b·sign V_θ) at the true state.
    Adversarial,
}

/// A disturbance of the error dynamics, ḋ += w_d (|w_d| ≤ `d`, m/s) and θ̇ += w_θ
/// (|w_θ| ≤ `theta`, rad/s): in the world frame w_d moves the car along the path's normal
/// at the foot point and w_θ turns it (docs/math.md, "Disturbance").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimDisturbance {
    pub d: f64,
    pub theta: f64,
    pub mode: DisturbanceMode,
}

impl SimDisturbance {
    /// (w_d, w_θ) for the true error state x.
    fn sample(&self, rng: &mut Rng, x: [f64; 2], net: &mut FastNet) -> [f64; 2] {
        match self.mode {
            DisturbanceMode::Random => [
                self.d * (2.0 * rng.uniform() - 1.0),
                self.theta * (2.0 * rng.uniform() - 1.0),
            ],
            DisturbanceMode::Adversarial => {
                // The signs of ∇V by central differences.
                let h = 1e-6;
                let gd = net.value([x[0] + h, x[1]]) - net.value([x[0] - h, x[1]]);
                let gt = net.value([x[0], x[1] + h]) - net.value([x[0], x[1] - h]);
                [self.d * gd.signum(), self.theta * gt.signum()]
            }
        }
    }
}

/// What a batch simulates.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The nominal start state (d₀, θ₀) and its foot point's arc length.
    pub start: [f64; 2],
    pub start_s: f64,
    pub dt: f64,
    /// σ of the Gaussian noise on the initial d and θ.
    pub init_noise: f64,
    /// σ of the Gaussian measurement noise on d and θ, truncated at `meas_bound`.
    pub meas_noise: f64,
    pub meas_bound: f64,
    /// Steering rate limit (rad/s), if any.
    pub rate_limit: Option<f64>,
    /// The speed (m/s) the car drives at (the vehicle file's nominal speed by default).
    pub speed: f64,
    pub wheelbase: f64,
    pub max_steer: f64,
    pub footprint: Option<Footprint>,
    /// The certified funnel the runs are judged against.
    pub funnel: Option<Funnel>,
    /// Record the trajectory every this many seconds (0: not at all).
    pub record: f64,
    /// End a run after this many seconds (None: 2·length/v + 20 s).
    pub duration: Option<f64>,
    /// The disturbance acting on the car (None: none).
    pub disturbance: Option<SimDisturbance>,
}

impl Scenario {
    /// A scenario on `path` for the vehicle `p`, starting at (d₀, θ₀) at arc length s₀.
    pub fn new(p: &Params, start: [f64; 2], start_s: f64) -> Scenario {
        Scenario {
            start,
            start_s,
            dt: 150e-6,
            init_noise: 0.1,
            meas_noise: 0.0,
            meas_bound: 0.0,
            rate_limit: None,
            speed: 0.5 * (p.speed.lo + p.speed.hi),
            wheelbase: 0.5 * (p.wheelbase.lo + p.wheelbase.hi),
            max_steer: p.max_steer,
            footprint: p.footprint,
            funnel: None,
            record: 0.0,
            duration: None,
            disturbance: None,
        }
    }

    pub fn plant(&self) -> Plant {
        Plant {
            wheelbase: self.wheelbase,
            max_steer: self.max_steer,
            speed: self.speed,
            dt: self.dt,
        }
    }
}

/// The certified funnel: the maximal ROA S_c (V < `level` within |x| ≤ `r_out`) and its
/// certified d-range.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Funnel {
    pub d: [f64; 2],
    pub level: f64,
    pub r_out: f64,
}

/// The result of one run.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Run {
    pub seed: u64,
    /// The initial (d, θ) after noise.
    pub start: [f64; 2],
    pub started_inside: bool,
    pub max_d: f64,
    /// Mean |d| after 10 m (None if the run is shorter).
    pub steady_l1: Option<f64>,
    pub collided: bool,
    /// d left the certified funnel (only for runs started inside the ROA).
    pub left_funnel: bool,
    pub lost: bool,
    pub completed: bool,
    /// The controller commanded a stop (a monitor's Emergency); the run ended there.
    #[serde(default)]
    pub stopped: bool,
    pub steps: usize,
    /// Seconds of simulated time.
    pub time: f64,
    /// Mean wall time of the controller per decision (s): per call, or per re-plan for an
    /// MPC (which holds its plan in between).
    pub control_time: f64,
    /// (x, y) every `record` seconds.
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub trajectory: Vec<[f64; 2]>,
}

impl Run {
    /// Safe: no collision, not lost, and inside the funnel (when it applies).
    pub fn safe(&self) -> bool {
        !self.collided && !self.lost && !self.left_funnel
    }
}

/// The workspace's seeded stream (`clfcert_core::rng`).
pub use clfcert_core::rng::Rng;

/// The seed of run `i` of controller `c` in a batch seeded with `seed`.
pub fn run_seed(seed: u64, c: usize, i: usize) -> u64 {
    let mut r =
        Rng::new(seed ^ ((c as u64) << 40) ^ (i as u64).wrapping_mul(0x2545_F491_4F6C_DD1D));
    r.next_u64()
}

/// True when the car's body (or the rear-axle point) at `p` meets an obstacle.
pub fn collides(p: &Pose, l: f64, fp: Option<&Footprint>, obstacles: &[Obstacle]) -> bool {
    // The body's rectangle in the car frame: along [−rear, L + front], across ±w/2.
    let (c, s) = (p.heading.cos(), p.heading.sin());
    let corners: Vec<[f64; 2]> = match fp {
        None => vec![[p.x, p.y]],
        Some(f) => [
            (-f.rear_overhang, -0.5 * f.width),
            (l + f.front_overhang, -0.5 * f.width),
            (l + f.front_overhang, 0.5 * f.width),
            (-f.rear_overhang, 0.5 * f.width),
        ]
        .iter()
        .map(|&(a, b)| [p.x + a * c - b * s, p.y + a * s + b * c])
        .collect(),
    };
    obstacles.iter().any(|o| match o {
        Obstacle::Circle { center, radius } => {
            if corners.len() == 1 {
                (corners[0][0] - center[0]).hypot(corners[0][1] - center[1]) <= *radius
            } else {
                point_polygon_distance(*center, &corners) <= *radius
            }
        }
        Obstacle::Polygon { vertices } => convex_overlap(&corners, vertices),
    })
}

/// Distance from q to a convex polygon (0 inside).
fn point_polygon_distance(q: [f64; 2], poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    let mut inside = true;
    let mut best = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let (px, py) = (q[0] - a[0], q[1] - a[1]);
        if ex * py - ey * px < 0.0 {
            inside = false;
        }
        let t = ((px * ex + py * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
        best = best.min((px - t * ex).hypot(py - t * ey));
    }
    if inside { 0.0 } else { best }
}

/// Separating-axis overlap test of two convex polygons (a point is a polygon of one vertex).
fn convex_overlap(a: &[[f64; 2]], b: &[[f64; 2]]) -> bool {
    let axes = |p: &[[f64; 2]]| -> Vec<[f64; 2]> {
        (0..p.len())
            .filter(|_| p.len() > 1)
            .map(|i| {
                let (u, v) = (p[i], p[(i + 1) % p.len()]);
                [-(v[1] - u[1]), v[0] - u[0]]
            })
            .collect()
    };
    let proj = |p: &[[f64; 2]], ax: [f64; 2]| {
        p.iter()
            .map(|v| v[0] * ax[0] + v[1] * ax[1])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
    };
    !axes(a).into_iter().chain(axes(b)).any(|ax| {
        let (p, q) = (proj(a, ax), proj(b, ax));
        p.1 < q.0 || q.1 < p.0
    })
}

/// Simulates one run.
pub fn run(sc: &Scenario, path: &Path, net: &FastNet, ctrl: &mut dyn Controller, seed: u64) -> Run {
    let track = Track::new(path);
    let mut net = net.clone();
    let mut rng = Rng::new(seed);
    ctrl.reset();
    let d0 = sc.start[0] + sc.init_noise * rng.normal();
    let t0 = sc.start[1] + sc.init_noise * rng.normal();
    let (foot0, _) = track.at(sc.start_s);
    let n = [-foot0.heading.sin(), foot0.heading.cos()];
    let mut pose = Pose {
        x: foot0.x + d0 * n[0],
        y: foot0.y + d0 * n[1],
        heading: foot0.heading + t0,
    };
    let inside = |x: [f64; 2], net: &mut FastNet| match sc.funnel {
        Some(f) => x[0].hypot(x[1]) <= f.r_out && net.value(x) < f.level,
        None => false,
    };
    let mut r = Run {
        seed,
        start: [d0, t0],
        started_inside: inside([d0, t0], &mut net),
        ..Run::default()
    };
    let length = track.length();
    let t_max = sc.duration.unwrap_or(2.0 * length / sc.speed + 20.0);
    let mut s_prev = sc.start_s;
    let mut travelled = 0.0;
    let mut u_prev = 0.0;
    let mut steady = (0.0, 0usize);
    let mut ctrl_time = 0.0;
    let mut next_record = 0.0;
    let mut time = 0.0;
    let obstacles = &path.obstacles;
    loop {
        let foot = track.follow(pose.pos(), pose.heading, Some(s_prev), 1.0);
        // Arc length travelled (a closed path wraps).
        let mut ds = foot.s - s_prev;
        if path.closed {
            if ds > 0.5 * length {
                ds -= length;
            } else if ds < -0.5 * length {
                ds += length;
            }
        }
        travelled += ds;
        s_prev = foot.s;
        let d_abs = foot.d.abs();
        r.max_d = r.max_d.max(d_abs);
        if travelled >= 10.0 {
            steady.0 += d_abs;
            steady.1 += 1;
        }
        if let Some(f) = sc.funnel {
            if r.started_inside && !(f.d[0] <= foot.d && foot.d <= f.d[1]) {
                r.left_funnel = true;
            }
        }
        if !obstacles.is_empty() && collides(&pose, sc.wheelbase, sc.footprint.as_ref(), obstacles)
        {
            r.collided = true;
        }
        if sc.record > 0.0 && time >= next_record {
            r.trajectory.push([pose.x, pose.y]);
            next_record += sc.record;
        }
        let done_open = !path.closed && (foot.at_end || foot.s >= length - 1e-9);
        let done_closed = path.closed && travelled >= length;
        if done_open || done_closed {
            r.completed = true;
            break;
        }
        if d_abs > 5.0 {
            r.lost = true;
            break;
        }
        if time > t_max {
            break;
        }
        // Measure, control, act.
        let noise = |rng: &mut Rng| {
            if sc.meas_noise > 0.0 {
                (sc.meas_noise * rng.normal()).clamp(-sc.meas_bound, sc.meas_bound)
            } else {
                0.0
            }
        };
        let obs = Observation {
            pose,
            s: foot.s,
            d: foot.d + noise(&mut rng),
            theta: foot.theta + noise(&mut rng),
            kappa: foot.kappa,
            speed: sc.speed,
        };
        let t = std::time::Instant::now();
        let mut u = ctrl.steer(&obs, &track);
        ctrl_time += t.elapsed().as_secs_f64();
        if ctrl.stopped() {
            r.stopped = true;
            break;
        }
        if !u.is_finite() {
            u = 0.0;
        }
        u = u.clamp(-sc.max_steer, sc.max_steer);
        if let Some(rate) = sc.rate_limit {
            let du = rate * sc.dt;
            u = u.clamp(u_prev - du, u_prev + du);
        }
        u_prev = u;
        let dist = match &sc.disturbance {
            None => bicycle::CALM,
            Some(w) => {
                let [wd, wt] = w.sample(&mut rng, [foot.d, foot.theta], &mut net);
                let path_heading = pose.heading - foot.theta;
                [-wd * path_heading.sin(), wd * path_heading.cos(), wt]
            }
        };
        pose = bicycle::step(pose, sc.speed, sc.wheelbase, u, sc.dt, &dist);
        time += sc.dt;
        r.steps += 1;
    }
    r.time = time;
    r.steady_l1 = (steady.1 > 0).then(|| steady.0 / steady.1 as f64);
    let decisions = ctrl.decisions().unwrap_or(r.steps);
    r.control_time = if decisions > 0 {
        ctrl_time / decisions as f64
    } else {
        0.0
    };
    r
}

/// Summary of a controller's batch (one row of Table 1).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    pub controller: String,
    pub runs: usize,
    /// Mean over runs of the mean computation time per decision (ms).
    pub time_ms: f64,
    pub safe: usize,
    pub collisions: usize,
    pub funnel_exits: usize,
    pub lost: usize,
    /// Runs whose noisy start lay outside the ROA (no funnel guarantee).
    pub started_outside: usize,
    pub mean_max_d: f64,
    pub max_max_d: f64,
    pub mean_steady_l1: Option<f64>,
}

/// Summarises runs.
pub fn row(controller: &str, runs: &[Run]) -> Row {
    let n = runs.len().max(1) as f64;
    let steady: Vec<f64> = runs.iter().filter_map(|r| r.steady_l1).collect();
    Row {
        controller: controller.to_string(),
        runs: runs.len(),
        time_ms: runs.iter().map(|r| r.control_time).sum::<f64>() / n * 1e3,
        safe: runs.iter().filter(|r| r.safe()).count(),
        collisions: runs.iter().filter(|r| r.collided).count(),
        funnel_exits: runs.iter().filter(|r| r.left_funnel).count(),
        lost: runs.iter().filter(|r| r.lost).count(),
        started_outside: runs.iter().filter(|r| !r.started_inside).count(),
        mean_max_d: runs.iter().map(|r| r.max_d).sum::<f64>() / n,
        max_max_d: runs.iter().map(|r| r.max_d).fold(0.0, f64::max),
        mean_steady_l1: (!steady.is_empty())
            .then(|| steady.iter().sum::<f64>() / steady.len() as f64),
    }
}

/// How many runs of each controller, and the batch's seed.
#[derive(Clone, Copy, Debug)]
pub struct Seeds {
    pub runs: usize,
    pub seed: u64,
}

/// Runs `runs` seeded runs of each controller (built by `make`) in parallel; the runs of
/// controller c are seeded by [`run_seed`]`(seed, c, i)`. `tick` is called after each run.
pub fn batch<F>(
    sc: &Scenario,
    path: &Path,
    net: &FastNet,
    names: &[String],
    make: F,
    Seeds { runs, seed }: Seeds,
    tick: &(dyn Fn() + Sync),
) -> Vec<(String, Vec<Run>)>
where
    F: Fn(&str) -> Box<dyn Controller> + Sync,
{
    names
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let rs: Vec<Run> = (0..runs)
                .into_par_iter()
                .map(|i| {
                    let mut ctrl = make(name);
                    let r = run(sc, path, net, ctrl.as_mut(), run_seed(seed, c, i));
                    tick();
                    r
                })
                .collect();
            (name.clone(), rs)
        })
        .collect()
}
