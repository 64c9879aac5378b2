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
//! that binds the model, the certificate, the path and the configuration by SHA-256 (and,
//! with a key, an HMAC tag). It holds the level, the parameter ranges the certificate was
//! proved for and the configured assumptions; nothing in [`Monitor::check`] can widen them.
//!
//! Each check proves, for the proposed steering u, with T = latency + dt_max, the steering
//! set U = hull(previous command, u) (what can act during the step: the previous command
//! until the new one takes effect, any servo ramp in between), the certified speed,
//! wheelbase and curvature ranges P:
//! 1. a reach box R with B + [0, T]·F(R, U, P) ⊆ R (first-order Picard enclosure; B the
//!    measurement box, F the interval extension of the Frenet dynamics), so the state stays
//!    in R during the step;
//! 2. R ⊂ {‖x‖ < r_out} and |d|·κ_max < 1 on R;
//! 3. (a) V ≤ c_m on R, or (b) ∇V·f ≤ −δ_s on R × U × P together with the induction
//!    hypothesis that the state at the measurement lies in S_{c_m} (the previous step's
//!    proof covers this instant).
//!
//! All arithmetic is [`Ivl`] (round to nearest, one ulp outward) with the elementary
//! enclosures of `clfcert_core::elementary` built from + − × only: sound on any IEEE binary64
//! platform without flush-to-zero, which [`Monitor::new`] checks. No inari, no libm in the
//! proof. `check` allocates nothing and does bounded work: at most 1 + 31 proofs of at most
//! `PICARD` iterations.

pub mod config;
pub mod ffi;
pub mod guard;
pub mod image;
pub mod link;
pub mod serve;
pub mod wire;

pub use config::Config;
pub use guard::Guard;

use clfcert_core::activation::Order;
use clfcert_core::arith::{Ivl, Portable};
use clfcert_core::network::{Evaluate, Workspace};
use clfcert_input::network::Network;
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

/// A measurement: the estimated error state, its hard error bound, speed, curvature and
/// the time it was taken (s, monotonic).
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
}

/// The number of fallback candidates (docs/math.md's Algorithm 1 grid).
pub const CANDIDATES: usize = 31;
/// Picard iterations per reach box.
pub const PICARD: usize = 4;

#[derive(Clone, Copy, Debug)]
struct Prev {
    t: f64,
    /// The certified command issued at `t` (None after an Emergency: nothing certified was
    /// commanded, and whether the integrator applied the Emergency's steering is unknown).
    u: Option<f64>,
    /// The steering angles that may have been acting at `t` (None: any).
    in_force: Option<Ivl>,
    /// The reach box proved for the step from `t` (None after an Emergency).
    reach: Option<[Ivl; 2]>,
}

/// The monitor. A clone is a second monitor for the same certificate, sharing nothing
/// (a clone carries the previous step: [`Monitor::reset`] it for a new run).
#[derive(Clone)]
pub struct Monitor {
    net: Network,
    ws: Workspace<Ivl>,
    /// The guarded level c_m.
    pub level: f64,
    level_from: &'static str,
    r_out: f64,
    /// r_out², rounded down.
    r_out2: f64,
    kappa: Ivl,
    kappa_mag: f64,
    speed: Ivl,
    wheelbase: Ivl,
    max_steer: f64,
    pub config: Config,
    grid: [f64; CANDIDATES],
    /// tan of the grid's angles (the portable enclosures' midpoints: the same everywhere).
    tans: [f64; CANDIDATES],
    costs: [(f64, usize); CANDIDATES],
    prev: Option<Prev>,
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
    pub curvature: [f64; 2],
    pub max_steer: f64,
    pub r_out: f64,
    pub config: Config,
}

