//! Which steering angles may act on the car: the commands issued and their latency, the
//! servo, the steering feedback and the applied command's echo (docs/monitor.md, "The
//! steering acting").
//!
//! A command issued at t_i takes effect at some instant of [t_i, t_i + λ] (λ = latency_max),
//! commands take effect in the order issued, and a command in force stays until the next
//! takes effect. So at time t the command in force is the latest one issued at or before
//! t − λ, or one issued after t − λ; with the measurement's echo of the last applied command
//! it is exactly that one. Without a servo model the angle is the command in force; with
//! `servo_rate` r (the servo's guaranteed slew rate) the angle moves towards the command in
//! force at r or faster and never past it. The history of commands is a fixed ring: nothing
//! is allocated after construction.

use crate::time::Gap;
use clfcert_core::arith::Ivl;

/// Commands remembered; an older one than these is treated as unknown.
pub const HISTORY: usize = 32;

/// A command issued: when (the time of its measurement), its sequence number, its angle (NaN:
/// unknown — what follows an Emergency, whose steering the integrator may or may not apply).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Issued {
    pub t: f64,
    pub seq: u64,
    pub u: f64,
}

/// Why the steering acting cannot be trusted: the integrator broke an assumption.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Broken {
    /// The echo names a command older than one echoed before, or one never issued.
    OutOfOrder,
    /// A command issued at least λ before the measurement was not applied by then.
    LatencyExceeded,
}

#[derive(Clone, Debug)]
pub struct History {
    buf: [Issued; HISTORY],
    len: usize,
    /// The slot of the newest entry.
    head: usize,
    /// The sequence number of the last command issued (0: none yet).
    pub last_seq: u64,
    /// The last applied command echoed (0: none).
    pub applied: u64,
}

fn hull(a: Option<Ivl>, b: Ivl) -> Option<Ivl> {
    Some(a.map_or(b, |a| a.hull(b)))
}

impl History {
    pub fn new() -> History {
        History {
            buf: [Issued {
                t: 0.0,
                seq: 0,
                u: f64::NAN,
            }; HISTORY],
            len: 0,
            head: 0,
            last_seq: 0,
            applied: 0,
        }
    }

    /// Forgets every command (the sequence numbers go on).
    pub fn clear(&mut self) {
        self.len = 0;
        self.applied = 0;
    }

    /// Records a command (`u` NaN: unknown) issued at `t`; returns its sequence number.
    pub fn push(&mut self, t: f64, u: f64) -> u64 {
        self.last_seq += 1;
        self.head = (self.head + 1) % HISTORY;
        self.buf[self.head] = Issued {
            t,
            seq: self.last_seq,
            u,
        };
        self.len = (self.len + 1).min(HISTORY);
        self.last_seq
    }

    /// Newest first.
    fn newest(&self) -> impl Iterator<Item = &Issued> {
        (0..self.len).map(move |k| &self.buf[(self.head + HISTORY - k) % HISTORY])
    }

    /// Whether command `c` is surely in effect (or superseded) at `t`: t − t_i ≥ λ.
    fn effective(c: &Issued, t: f64, latency: f64) -> bool {
        Gap::between(c.t, t).at_least(latency)
    }

    /// The hull of the commands that may be in force at `t` or later: every command issued
    /// after t − λ and the latest issued at or before it. `None`: unknown (an unknown
    /// command among them, or none that surely took effect is remembered).
    pub fn in_force(&self, t: f64, latency: f64) -> Option<Ivl> {
        let mut acc: Option<Ivl> = None;
        for c in self.newest() {
            if c.u.is_nan() {
                return None;
            }
            acc = hull(acc, Ivl::point(c.u));
            if Self::effective(c, t, latency) {
                return acc;
            }
        }
        None
    }

    /// The hull of the commands that may still take effect after `t`: those issued after
    /// t − λ and after the last applied one echoed (commands take effect in order, so one
    /// before an applied one has taken effect). `None`: none. An unknown command, or a
    /// pending one older than the ring remembers, makes it the whole line.
    pub fn pending(&self, t: f64, latency: f64) -> Option<Ivl> {
        let mut acc = None;
        let mut seen = 0;
        for c in self.newest() {
            if c.seq <= self.applied || Self::effective(c, t, latency) {
                return acc;
            }
            acc = hull(
                acc,
                if c.u.is_nan() {
                    Ivl::ENTIRE
                } else {
                    Ivl::point(c.u)
                },
            );
            seen += 1;
        }
        // Every remembered command is pending: an older one may be too, unless none was
        // issued before them (or after the last clear, none is remembered at all).
        if seen == HISTORY {
            Some(Ivl::ENTIRE)
        } else {
            acc
        }
    }

