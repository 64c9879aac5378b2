//! DLC: the linear law learned together with the CLF, u = k₁ d_e + k₂ θ_e (the model
//! file's `controller`), as the paper's verified comparison controller.

use super::{Controller, Observation};
use clfcert_cert::LinearController;
use clfcert_input::path::track::Track;

pub struct Dlc {
    k: [f64; 2],
}

impl Dlc {
    pub fn new(k: LinearController) -> Dlc {
        Dlc { k: k.k }
    }
}

impl Controller for Dlc {
    fn name(&self) -> &str {
        "dlc"
    }

    fn steer(&mut self, o: &Observation, _track: &Track) -> f64 {
        self.k[0] * o.d + self.k[1] * o.theta
    }
}
