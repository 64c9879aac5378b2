//! The proof of one control step (docs/monitor.md, "The proof of one step"): reach boxes by
//! a Picard enclosure, the domain, and the level kept by (a) V ≤ c_m or (b) strict decrease
//! with the induction hypothesis; and the step from a mission's start box, proved once.

use crate::{CANDIDATES, Config, Guard, Monitor, PICARD, Proof};
use clfcert_core::activation::Order;
use clfcert_core::arith::{Ivl, Portable};
use clfcert_core::network::{Evaluate, Workspace};
use clfcert_input::network::Network;

fn subset(a: Ivl, b: Ivl) -> bool {
    b.lo <= a.lo && a.hi <= b.hi
}

/// The certified ranges the dynamics are enclosed over: curvature, speed, wheelbase, the
/// steering limit and the outer radius of the Lyapunov region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant {
    pub kappa: Ivl,
    pub speed: Ivl,
    pub wheelbase: Ivl,
    pub max_steer: f64,
    pub r_out: f64,
    kappa_mag: f64,
    /// r_out², rounded down.
    r_out2: f64,
    /// [−a, a] and [−b, b]: the disturbance added to (ḋ, θ̇) (None: none).
    disturbance: Option<[Ivl; 2]>,
}

impl Plant {
    pub fn new(kappa: Ivl, speed: Ivl, wheelbase: Ivl, max_steer: f64, r_out: f64) -> Plant {
        Plant {
            kappa,
            speed,
            wheelbase,
            max_steer,
            r_out,
            kappa_mag: kappa.mag(),
            r_out2: Ivl::point(r_out).sqr().lo,
            disturbance: None,
        }
    }

    /// The same plant for every curvature a measurement may state: the range widened outward
    /// by the configuration's `kappa_tolerance`, which the plausibility check admits
    /// (regression, a review of 2026-12-25: with a tolerance of 0.5 a measured and true
    /// κ = 0.74 passed, while every step proof used the certified [0.25, 0.25]).
    pub fn with_kappa_tolerance(self, tol: f64) -> Plant {
        if tol == 0.0 {
            return self;
        }
        let kappa = Ivl::new(
            (self.kappa.lo - tol).next_down(),
            (self.kappa.hi + tol).next_up(),
        );
        Plant {
            kappa,
            kappa_mag: kappa.mag(),
            ..self
        }
    }

    /// The same plant with the disturbance |w_d| ≤ a, |w_θ| ≤ b added to the field ([0, 0]:
    /// none, the field computed exactly as without).
    pub fn with_disturbance(self, [a, b]: [f64; 2]) -> Plant {
        Plant {
            disturbance: (a != 0.0 || b != 0.0).then(|| [Ivl::new(-a, a), Ivl::new(-b, b)]),
            ..self
        }
    }

    /// The disturbance bounds [a, b] of the field (None: none).
    pub fn disturbance(&self) -> Option<[f64; 2]> {
        self.disturbance.map(|w| [w[0].hi, w[1].hi])
    }

    /// The plant of a guard.
    pub fn of(g: &Guard) -> Plant {
        Plant::new(g.kappa, g.speed, g.wheelbase, g.max_steer, g.r_out)
    }

    /// Every steering angle the certificate allows.
    pub fn full_range(&self) -> Ivl {
        Ivl::new(-self.max_steer, self.max_steer)
    }

    /// The right-hand side of the Frenet error dynamics over a box, for steering tangents
    /// `tan_u` and the certified ranges: (v sin θ, v (tan u / L − κ cos θ / (1 − dκ))), plus
    /// ([−a, a], [−b, b]) with a disturbance. The reach boxes and the decrease check (b)
    /// therefore hold for every disturbance signal within the bounds.
    #[inline]
    pub(crate) fn field(&self, r: [Ivl; 2], tan_u: Ivl) -> Option<[Ivl; 2]> {
        let one_minus = Ivl::ONE - r[0] * self.kappa;
        if one_minus.lo.is_nan() || one_minus.lo <= 0.0 {
            return None;
        }
        let (s, c) = (r[1].sin(), r[1].cos());
        let v = self.speed;
        let turn = tan_u / self.wheelbase - self.kappa * c / one_minus;
        let f = [v * s, v * turn];
        Some(match self.disturbance {
            None => f,
            Some(w) => [f[0] + w[0], f[1] + w[1]],
        })
    }

