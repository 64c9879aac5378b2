//! Pure pursuit: aim at the path point a fixed arc length ahead of the foot point,
//! u = atan(2 L sin α / ℓ), α the target's bearing from the rear axle, ℓ its distance.

use super::{Controller, Observation, Plant};
use clfcert_input::path::track::Track;

pub struct PurePursuit {
    plant: Plant,
    lookahead: f64,
}

impl PurePursuit {
    pub fn new(plant: Plant, lookahead: f64) -> PurePursuit {
        PurePursuit { plant, lookahead }
    }
}

impl Controller for PurePursuit {
    fn name(&self) -> &str {
        "pure-pursuit"
    }

    fn steer(&mut self, o: &Observation, track: &Track) -> f64 {
        let (t, _) = track.at(o.s + self.lookahead);
        let (dx, dy) = (t.x - o.pose.x, t.y - o.pose.y);
        let dist = dx.hypot(dy).max(1e-6);
        let alpha = dy.atan2(dx) - o.pose.heading;
        (2.0 * self.plant.wheelbase * alpha.sin() / dist).atan()
    }
}
