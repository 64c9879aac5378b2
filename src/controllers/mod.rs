//! Steering controllers for the simulator: one trait, one file each.
//!
//! | name | what | file |
//! |---|---|---|
//! | `alg1` | the paper's Algorithm 1: N candidates over [−u_max, u_max], one-step prediction, cost K_v u² + V(x_next) | `alg1.rs` |
//! | `alg1-ff` | Algorithm 1 with the exact curvature feedforward tan u = tan u₀ + Lκcos θ/(1 − dκ), u₀ ∈ [−u_req, u_req] (docs/math.md) | `alg1.rs` |
//! | `dlc` | the linear law u = k₁d + k₂θ learned with the CLF, stored with the model | `dlc.rs` |
//! | `mpc-low`, `mpc-high` | LTV MPC on the linearised error model, a QP (clarabel) every 50 ms, low / high control cost | `mpc.rs` |
//! | `stanley` | Stanley's front-axle law with curvature feedforward | `stanley.rs` |
//! | `pure-pursuit` | pure pursuit with a fixed look-ahead | `pure_pursuit.rs` |
//!
//! Controllers see the measured error state and the path (for preview); they are not
//! trusted by any proof (the runtime monitor gates them).

pub mod alg1;
pub mod dlc;
pub mod mpc;
pub mod pure_pursuit;
pub mod stanley;

use crate::error::Error;
use clfcert_cert::{LinearController, Pose};
use clfcert_input::network::Network;
use clfcert_input::path::track::Track;

/// What a controller sees at a control step (measured, possibly noisy).
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    /// The car's pose in the world frame (rear axle).
    pub pose: Pose,
    /// Arc length of the foot point.
    pub s: f64,
    pub d: f64,
    pub theta: f64,
    pub kappa: f64,
    pub speed: f64,
}

/// The vehicle as the controllers model it (nominal values).
#[derive(Clone, Copy, Debug)]
pub struct Plant {
    pub wheelbase: f64,
    pub max_steer: f64,
    pub speed: f64,
    /// The control period (s).
    pub dt: f64,
}

/// A steering controller.
pub trait Controller: Send {
    fn name(&self) -> &str;
    /// The steering angle (rad) to apply until the next step; the simulator clamps it to
    /// ±u_max.
    fn steer(&mut self, obs: &Observation, track: &Track) -> f64;
    /// Forget any state (a new run starts).
    fn reset(&mut self) {}
    /// How many of the calls since `reset` computed a new decision (an MPC re-plans only
    /// every period and holds its plan in between); `None`: every call does.
    fn decisions(&self) -> Option<usize> {
        None
    }
    /// True once the controller has commanded a stop (a runtime monitor's Emergency): the
    /// run ends there, counted as stopped.
    fn stopped(&self) -> bool {
        false
    }
}

/// What the controllers may be built from.
pub struct Build<'a> {
    pub net: &'a Network,
    pub plant: Plant,
    /// The controller stored with the model (for `dlc`).
    pub learned: Option<LinearController>,
    /// An upper bound of tan(u_req) on A (for `alg1-ff`), when certified.
    pub tan_u_req: Option<f64>,
}

/// The controller names `by_name` accepts.
pub const NAMES: [&str; 7] = [
    "alg1",
    "alg1-ff",
    "dlc",
    "mpc-low",
    "mpc-high",
    "stanley",
    "pure-pursuit",
];

/// Builds a controller by name.
pub fn by_name(name: &str, b: &Build) -> Result<Box<dyn Controller>, Error> {
    Ok(match name {
        "alg1" => Box::new(alg1::Alg1::new(b.net, b.plant, None)),
        "alg1-ff" => {
            let t = b.tan_u_req.ok_or_else(|| {
                Error::Usage(
                    "alg1-ff needs a certified u_req (decrease on A must be proved)".into(),
                )
            })?;
            Box::new(alg1::Alg1::new(b.net, b.plant, Some(t)))
        }
        "dlc" => {
            let k = b.learned.ok_or_else(|| {
                Error::Usage("dlc: the model file stores no learned controller".into())
            })?;
            Box::new(dlc::Dlc::new(k))
        }
        "mpc-low" => Box::new(mpc::Mpc::new(b.plant, mpc::Weights::low(), "mpc-low")),
        "mpc-high" => Box::new(mpc::Mpc::new(b.plant, mpc::Weights::high(), "mpc-high")),
        "stanley" => Box::new(stanley::Stanley::new(b.plant, 1.0)),
        "pure-pursuit" => Box::new(pure_pursuit::PurePursuit::new(b.plant, 1.0)),
        other => {
            return Err(Error::Usage(format!(
                "unknown controller {other:?} (known: {})",
                NAMES.join(", ")
            )));
        }
    })
}
