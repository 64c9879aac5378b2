//! The paper's Algorithm 1 (docs/math.md, "Control extraction"): for each of N steering
//! candidates predict one step ahead with the error model, cost K_v u² + V(x_next), apply
//! the argmin. With `tan_u_req` the candidates are u₀ ∈ [−u_req, u_req] and the exact
//! curvature feedforward is added: tan u = tan u₀ + Lκcos θ/(1 − dκ).
//!
//! Only θ_next depends on u (ḋ = v sin θ does not), so the first layer's pre-activations
//! are computed once per step and shifted per candidate.

use super::{Controller, Observation, Plant};
use clfcert_core::network::fast::FastNet;
use clfcert_input::network::Network;
use clfcert_input::path::track::Track;

/// The control cost per second: K_v = K_V_RATE · dt. The paper does not give its K_v; a
/// weight proportional to the step keeps the u² term comparable to the one-step change of
/// V (itself ∝ dt) whatever the control period.
pub const K_V_RATE: f64 = 0.2;
/// The paper's number of candidates.
pub const CANDIDATES: usize = 31;

pub struct Alg1 {
    net: FastNet,
    plant: Plant,
    /// tan of the candidates (over [−u_max, u_max], or [−u_req, u_req] with feedforward).
    tans: Vec<f64>,
    feedforward: bool,
    name: &'static str,
    /// Per-candidate buffers: tan u, θ_next, V(x_next).
    t: Vec<f64>,
    th: Vec<f64>,
    v: Vec<f64>,
}

impl Alg1 {
    pub fn new(net: &Network, plant: Plant, tan_u_req: Option<f64>) -> Alg1 {
        let umax = match tan_u_req {
            Some(t) => t.atan().min(plant.max_steer),
            None => plant.max_steer,
        };
        let n = CANDIDATES;
        let tans = (0..n)
            .map(|i| (-umax + 2.0 * umax * i as f64 / (n - 1) as f64).tan())
            .collect();
        Alg1 {
            net: FastNet::new(net),
            plant,
            tans,
            feedforward: tan_u_req.is_some(),
            name: if tan_u_req.is_some() {
                "alg1-ff"
            } else {
                "alg1"
            },
            t: vec![0.0; n],
            th: vec![0.0; n],
            v: vec![0.0; n],
        }
    }

    fn grid(&self, i: usize) -> f64 {
        let n = self.tans.len();
        -self.plant.max_steer + 2.0 * self.plant.max_steer * i as f64 / (n - 1) as f64
    }

    /// The argmin over the candidates, as tan u.
    pub fn choose(&mut self, d: f64, theta: f64, kappa: f64, v: f64) -> f64 {
        let (l, dt) = (self.plant.wheelbase, self.plant.dt);
        let drift = kappa * theta.cos() / (1.0 - d * kappa);
        let ff = if self.feedforward { l * drift } else { 0.0 };
        let d1 = d + dt * v * theta.sin();
        let tmax = self.plant.max_steer.tan();
        for i in 0..self.tans.len() {
            let t = (self.tans[i] + ff).clamp(-tmax, tmax);
            self.t[i] = t;
            self.th[i] = theta + dt * v * (t / l - drift);
        }
        self.net.batch_along_theta(d1, &self.th, &mut self.v);
        // The candidates' u: exact without feedforward (u_i on the grid), atan with it.
        let kv = K_V_RATE * dt;
        let mut best = (f64::INFINITY, 0.0);
        for i in 0..self.t.len() {
            let u = if self.feedforward {
                self.t[i].atan()
            } else {
                self.grid(i)
            };
            let cost = kv * u * u + self.v[i];
            if cost < best.0 {
                best = (cost, self.t[i]);
            }
        }
        best.1
    }
}

impl Controller for Alg1 {
    fn name(&self) -> &str {
        self.name
    }

    fn steer(&mut self, o: &Observation, _track: &Track) -> f64 {
        self.choose(o.d, o.theta, o.kappa, o.speed).atan()
    }
}
