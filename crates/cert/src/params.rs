//! The parameters a proof is made for (docs/formats.md, "Vehicle file"), as plain values with
//! their invariants, and the canonical text a certificate binds to by SHA-256.

use serde::{Deserialize, Serialize};

/// A closed interval of a parameter, lo ≤ hi (a number is the interval [x, x]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    pub lo: f64,
    pub hi: f64,
}

impl Range {
    pub fn point(x: f64) -> Range {
        Range { lo: x, hi: x }
    }
    pub fn is_point(&self) -> bool {
        self.lo == self.hi
    }
    /// The distinct endpoints (one for a point).
    pub fn endpoints(&self) -> Vec<f64> {
        if self.is_point() {
            vec![self.lo]
        } else {
            vec![self.lo, self.hi]
        }
    }
    pub fn mag(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }
}

impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_point() {
            write!(f, "{}", self.lo)
        } else {
            write!(f, "[{}, {}]", self.lo, self.hi)
        }
    }
}

/// The parameters a proof is made for. Construct through [`Params::validated`] (the vehicle
/// file reader does) so the invariants below hold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// v, m/s, lo > 0.
    pub speed: Range,
    /// L, m, lo > 0.
    pub wheelbase: Range,
    /// u_max, rad, 0 < u_max < π/2.
    pub max_steer: f64,
    /// Inner radius of the Lyapunov region, 0 ≤ r_in < r_out.
    pub r_in: f64,
    pub r_out: f64,
    /// κ, 1/m, with max |κ| · r_out < 1.
    pub curvature: Range,
    /// The car's body, for the mission funnel (optional; without it the car is a point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub footprint: Option<Footprint>,
    /// Bounds on unmodelled motion the proofs must withstand (docs/math.md, "Disturbance");
    /// `None` is no disturbance (a zero one is stored as `None`, so that certificates without
    /// one keep their parameters' SHA-256).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<Disturbance>,
}

/// Unknown, time-varying, measurable additive disturbances of the error dynamics:
/// ḋ = v sin θ + w_d and θ̇ = … + w_θ with |w_d| ≤ `d` (m/s, lateral slip) and
/// |w_θ| ≤ `theta` (rad/s, yaw-rate error or steering bias). Both finite and ≥ 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    pub d: f64,
    pub theta: f64,
}

impl Disturbance {
    /// The disturbance (a, b), or `None` when both are 0 (no disturbance).
    pub fn nonzero(d: f64, theta: f64) -> Option<Disturbance> {
        (d != 0.0 || theta != 0.0).then_some(Disturbance { d, theta })
    }

    /// The same direction scaled by `s` ≥ 0.
    pub fn scaled(&self, s: f64) -> Disturbance {
        Disturbance {
            d: self.d * s,
            theta: self.theta * s,
        }
    }
}

/// The car's body around the rear axle (the point d_e measures): width, and how far it
/// reaches beyond the front axle and behind the rear axle. All ≥ 0, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Footprint {
    pub width: f64,
    pub front_overhang: f64,
    pub rear_overhang: f64,
}

/// A parameter problem: which field and why (the caller attaches the file or flag).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    pub field: &'static str,
    pub problem: String,
}

fn perr(field: &'static str, problem: impl Into<String>) -> ParamError {
    ParamError {
        field,
        problem: problem.into(),
    }
}

/// The binary64 number nearest π/2 lies below it, so `max_steer <= PI_2_LO` means
/// `max_steer < π/2`.
#[allow(clippy::approx_constant)]
const PI_2_LO: f64 = 1.5707963267948966;

/// The plausible ranges of docs/formats.md: what a road or research car can have.
pub const PLAUSIBLE_SPEED: (f64, f64) = (1e-3, 100.0);
pub const PLAUSIBLE_WHEELBASE: (f64, f64) = (1e-2, 20.0);
pub const PLAUSIBLE_R_OUT: (f64, f64) = (0.0, 10.0);
pub const PLAUSIBLE_DISTURBANCE: (f64, f64) = (0.0, 100.0);

fn check_range(r: Range, field: &'static str) -> Result<Range, ParamError> {
    if !r.lo.is_finite() || !r.hi.is_finite() {
        return Err(perr(field, format!("must be finite, got {r}")));
    }
    if r.lo > r.hi {
        return Err(perr(
            field,
            format!("interval [{}, {}] has lo > hi", r.lo, r.hi),
        ));
    }
    Ok(r)
}

impl Range {
    /// The range `[lo, hi]`, checked finite and ordered; `field` names it in the error.
    pub fn checked(lo: f64, hi: f64, field: &'static str) -> Result<Range, ParamError> {
        check_range(Range { lo, hi }, field)
    }
}

