//! The runtime safety monitor: gates every steering command on the car, accepting it only
//! when a proof over the coming step keeps the state in the certified set S_{c_m}
//! (docs/math.md, "Sampled control: what the runtime monitor proves"; docs/monitor.md).
//!
//! This crate is what runs on the car: the check, its construction, the process loop and
//! the C ABI (`include/clfcert_monitor.h`), on the portable arithmetic of `clfcert-core`.
//! It links no solver, no MPFR/GMP and no C++, and allocates nothing after construction.
//!
//! A monitor is built from a certificate that a full audit found valid (for a mission: the
//! mission certificate, so the level guarded is the c_m the obstacle clearance was computed
//! for): either by `clfcert monitor`, which runs the independent checker itself, or here
//! from a [monitor image](image) that `clfcert monitor-image` writes after that audit and
//! that binds the model, the network as parsed, the certificate, the path and the
//! configuration by SHA-256 (and, with the station's key, an Ed25519 signature). It holds
//! the level, the parameter ranges the certificate was proved for and the configured
//! assumptions; nothing in [`Monitor::check`] can widen them.
//!
//! Each check ([`check`](Monitor::check), docs/monitor.md "The proof of one step") works out
//! which steering angles may act ([`acting`]: the commands issued, their latency and order,
//! the servo, the steering sensor and the echo), then proves for the proposed command u, over
//! the certified speed, wheelbase and curvature ranges P, two phases: until u takes effect
//! (at most `latency_max`) any of those angles or u, then u (with a servo, still the hull) up
//! to the period's horizon ([`time::horizon`]):
//! 1. reach boxes R_a, R_b by first-order Picard enclosures (B the measurement box, F the
//!    interval extension of the Frenet dynamics), so the state stays in R = R_a ∪ R_b;
//! 2. R ⊂ {‖x‖ < r_out} and |d|·κ_max < 1 on R;
//! 3. per phase (a) V ≤ c_m on its box, or (b) ∇V·f ≤ −δ_s on it with V ≤ c_m at the phase's
//!    start (for the first phase the induction hypothesis: the previous step's proof covers
//!    this instant).
//!
//! All arithmetic is [`Ivl`] (round to nearest, one ulp outward) with the elementary
//! enclosures of `clfcert_core::elementary` built from + − × only: sound on any IEEE binary64
//! platform without flush-to-zero, which [`Monitor::new`] checks. No inari, no libm in the
//! proof. `check` allocates nothing and does bounded work: at most 1 + 31 proofs of at most
//! `PICARD` iterations.

pub mod acting;
mod check;
pub mod config;
pub mod ffi;
pub mod guard;
pub mod image;
pub mod keys;
pub mod link;
pub mod proof;
pub mod serve;
pub mod time;
pub mod wire;

pub use config::Config;
pub use guard::Guard;

use acting::History;
use clfcert_core::arith::Ivl;
use clfcert_core::network::Workspace;
use clfcert_input::network::Network;
pub use proof::{Plant, StartCell, StartStep, start_step};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a monitor could not be built.
#[derive(Debug, Error)]
pub enum MonitorError {
    #[error("the certificate does not re-verify against the model, vehicle and path: {0}")]
    InvalidCertificate(String),
    #[error("the certificate certifies no level to guard: {0}")]
    NoLevel(String),
    #[error("this platform's arithmetic is not IEEE binary64 with round-to-nearest and subnormals")]
    Arithmetic,
    #[error("configuration: {0}")]
    Config(String),
    /// A file could not be read or parsed.
    #[error("{0}")]
    Input(String),
    /// The monitor image does not bind these files, or its tag is wrong.
    #[error("the monitor image does not match: {0}")]
    Image(String),
}

