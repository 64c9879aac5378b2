//! The portable core of clfcert, shared by the prover and the runtime monitor: one copy of
//! the arithmetic both run on.
//!
//! - [`arith`]: the [`Algebra`](arith::Algebra) the network and the dynamics are written
//!   against, binary64 ([`arith::F64`]) and the portable outward-rounded intervals
//!   ([`arith::Ivl`]: round to nearest, then one ulp outward; no rounding-mode changes);
//! - [`float`]: binary64 exp, ln, ln_1p, tanh, sin, cos, tan, hypot and powi with the same
//!   bits on every platform (not rigorous; for the float searches, training and simulation);
//! - [`elementary`]: table enclosures of tanh, the logistic function, softplus, sin, cos
//!   and tan in that arithmetic (docs/soundness.md §2);
//! - [`activation`], [`network`]: the activations' enclosures and the network's value,
//!   gradient and Hessian over boxes (and in binary64 at points, one at a time or, for the
//!   float searches, in blocks of points);
//! - [`dynamics`]: the path-following error model and the decrease quantity D̃;
//! - [`region`]: boxes against the Lyapunov region's sets, and the split;
//! - [`path`]: rigorous pieces of a path and the funnel's plane geometry.
//!
//! No allocation on the hot paths (evaluation takes a workspace), no platform intrinsics,
//! no dependency beyond the wire format and the readers.

#![deny(clippy::disallowed_methods)] // libm refused: clfcert_core::float (docs/determinism.md)

pub mod activation;
pub mod arith;
pub mod dynamics;
pub mod elementary;
pub mod float;
pub mod network;
pub mod path;
pub mod region;
pub mod rng;