impl Monitor {
    /// Builds a monitor for `network` guarding what `guard` states (taken from a certificate
    /// a full audit found valid), under the assumptions `config`.
    pub fn new(network: Network, guard: Guard, config: Config) -> Result<Monitor, MonitorError> {
        if !clfcert_core::elementary::arithmetic_is_ieee() {
            return Err(MonitorError::Arithmetic);
        }
        config.validate().map_err(MonitorError::Config)?;
        let max_steer = guard.max_steer;
        let grid = std::array::from_fn(|i| {
            (-max_steer + 2.0 * max_steer * i as f64 / (CANDIDATES - 1) as f64)
                .clamp(-max_steer, max_steer)
        });
        let ws = Workspace::new(&network, Ivl::ZERO);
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
            r_out: guard.r_out,
            r_out2: Ivl::point(guard.r_out).sqr().lo,
            kappa: guard.kappa,
            kappa_mag: guard.kappa.mag(),
            speed: guard.speed,
            wheelbase: guard.wheelbase,
            max_steer,
            config,
            grid,
            costs: [(0.0, 0); CANDIDATES],
            prev: None,
            best: 0.0,
        })
    }

    /// What the monitor guards and assumes (logged when it starts).
    pub fn summary(&self) -> Summary {
        Summary {
            level: self.level,
            level_from: self.level_from.into(),
            speed: [self.speed.lo, self.speed.hi],
            wheelbase: [self.wheelbase.lo, self.wheelbase.hi],
            curvature: [self.kappa.lo, self.kappa.hi],
            max_steer: self.max_steer,
            r_out: self.r_out,
            config: self.config,
        }
    }

    /// Forgets the previous step (a new start: the next accept needs V ≤ c_m on its box).
    pub fn reset(&mut self) {
        self.prev = None;
        self.best = 0.0;
    }

    /// The right-hand side of the Frenet error dynamics over a box, for steering tangents
    /// `tan_u` and the certified ranges: (v sin θ, v (tan u / L − κ cos θ / (1 − dκ))).
    #[inline]
    fn field(&self, r: [Ivl; 2], tan_u: Ivl) -> Option<[Ivl; 2]> {
        let one_minus = Ivl::ONE - r[0] * self.kappa;
        if one_minus.lo.is_nan() || one_minus.lo <= 0.0 {
            return None;
        }
        let (s, c) = (r[1].sin(), r[1].cos());
        let v = self.speed;
        let turn = tan_u / self.wheelbase - self.kappa * c / one_minus;
        Some([v * s, v * turn])
    }

    /// The reach box from `b` over [0, `dur`] under steering tangents `tan_u`.
    #[inline]
    fn reach(&self, b: [Ivl; 2], tan_u: Ivl, dur: f64) -> Option<[Ivl; 2]> {
        let horizon = Ivl::new(0.0, dur);
        let grow = |f: [Ivl; 2]| [b[0] + horizon * f[0], b[1] + horizon * f[1]];
        let mut r = grow(self.field(b, tan_u)?);
        for _ in 0..PICARD {
            // Inflate the candidate a little, then check the Picard inclusion.
            let w = [
                Ivl::new(
                    r[0].lo - 0.1 * r[0].width() - 1e-12,
                    r[0].hi + 0.1 * r[0].width() + 1e-12,
                ),
                Ivl::new(
                    r[1].lo - 0.1 * r[1].width() - 1e-12,
                    r[1].hi + 0.1 * r[1].width() + 1e-12,
                ),
            ];
            let next = grow(self.field(w, tan_u)?);
            if subset(next[0], w[0]) && subset(next[1], w[1]) {
                return Some(w);
            }
            r = next;
        }
        None
    }

    /// The steering tangents of a set of angles, enclosed (`tan_interval` of the
    /// elementary enclosures: tan is increasing on (−π/2, π/2)).
    fn tangents(&self, u: Ivl) -> Ivl {
        let (tl, th) = clfcert_core::elementary::tan_interval(u.lo, u.hi);
        Ivl::new(tl, th)
    }

    /// Whether V ≤ c_m is kept on reach box `r` of a phase with steering tangents `tan_u`:
    /// (a) V ≤ c_m on it (the natural extension first, then the mean-value form), or
    /// (b) strict decrease on it when the state at the phase's start is in S_{c_m}.
    fn keeps(&mut self, r: [Ivl; 2], tan_u: Ivl, induction: bool) -> Option<Proof> {
        let jet = self.net.eval(&mut Portable, r, Order::Value, &mut self.ws);
        if jet.v.hi <= self.level {
            return Some(Proof::Level);
        }
        let g = self
            .net
            .eval(&mut Portable, r, Order::Gradient, &mut self.ws)
            .g;
        let c = [Ivl::point(r[0].mid()), Ivl::point(r[1].mid())];
        let vc = self
            .net
            .eval(&mut Portable, c, Order::Value, &mut self.ws)
            .v;
        let mvf = vc + g[0] * (r[0] - c[0]) + g[1] * (r[1] - c[1]);
        if mvf.hi <= self.level {
            return Some(Proof::Level);
        }
        if induction {
            let f = self.field(r, tan_u)?;
            let dv = g[0] * f[0] + g[1] * f[1];
            if dv.hi <= -self.config.delta_s {
                return Some(Proof::Decrease);
            }
        }
        None
    }

    /// Inside D_out, and away from the path's centre of curvature.
    fn in_domain(&self, r: [Ivl; 2]) -> bool {
        let n2 = r[0].sqr() + r[1].sqr();
        n2.hi < self.r_out2 && (r[0].abs() * Ivl::point(self.kappa_mag)).hi < 1.0
    }

    /// Proves the new command `u` from measurement box `b`, the command in force being
    /// `prev` (None: unknown). The step has two phases: for up to `latency_max` either
    /// command may act (steering in their hull, or the whole range when `prev` is unknown);
    /// then the new one acts (its hull with `prev` when the servo is rate-limited) for up
    /// to `dt_max`, until the next command can take effect. The reach box of the step is
    /// the hull R of both phases' boxes. V ≤ c_m on R proves the step at once; otherwise
    /// each phase must keep V ≤ c_m by (a) or (b), the first phase's proof giving the
    /// second its induction hypothesis.
    fn prove(
        &mut self,
        b: [Ivl; 2],
        acting: Option<Ivl>,
        u: f64,
        induction: bool,
    ) -> Option<([Ivl; 2], Proof)> {
        let both = self.tangents(self.steering(acting, u));
        let after = if self.config.servo_rate.is_some() {
            both
        } else {
            self.tangents(Ivl::point(u))
        };
        let lat = self.config.latency_max;
        let ra = if lat > 0.0 {
            self.reach(b, both, lat)?
        } else {
            b
        };
        let rb = self.reach(ra, after, self.config.dt_max)?;
        let r = [ra[0].hull(rb[0]), ra[1].hull(rb[1])];
        if !self.in_domain(r) {
            return None;
        }
        if self
            .net
            .eval(&mut Portable, r, Order::Value, &mut self.ws)
            .v
            .hi
            <= self.level
        {
            return Some((r, Proof::Level));
        }
        let (pa, entering) = if lat > 0.0 {
            (self.keeps(ra, both, induction)?, true)
        } else {
            (Proof::Level, induction)
        };
        let pb = self.keeps(rb, after, entering)?;
        let proof = if pa == Proof::Decrease || pb == Proof::Decrease {
            Proof::Decrease
        } else {
            Proof::Level
        };
        Some((r, proof))
    }

    fn emergency(&mut self, reason: Reason, t: Option<f64>) -> Decision {
        // The induction is lost (no reach box); the time is kept so that staleness is still
        // judged, and the steering in force is the best certified one.
        let lost = |t| Prev {
            t,
            u: None,
            in_force: None,
            reach: None,
        };
        self.prev = match (t, self.prev) {
            (Some(t), _) => Some(lost(t)),
            (None, Some(p)) => Some(lost(p.t)),
            (None, None) => None,
        };
        Decision {
            verdict: Verdict::Emergency,
            reason,
            steer: self.best,
            proof: Proof::None,
        }
    }

    /// Gates the proposed steering `u` (rad) for measurement `m`.
    pub fn check(&mut self, m: &Measurement, u: f64) -> Decision {
        if !clfcert_core::elementary::arithmetic_is_ieee() {
            return self.emergency(Reason::ArithmeticFault, None);
        }
        let vals = [m.d, m.theta, m.speed, m.kappa, m.t, m.err_d, m.err_theta];
        if vals.iter().any(|x| !x.is_finite()) || m.err_d < 0.0 || m.err_theta < 0.0 {
            return self.emergency(Reason::NonFiniteInput, None);
        }
        if !(self.speed.lo <= m.speed && m.speed <= self.speed.hi) {
            return self.emergency(Reason::SpeedOutOfRange, Some(m.t));
        }
        if !(self.kappa.lo <= m.kappa && m.kappa <= self.kappa.hi) {
            return self.emergency(Reason::CurvatureOutOfRange, Some(m.t));
        }
        let mut induction = false;
        let mut acting = None;
        let (ed, et) = (
            m.err_d.max(self.config.state_error[0]),
            m.err_theta.max(self.config.state_error[1]),
        );
        let mut b = [
            Ivl::point(m.d) + Ivl::new(-ed, ed),
            Ivl::point(m.theta) + Ivl::new(-et, et),
        ];
        if let Some(p) = self.prev {
            if m.t.is_nan() || m.t <= p.t {
                return self.emergency(Reason::StaleMeasurement, None);
            }
            // The exact gap lies in [gap_lo, gap_hi] (the subtraction rounds).
            let (gap_lo, gap_hi) = ((m.t - p.t).next_down(), (m.t - p.t).next_up());
            if gap_hi <= self.config.dt_max {
                acting = self.in_force(&p, gap_lo);
                if let Some(r) = p.reach {
                    // The true state lies in the previous reach box (the previous proof) and
                    // in B (the error bound): missing both is a jump.
                    match (b[0].meet(r[0]), b[1].meet(r[1])) {
                        (Some(x), Some(y)) => {
                            b = [x, y];
                            // gap ≤ dt_max ≤ latency + dt_max: the previous proof covers now.
                            induction = true;
                        }
                        _ => return self.emergency(Reason::MeasurementJump, Some(m.t)),
                    }
                }
            } else if p.reach.is_some() {
                // Too late for the previous proof: no induction, and the steering acting is
                // taken as unknown; (a) must hold from scratch.
                if !u.is_finite() {
                    return self.fallback(m, b, false, None, Reason::NonFiniteInput);
                }
                return self.stale_or_level(m, u, b);
            }
        }
        if !u.is_finite() {
            // A broken source, a sound measurement: a certified fallback, not a stop.
            return self.fallback(m, b, induction, acting, Reason::NonFiniteInput);
        }
        let clamped = u.clamp(-self.max_steer, self.max_steer);
        if let Some((r, proof)) = self.prove(b, acting, clamped, induction) {
            let (verdict, reason) = if clamped == u {
                (Verdict::Accept, Reason::None)
            } else {
                (Verdict::Veto, Reason::SteeringOutOfRange)
            };
            return self.accept(m.t, clamped, acting, r, proof, verdict, reason);
        }
        self.fallback(m, b, induction, acting, Reason::WouldLeave)
    }

    /// The steering angles that may be acting at a measurement `gap` ≥ `gap_lo` after the
    /// previous one `p` (None: any). Without a servo model the previous command acts once
    /// its latency has passed, and before that the angles that were acting at `p.t` may
    /// still act. With `servo_rate` r (the servo's guaranteed slew rate) the angle moves
    /// from where it was towards the command in force, so it stays in their hull, and it
    /// has reached the command once r·(gap − latency) covers that hull.
    fn in_force(&self, p: &Prev, gap_lo: f64) -> Option<Ivl> {
        acting_after(
            p.u?,
            p.in_force,
            gap_lo,
            self.config.latency_max,
            self.config.servo_rate,
            self.max_steer,
        )
    }

    /// The steering that can act during the step: the angles that may be acting now and
    /// the new command (the whole range when nothing is known).
    fn steering(&self, acting: Option<Ivl>, u: f64) -> Ivl {
        match acting {
            Some(f) => f.hull(Ivl::point(u)),
            None => Ivl::new(-self.max_steer, self.max_steer),
        }
    }

    fn stale_or_level(&mut self, m: &Measurement, u: f64, b: [Ivl; 2]) -> Decision {
        let clamped = u.clamp(-self.max_steer, self.max_steer);
        match self.prove(b, None, clamped, false) {
            Some((r, proof)) => {
                let (verdict, reason) = if clamped == u {
                    (Verdict::Accept, Reason::None)
                } else {
                    (Verdict::Veto, Reason::SteeringOutOfRange)
                };
                self.accept(m.t, clamped, None, r, proof, verdict, reason)
            }
            None => self.emergency(Reason::StaleMeasurement, Some(m.t)),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn accept(
        &mut self,
        t: f64,
        u: f64,
        acting: Option<Ivl>,
        r: [Ivl; 2],
        proof: Proof,
        verdict: Verdict,
        reason: Reason,
    ) -> Decision {
        self.prev = Some(Prev {
            t,
            u: Some(u),
            in_force: acting,
            reach: Some(r),
        });
        self.best = u;
        Decision {
            verdict,
            reason,
            steer: u,
            proof,
        }
    }

    /// The Algorithm 1 candidates, cheapest first (K_v u² + V at the predicted centre),
    /// each checked by the same proof.
    fn fallback(
        &mut self,
        m: &Measurement,
        b: [Ivl; 2],
        induction: bool,
        acting: Option<Ivl>,
        why: Reason,
    ) -> Decision {
        let dt = self.config.dt_max;
        let (l, v) = (self.wheelbase.mid(), m.speed);
        // The ordering is a heuristic (every candidate is proved before it is used), computed
        // with the portable enclosures' midpoints rather than libm, so that it is the same
        // on every platform: the same measurements give the same decisions everywhere.
        let th = Ivl::point(m.theta);
        let drift = m.kappa * th.cos().mid() / (1.0 - m.d * m.kappa);
        let d1 = m.d + dt * v * th.sin().mid();
        for i in 0..CANDIDATES {
            let u = self.grid[i];
            let t1 = m.theta + dt * v * (self.tans[i] / l - drift);
            let vx = self
                .net
                .eval(
                    &mut Portable,
                    [Ivl::point(d1), Ivl::point(t1)],
                    Order::Value,
                    &mut self.ws,
                )
                .v
                .mid();
            self.costs[i] = (self.config.kv * u * u + vx, i);
        }
        self.costs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        for k in 0..CANDIDATES {
            let u = self.grid[self.costs[k].1];
            if let Some((r, proof)) = self.prove(b, acting, u, induction) {
                let reason = if induction || proof == Proof::Level {
                    why
                } else {
                    Reason::OutsideCertifiedSet
                };
                return self.accept(m.t, u, acting, r, proof, Verdict::Veto, reason);
            }
        }
        let at = [Ivl::point(m.d), Ivl::point(m.theta)];
        let reason = if self
            .net
            .eval(&mut Portable, at, Order::Value, &mut self.ws)
            .v
            .lo
            > self.level
            && !induction
        {
            Reason::OutsideCertifiedSet
        } else {
            Reason::NoCertifiedInput
        };
        self.emergency(reason, Some(m.t))
    }
}

/// [`Monitor::in_force`] as a function: the angles that may act `gap` ≥ `gap_lo` after a
/// certified command `u` was issued while `prev` could act (None: any).
fn acting_after(
    u: f64,
    prev: Option<Ivl>,
    gap_lo: f64,
    latency: f64,
    servo_rate: Option<f64>,
    max_steer: f64,
) -> Option<Ivl> {
    let u = Ivl::point(u);
    match servo_rate {
        None if gap_lo >= latency => Some(u),
        None => prev.map(|f| f.hull(u)),
        Some(rate) => {
            let w = prev.unwrap_or(Ivl::new(-max_steer, max_steer)).hull(u);
            // (gap − latency)·rate rounded down, against the hull's width rounded up.
            let travel = Ivl::point(gap_lo - latency).scale(rate).lo.next_down();
            if gap_lo > latency && travel >= w.width().next_up() {
                Some(u)
            } else {
                Some(w)
            }
        }
    }
}

fn subset(a: Ivl, b: Ivl) -> bool {
    b.lo <= a.lo && a.hi <= b.hi
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (review): with measurements closer together than the latency, the
    /// command before the previous one may still act; after an Emergency nothing is known.
    #[test]
    fn regression_commands_closer_than_the_latency_keep_the_older_ones() {
        let f = Some(Ivl::new(-0.2, -0.1));
        // Latency passed: the previous command acts.
        assert_eq!(
            acting_after(0.3, f, 0.010, 0.002, None, 0.78),
            Some(Ivl::point(0.3))
        );
        // Not yet: the older angles may still act.
        assert_eq!(
            acting_after(0.3, f, 0.001, 0.002, None, 0.78),
            Some(Ivl::new(-0.2, 0.3))
        );
        // Unknown before stays unknown until the latency has passed.
        assert_eq!(acting_after(0.3, None, 0.001, 0.002, None, 0.78), None);
    }

    /// Regression (review): a ramping servo reaches the command only after
    /// rate·(gap − latency) has covered the hull of where it was and the command.
    #[test]
    fn regression_a_servo_ramp_spans_several_steps() {
        let f = Some(Ivl::new(-0.5, -0.5));
        // 6 rad/s over 8 ms covers 0.048 rad, not the 0.8 rad swing.
        assert_eq!(
            acting_after(0.3, f, 0.010, 0.002, Some(6.0), 0.78),
            Some(Ivl::new(-0.5, 0.3))
        );
        // A long enough gap reaches it.
        assert_eq!(
            acting_after(0.3, f, 0.2, 0.002, Some(6.0), 0.78),
            Some(Ivl::point(0.3))
        );
        // Unknown before: the whole range, until the ramp covers it.
        assert_eq!(
            acting_after(0.3, None, 0.010, 0.002, Some(6.0), 0.78),
            Some(Ivl::new(-0.78, 0.78))
        );
    }
}