/// A measurement: the estimated error state and its hard error bound, the speed and its
/// error bound, the path curvature, the time it was taken (s, monotonic), and optionally the
/// steering feedback: the measured steering angle with its error bound, and the sequence
/// number of the last command the drive controller applied (its echo of
/// [`Decision::command`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[repr(C)]
pub struct Measurement {
    pub d: f64,
    pub theta: f64,
    pub speed: f64,
    pub kappa: f64,
    pub t: f64,
    /// Bound on |d̂ − d| and |θ̂ − θ| for this estimate (the larger of this and the
    /// configured bound is used).
    pub err_d: f64,
    pub err_theta: f64,
    /// Bound on |v̂ − v| (m/s); the larger of this and the configured `speed_error` is used.
    pub err_speed: f64,
    /// The measured steering angle (rad) at time `t`, NaN when there is no steering sensor.
    pub steer: f64,
    /// Bound on the steering sensor's error (rad); the larger of this and `steer_error`.
    pub err_steer: f64,
    /// The sequence number of the last command applied by time `t`, not later (0: no echo):
    /// the monitor takes that command to be the one in force at `t`.
    pub applied: u64,
}

impl Measurement {
    /// A measurement of state (d, θ) at speed v and curvature κ at time t, with no error
    /// bounds of its own (the configured ones apply) and no steering feedback.
    pub fn new(d: f64, theta: f64, speed: f64, kappa: f64, t: f64) -> Measurement {
        Measurement {
            d,
            theta,
            speed,
            kappa,
            t,
            err_d: 0.0,
            err_theta: 0.0,
            err_speed: 0.0,
            steer: f64::NAN,
            err_steer: 0.0,
            applied: 0,
        }
    }
}

/// The decision's kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u32)]
pub enum Verdict {
    /// Apply the proposed command.
    Accept = 0,
    /// Apply `steer` (a certified fallback) instead.
    Veto = 1,
    /// No certified input: command the configured stop, steering `steer` (the best
    /// certified one known) while braking.
    Emergency = 2,
}

/// Why a command was not accepted. Stable numbers (the C ABI uses them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u32)]
pub enum Reason {
    None = 0,
    /// The measurement box is not proved inside S_{c_m}, and no induction covers it.
    OutsideCertifiedSet = 1,
    /// The proposed command could leave S_{c_m} within the step.
    WouldLeave = 2,
    SpeedOutOfRange = 3,
    CurvatureOutOfRange = 4,
    NonFiniteInput = 5,
    /// Not newer than the previous measurement, or too old to continue the induction.
    StaleMeasurement = 6,
    /// The measurement box misses the previous step's reach box.
    MeasurementJump = 7,
    /// No candidate steering could be certified.
    NoCertifiedInput = 8,
    /// The proposed steering exceeds the certified limit: `steer` is the clamped command.
    SteeringOutOfRange = 9,
    /// The thread's floating-point environment is no longer IEEE round-to-nearest with
    /// subnormals (checked on every call).
    ArithmeticFault = 10,
    /// A datagram the authenticated link refused (wrong peer, framing, tag, replay or
    /// order): answered unauthenticated, nothing changed.
    LinkRejected = 11,
    /// An Emergency was answered before and the monitor latches it (`latch_emergency`):
    /// nothing is accepted until a reset.
    Latched = 12,
    /// The measured steering angle is outside every angle that can be acting.
    SteeringFeedback = 13,
    /// The echo of the applied command names one older than an earlier echo, or one never
    /// issued: commands were applied out of order.
    OutOfOrder = 14,
    /// A command issued at least `latency_max` ago has not been applied by the echo.
    LatencyExceeded = 15,
}

/// How an accepted (or fallback) command was proved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u32)]
pub enum Proof {
    None = 0,
    /// V ≤ c_m on the reach box.
    Level = 1,
    /// Strict decrease on the reach box, with the induction hypothesis.
    Decrease = 2,
}

/// A decision.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[repr(C)]
pub struct Decision {
    pub verdict: Verdict,
    pub reason: Reason,
    /// The steering to apply (rad).
    pub steer: f64,
    pub proof: Proof,
    /// The sequence number of the command `steer` (from 1; 0 for an Emergency): the drive
    /// controller echoes the last one it applied in [`Measurement::applied`].
    pub command: u64,
}

impl Verdict {
    /// The wire name (`"accept"`, `"veto"`, `"emergency"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Accept => "accept",
            Verdict::Veto => "veto",
            Verdict::Emergency => "emergency",
        }
    }
}

