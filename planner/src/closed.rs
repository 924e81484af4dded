//! The closed table: the least cost seen per state hash.
//!
//! Open addressing over the Zobrist hash itself, linear probing, at most
//! three quarters full (fuller probes longer, emptier spends the memory
//! budget sooner; a slot is 16 bytes). The hashes are uniform already, so
//! their low bits index the table with no hashing of their own, and a key
//! and its cost share a slot: a lookup is one cache miss where hashbrown's
//! separate control bytes make it two, and the children's lookups are a
//! large share of an exact search.

/// The empty slot's key. A state whose hash is 0 is stored as 1 (two
/// states' hashes colliding is as likely as any other pair's).
const EMPTY: u64 = 0;

/// State hash → least g.
pub struct Closed {
    slots: Vec<(u64, u32)>,
    len: usize,
}

#[inline]
fn stored(hash: u64) -> u64 {
    if hash == EMPTY {
        1
    } else {
        hash
    }
}

impl Closed {
    /// A table for about `n` states before it first grows.
    pub fn with_capacity(n: usize) -> Self {
        Closed { slots: vec![(EMPTY, 0); (4 * n / 3 + 1).next_power_of_two().max(16)], len: 0 }
    }

    /// States held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The slot of `key`, or the empty one where it would go.
    #[inline]
    fn find(&self, key: u64) -> usize {
        let mask = self.slots.len() - 1;
        let mut i = key as usize & mask;
        loop {
            let k = self.slots[i].0;
            if k == key || k == EMPTY {
                return i;
            }
            i = (i + 1) & mask;
        }
    }

    /// The least g recorded for `hash`.
    #[inline]
    pub fn get(&self, hash: u64) -> Option<u32> {
        let key = stored(hash);
        let s = self.slots[self.find(key)];
        (s.0 == key).then_some(s.1)
    }

    /// Starts loading the slot of `hash` into the cache.
    #[inline]
    pub fn prefetch(&self, hash: u64) {
        let i = stored(hash) as usize & (self.slots.len() - 1);
        #[cfg(target_arch = "x86_64")]
        // SAFETY: a prefetch is only a hint; the pointer is in bounds.
        unsafe {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            _mm_prefetch::<_MM_HINT_T0>(self.slots.as_ptr().add(i) as *const i8);
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = i;
    }

    /// Records `g` for `hash` (replacing what was there).
    pub fn insert(&mut self, hash: u64, g: u32) {
        if 4 * (self.len + 1) > 3 * self.slots.len() {
            self.grow();
        }
        let key = stored(hash);
        let i = self.find(key);
        if self.slots[i].0 == EMPTY {
            self.len += 1;
        }
        self.slots[i] = (key, g);
    }

    fn grow(&mut self) {
        let bigger = vec![(EMPTY, 0); 2 * self.slots.len()];
        let old = std::mem::replace(&mut self.slots, bigger);
        for s in old.into_iter().filter(|s| s.0 != EMPTY) {
            let i = self.find(s.0);
            self.slots[i] = s;
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.slots.len() * std::mem::size_of::<(u64, u32)>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::HashMap;

    proptest! {
        #[test]
        fn holds_what_a_hash_map_holds(ops in proptest::collection::vec((0u64..64, 0u32..100), 1..300)) {
            let mut t = Closed::with_capacity(4);
            let mut m = HashMap::new();
            for (k, g) in ops {
                // Small keys collide in the low bits: the probing is tested.
                let hash = k << 40 | (k % 3);
                prop_assert_eq!(t.get(hash), m.get(&hash).copied());
                t.insert(hash, g);
                m.insert(hash, g);
                prop_assert_eq!(t.len(), m.len());
            }
            for (h, g) in &m {
                prop_assert_eq!(t.get(*h), Some(*g));
            }
        }
    }

    #[test]
    fn the_hash_zero_is_a_key_like_any_other() {
        let mut t = Closed::with_capacity(4);
        assert_eq!(t.get(0), None);
        t.insert(0, 7);
        assert_eq!(t.get(0), Some(7));
        assert_eq!(t.len(), 1);
    }
}
