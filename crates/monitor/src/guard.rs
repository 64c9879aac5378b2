//! What a monitor guards, taken from a certificate that a full audit found valid: the level
//! c_m, the curvature range the proofs cover, the speed and wheelbase ranges, the steering
//! limit and the outer radius of the Lyapunov region.

use crate::MonitorError;
use clfcert_cert::{Certificate, Claim, Verdict};
use clfcert_core::arith::Ivl;

/// The monitor's guarantees, from one certificate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guard {
    /// The level c_m of the set S_{c_m} the state must stay in.
    pub level: f64,
    /// Where the level comes from (for the log).
    pub level_from: &'static str,
    /// The curvatures the proofs cover (a mission: the path's enclosure).
    pub kappa: Ivl,
    pub speed: Ivl,
    pub wheelbase: Ivl,
    pub max_steer: f64,
    pub r_out: f64,
    /// A mission's start box (d, θ), widened by the projection's error.
    pub start: Option<[Ivl; 2]>,
    /// The disturbance [a, b] the certificate is proved under ([0, 0] without one).
    pub disturbance: [f64; 2],
}

impl Guard {
    /// The guard of `cert`. The caller vouches that the independent checker found `cert`
    /// valid against the files it is about (`clfcert monitor` runs it; a monitor image
    /// attests it); this only refuses a certificate that certifies nothing to guard, and
    /// takes what it guards from it.
    pub fn from_audited(cert: &Certificate) -> Result<Guard, MonitorError> {
        if !cert.claim.includes(&Claim::Invariance)
            || cert.verdict != Verdict::Certified
            || cert.shard.is_some()
        {
            return Err(MonitorError::InvalidCertificate(format!(
                "a monitor needs a whole certificate of the invariance claim, certified; this one claims {} with verdict {}{}",
                cert.claim,
                cert.verdict,
                if cert.shard.is_some() {
                    " and is one shard of a split proof"
                } else {
                    ""
                }
            )));
        }
        let p = &cert.parameters;
        let (level, kappa, level_from) = match &cert.mission {
            // The κ range of a mission is the path's enclosure, which its limit covers.
            Some(m) => (
                m.c_m,
                Ivl::new(m.curvature[0], m.curvature[1]),
                "the mission's c_m",
            ),
            // Otherwise the vehicle file's range is the one proved.
            None => {
                let bs = cert
                    .figures
                    .iter()
                    .find(|f| f.name == "beta_star")
                    .ok_or_else(|| {
                        MonitorError::NoLevel(
                            "no mission section and no beta_star figure (use a mission certificate or `analyze --certificate`)".into(),
                        )
                    })?;
                (
                    bs.value[0].next_down(),
                    Ivl::new(p.curvature.lo, p.curvature.hi),
                    "below beta_star's lower end (no mission)",
                )
            }
        };
        Ok(Guard {
            level,
            level_from,
            kappa,
            speed: p.speed.into(),
            wheelbase: p.wheelbase.into(),
            max_steer: p.max_steer,
            r_out: p.r_out,
            start: cert
                .mission
                .as_ref()
                .map(|m| [m.start_state.d.into(), m.start_state.t.into()]),
            disturbance: p.disturbance.map_or([0.0, 0.0], |w| [w.d, w.theta]),
        })
    }
}
