//! Jets shared between the proofs of one run.
//!
//! A jet depends only on the network and the interval it is taken over. The decrease and
//! controller_decrease searches split the same root at the same binary64 midpoints, so they
//! judge many of the same boxes: on the paper's models 90 % of decrease's boxes come again
//! in controller_decrease (1209 of 1361 on the 2-16-16-1, 2437 of 2853 on the 2-64-64-1).
//! The cache hands the second search the jets the first computed. A hit returns exactly the
//! jet the evaluation would (it is the same deterministic computation on the same bits), so
//! trees, bounds and verdicts are the same with or without it. A cache belongs to one
//! network: its users (one `certify` run, one `Analyzer`) hold their network fixed.

use super::{Ws, jet, jet_portable};
use clfcert_core::activation::Order;
use clfcert_core::network::Jet;
use clfcert_input::network::Network;
use inari::Interval;
use std::collections::HashMap;
use std::sync::Mutex;

/// The bits of an interval pair, the key of its jets.
type Key = [u64; 4];

/// Jets per chunk of a [`Store`].
const CHUNK: usize = 1024;

/// What one entry may cost: its key and place, with the index's control byte, four times
/// over (the index has up to 16/7 slots an entry, and while it grows by doubling the old
/// table, half the size, and the new one coexist), and its jet once (the chunks never
/// move, and none is bigger than the cap leaves room for).
const ENTRY_BYTES: usize =
    4 * (std::mem::size_of::<(Key, u32)>() + 1) + std::mem::size_of::<Jet<Interval>>();

/// The jets of one map: an index from the bits of their intervals to their place, and the
/// jets in chunks of [`CHUNK`] that are filled in turn and never moved (jet i is the
/// (i mod CHUNK)-th of chunk i / CHUNK: every chunk but the last holds exactly CHUNK). A
/// map of jets that grows by doubling writes every jet again into fresh memory at each
/// step; here the index, a third of the size, does, and each page of jets is written once.
/// On this machine's virtual memory a first touch costs ≈ 2.7 µs, and the maps were half
/// the page faults of a 2-16-16-1 certify (docs/benchmarks.md).
#[derive(Default)]
struct Store {
    index: HashMap<Key, u32>,
    chunks: Vec<Vec<Jet<Interval>>>,
}

impl Store {
    fn get(&self, key: &Key) -> Option<Jet<Interval>> {
        let &i = self.index.get(key)?;
        let i = i as usize;
        self.chunks.get(i / CHUNK)?.get(i % CHUNK).cloned()
    }

    /// Keeps `jet` under `key` unless the store holds `cap` jets (or more than `u32` can
    /// number) or one under `key` already.
    fn insert(&mut self, key: Key, jet: Jet<Interval>, cap: usize) {
        let n = self.index.len();
        let Ok(i) = u32::try_from(n) else { return };
        if n >= cap || self.index.contains_key(&key) {
            return;
        }
        // By length, not capacity: an allocation may give a chunk more room than asked.
        if self.chunks.last().is_none_or(|c| c.len() == CHUNK) {
            self.chunks.push(Vec::with_capacity(CHUNK.min(cap - n)));
        }
        let chunk = self
            .chunks
            .last_mut()
            .expect("a chunk with room was pushed");
        chunk.push(jet);
        self.index.insert(key, i);
    }
}

/// The order-2 jets over boxes and the order-1 jets at points of one run, each map capped
/// (beyond its cap a jet is computed and not kept).
pub struct JetCache {
    boxes: Mutex<Store>,
    points: Mutex<Store>,
    cap: usize,
}

impl JetCache {
    /// A cache whose two maps take at most `max_bytes` together.
    pub fn new(max_bytes: usize) -> JetCache {
        JetCache {
            boxes: Mutex::new(Store::default()),
            points: Mutex::new(Store::default()),
            cap: max_bytes / 2 / ENTRY_BYTES,
        }
    }

    /// How many jets are kept.
    #[cfg(test)]
    fn len(&self) -> usize {
        let n = |m: &Mutex<Store>| m.lock().map_or(0, |m| m.index.len());
        n(&self.boxes) + n(&self.points)
    }

    fn get(
        &self,
        map: &Mutex<Store>,
        x: [Interval; 2],
        compute: impl FnOnce() -> Jet<Interval>,
    ) -> Jet<Interval> {
        let key = [x[0].inf(), x[0].sup(), x[1].inf(), x[1].sup()].map(f64::to_bits);
        // A poisoned lock (a panicking worker) only costs the cache.
        if let Some(j) = map.lock().ok().and_then(|m| m.get(&key)) {
            return j;
        }
        let j = compute();
        if let Ok(mut m) = map.lock() {
            m.insert(key, j.clone(), self.cap);
        }
        j
    }
}

/// [`jet`] of order 2 (the Hessian) over the box `x`, through the run's cache if any.
pub fn hessian(
    cache: Option<&JetCache>,
    net: &Network,
    x: [Interval; 2],
    ws: &mut Ws,
) -> Jet<Interval> {
    let mut eval = || jet(net, x, Order::Hessian, ws);
    match cache {
        Some(c) => c.get(&c.boxes, x, eval),
        None => eval(),
    }
}

