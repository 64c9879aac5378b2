//! The monitor's assumptions (docs/math.md, "Sampled control"), stated in a TOML file and
//! logged when the monitor starts:
//!
//! ```toml
//! state_error = [0.005, 0.005]   # default: hard bound on |d̂ − d| (m) and |θ̂ − θ| (rad)
//! latency_max = 0.002            # default, s: a new command takes effect at most this long after its measurement
//! dt_max = 0.012                 # default, s: the longest control period, jitter included
//! servo_rate = 6.0               # default none, rad/s: the servo's guaranteed slew rate; with it the
//!                                # steering ramps, anywhere between the angles acting and the command
//! delta_s = 1e-6                 # default: strict-progress margin of proof (b)
//! kv = 0.0003                    # default: control cost of the fallback ordering (Algorithm 1's K_v)
//! speed_error = 0.0              # default, m/s: hard bound on |v̂ − v| (a measurement may state a larger one)
//! steer_error = 0.0              # default, rad: hard bound on the steering sensor's error
//! kappa_tolerance = 1e-6         # default, 1/m: how far a measured curvature may lie outside the
//!                                # certified range before it is taken for a different path
//! latch_emergency = true         # default: after an Emergency accept nothing until a reset
//! disturbance = [0.01, 0.02]     # default: the certificate's: bounds on the unmodelled |w_d| (m/s)
//!                                # and |w_theta| (rad/s) the reach boxes include; never above the certificate's
//! ```
//!
//! Every key may be left out (its default, as above, applies): a file holding only
//! `dt_max = 0.02` is a configuration. An empty file is the default configuration.

use clfcert_input::error::{InputError, line_of};
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub state_error: [f64; 2],
    pub latency_max: f64,
    pub dt_max: f64,
    pub servo_rate: Option<f64>,
    pub delta_s: f64,
    pub kv: f64,
    pub speed_error: f64,
    pub steer_error: f64,
    pub kappa_tolerance: f64,
    pub latch_emergency: bool,
    /// [a, b]: the disturbance bounds the step proofs include (docs/math.md, "Disturbance");
    /// `None`: the certificate's (none without one). Logged only when given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<[f64; 2]>,
}

impl Default for Config {
    /// 5 mm / 5 mrad estimate error, 2 ms latency, 12 ms control period.
    fn default() -> Self {
        Config {
            state_error: [0.005, 0.005],
            latency_max: 0.002,
            dt_max: 0.012,
            servo_rate: None,
            delta_s: 1e-6,
            kv: 3e-4,
            speed_error: 0.0,
            steer_error: 0.0,
            kappa_tolerance: 1e-6,
            latch_emergency: true,
            disturbance: None,
        }
    }
}

/// A configuration value out of its range: which key, the value and what it must be.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    pub key: &'static str,
    pub value: String,
    pub must: &'static str,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} = {}: {}", self.key, self.value, self.must)
    }
}

impl Config {
    /// Checks every value's range; the error names the first key out of range.
    pub fn check(&self) -> Result<(), ConfigError> {
        let err = |key, value: String, must| Err(ConfigError { key, value, must });
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        if !(ok(self.state_error[0]) && ok(self.state_error[1])) {
            let [a, b] = self.state_error;
            return err(
                "state_error",
                format!("[{a}, {b}]"),
                "two finite bounds >= 0 (m, rad)",
            );
        }
        if !ok(self.latency_max) {
            return err(
                "latency_max",
                self.latency_max.to_string(),
                "a finite time >= 0 s",
            );
        }
        if !(self.dt_max > 0.0 && self.dt_max.is_finite()) {
            return err("dt_max", self.dt_max.to_string(), "a finite time > 0 s");
        }
        if self.latency_max + self.dt_max > 1.0 {
            return err(
                "dt_max",
                self.dt_max.to_string(),
                "latency_max + dt_max must be <= 1 s",
            );
        }
        if let Some(r) = self.servo_rate
            && !(r > 0.0 && r.is_finite())
        {
            return err("servo_rate", r.to_string(), "a finite rate > 0 rad/s");
        }
        if !(self.delta_s > 0.0 && self.delta_s.is_finite()) {
            return err("delta_s", self.delta_s.to_string(), "a finite margin > 0");
        }
        if !ok(self.kv) {
            return err("kv", self.kv.to_string(), "a finite cost >= 0");
        }
        for (key, x, must) in [
            ("speed_error", self.speed_error, "a finite bound >= 0 m/s"),
            ("steer_error", self.steer_error, "a finite bound >= 0 rad"),
            (
                "kappa_tolerance",
                self.kappa_tolerance,
                "a finite tolerance >= 0 1/m",
            ),
        ] {
            if !ok(x) {
                return err(key, x.to_string(), must);
            }
        }
        if let Some([a, b]) = self.disturbance
            && !(ok(a) && ok(b))
        {
            return err(
                "disturbance",
                format!("[{a}, {b}]"),
                "two finite bounds >= 0 (m/s, rad/s)",
            );
        }
        Ok(())
    }