impl Reason {
    /// The wire name (`"none"`, `"would_leave"`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            Reason::None => "none",
            Reason::OutsideCertifiedSet => "outside_certified_set",
            Reason::WouldLeave => "would_leave",
            Reason::SpeedOutOfRange => "speed_out_of_range",
            Reason::CurvatureOutOfRange => "curvature_out_of_range",
            Reason::NonFiniteInput => "non_finite_input",
            Reason::StaleMeasurement => "stale_measurement",
            Reason::MeasurementJump => "measurement_jump",
            Reason::NoCertifiedInput => "no_certified_input",
            Reason::SteeringOutOfRange => "steering_out_of_range",
            Reason::ArithmeticFault => "arithmetic_fault",
            Reason::LinkRejected => "link_rejected",
            Reason::Latched => "latched",
            Reason::SteeringFeedback => "steering_feedback",
            Reason::OutOfOrder => "out_of_order",
            Reason::LatencyExceeded => "latency_exceeded",
        }
    }
}

impl Proof {
    /// The wire name (`"none"`, `"level"`, `"decrease"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Proof::None => "none",
            Proof::Level => "level",
            Proof::Decrease => "decrease",
        }
    }
}

/// The number of fallback candidates (docs/math.md's Algorithm 1 grid).
pub const CANDIDATES: usize = 31;
/// Picard iterations per reach box.
pub const PICARD: usize = 4;

/// What the last decision left for the next: its time, the steering angles that may have
/// been acting then, and the reach box proved for the step from it (None after an
/// Emergency: the induction is lost).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Step {
    pub t: f64,
    pub acting: Ivl,
    /// The commands that may be in force from `t` until the next command is issued: the
    /// one in force at `t`, the pending ones and the new one (the servo's targets).
    pub targets: Ivl,
    pub reach: Option<[Ivl; 2]>,
}

/// The monitor. A clone is a second monitor for the same certificate, sharing nothing
/// (a clone carries the previous step: [`Monitor::reset`] it for a new run).
#[derive(Clone)]
pub struct Monitor {
    net: Network,
    ws: Workspace<Ivl>,
    /// The guarded level c_m.
    level: f64,
    level_from: &'static str,
    /// The certified ranges the proofs are over.
    plant: Plant,
    /// The mission's start step, when it is proved at this level.
    start: Option<StartStep>,
    /// The mission's start step, whatever its level (for the log).
    start_step: Option<StartStep>,
    config: Config,
    grid: [f64; CANDIDATES],
    /// tan of the grid's angles (the portable enclosures' midpoints: the same everywhere).
    tans: [f64; CANDIDATES],
    costs: [(f64, usize); CANDIDATES],
    prev: Option<Step>,
    /// The commands issued (a fixed ring).
    history: History,
    /// The time of the last measurement used; never goes back within a session.
    last_t: Option<f64>,
    /// An Emergency is latched until a reset.
    latched: bool,
    /// The current session's id (0 for the first).
    session: u64,
    /// The best certified steering known (kept through an Emergency).
    best: f64,
}

/// What the monitor was built from, for the log.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    pub level: f64,
    pub level_from: String,
    pub speed: [f64; 2],
    pub wheelbase: [f64; 2],
    /// The curvature range the step proofs cover: the certified one widened outward by
    /// `kappa_tolerance`.
    pub curvature: [f64; 2],
    pub max_steer: f64,
    pub r_out: f64,
    pub config: Config,
    /// The disturbance bounds [a, b] the step proofs include (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<[f64; 2]>,
    /// The mission's start step: the measurement boxes it covers and the level it needs
    /// (None: no mission start, or its reach cannot be enclosed).
    pub start: Option<StartSummary>,
    /// Whether the start step is proved at the guarded level (then the first check from a
    /// start in the mission's start box passes for any proposed steering).
    pub start_covered: bool,
}

/// The start step, for the log.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StartSummary {
    pub d: [f64; 2],
    pub theta: [f64; 2],
    pub level: f64,
}

