//! The JSON protocol of `clfcert monitor` (one object per line or per datagram).
//!
//! A request is a [`Wire`] measurement with the proposed steering, or `{"reset": true}`;
//! the answer is a [`Response`] (to a reset: a [`ResetDone`]). Enum values are snake_case strings (`"accept"`,
//! `"would_leave"`, `"level"`, …) named as in [`Verdict`], [`Reason`] and [`Proof`].
//!
//! ```json
//! {"d":0.05,"theta":-0.02,"speed":0.5,"kappa":0.0,"t":12.34,"err_d":0.004,"u":0.3}
//! {"seq":7,"verdict":"accept","reason":"none","proof":"level","steer":0.3}
//! ```

use super::{Decision, Measurement, Proof, Reason, Verdict};
use serde::{Deserialize, Serialize};

/// A measurement and the proposed steering `u` (rad); `err_d`, `err_theta` default to 0
/// (the configured bound applies).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Wire {
    pub d: f64,
    pub theta: f64,
    pub speed: f64,
    pub kappa: f64,
    pub t: f64,
    #[serde(default)]
    pub err_d: f64,
    #[serde(default)]
    pub err_theta: f64,
    pub u: f64,
}

impl Wire {
    pub fn measurement(&self) -> Measurement {
        Measurement {
            d: self.d,
            theta: self.theta,
            speed: self.speed,
            kappa: self.kappa,
            t: self.t,
            err_d: self.err_d,
            err_theta: self.err_theta,
        }
    }
}

/// A parsed request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Request {
    Check(Wire),
    Reset,
}

impl Request {
    /// Parses one request; the error says what is wrong with it.
    pub fn parse(s: &str) -> Result<Request, String> {
        let v: serde_json::Value = serde_json::from_str(s).map_err(|e| e.to_string())?;
        if let Some(o) = v.as_object()
            && o.contains_key("reset")
        {
            return match (o.len(), o["reset"].as_bool()) {
                (1, Some(true)) => Ok(Request::Reset),
                _ => Err("a reset request is exactly {\"reset\": true}".into()),
            };
        }
        serde_json::from_value(v)
            .map(Request::Check)
            .map_err(|e| e.to_string())
    }
}

/// One answer: the decision for request number `seq` (from 1), and for a request that could
/// not be parsed the reason in `error` (its decision is the one for a non-finite
/// measurement: an Emergency).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Response {
    pub seq: u64,
    pub verdict: Verdict,
    pub reason: Reason,
    pub proof: Proof,
    pub steer: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The answer to `{"reset": true}`: `{"seq": N, "reset": true}`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ResetDone {
    pub seq: u64,
    pub reset: bool,
}

impl Response {
    pub fn new(seq: u64, d: Decision, error: Option<String>) -> Response {
        Response {
            seq,
            verdict: d.verdict,
            reason: d.reason,
            proof: d.proof,
            steer: d.steer,
            error,
        }
    }
}