    /// The reach box from `b` over [0, `dur`] under steering tangents `tan_u`: R with
    /// b + [0, dur]·F(R) ⊆ R (a first-order Picard enclosure).
    #[inline]
    pub(crate) fn reach(&self, b: [Ivl; 2], tan_u: Ivl, dur: f64) -> Option<[Ivl; 2]> {
        let horizon = Ivl::new(0.0, dur);
        let grow = |f: [Ivl; 2]| [b[0] + horizon * f[0], b[1] + horizon * f[1]];
        let mut r = grow(self.field(b, tan_u)?);
        for _ in 0..PICARD {
            // Inflate the candidate a little, then check the Picard inclusion.
            let inflate = |x: Ivl| {
                Ivl::new(
                    x.lo - 0.1 * x.width() - 1e-12,
                    x.hi + 0.1 * x.width() + 1e-12,
                )
            };
            let w = [inflate(r[0]), inflate(r[1])];
            let next = grow(self.field(w, tan_u)?);
            if subset(next[0], w[0]) && subset(next[1], w[1]) {
                return Some(w);
            }
            r = next;
        }
        None
    }

    /// Inside D_out, and away from the path's centre of curvature.
    pub(crate) fn in_domain(&self, r: [Ivl; 2]) -> bool {
        let n2 = r[0].sqr() + r[1].sqr();
        n2.hi < self.r_out2 && (r[0].abs() * Ivl::point(self.kappa_mag)).hi < 1.0
    }
}

/// The steering tangents of a set of angles, enclosed (`tan_interval` of the elementary
/// enclosures: tan is increasing on (−π/2, π/2)).
pub(crate) fn tangents(u: Ivl) -> Ivl {
    let (tl, th) = clfcert_core::elementary::tan_interval(u.lo, u.hi);
    Ivl::new(tl, th)
}

/// The mean-value form of V on box `r` about its centre, V(c) + ∇V(r)·(r − c), and the
/// gradient's enclosure on `r`.
fn mean_value(net: &Network, ws: &mut Workspace<Ivl>, r: [Ivl; 2]) -> (Ivl, [Ivl; 2]) {
    let g = net.eval(&mut Portable, r, Order::Gradient, ws).g;
    let c = [Ivl::point(r[0].mid()), Ivl::point(r[1].mid())];
    let vc = net.eval(&mut Portable, c, Order::Value, ws).v;
    (vc + g[0] * (r[0] - c[0]) + g[1] * (r[1] - c[1]), g)
}

/// The four quarters of box `r` (split at the midpoints; together they cover it).
fn split4(r: [Ivl; 2]) -> [[Ivl; 2]; 4] {
    let (m0, m1) = (r[0].mid(), r[1].mid());
    let (a0, b0) = (Ivl::new(r[0].lo, m0), Ivl::new(m0, r[0].hi));
    let (a1, b1) = (Ivl::new(r[1].lo, m1), Ivl::new(m1, r[1].hi));
    [[a0, a1], [a0, b1], [b0, a1], [b0, b1]]
}

/// An upper bound of V on box `r`: the largest mean-value form on its four quarters.
fn quarters_upper(net: &Network, ws: &mut Workspace<Ivl>, r: [Ivl; 2]) -> f64 {
    split4(r)
        .iter()
        .map(|&q| mean_value(net, ws, q).0.hi)
        .fold(f64::NEG_INFINITY, upper_max)
}

