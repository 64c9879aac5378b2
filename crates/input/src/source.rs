//! Where an input comes from: a file, or standard input when the path is `-` (every reader
//! goes through here, so `-` works wherever a file is read; standard input can be read once
//! per process, a second `-` is an error).

use crate::error::InputError;
use std::io::Read;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

static STDIN_TAKEN: AtomicBool = AtomicBool::new(false);

/// True for the path `-`.
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// The bytes of `path` (standard input for `-`).
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, InputError> {
    if is_stdin(path) {
        if STDIN_TAKEN.swap(true, Ordering::SeqCst) {
            return Err(InputError::whole(
                path,
                "standard input is read once: give `-` for one input only",
            ));
        }
        let mut b = Vec::new();
        std::io::stdin()
            .lock()
            .read_to_end(&mut b)
            .map_err(|e| InputError::whole(path, format!("cannot read standard input: {e}")))?;
        return Ok(b);
    }
    std::fs::read(path).map_err(|e| InputError::whole(path, format!("cannot read: {e}")))
}

/// The text of `path` (standard input for `-`), which must be UTF-8.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    String::from_utf8(read_bytes(path)?).map_err(|e| {
        InputError::whole(
            path,
            format!(
                "cannot read: not UTF-8 text (byte {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}