    /// Takes the measurement's echo `applied` (0: none) at time `t`: the command in force
    /// then, exactly, when it is remembered.
    pub fn echo(&mut self, applied: u64, t: f64, latency: f64) -> Result<Option<Ivl>, Broken> {
        if applied == 0 {
            return Ok(None);
        }
        if applied > self.last_seq || applied < self.applied {
            return Err(Broken::OutOfOrder);
        }
        // A newer command that should have taken effect by now, and has not (the unknown
        // entries of Emergencies carry no number the controller could echo: not counted).
        if self
            .newest()
            .any(|c| c.seq > applied && !c.u.is_nan() && Self::effective(c, t, latency))
        {
            return Err(Broken::LatencyExceeded);
        }
        self.applied = applied;
        // The echoed command is in force, unless an Emergency came after it: the integrator
        // may have steered as it saw fit since, with nothing to echo.
        let mut pinned = None;
        for c in self.newest() {
            if c.seq == applied {
                pinned = (!c.u.is_nan()).then(|| Ivl::point(c.u));
                break;
            }
            if c.u.is_nan() {
                break;
            }
        }
        Ok(pinned)
    }
}

impl Default for History {
    fn default() -> Self {
        History::new()
    }
}

/// The angles a servo can be at after `g` seconds (a lower bound of the gap), starting in
/// `from`, moving towards targets in `to` at the guaranteed rate `rate` or faster and never
/// past them.
pub fn servo(from: Ivl, to: Ivl, rate: f64, g: f64) -> Ivl {
    let step = Ivl::point(g.max(0.0))
        .scale(rate)
        .lo
        .max(0.0)
        .next_down()
        .max(0.0);
    let lo = if from.lo < to.lo {
        (from.lo + step).next_down().min(to.lo)
    } else {
        to.lo.min(from.lo)
    };
    let hi = if from.hi > to.hi {
        (from.hi - step).next_up().max(to.hi)
    } else {
        to.hi.max(from.hi)
    };
    Ivl::new(lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_in_force_is_the_latest_effective_or_a_newer_one() {
        let mut h = History::new();
        assert_eq!(h.in_force(0.0, 0.002), None, "nothing issued: unknown");
        h.push(0.00, 0.1);
        h.push(0.01, 0.2);
        h.push(0.02, 0.3);
        // At 0.021 with 2 ms latency: 0.3 may not act yet, 0.2 surely took effect.
        assert_eq!(h.in_force(0.021, 0.002), Some(Ivl::new(0.2, 0.3)));
        assert_eq!(h.pending(0.021, 0.002), Some(Ivl::point(0.3)));
        // Period shorter than the latency (1 ms period, 5 ms latency): a window, not the
        // hull of everything since the start.
        let mut h = History::new();
        for k in 0..20 {
            h.push(k as f64 * 0.001, if k < 10 { -0.5 } else { 0.4 });
        }
        let f = h.in_force(0.020, 0.005).unwrap();
        assert_eq!(f, Ivl::point(0.4), "{f:?}");
        // An unknown command (after an Emergency) is unknown until a later one took effect.
        let mut h = History::new();
        h.push(0.0, 0.1);
        h.push(0.01, f64::NAN);
        assert_eq!(h.in_force(0.02, 0.002), None);
        h.push(0.02, 0.2);
        assert_eq!(h.in_force(0.021, 0.002), None);
        assert_eq!(h.in_force(0.03, 0.002), Some(Ivl::point(0.2)));
    }

    #[test]
    fn the_echo_pins_the_command_and_catches_disorder_and_lateness() {
        let mut h = History::new();
        let a = h.push(0.00, 0.1);
        let b = h.push(0.01, 0.2);
        assert_eq!(h.echo(a, 0.011, 0.002), Ok(Some(Ivl::point(0.1))));
        assert_eq!(h.pending(0.011, 0.002), Some(Ivl::point(0.2)));
        assert_eq!(h.echo(b, 0.02, 0.002), Ok(Some(Ivl::point(0.2))));
        assert_eq!(h.echo(a, 0.03, 0.002), Err(Broken::OutOfOrder));
        assert_eq!(h.echo(b + 5, 0.03, 0.002), Err(Broken::OutOfOrder));
        let c = h.push(0.03, 0.3);
        // 0.3 was issued 10 ms ago with 2 ms latency, yet b is echoed as the last applied.
        assert_eq!(h.echo(b, 0.04, 0.002), Err(Broken::LatencyExceeded));
        assert_eq!(h.echo(c, 0.04, 0.002), Ok(Some(Ivl::point(0.3))));
    }

    /// Regression (campaign): with `servo_rate` the set of angles that may act never
    /// narrowed unless one gap let the servo cross all of it; it now moves towards the
    /// commands in force by rate × gap each step.
    #[test]
    fn regression_a_slow_servo_narrows_step_by_step() {
        let full = Ivl::new(-0.78, 0.78);
        let mut f = full;
        let mut steps = 0;
        while f.width() > 1e-9 && steps < 100 {
            f = servo(f, Ivl::point(0.05), 6.0, 0.01);
            steps += 1;
        }
        // 1.56 rad at 0.06 rad a step, from both sides towards 0.05: 14 steps.
        assert!((13..=15).contains(&steps), "{steps} steps");
        assert!(f.lo <= 0.05 && 0.05 <= f.hi);
        // Never past the targets, never outside where it started and the targets.
        let g = servo(Ivl::new(0.1, 0.2), Ivl::new(-0.3, -0.25), 6.0, 0.01);
        assert!(g.lo >= -0.3 && g.hi <= 0.2 && g.hi >= 0.2 - 0.0601);
    }
}
