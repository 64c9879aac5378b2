//! The JSON protocol of `clfcert monitor` (one object per line or per datagram).
//!
//! A request is a measurement with the proposed steering `u`, or a reset: `{"reset": true}`
//! (within the session: time still never goes back) or `{"reset": true, "session": N}` (a new
//! session N, which must be above the current one; the clock may start again). The answer
//! to a measurement is a [`Response`], to a reset a [`ResetDone`]. Enum values are snake_case
//! strings (`"accept"`, `"would_leave"`, `"level"`, …) named as in [`Verdict`], [`Reason`] and
//! [`Proof`]. Unknown keys, duplicate keys and missing required keys are errors.
//!
//! ```json
//! {"d":0.05,"theta":-0.02,"speed":0.5,"kappa":0.0,"t":12.34,"err_d":0.004,"u":0.3}
//! {"seq":7,"verdict":"accept","reason":"none","proof":"level","steer":0.3,"command":7}
//! {"d":0.05,"theta":-0.02,"speed":0.5,"kappa":0.0,"t":12.35,"steer":0.29,"err_steer":0.01,"applied":7,"u":0.3}
//! ```

use super::{Decision, Measurement, Proof, Reason, Verdict};
use serde::{Deserialize, Serialize};

/// A measurement and the proposed steering `u` (rad). `err_d`, `err_theta`, `err_speed`,
/// `err_steer` default to 0 (the configured bounds apply), `steer` to none (no steering
/// sensor) and `applied` to 0 (no echo).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Wire {
    pub d: f64,
    pub theta: f64,
    pub speed: f64,
    pub kappa: f64,
    pub t: f64,
    pub err_d: f64,
    pub err_theta: f64,
    pub err_speed: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steer: Option<f64>,
    pub err_steer: f64,
    pub applied: u64,
    pub u: f64,
}

impl Wire {
    pub fn measurement(&self) -> Measurement {
        Measurement {
            err_d: self.err_d,
            err_theta: self.err_theta,
            err_speed: self.err_speed,
            steer: self.steer.unwrap_or(f64::NAN),
            err_steer: self.err_steer,
            applied: self.applied,
            ..Measurement::new(self.d, self.theta, self.speed, self.kappa, self.t)
        }
    }
}

/// A parsed request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Request {
    Check(Wire),
    /// A reset; with a session id, a new session.
    Reset(Option<u64>),
}

/// Every key a request may have, read straight from the text (so that serde's derive names
/// a duplicate key; a `serde_json::Value` would keep the last one silently).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    d: Option<f64>,
    theta: Option<f64>,
    speed: Option<f64>,
    kappa: Option<f64>,
    t: Option<f64>,
    err_d: Option<f64>,
    err_theta: Option<f64>,
    err_speed: Option<f64>,
    steer: Option<f64>,
    err_steer: Option<f64>,
    applied: Option<u64>,
    u: Option<f64>,
    reset: Option<bool>,
    session: Option<u64>,
}

impl Raw {
    fn reset(&self) -> Result<Request, String> {
        let fields = [
            self.d,
            self.theta,
            self.speed,
            self.kappa,
            self.t,
            self.err_d,
            self.err_theta,
            self.err_speed,
            self.steer,
            self.err_steer,
            self.u,
        ];
        if self.reset != Some(true) || fields.iter().any(Option::is_some) || self.applied.is_some()
        {
            return Err(
                "a reset request is {\"reset\": true} or {\"reset\": true, \"session\": N}".into(),
            );
        }
        Ok(Request::Reset(self.session))
    }

    fn check(&self) -> Result<Request, String> {
        if self.session.is_some() {
            return Err("`session` belongs to a reset request".into());
        }
        let need = |x: Option<f64>, key: &str| x.ok_or(format!("missing field `{key}`"));
        Ok(Request::Check(Wire {
            d: need(self.d, "d")?,
            theta: need(self.theta, "theta")?,
            speed: need(self.speed, "speed")?,
            kappa: need(self.kappa, "kappa")?,
            t: need(self.t, "t")?,
            u: need(self.u, "u")?,
            err_d: self.err_d.unwrap_or(0.0),
            err_theta: self.err_theta.unwrap_or(0.0),
            err_speed: self.err_speed.unwrap_or(0.0),
            steer: self.steer,
            err_steer: self.err_steer.unwrap_or(0.0),
            applied: self.applied.unwrap_or(0),
        }))
    }
}

