//! clfcert: formal certification and audit of neural control Lyapunov functions (CLFs) for
//! path following — the prover and the commands built on it. See `README.md`, and
//! `docs/math.md` for what is proved.
//!
//! The workspace around it (docs/architecture.md): `clfcert-cert` (the certificate's wire
//! format), `clfcert-input` (the readers of every input file), `clfcert-core` (the portable
//! arithmetic shared with the runtime monitor) and `clfcert-check` (the independent checker,
//! which depends on none of this crate).
pub mod analyze;
pub mod bnb;
pub mod cancel;
pub mod certificate;
pub mod certify;
pub mod conditions;
pub mod controllers;
pub mod error;
pub mod gate;
pub mod interval;
pub mod merge;
pub mod mission;
pub mod monitor;
pub mod report;
pub mod residual;
pub mod sampling;
pub mod simulate;
pub mod smt;
pub mod train;

/// The specification, the soundness argument and the file formats, as written in `docs/`.
pub mod docs {
    #[doc = include_str!("../docs/math.md")]
    pub mod math {}
    #[doc = include_str!("../docs/soundness.md")]
    pub mod soundness {}
    #[doc = include_str!("../docs/formats.md")]
    pub mod formats {}
    #[doc = include_str!("../docs/certificate.md")]
    pub mod certificate {}
    #[doc = include_str!("../docs/dependencies.md")]
    pub mod dependencies {}
    #[doc = include_str!("../docs/analyze.md")]
    pub mod analyze {}
    #[doc = include_str!("../docs/mission.md")]
    pub mod mission {}
    #[doc = include_str!("../docs/z3.md")]
    pub mod z3 {}
    #[doc = include_str!("../docs/simulate.md")]
    pub mod simulate {}
    #[doc = include_str!("../docs/table1.md")]
    pub mod table1 {}
}