/// [`jet_portable`] of order 1 (the gradient) at the point `c`, through the run's cache if
/// any.
pub fn gradient(
    cache: Option<&JetCache>,
    net: &Network,
    c: [Interval; 2],
    ws: &mut Ws,
) -> Jet<Interval> {
    let mut eval = || jet_portable(net, c, Order::Gradient, ws);
    match cache {
        Some(k) => k.get(&k.points, c, eval),
        None => eval(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bnb::Judge;
    use crate::conditions::Setup;
    use crate::conditions::controller::ControllerJudge;
    use crate::conditions::decrease::DecreaseJudge;
    use clfcert_cert::{Box2, Range};
    use clfcert_core::region::ShapeOps;
    use std::path::Path;

    fn setup() -> Setup {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("certificates");
        let m = clfcert_input::model::load_model(&dir.join("paper_car_2x16x16.json")).unwrap();
        let p = clfcert_input::vehicle::load_vehicle(&dir.join("paper_car.toml")).unwrap();
        Setup::new(m.network, p, m.controller)
    }

    /// Boxes of the root square cut into n×n, for n = 4, 8, 16 (the first levels of a
    /// search and some leaves).
    fn boxes(s: &Setup) -> Vec<Box2> {
        let root = s.region.root();
        let mut v = Vec::new();
        for n in [4, 8, 16] {
            let w = (root.d.hi - root.d.lo) / n as f64;
            let r = |i: usize| Range {
                lo: root.d.lo + w * i as f64,
                hi: root.d.lo + w * (i + 1) as f64,
            };
            v.extend((0..n * n).map(|j| Box2 {
                d: r(j / n),
                t: r(j % n),
            }));
        }
        v
    }

    /// Every judgement through the cache (on a miss, then on a hit, and with a cache that
    /// keeps nothing) is the judgement without it, bit for bit.
    #[test]
    fn judgements_through_the_cache_are_the_uncached_ones() {
        let s = setup();
        let k = s.controller.unwrap();
        let (full, none) = (JetCache::new(1 << 26), JetCache::new(0));
        let dec = |jets| DecreaseJudge {
            jets,
            ..DecreaseJudge::new(&s)
        };
        let ctl = |jets| ControllerJudge {
            setup: &s,
            k,
            shape: s.region,
            jets,
        };
        let mut ws = Ws::new(&s.net);
        for b in boxes(&s) {
            let want = format!("{:?}", dec(None).judge(&b, &mut ws));
            for jets in [Some(&full), Some(&full), Some(&none)] {
                assert_eq!(format!("{:?}", dec(jets).judge(&b, &mut ws)), want, "{b:?}");
            }
            let want = format!("{:?}", ctl(None).judge(&b, &mut ws));
            for jets in [Some(&full), Some(&full), Some(&none)] {
                assert_eq!(format!("{:?}", ctl(jets).judge(&b, &mut ws)), want, "{b:?}");
            }
        }
        assert!(full.len() > 300, "{} jets kept", full.len());
        assert_eq!(none.len(), 0);
    }

    #[test]
    fn a_hit_is_the_evaluation() {
        let s = setup();
        let cache = JetCache::new(1 << 20);
        let mut ws = Ws::new(&s.net);
        let x = [
            crate::interval::iv(0.3, 0.35),
            crate::interval::iv(-0.1, 0.0),
        ];
        let want = format!("{:?}", jet(&s.net, x, Order::Hessian, &mut ws));
        for _ in 0..2 {
            assert_eq!(
                format!("{:?}", hessian(Some(&cache), &s.net, x, &mut ws)),
                want
            );
        }
        let c = [
            crate::interval::iv(0.3, 0.3),
            crate::interval::iv(-0.05, -0.05),
        ];
        let want = format!("{:?}", jet_portable(&s.net, c, Order::Gradient, &mut ws));
        for _ in 0..2 {
            assert_eq!(
                format!("{:?}", gradient(Some(&cache), &s.net, c, &mut ws)),
                want
            );
        }
        assert_eq!(cache.len(), 2);
    }

    /// A store keeps each jet under its key across chunks, and no more than its cap; a key
    /// kept once is not kept again.
    #[test]
    fn a_store_keeps_up_to_its_cap_across_chunks() {
        let jet = |i: usize| {
            let x = crate::interval::iv(i as f64, i as f64 + 0.5);
            Jet {
                v: x,
                g: [x; 2],
                h: [x; 3],
            }
        };
        let key = |i: usize| [i as u64, 0, 0, 1];
        let cap = CHUNK + 7;
        let mut s = Store::default();
        for i in 0..cap + 100 {
            s.insert(key(i), jet(i), cap);
            s.insert(key(i), jet(i + 1), cap);
        }
        assert_eq!(s.index.len(), cap);
        assert_eq!(s.chunks.len(), 2);
        for i in 0..cap {
            assert_eq!(
                format!("{:?}", s.get(&key(i))),
                format!("{:?}", Some(jet(i)))
            );
        }
        assert!(s.get(&key(cap)).is_none());
        assert!(s.chunks.iter().all(|c| c.len() <= CHUNK) && s.chunks[0].len() == CHUNK);
        let mut small = Store::default();
        for i in 0..5 {
            small.insert(key(i), jet(i), 3);
        }
        assert_eq!((small.index.len(), small.chunks.len()), (3, 1));
        assert!(
            small.chunks[0].capacity() < CHUNK,
            "a chunk sized to the cap"
        );
    }
}