/// The larger of two upper bounds, NaN (no bound) when either is: `f64::max` would drop a
/// NaN and keep the other, so four NaN quarters would have bounded V by −∞ (a review,
/// 2026-12-25; unreachable with an audited network, whose enclosures on D_out are finite).
fn upper_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// An upper bound of V on box `r`: the smallest of the natural extension, the mean-value
/// form and [`quarters_upper`] (what [`Monitor::keeps`] tries for proof (a)).
fn v_upper(net: &Network, ws: &mut Workspace<Ivl>, r: [Ivl; 2]) -> f64 {
    let natural = net.eval(&mut Portable, r, Order::Value, ws).v.hi;
    natural
        .min(mean_value(net, ws, r).0.hi)
        .min(quarters_upper(net, ws, r))
}

/// The fallback grid (docs/math.md's Algorithm 1 candidates): `CANDIDATES` angles evenly
/// spaced over [−max_steer, max_steer].
pub fn grid(max_steer: f64) -> [f64; CANDIDATES] {
    std::array::from_fn(|i| {
        (-max_steer + 2.0 * max_steer * i as f64 / (CANDIDATES - 1) as f64)
            .clamp(-max_steer, max_steer)
    })
}

/// The step from a mission's start box, proved once for every measurement of a start in the
/// box: `boxed` holds every measurement box of such a start (the start box widened by twice
/// the state error), and for each cell [g_i, g_{i+1}] of the fallback grid, `cells[i]` proves
/// the step for every command in the cell: any steering within the limit for latency_max
/// (the angle acting at the start is unknown), then the command. `level` is the lowest level
/// at which one cell is proved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartStep {
    pub boxed: [Ivl; 2],
    pub cells: [Option<StartCell>; CANDIDATES - 1],
    pub level: f64,
}

/// The proof of the start step for the commands in `u`: the step's reach box, the level the
/// proof needs (V ≤ level on the first phase's box, and on the second's unless V strictly
/// decreases there) and how the second phase is proved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartCell {
    pub u: Ivl,
    pub reach: [Ivl; 2],
    pub level: f64,
    pub proof: Proof,
}

/// [`StartStep`] for start box `start` (None: no cell's reach stays in the domain).
/// `clfcert mission` calls it to choose c_m ≥ `level`, so that the monitor's first check at
/// the start passes; the monitor calls it at construction with the same inputs, and uses the
/// cells proved at the level it guards.
pub fn start_step(
    net: &Network,
    plant: &Plant,
    config: &Config,
    start: [Ivl; 2],
) -> Option<StartStep> {
    // Every rounding below goes outward; the margin absorbs the one of a measurement box.
    let widen = |x: Ivl, e: f64| {
        let w = (2.0 * e * (1.0 + 1e-9) + 1e-12).next_up();
        Ivl::new((x.lo - w).next_down(), (x.hi + w).next_up())
    };
    let [ed, et] = config.state_error;
    let boxed = [widen(start[0], ed), widen(start[1], et)];
    let g = grid(plant.max_steer);
    let mut ws = Workspace::new(net, Ivl::ZERO);
    let cells: [Option<StartCell>; CANDIDATES - 1] = std::array::from_fn(|i| {
        start_cell(net, &mut ws, plant, config, boxed, Ivl::new(g[i], g[i + 1]))
    });
    let level = cells
        .iter()
        .flatten()
        .map(|c| c.level)
        .fold(f64::INFINITY, f64::min);
    level.is_finite().then_some(StartStep {
        boxed,
        cells,
        level,
    })
}

