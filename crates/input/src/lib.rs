//! The readers of clfcert's input files — models (ONNX, JSON, TOML), vehicle files, path
//! files (TOML segments, CSV waypoints, F1TENTH tracks) and certificates — into plain,
//! validated values, with an [`InputError`](error::InputError) that names the file, the
//! place in it and the problem (`docs/formats.md`).
//!
//! The prover, the independent checker and the monitor all read their inputs through this
//! crate, so they agree on what a file means; none of their arithmetic is here (the one
//! evaluation here is the path's own binary64 evaluation at its cuts, with its stated error
//! bound: `path::Segment::chain`).

pub mod activation;
pub mod certificate;
pub mod error;
pub mod model;
pub mod network;
pub mod path;
pub mod source;
pub mod vehicle;