    /// [`Config::check`] with the error as text.
    pub fn validate(&self) -> Result<(), String> {
        self.check().map_err(|e| e.to_string())
    }

    /// Parses a configuration's text; `file` names it in messages.
    pub fn parse(file: &Path, text: &str) -> Result<Config, InputError> {
        let text = clfcert_input::error::strip_bom(text);
        let c: Config = toml::from_str(text).map_err(|e| {
            let at = e.span().map(|s| format!("line {}", line_of(text, s.start)));
            InputError::new(file, at, clfcert_input::error::toml_message(text, &e))
        })?;
        c.check()
            .map_err(|e| InputError::at(file, e.key, format!("{}: {}", e.value, e.must)))?;
        Ok(c)
    }

    /// Reads a configuration file.
    pub fn load(file: &Path) -> Result<Config, InputError> {
        let text = clfcert_input::source::read_text(file)?;
        Config::parse(file, &text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_has_its_documented_default() {
        let p = Path::new("m.toml");
        let c = Config::parse(p, "dt_max = 0.02\n").unwrap();
        assert_eq!(
            c,
            Config {
                dt_max: 0.02,
                ..Config::default()
            }
        );
        assert_eq!(Config::parse(p, "").unwrap(), Config::default());
        let d = Config::default();
        assert_eq!(
            (
                d.state_error,
                d.latency_max,
                d.dt_max,
                d.servo_rate,
                d.delta_s,
                d.kv
            ),
            ([0.005, 0.005], 0.002, 0.012, None, 1e-6, 3e-4)
        );
        assert_eq!(
            (
                d.speed_error,
                d.steer_error,
                d.kappa_tolerance,
                d.latch_emergency
            ),
            (0.0, 0.0, 1e-6, true)
        );
    }

    #[test]
    fn a_range_error_names_the_key_and_the_value() {
        let p = Path::new("m.toml");
        for (text, key, value) in [
            ("dt_max = -0.01", "dt_max", "-0.01"),
            ("dt_max = 0.0", "dt_max", "0"),
            ("latency_max = -1.0", "latency_max", "-1"),
            ("latency_max = 0.6\ndt_max = 0.6", "dt_max", "0.6"),
            ("servo_rate = 0.0", "servo_rate", "0"),
            ("state_error = [0.1, -0.2]", "state_error", "[0.1, -0.2]"),
            ("delta_s = 0.0", "delta_s", "0"),
            ("kv = -3.0", "kv", "-3"),
            ("speed_error = -0.1", "speed_error", "-0.1"),
            ("steer_error = inf", "steer_error", "inf"),
            ("kappa_tolerance = -1e-3", "kappa_tolerance", "-0.001"),
            (
                "disturbance = [0.01, -0.02]",
                "disturbance",
                "[0.01, -0.02]",
            ),
            ("disturbance = [nan, 0.0]", "disturbance", "NaN"),
        ] {
            let e = Config::parse(p, text).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains(value), "{text}: {e}");
        }
        let e = Config::parse(p, "dt = 0.01").unwrap_err().to_string();
        assert!(e.contains("dt"), "{e}");
    }
}
