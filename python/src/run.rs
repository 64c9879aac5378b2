//! Long calls with the GIL released and Ctrl-C honoured.
//!
//! The work runs on a scoped worker thread (inside a rayon pool of the requested size, or the
//! global one) with a cancellation token in its budget; the calling thread waits with the GIL
//! released and, every 50 ms, takes it back only to run Python's signal handlers. A
//! `KeyboardInterrupt` (or any exception a handler raises) cancels the token, the proof stops
//! as at a deadline, the worker is joined, and the exception propagates: nothing the call
//! would have returned or written exists. A panic of the worker becomes `InternalError`.

use crate::errors;
use clfcert::cancel::{Cancel, CancelGuard};
use pyo3::prelude::*;
use std::sync::{Condvar, Mutex};
use std::time::Duration;

/// How often the waiting thread looks at Python's signals.
const POLL: Duration = Duration::from_millis(50);

/// Runs `f` with the token of a fresh cancellation flag, `threads` worker threads (None: the
/// global pool, one per core), the GIL released.
pub fn interruptible<T, F>(py: Python<'_>, threads: Option<usize>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(Cancel) -> T + Send,
{
    if threads == Some(0) {
        return Err(errors::usage("threads must be at least 1"));
    }
    let pool = match threads {
        None => None,
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| errors::internal(format!("cannot start {n} threads: {e}")))?,
        ),
    };
    let guard = CancelGuard::new();
    let token = guard.token();
    // Set by the worker when it ends (even by a panic: the flag is set in a drop guard).
    let done = (Mutex::new(false), Condvar::new());
    struct Finish<'a>(&'a (Mutex<bool>, Condvar));
    impl Drop for Finish<'_> {
        fn drop(&mut self) {
            if let Ok(mut d) = self.0.0.lock() {
                *d = true;
            }
            self.0.1.notify_all();
        }
    }
    std::thread::scope(|s| {
        let worker = s.spawn(|| {
            let _finish = Finish(&done);
            match &pool {
                Some(p) => p.install(|| f(token)),
                None => f(token),
            }
        });
        loop {
            let finished = py.detach(|| {
                let g = done.0.lock().unwrap_or_else(|e| e.into_inner());
                let (g, _) = done
                    .1
                    .wait_timeout_while(g, POLL, |d| !*d)
                    .unwrap_or_else(|e| e.into_inner());
                *g
            });
            if finished {
                break;
            }
            if let Err(e) = py.check_signals() {
                guard.cancel();
                let _ = py.detach(|| worker.join());
                return Err(e);
            }
        }
        py.detach(|| worker.join())
            .map_err(|_| errors::internal("a panic was caught in the proof (a bug)"))
    })
}
