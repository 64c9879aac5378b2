//! Stanley (Hoffmann et al., DARPA 2005): steer by the heading error plus the arctangent
//! of the front axle's cross-track error over speed, u = −θ − atan(k e_f / v) + atan(Lκ),
//! e_f = d + L sin θ the front axle's offset (> 0 left).

use super::{Controller, Observation, Plant};
use clfcert_input::path::track::Track;

pub struct Stanley {
    plant: Plant,
    gain: f64,
}

impl Stanley {
    pub fn new(plant: Plant, gain: f64) -> Stanley {
        Stanley { plant, gain }
    }
}

impl Controller for Stanley {
    fn name(&self) -> &str {
        "stanley"
    }

    fn steer(&mut self, o: &Observation, _track: &Track) -> f64 {
        let l = self.plant.wheelbase;
        let ef = o.d + l * o.theta.sin();
        -o.theta - (self.gain * ef / o.speed.max(0.05)).atan() + (l * o.kappa).atan()
    }
}