impl Params {
    /// Checks the invariants of [`Params`] and names the first field that breaks one.
    pub fn validated(self) -> Result<Params, ParamError> {
        let finite = |x: f64, f: &'static str| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(perr(f, format!("must be finite, got {x}")))
            }
        };
        for (r, f) in [
            (self.speed, "vehicle.speed"),
            (self.wheelbase, "vehicle.wheelbase"),
            (self.curvature, "path.curvature"),
        ] {
            check_range(r, f)?;
        }
        finite(self.max_steer, "vehicle.max_steer")?;
        if let Some(w) = &self.disturbance {
            for (x, f) in [(w.d, "disturbance.d"), (w.theta, "disturbance.theta")] {
                if !(x.is_finite() && x >= 0.0) {
                    return Err(perr(f, format!("must be a finite bound >= 0, got {x}")));
                }
            }
        }
        finite(self.r_in, "region.r_in")?;
        finite(self.r_out, "region.r_out")?;
        if self.speed.lo <= 0.0 {
            return Err(perr(
                "vehicle.speed",
                format!("must be > 0 m/s, got {}", self.speed),
            ));
        }
        if self.wheelbase.lo <= 0.0 {
            return Err(perr(
                "vehicle.wheelbase",
                format!("must be > 0 m, got {}", self.wheelbase),
            ));
        }
        // The binary64 number 1.5707963267948966 lies below π/2, so `<=` it is `< π/2`.
        if !(self.max_steer > 0.0 && self.max_steer <= PI_2_LO) {
            return Err(perr(
                "vehicle.max_steer",
                format!(
                    "must satisfy 0 < max_steer < pi/2 rad, got {}",
                    self.max_steer
                ),
            ));
        }
        if self.r_in < 0.0 {
            return Err(perr(
                "region.r_in",
                format!("must be >= 0, got {}", self.r_in),
            ));
        }
        if self.r_out <= self.r_in {
            return Err(perr(
                "region.r_out",
                format!("must be > r_in = {}, got {}", self.r_in, self.r_out),
            ));
        }
        self.plausible()?;
        // |κ|·|d| < 1 on the whole region (the model is valid only there): rounded up.
        let kd = (self.curvature.mag() * self.r_out).next_up();
        if kd >= 1.0 {
            return Err(perr(
                "path.curvature",
                format!(
                    "|curvature| * r_out must be < 1 (the error model breaks down at the curvature centre), got {kd}"
                ),
            ));
        }
        Ok(self)
    }

    /// Rejects values no car has (docs/formats.md, "Plausible ranges"): a speed of 1e300 m/s
    /// or a wheelbase of 1e-300 m is a unit or typing error, and a proof about it is no proof
    /// about the car.
    fn plausible(&self) -> Result<(), ParamError> {
        let mut checks = vec![
            (
                "vehicle.speed",
                self.speed.lo,
                self.speed.hi,
                PLAUSIBLE_SPEED,
                "m/s",
            ),
            (
                "vehicle.wheelbase",
                self.wheelbase.lo,
                self.wheelbase.hi,
                PLAUSIBLE_WHEELBASE,
                "m",
            ),
            ("region.r_out", self.r_out, self.r_out, PLAUSIBLE_R_OUT, ""),
        ];
        if let Some(w) = &self.disturbance {
            checks.push(("disturbance.d", w.d, w.d, PLAUSIBLE_DISTURBANCE, "m/s"));
            checks.push((
                "disturbance.theta",
                w.theta,
                w.theta,
                PLAUSIBLE_DISTURBANCE,
                "rad/s",
            ));
        }
        for (field, lo, hi, (min, max), unit) in checks {
            if lo < min || hi > max {
                let v = if lo == hi {
                    format!("{lo:?}")
                } else {
                    format!("[{lo:?}, {hi:?}]")
                };
                return Err(perr(
                    field,
                    format!(
                        "{v} {unit} is outside the plausible range [{min:?}, {max:?}] {unit} (docs/formats.md, \"Plausible ranges\")"
                    )
                    .replace("  ", " "),
                ));
            }
        }
        Ok(())
    }

    /// The canonical text of the parameters (stable key order, shortest round-trip numbers).
    pub fn canonical_json(&self) -> String {
        serde_json::to_string(self).expect("finite parameters serialize")
    }

    /// SHA-256 of [`Params::canonical_json`]: what certificates bind to.
    pub fn sha256(&self) -> String {
        crate::sha256_hex(self.canonical_json().as_bytes())
    }
}
