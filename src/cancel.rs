//! Stopping a proof early from another thread (Python's Ctrl-C, `clfcert.certify` from a
//! notebook): a [`Cancel`] token in the [`Budget`](crate::bnb::Budget) makes every search and
//! every z3 pass stop as at a deadline, its open boxes staying open — the verdict is then
//! `inconclusive`, never `certified`.
//!
//! Budgets are `Copy`, so the token is a reference to one of a fixed set of process-wide
//! flags, held by a [`CancelGuard`] for the duration of a run and cleared when it drops (more
//! runs at once than flags: the extra flags are leaked, one byte each).

use std::sync::atomic::{AtomicBool, Ordering};

const SLOTS: usize = 64;
static FLAGS: [AtomicBool; SLOTS] = [const { AtomicBool::new(false) }; SLOTS];
static TAKEN: [AtomicBool; SLOTS] = [const { AtomicBool::new(false) }; SLOTS];

/// A cancellation token: `Cancel::default()` is never set.
#[derive(Clone, Copy, Debug, Default)]
pub struct Cancel(Option<&'static AtomicBool>);

impl Cancel {
    /// Whether the run was asked to stop.
    pub fn is_set(self) -> bool {
        self.0.is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

/// Owns a flag for one run; [`CancelGuard::cancel`] sets it, dropping the guard clears it.
pub struct CancelGuard {
    flag: &'static AtomicBool,
    slot: Option<usize>,
}

impl CancelGuard {
    pub fn new() -> CancelGuard {
        for (i, t) in TAKEN.iter().enumerate() {
            if t.compare_exchange(false, true, Ordering::AcqRel, Ordering::Relaxed)
                .is_ok()
            {
                FLAGS[i].store(false, Ordering::Relaxed);
                return CancelGuard {
                    flag: &FLAGS[i],
                    slot: Some(i),
                };
            }
        }
        CancelGuard {
            flag: Box::leak(Box::new(AtomicBool::new(false))),
            slot: None,
        }
    }

    /// The token to put in the run's budget.
    pub fn token(&self) -> Cancel {
        Cancel(Some(self.flag))
    }

    /// Asks the run to stop.
    pub fn cancel(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }
}

impl Default for CancelGuard {
    fn default() -> Self {
        CancelGuard::new()
    }
}

impl Drop for CancelGuard {
    fn drop(&mut self) {
        self.flag.store(false, Ordering::Relaxed);
        if let Some(i) = self.slot {
            TAKEN[i].store(false, Ordering::Release);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_guard_sets_its_token_only_and_clears_it_when_dropped() {
        assert!(!Cancel::default().is_set());
        let a = CancelGuard::new();
        let b = CancelGuard::new();
        a.cancel();
        assert!(a.token().is_set() && !b.token().is_set());
        let t = a.token();
        drop(a);
        assert!(!t.is_set());
        // More guards than slots still work.
        let many: Vec<CancelGuard> = (0..100).map(|_| CancelGuard::new()).collect();
        many[99].cancel();
        assert!(many[99].token().is_set() && !many[0].token().is_set());
    }
}
