//! The monitor's assumptions (docs/math.md, "Sampled control"), stated in a TOML file and
//! logged when the monitor starts:
//!
//! ```toml
//! state_error = [0.005, 0.005]   # hard bound on |d̂ − d| (m) and |θ̂ − θ| (rad)
//! latency_max = 0.002            # s: a new command takes effect at most this long after its measurement
//! dt_max = 0.012                 # s: the longest control period, jitter included
//! servo_rate = 6.0               # rad/s (optional): the servo's guaranteed slew rate; with it the
//!                                # steering ramps, anywhere between the angles acting and the command
//! delta_s = 1e-6                 # strict-progress margin of proof (b)
//! kv = 0.0003                    # control cost of the fallback ordering (Algorithm 1's K_v)
//! ```

use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub state_error: [f64; 2],
    pub latency_max: f64,
    pub dt_max: f64,
    #[serde(default)]
    pub servo_rate: Option<f64>,
    #[serde(default = "default_delta")]
    pub delta_s: f64,
    #[serde(default = "default_kv")]
    pub kv: f64,
}

fn default_delta() -> f64 {
    1e-6
}

fn default_kv() -> f64 {
    3e-4
}

impl Default for Config {
    /// 5 mm / 5 mrad estimate error, 2 ms latency, 12 ms control period.
    fn default() -> Self {
        Config {
            state_error: [0.005, 0.005],
            latency_max: 0.002,
            dt_max: 0.012,
            servo_rate: None,
            delta_s: default_delta(),
            kv: default_kv(),
        }
    }
}

impl Config {
    pub fn validate(&self) -> Result<(), String> {
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        if !(ok(self.state_error[0]) && ok(self.state_error[1])) {
            return Err("state_error must be two finite bounds >= 0".into());
        }
        if !(ok(self.latency_max)
            && self.dt_max > 0.0
            && self.dt_max.is_finite()
            && self.latency_max + self.dt_max <= 1.0)
        {
            return Err(
                "latency_max >= 0 and dt_max > 0 (s), with latency_max + dt_max <= 1 s".into(),
            );
        }
        if self.servo_rate.is_some_and(|r| !(r > 0.0 && r.is_finite())) {
            return Err("servo_rate must be > 0 rad/s".into());
        }
        if !(self.delta_s > 0.0 && self.delta_s.is_finite() && ok(self.kv)) {
            return Err("delta_s must be > 0 and kv >= 0".into());
        }
        Ok(())
    }

    /// Reads a configuration file.
    pub fn load(file: &Path) -> Result<Config, clfcert_input::error::InputError> {
        let text = std::fs::read_to_string(file).map_err(|e| {
            clfcert_input::error::InputError::whole(file, format!("cannot read: {e}"))
        })?;
        let c: Config = toml::from_str(&text).map_err(|e| {
            let at = e
                .span()
                .map(|s| format!("line {}", clfcert_input::error::line_of(&text, s.start)));
            clfcert_input::error::InputError::new(file, at, e.message().trim().to_string())
        })?;
        c.validate()
            .map_err(|e| clfcert_input::error::InputError::whole(file, e))?;
        Ok(c)
    }
}
