//! clfcert: formal certification and audit of neural control Lyapunov functions (CLFs) for
//! path following. See `README.md`, `docs/` and `../shared/MATH.md` for what is proved.
pub mod activation;
pub mod analyze;
pub mod arith;
pub mod bnb;
pub mod certificate;
pub mod certify;
pub mod checker;
pub mod conditions;
pub mod controllers;
pub mod dynamics;
pub mod elementary;
pub mod error;
pub mod gate;
pub mod merge;
pub mod mission;
pub mod model;
pub mod monitor;
pub mod network;
pub mod path;
pub mod region;
pub mod report;
pub mod residual;
pub mod sampling;
pub mod simulate;
pub mod train;
pub mod vehicle;
pub mod verdict;

/// The soundness argument and the file formats, as written in `docs/`.
pub mod docs {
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
pub mod smt;
