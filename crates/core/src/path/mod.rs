//! The path geometry the mission check and the monitor run on: rigorous pieces of a
//! parsed path ([`pieces`](mod@pieces)) and the funnel's plane geometry around them ([`geometry`]).

pub mod geometry;
pub mod pieces;
pub mod truth;

pub use pieces::{Piece, pieces};
