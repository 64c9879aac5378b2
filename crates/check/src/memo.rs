//! A leaf's evaluations shared between the covers of one audit.
//!
//! The network's Taylor data over a box and θ's sine and cosine there ([`Evals`]) depend
//! only on the network and the box, not on the condition, its curvatures or its level. The
//! covers of one certificate split the same root at the same binary64 midpoints, so many of
//! their leaves are the same boxes: on the paper's 2-16-16-1, 340 of decrease's 672 closed
//! leaves are closed leaves of controller_decrease too, and the figures' covers repeat them
//! again. Each box is evaluated once. A kept entry is what the evaluation would return (the
//! same deterministic computation on the same bits), so every check is the same with or
//! without it. The memo belongs to one checker, whose network is fixed.

use crate::checker::Evals;
use clfcert_input::network::Network;
use inari::Interval;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// The boxes kept at most (≈ 330 bytes each and ≈ 100 in the map with its slack: at most
/// ≈ 30 MiB); beyond, evaluations are not kept. Each is allocated once and shared: the
/// map's growth moves pointers, not evaluations, and a hit copies none.
const CAP: usize = 1 << 16;

/// The box's bits, and whether the mean-value data were asked for.
type Key = ([u64; 4], bool);

pub(crate) struct Memo {
    map: Mutex<HashMap<Key, Arc<Evals>>>,
}

impl Memo {
    pub(crate) fn new() -> Memo {
        Memo {
            map: Mutex::new(HashMap::new()),
        }
    }

    /// [`Evals::new`], computed once per box and `mvf`.
    pub(crate) fn evals(&self, net: &Network, x: [Interval; 2], mvf: bool) -> Arc<Evals> {
        let bits = [x[0].inf(), x[0].sup(), x[1].inf(), x[1].sup()].map(f64::to_bits);
        let key = (bits, mvf);
        // A poisoned lock (a panicking worker) only costs the memo.
        if let Some(e) = self.map.lock().ok().and_then(|m| m.get(&key).cloned()) {
            return e;
        }
        let e = Arc::new(Evals::new(net, x, mvf));
        if let Ok(mut m) = self.map.lock() {
            if m.len() < CAP {
                m.insert(key, Arc::clone(&e));
            }
        }
        e
    }

    /// How many boxes are kept.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.map.lock().map_or(0, |m| m.len())
    }
}
