//! Evaluation of the neural CLF V: ℝ² → ℝ ([`Network`](clfcert_input::network::Network)).
//!
//! [`Evaluate::eval`] is written once, generic over an [`Algebra`](crate::arith::Algebra),
//! and computes the value, the gradient and the Hessian in forward mode up to a requested
//! [`Order`](crate::activation::Order); the caller supplies a [`Workspace`] so that
//! evaluation never allocates. [`fast`] is a flattened binary64 evaluator for simulation, and
//! [`batch`] evaluates V and ∇V at many points at once for the float searches.

pub mod batch;
mod eval;
pub mod fast;

pub use eval::{Evaluate, Jet, Workspace};

#[cfg(test)]
mod tests;