fn start_cell(
    net: &Network,
    ws: &mut Workspace<Ivl>,
    plant: &Plant,
    config: &Config,
    boxed: [Ivl; 2],
    u: Ivl,
) -> Option<StartCell> {
    let any = tangents(plant.full_range());
    let after = if config.servo_rate.is_some() {
        any
    } else {
        tangents(u)
    };
    let lat = config.latency_max;
    let ra = if lat > 0.0 {
        plant.reach(boxed, any, lat)?
    } else {
        boxed
    };
    let rb = plant.reach(ra, after, crate::time::horizon(config.dt_max))?;
    let reach = [ra[0].hull(rb[0]), ra[1].hull(rb[1])];
    if !plant.in_domain(reach) {
        return None;
    }
    // Without a first phase, the measurement box itself is only bounded through rb ⊇ boxed.
    let first = if lat > 0.0 {
        v_upper(net, ws, ra)
    } else {
        f64::NEG_INFINITY
    };
    let natural = net.eval(&mut Portable, rb, Order::Value, ws).v.hi;
    let (mvf, grad) = mean_value(net, ws, rb);
    let f = plant.field(rb, after)?;
    let decreases = lat > 0.0 && (grad[0] * f[0] + grad[1] * f[1]).hi <= -config.delta_s;
    let (second, proof) = if decreases {
        (f64::NEG_INFINITY, Proof::Decrease)
    } else {
        (natural.min(mvf.hi), Proof::Level)
    };
    let level = upper_max(first, second);
    level.is_finite().then_some(StartCell {
        u,
        reach,
        level,
        proof,
    })
}

impl Monitor {
    /// Whether V ≤ c_m is kept on reach box `r` of a phase with steering tangents `tan_u`:
    /// (a) V ≤ c_m on it (the natural extension first, then the mean-value form), or
    /// (b) strict decrease on it when the state at the phase's start is in S_{c_m}.
    fn keeps(&mut self, r: [Ivl; 2], tan_u: Ivl, induction: bool) -> Option<Proof> {
        let jet = self.net.eval(&mut Portable, r, Order::Value, &mut self.ws);
        if jet.v.hi <= self.level {
            return Some(Proof::Level);
        }
        let (mvf, g) = mean_value(&self.net, &mut self.ws, r);
        if mvf.hi <= self.level {
            return Some(Proof::Level);
        }
        if !induction {
            // Only (a) can hold: the mean-value form on the four quarters of the box.
            return (quarters_upper(&self.net, &mut self.ws, r) <= self.level)
                .then_some(Proof::Level);
        }
        let f = self.plant.field(r, tan_u)?;
        let dv = g[0] * f[0] + g[1] * f[1];
        (dv.hi <= -self.config.delta_s).then_some(Proof::Decrease)
    }

    /// Proves the new command `u` from measurement box `b`. The step has two phases: for up
    /// to `latency_max` the angle may be anywhere in `before` (the angles acting now, the
    /// commands that may still take effect) or at `u`; then `u` acts (with `servo_rate`,
    /// anywhere in that hull still) for up to the period's horizon, until the next command
    /// can take effect. The reach box of the step is the hull R of both phases' boxes. V ≤ c_m
    /// on R proves the step at once; otherwise each phase must keep V ≤ c_m by (a) or (b),
    /// the first phase's proof giving the second its induction hypothesis.
    pub(crate) fn prove(
        &mut self,
        b: [Ivl; 2],
        before: Ivl,
        u: f64,
        induction: bool,
    ) -> Option<([Ivl; 2], Proof)> {
        let both = tangents(before.hull(Ivl::point(u)));
        let after = if self.config.servo_rate.is_some() {
            both
        } else {
            tangents(Ivl::point(u))
        };
        let lat = self.config.latency_max;
        let ra = if lat > 0.0 {
            self.plant.reach(b, both, lat)?
        } else {
            b
        };
        let rb = self
            .plant
            .reach(ra, after, crate::time::horizon(self.config.dt_max))?;
        let r = [ra[0].hull(rb[0]), ra[1].hull(rb[1])];
        if !self.plant.in_domain(r) {
            return None;
        }
        let v = self
            .net
            .eval(&mut Portable, r, Order::Value, &mut self.ws)
            .v;
        if v.hi <= self.level {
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
}

impl Monitor {
    /// The start step's proof for command `u` from box `b` without the induction: when `b`
    /// lies in the start step's box and a cell holding `u` is proved at the guarded level.
    pub(crate) fn start_proof(&self, b: [Ivl; 2], u: f64) -> Option<([Ivl; 2], Proof)> {
        let s = self.start.as_ref()?;
        if !(subset(b[0], s.boxed[0]) && subset(b[1], s.boxed[1])) {
            return None;
        }
        s.cells
            .iter()
            .flatten()
            .find(|c| c.level <= self.level && c.u.lo <= u && u <= c.u.hi)
            .map(|c| (c.reach, c.proof))
    }
}

#[cfg(test)]
mod tests {
    /// An upper bound that is NaN stays no bound: the larger of it and any other is NaN,
    /// and so is a fold of NaN quarters, which `<= level` rejects.
    #[test]
    fn upper_max_keeps_nan() {
        assert!(upper_max(f64::NEG_INFINITY, f64::NAN).is_nan());
        assert!(upper_max(f64::NAN, 1.0).is_nan());
        assert_eq!(upper_max(-1.0, 2.0), 2.0);
        let q = [f64::NAN; 4].into_iter().fold(f64::NEG_INFINITY, upper_max);
        assert!(q.is_nan());
    }

    use super::*;

    /// A seeded uniform generator in [0, 1) (the monitor crate has no rand dependency).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn within(&mut self, x: Ivl) -> f64 {
            x.lo + (x.hi - x.lo) * self.next()
        }
    }

