//! The errors of the prover and the CLI. The binary maps them to exit codes (`cli`).

use clfcert_input::error::InputError;
use std::path::PathBuf;
use thiserror::Error;

/// Every error the library reports.
#[derive(Debug, Error)]
pub enum Error {
    /// Bad input data (exit 65).
    #[error(transparent)]
    Input(#[from] InputError),
    /// A usage problem: flags that contradict each other or ask for the impossible (exit 64).
    #[error("{0}")]
    Usage(String),
    /// An output file could not be created or written (exit 73, sysexits' CANTCREAT). The
    /// message is the path; the I/O error follows as its source (one line with `{:#}`).
    #[error("cannot write {}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A bug or an unexpected state (exit 70).
    #[error("internal error: {0}")]
    Internal(String),
}