/// The disturbance the step proofs include: the configuration's, which must not exceed the
/// certificate's (the funnel is certified for that one only), or the certificate's.
pub fn disturbance(config: &Config, cert: [f64; 2]) -> Result<[f64; 2], MonitorError> {
    match config.disturbance {
        None => Ok(cert),
        Some(w) if w[0] <= cert[0] && w[1] <= cert[1] => Ok(w),
        Some([a, b]) => Err(MonitorError::Config(format!(
            "disturbance = [{a}, {b}]: must not exceed the certificate's [{}, {}] (the funnel is proved under that one only)",
            cert[0], cert[1]
        ))),
    }
}

impl Monitor {
    /// The guarded level c_m. (Read-only, as the plant and the configuration: what the
    /// monitor proves is fixed when it is built from an audited certificate.)
    pub fn level(&self) -> f64 {
        self.level
    }

    /// The ranges the step proofs are over: the certified ones, κ widened by the
    /// configuration's `kappa_tolerance`.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The configuration (checked) the monitor runs under.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Builds a monitor for `network` guarding what `guard` states (taken from a certificate
    /// a full audit found valid), under the assumptions `config`.
    pub fn new(network: Network, guard: Guard, config: Config) -> Result<Monitor, MonitorError> {
        if !clfcert_core::elementary::arithmetic_is_ieee() {
            return Err(MonitorError::Arithmetic);
        }
        config.validate().map_err(MonitorError::Config)?;
        let grid = proof::grid(guard.max_steer);
        let ws = Workspace::new(&network, Ivl::ZERO);
        let plant = Plant::of(&guard)
            .with_disturbance(disturbance(&config, guard.disturbance)?)
            .with_kappa_tolerance(config.kappa_tolerance);
        let start = guard
            .start
            .and_then(|b| proof::start_step(&network, &plant, &config, b));
        let tans = grid.map(|u: f64| {
            let (lo, hi) = clfcert_core::elementary::tan_interval(u, u);
            0.5 * lo + 0.5 * hi
        });
        Ok(Monitor {
            ws,
            tans,
            net: network,
            level: guard.level,
            level_from: guard.level_from,
            plant,
            start: start.filter(|s| s.level <= guard.level),
            start_step: start,
            config,
            grid,
            costs: [(0.0, 0); CANDIDATES],
            prev: None,
            history: History::new(),
            last_t: None,
            latched: false,
            session: 0,
            best: 0.0,
        })
    }

    /// What the monitor guards and assumes (logged when it starts).
    pub fn summary(&self) -> Summary {
        let p = &self.plant;
        Summary {
            level: self.level,
            level_from: self.level_from.into(),
            speed: [p.speed.lo, p.speed.hi],
            wheelbase: [p.wheelbase.lo, p.wheelbase.hi],
            curvature: [p.kappa.lo, p.kappa.hi],
            max_steer: p.max_steer,
            r_out: p.r_out,
            config: self.config,
            disturbance: p.disturbance(),
            start: self.start_step.map(|s| StartSummary {
                d: [s.boxed[0].lo, s.boxed[0].hi],
                theta: [s.boxed[1].lo, s.boxed[1].hi],
                level: s.level,
            }),
            start_covered: self.start.is_some(),
        }
    }

    /// Forgets the previous step and a latched Emergency, within the session: the next
    /// accept needs V ≤ c_m on its box, and time still never goes back (a measurement not
    /// newer than the last one is stale, so a replay after a reconnect is caught).
    pub fn reset(&mut self) {
        self.prev = None;
        self.history.clear();
        self.latched = false;
        self.best = 0.0;
    }

    /// Starts a new session `id` (the clock of the measurements may start again, e.g. after
    /// the car's computer restarted): a [`Monitor::reset`] that also forgets the time. Ids
    /// increase: `id` must be above the current one, so that a replayed session start (of
    /// this session or an earlier one) is refused.
    pub fn new_session(&mut self, id: u64) -> Result<(), SessionError> {
        if id <= self.session {
            return Err(SessionError {
                id,
                current: self.session,
            });
        }
        self.reset();
        self.session = id;
        self.last_t = None;
        Ok(())
    }

    /// The current session's id.
    pub fn session(&self) -> u64 {
        self.session
    }
}

/// A new session whose id is not above the current one's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Error)]
#[error("session {id} is not above the current session {current}: session ids increase")]
pub struct SessionError {
    pub id: u64,
    pub current: u64,
}
