//! The MPC baseline: linear time-varying MPC on the path-error model, re-planned every
//! `PERIOD` seconds (20 Hz) and held in between, as MPCs run on such cars.
//!
//! Model: the Frenet error dynamics linearised along the reference (e = 0, tan u = Lκ),
//! discretised with step Ts = `PERIOD` over a horizon of `HORIZON` steps (1 s), with the
//! path's curvature previewed at the predicted arc lengths:
//!   d_{k+1} = d_k + Ts v θ_k
//!   θ_{k+1} = θ_k + Ts v (w_k / L − κ_k − κ_k² d_k),   w = tan u.
//! Cost Σ q_d d_k² + q_θ θ_k² + r (w_k − Lκ_k)², constraints |w_k| ≤ tan u_max. The states
//! are eliminated (condensed QP in the N inputs) and clarabel solves the QP. If the solver
//! fails, the previous plan's next input is used (and counted).

use super::{Controller, Observation, Plant};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use clfcert_input::path::track::Track;
use nalgebra::{DMatrix, DVector};

/// Re-planning period (s).
pub const PERIOD: f64 = 0.05;
/// Horizon (steps of PERIOD).
pub const HORIZON: usize = 20;

/// The MPC's weights.
#[derive(Clone, Copy, Debug)]
pub struct Weights {
    pub q_d: f64,
    pub q_theta: f64,
    pub r: f64,
}

impl Weights {
    /// Low control cost (MPCL).
    pub fn low() -> Weights {
        Weights {
            q_d: 1.0,
            q_theta: 0.1,
            r: 0.01,
        }
    }
    /// High control cost (MPCH).
    pub fn high() -> Weights {
        Weights {
            q_d: 1.0,
            q_theta: 0.1,
            r: 3.0,
        }
    }
}

pub struct Mpc {
    plant: Plant,
    w: Weights,
    name: &'static str,
    /// The current plan (tan u per step) and the time since it was made.
    plan: Vec<f64>,
    since: f64,
    /// QPs solved and failures.
    pub solves: usize,
    pub failures: usize,
}

impl Mpc {
    pub fn new(plant: Plant, w: Weights, name: &'static str) -> Mpc {
        Mpc {
            plant,
            w,
            name,
            plan: vec![],
            since: f64::INFINITY,
            solves: 0,
            failures: 0,
        }
    }

    /// Solves the QP from error state (d, θ) with previewed curvatures; the plan of tan u.
    pub fn solve(&mut self, d: f64, theta: f64, kappas: &[f64], v: f64) -> Option<Vec<f64>> {
        let n = kappas.len();
        let (l, ts) = (self.plant.wheelbase, PERIOD);
        let tmax = self.plant.max_steer.tan();
        // e_{k+1} = A_k e_k + B w_k + c_k; stack e_1..e_n = M e_0 + G w + h.
        let mut m = DMatrix::<f64>::identity(2, 2);
        let mut h = DVector::<f64>::zeros(2);
        let mut g = DMatrix::<f64>::zeros(2 * n, n);
        let mut big_m = DMatrix::<f64>::zeros(2 * n, 2);
        let mut big_h = DVector::<f64>::zeros(2 * n);
        let b = DVector::from_vec(vec![0.0, ts * v / l]);
        // The block row of the previous state in terms of w.
        let mut prev_g = DMatrix::<f64>::zeros(2, n);
        for k in 0..n {
            let kap = kappas[k];
            let a = DMatrix::from_row_slice(2, 2, &[1.0, ts * v, -ts * v * kap * kap, 1.0]);
            let c = DVector::from_vec(vec![0.0, -ts * v * kap]);
            m = &a * m;
            h = &a * h + c;
            let mut gk = &a * &prev_g;
            gk[(0, k)] += b[0];
            gk[(1, k)] += b[1];
            g.view_mut((2 * k, 0), (2, n)).copy_from(&gk);
            big_m.view_mut((2 * k, 0), (2, 2)).copy_from(&m);
            big_h.view_mut((2 * k, 0), (2, 1)).copy_from(&h);
            prev_g = gk;
        }
        let q = DVector::from_iterator(2 * n, (0..n).flat_map(|_| [self.w.q_d, self.w.q_theta]));
        let e0 = DVector::from_vec(vec![d, theta]);
        let free = &big_m * e0 + big_h;
        let gq = g.transpose() * DMatrix::from_diagonal(&q);
        let hess = &gq * &g + DMatrix::<f64>::identity(n, n) * self.w.r;
        let wref = DVector::from_iterator(n, kappas.iter().map(|k| l * k));
        let lin = &gq * free - wref * self.w.r;
        // Clarabel: min ½ wᵀPw + qᵀw, P = 2·hess (upper triangle), q = 2·lin;
        // |w| ≤ tmax as [I; −I] w + s = [tmax; tmax], s ≥ 0.
        let mut p_rows = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in i..n {
                p_rows[i][j] = 2.0 * hess[(i, j)];
            }
        }
        let p = CscMatrix::from(&p_rows);
        let qv: Vec<f64> = lin.iter().map(|x| 2.0 * x).collect();
        let mut a_rows = vec![vec![0.0; n]; 2 * n];
        for i in 0..n {
            a_rows[i][i] = 1.0;
            a_rows[n + i][i] = -1.0;
        }
        let a = CscMatrix::from(&a_rows);
        let bv = vec![tmax; 2 * n];
        let cones = [SupportedConeT::NonnegativeConeT(2 * n)];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(60)
            .build()
            .ok()?;
        let mut solver = DefaultSolver::new(&p, &qv, &a, &bv, &cones, settings).ok()?;
        solver.solve();
        self.solves += 1;
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Some(
                solver
                    .solution
                    .x
                    .iter()
                    .map(|w| w.clamp(-tmax, tmax))
                    .collect(),
            ),
            _ => {
                self.failures += 1;
                None
            }
        }
    }
}

impl Controller for Mpc {
    fn name(&self) -> &str {
        self.name
    }

    fn steer(&mut self, o: &Observation, track: &Track) -> f64 {
        self.since += self.plant.dt;
        if self.since >= PERIOD - 1e-12 || self.plan.is_empty() {
            let kappas: Vec<f64> = (0..HORIZON)
                .map(|k| track.at(o.s + o.speed * PERIOD * k as f64).1)
                .collect();
            match self.solve(o.d, o.theta, &kappas, o.speed) {
                Some(plan) => self.plan = plan,
                None => {
                    if !self.plan.is_empty() {
                        self.plan.remove(0);
                    }
                }
            }
            self.since = 0.0;
        }
        self.plan.first().copied().unwrap_or(0.0).atan()
    }

    fn reset(&mut self) {
        self.plan.clear();
        self.since = f64::INFINITY;
        self.solves = 0;
        self.failures = 0;
    }

    fn decisions(&self) -> Option<usize> {
        Some(self.solves)
    }
}