impl Request {
    /// Parses one request; the error says what is wrong with it.
    pub fn parse(s: &str) -> Result<Request, String> {
        if s.trim().is_empty() {
            return Err("an empty request".into());
        }
        let raw: Raw = serde_json::from_str(s).map_err(|e| e.to_string())?;
        if raw.reset.is_some() {
            raw.reset()
        } else {
            raw.check()
        }
    }
}

/// One answer: the decision for request number `seq` (from 1), and for a request that could
/// not be parsed the reason in `error` (its decision is the one for a non-finite
/// measurement: an Emergency). `command` is the decision's sequence number, to be echoed
/// as `applied` once the drive controller applies `steer` (0 for an Emergency).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Response {
    pub seq: u64,
    pub verdict: Verdict,
    pub reason: Reason,
    pub proof: Proof,
    pub steer: f64,
    pub command: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The answer to a reset: `{"seq": N, "reset": true, "session": S}` (the session now), or
/// for a refused new session the reason in `error` (nothing changed).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ResetDone {
    pub seq: u64,
    pub reset: bool,
    pub session: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl Response {
    pub fn new(seq: u64, d: Decision, error: Option<String>) -> Response {
        Response {
            seq,
            verdict: d.verdict,
            reason: d.reason,
            proof: d.proof,
            steer: d.steer,
            command: d.command,
            error,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names of `as_str` are the wire's (serde's) names.
    #[test]
    fn as_str_names_are_the_wire_names() {
        use Reason::*;
        let wire = |v: serde_json::Value| v.as_str().unwrap().to_string();
        for r in [
            None,
            OutsideCertifiedSet,
            WouldLeave,
            SpeedOutOfRange,
            CurvatureOutOfRange,
            NonFiniteInput,
            StaleMeasurement,
            MeasurementJump,
            NoCertifiedInput,
            SteeringOutOfRange,
            ArithmeticFault,
            LinkRejected,
            Latched,
            SteeringFeedback,
            OutOfOrder,
            LatencyExceeded,
        ] {
            assert_eq!(wire(serde_json::to_value(r).unwrap()), r.as_str());
        }
        for v in [Verdict::Accept, Verdict::Veto, Verdict::Emergency] {
            assert_eq!(wire(serde_json::to_value(v).unwrap()), v.as_str());
        }
        for p in [Proof::None, Proof::Level, Proof::Decrease] {
            assert_eq!(wire(serde_json::to_value(p).unwrap()), p.as_str());
        }
    }

    /// Regression (campaign): duplicate keys were taken silently (the last one won).
    #[test]
    fn regression_duplicate_keys_are_an_error() {
        let e = Request::parse(r#"{"d":0,"d":0.5,"theta":0,"speed":0.5,"kappa":0,"t":1,"u":0}"#)
            .unwrap_err();
        assert!(e.contains("duplicate field `d`"), "{e}");
        let e = Request::parse(r#"{"reset":true,"reset":true}"#).unwrap_err();
        assert!(e.contains("duplicate"), "{e}");
    }

    #[test]
    fn requests_parse_with_their_defaults_and_name_what_is_wrong() {
        let w = match Request::parse(r#"{"d":0.1,"theta":0,"speed":0.5,"kappa":0,"t":1,"u":0.2}"#) {
            Ok(Request::Check(w)) => w,
            other => panic!("{other:?}"),
        };
        let m = w.measurement();
        assert!(m.steer.is_nan() && m.applied == 0 && m.err_speed == 0.0 && w.u == 0.2);
        assert_eq!(
            Request::parse(r#"{"reset":true}"#),
            Ok(Request::Reset(None))
        );
        assert_eq!(
            Request::parse(r#"{"reset":true,"session":4}"#),
            Ok(Request::Reset(Some(4)))
        );
        for (text, says) in [
            ("", "empty"),
            ("   ", "empty"),
            (r#"{"reset":false}"#, "reset request"),
            (r#"{"reset":true,"d":0}"#, "reset request"),
            (
                r#"{"d":0,"theta":0,"speed":0.5,"kappa":0,"t":1}"#,
                "missing field `u`",
            ),
            (
                r#"{"d":0,"theta":0,"speed":0.5,"kappa":0,"t":1,"u":0,"session":2}"#,
                "session",
            ),
            (
                r#"{"d":0,"theta":0,"speed":0.5,"kappa":0,"t":1,"u":0,"x":2}"#,
                "unknown field",
            ),
            (
                r#"{"d":0,"theta":0,"speed":0.5,"kappa":0,"t":1,"u":0,"applied":-1}"#,
                "u64",
            ),
        ] {
            let e = Request::parse(text).unwrap_err();
            assert!(e.contains(says), "{text}: {e}");
        }
    }
}
