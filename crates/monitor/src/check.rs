//! One decision: the measurement checked against the assumptions, the steering that may act,
//! the proposed command proved, or a certified fallback, or an Emergency.

use crate::acting::{Broken, servo};
use crate::time::{Gap, horizon};
use crate::{CANDIDATES, Decision, Measurement, Monitor, Proof, Reason, Step, Verdict};
use clfcert_core::activation::Order;
use clfcert_core::arith::{Ivl, Portable};
use clfcert_core::network::Evaluate;

/// What a step's proof starts from.
struct Context {
    /// The measurement box, intersected with the previous reach box when it covers now.
    b: [Ivl; 2],
    /// The angles that may be acting at the measurement.
    acting: Ivl,
    /// The angles that may act before the new command does (acting now, or pending).
    before: Ivl,
    /// The commands that may be in force now or take effect later (the servo's targets
    /// until the next command, with the new one added).
    targets: Ivl,
    /// The previous step's proof covers this instant.
    induction: bool,
    /// A previous proof exists but the gap exceeds its horizon: the period was missed.
    late: bool,
}

impl Monitor {
    fn full_range(&self) -> Ivl {
        self.plant.full_range()
    }

    /// Gates the proposed steering `u` (rad) for measurement `m`.
    pub fn check(&mut self, m: &Measurement, u: f64) -> Decision {
        if !clfcert_core::elementary::arithmetic_is_ieee() {
            return self.emergency(Reason::ArithmeticFault, None);
        }
        if self.latched {
            // Time still goes on: a measurement answered now cannot be replayed after a reset.
            if m.t.is_finite() && self.last_t.is_none_or(|last| m.t > last) {
                self.last_t = Some(m.t);
            }
            return self.stop(Reason::Latched);
        }
        if let Some(r) = self.implausible(m) {
            let t = (r != Reason::NonFiniteInput && r != Reason::StaleMeasurement).then_some(m.t);
            return self.emergency(r, t);
        }
        let ctx = match self.context(m) {
            Ok(c) => c,
            Err(r) => return self.emergency(r, Some(m.t)),
        };
        if !u.is_finite() {
            // A broken source, a sound measurement: a certified fallback, not a stop.
            return self.fallback(m, &ctx, Reason::NonFiniteInput);
        }
        let clamped = u.clamp(-self.plant.max_steer, self.plant.max_steer);
        match self.prove_step(&ctx, clamped) {
            Some(proved) => {
                let (verdict, reason) = if clamped == u {
                    (Verdict::Accept, Reason::None)
                } else {
                    (Verdict::Veto, Reason::SteeringOutOfRange)
                };
                self.accept(&ctx, m.t, clamped, proved, verdict, reason)
            }
            None => {
                let why = if ctx.late {
                    Reason::StaleMeasurement
                } else {
                    Reason::WouldLeave
                };
                self.fallback(m, &ctx, why)
            }
        }
    }

    /// The step's proof for command `u`: the general one, else (without the induction) the
    /// start step's.
    fn prove_step(&mut self, ctx: &Context, u: f64) -> Option<([Ivl; 2], Proof)> {
        self.prove(ctx.b, ctx.before, u, ctx.induction).or_else(|| {
            (!ctx.induction)
                .then(|| self.start_proof(ctx.b, u))
                .flatten()
        })
    }

    /// A reason the measurement cannot be used: not finite, not newer than the last one, a
    /// speed or curvature the certificate does not cover.
    fn implausible(&self, m: &Measurement) -> Option<Reason> {
        let vals = [
            m.d,
            m.theta,
            m.speed,
            m.kappa,
            m.t,
            m.err_d,
            m.err_theta,
            m.err_speed,
            m.err_steer,
        ];
        let errs = [m.err_d, m.err_theta, m.err_speed, m.err_steer];
        if vals.iter().any(|x| !x.is_finite())
            || errs.iter().any(|&e| e < 0.0)
            || m.steer.is_infinite()
        {
            return Some(Reason::NonFiniteInput);
        }
        // Time never goes back, not even across a reset (a new session resets it); m.t is
        // finite here.
        if self.last_t.is_some_and(|last| m.t <= last) {
            return Some(Reason::StaleMeasurement);
        }
        let e = m.err_speed.max(self.config.speed_error);
        let v = widen(m.speed, e);
        if !(self.plant.speed.lo <= v.lo && v.hi <= self.plant.speed.hi) {
            return Some(Reason::SpeedOutOfRange);
        }
        // The plant's range is the certified one widened by `kappa_tolerance` already.
        if !(self.plant.kappa.lo <= m.kappa && m.kappa <= self.plant.kappa.hi) {
            return Some(Reason::CurvatureOutOfRange);
        }
        None
    }