    /// The reach box with a disturbance encloses every trajectory of the disturbed error
    /// dynamics from the box, whatever the steering within its range, the parameters within
    /// theirs and the disturbance signal (piecewise constant, changing every substep, often
    /// at its corners); and it contains the undisturbed reach box.
    #[test]
    fn reach_boxes_enclose_disturbed_trajectories() {
        let base = Plant::new(
            Ivl::new(-0.2, 0.3),
            Ivl::new(0.45, 0.55),
            Ivl::new(0.28, 0.32),
            0.6,
            0.8,
        );
        let (a, b) = (0.3, 1.5);
        let plant = base.with_disturbance([a, b]);
        assert_eq!(plant.disturbance(), Some([a, b]));
        assert_eq!(base.with_disturbance([0.0, 0.0]), base);
        let start = [Ivl::new(0.10, 0.11), Ivl::new(-0.06, -0.05)];
        let tan_u = tangents(Ivl::new(-0.6, 0.2));
        let dur = 0.02;
        let r = plant.reach(start, tan_u, dur).expect("enclosed");
        let r0 = base.reach(start, tan_u, dur).expect("enclosed");
        for i in 0..2 {
            assert!(subset(r0[i], r[i]) && r[i].width() > r0[i].width());
        }
        let mut rng = Lcg(17);
        let n = 400;
        let h = dur / n as f64;
        for _ in 0..300 {
            let mut x = [rng.within(start[0]), rng.within(start[1])];
            let (v, l, k) = (
                rng.within(plant.speed),
                rng.within(plant.wheelbase),
                rng.within(plant.kappa),
            );
            for _ in 0..n {
                let t = rng.within(tan_u);
                let pick = |rng: &mut Lcg, m: f64| match (rng.next() * 3.0) as u32 {
                    0 => -m,
                    1 => m,
                    _ => m * (2.0 * rng.next() - 1.0),
                };
                let (wd, wt) = (pick(&mut rng, a), pick(&mut rng, b));
                let dd = v * x[1].sin() + wd;
                let dt = v * (t / l - k * x[1].cos() / (1.0 - x[0] * k)) + wt;
                x = [x[0] + h * dd, x[1] + h * dt];
                assert!(
                    r[0].lo <= x[0] && x[0] <= r[0].hi && r[1].lo <= x[1] && x[1] <= r[1].hi,
                    "{x:?} outside {r:?}"
                );
            }
        }
    }
}