    /// The steering that may act, the measurement box and the induction (docs/monitor.md,
    /// "The steering acting").
    fn context(&mut self, m: &Measurement) -> Result<Context, Reason> {
        let lat = self.config.latency_max;
        let full = self.full_range();
        let echoed = self
            .history
            .echo(m.applied, m.t, lat)
            .map_err(|b| match b {
                Broken::OutOfOrder => Reason::OutOfOrder,
                Broken::LatencyExceeded => Reason::LatencyExceeded,
            })?;
        let in_force = echoed.or(self.history.in_force(m.t, lat)).unwrap_or(full);
        let gap = self.prev.map(|p| (p, Gap::between(p.t, m.t)));
        let mut acting = match (self.config.servo_rate, gap) {
            (None, _) => in_force,
            // The servo moved from where it was towards the commands in force since then.
            (Some(rate), Some((p, g))) => servo(p.acting, p.targets, rate, g.minus_lower(0.0))
                .meet(full)
                .unwrap_or(full),
            (Some(_), None) => full,
        };
        if m.steer.is_finite() {
            let e = m.err_steer.max(self.config.steer_error);
            let measured = widen(m.steer, e);
            acting = acting.meet(measured).ok_or(Reason::SteeringFeedback)?;
        }
        let pending = self.history.pending(m.t, lat);
        let mut before = pending
            .map_or(acting, |p| p.hull(acting))
            .meet(full)
            .unwrap_or(full);
        if self.config.servo_rate.is_some() {
            // The angle moves towards the command in force, which may be any of these.
            before = before.hull(in_force);
        }
        let (ed, et) = (
            m.err_d.max(self.config.state_error[0]),
            m.err_theta.max(self.config.state_error[1]),
        );
        let mut b = [
            Ivl::point(m.d) + Ivl::new(-ed, ed),
            Ivl::point(m.theta) + Ivl::new(-et, et),
        ];
        let (mut induction, mut late) = (false, false);
        if let Some((p, g)) = gap
            && let Some(r) = p.reach
        {
            if g.at_most(horizon(self.config.dt_max)) {
                // The true state lies in the previous reach box (the previous proof) and in
                // B (the error bound): missing both is a jump.
                match (b[0].meet(r[0]), b[1].meet(r[1])) {
                    (Some(x), Some(y)) => {
                        b = [x, y];
                        induction = true;
                    }
                    _ => return Err(Reason::MeasurementJump),
                }
            } else {
                late = true;
            }
        }
        Ok(Context {
            b,
            acting,
            before,
            targets: pending.map_or(in_force, |p| p.hull(in_force)),
            induction,
            late,
        })
    }

    /// An Emergency for a measurement at `t` (None: not usable): the induction is lost, the
    /// steering applied from now on is unknown, and the monitor latches when configured to.
    pub(crate) fn emergency(&mut self, reason: Reason, t: Option<f64>) -> Decision {
        if let Some(t) = t {
            self.history.push(t, f64::NAN);
            self.last_t = Some(t);
            self.prev = Some(Step {
                t,
                acting: self.full_range(),
                targets: self.full_range(),
                reach: None,
            });
        } else if let Some(p) = &mut self.prev {
            p.reach = None;
        }
        if self.config.latch_emergency {
            self.latched = true;
        }
        self.stop(reason)
    }

    /// The Emergency answer: the best certified steering known, nothing changed.
    fn stop(&self, reason: Reason) -> Decision {
        Decision {
            verdict: Verdict::Emergency,
            reason,
            steer: self.best,
            proof: Proof::None,
            command: 0,
        }
    }

    fn accept(
        &mut self,
        ctx: &Context,
        t: f64,
        u: f64,
        (r, proof): ([Ivl; 2], Proof),
        verdict: Verdict,
        reason: Reason,
    ) -> Decision {
        let command = self.history.push(t, u);
        self.last_t = Some(t);
        self.prev = Some(Step {
            t,
            acting: ctx.acting,
            targets: ctx.targets.hull(Ivl::point(u)),
            reach: Some(r),
        });
        self.best = u;
        Decision {
            verdict,
            reason,
            steer: u,
            proof,
            command,
        }
    }

    /// The Algorithm 1 candidates, cheapest first (K_v u² + V at the predicted centre),
    /// each checked by the same proof.
    fn fallback(&mut self, m: &Measurement, ctx: &Context, why: Reason) -> Decision {
        let dt = self.config.dt_max;
        let (l, v) = (self.plant.wheelbase.mid(), m.speed);
        // The ordering is a heuristic (every candidate is proved before it is used), computed
        // with the portable enclosures' midpoints rather than libm, so that it is the same
        // on every platform: the same measurements give the same decisions everywhere.
        let th = Ivl::point(m.theta);
        let drift = m.kappa * th.cos().mid() / (1.0 - m.d * m.kappa);
        let d1 = m.d + dt * v * th.sin().mid();
        for i in 0..CANDIDATES {
            let u = self.grid[i];
            let t1 = m.theta + dt * v * (self.tans[i] / l - drift);
            let at = [Ivl::point(d1), Ivl::point(t1)];
            let vx = self
                .net
                .eval(&mut Portable, at, Order::Value, &mut self.ws)
                .v
                .mid();
            self.costs[i] = (self.config.kv * u * u + vx, i);
        }
        self.costs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        for k in 0..CANDIDATES {
            let u = self.grid[self.costs[k].1];
            if let Some(proved) = self.prove_step(ctx, u) {
                return self.accept(ctx, m.t, u, proved, Verdict::Veto, why);
            }
        }
        let at = [Ivl::point(m.d), Ivl::point(m.theta)];
        let outside = self
            .net
            .eval(&mut Portable, at, Order::Value, &mut self.ws)
            .v
            .lo
            > self.level;
        let reason = if ctx.late {
            Reason::StaleMeasurement
        } else if outside && !ctx.induction {
            Reason::OutsideCertifiedSet
        } else {
            Reason::NoCertifiedInput
        };
        self.emergency(reason, Some(m.t))
    }
}

/// [x − e, x + e] rounded outward; exactly x when e = 0 (a point range admits its own value).
fn widen(x: f64, e: f64) -> Ivl {
    if e == 0.0 {
        Ivl::point(x)
    } else {
        Ivl::new((x - e).next_down(), (x + e).next_up())
    }
}
