//! The search's bounded cache of full configurations, by node id.
//!
//! Node ids are dense, so a node finds its slot by index, not by hashing
//! (the hash map it replaces was a tenth of the exact search's profile).
//! The oldest configuration goes first when the cache is full; the root's
//! is never evicted, so every replay has somewhere to start. A node being
//! expanded borrows its configuration ("lent") and gives it back, so that
//! an expansion copies nothing and eviction skips it meanwhile.

use std::collections::VecDeque;
use trellis_core::Configuration;

const NOT_CACHED: u32 = u32::MAX;

/// Configurations of some nodes, at most `cap` of them.
pub struct ConfigCache {
    /// Per node id: its slot, or `NOT_CACHED`.
    slot_of: Vec<u32>,
    /// (node id, configuration; `None` while lent out).
    slots: Vec<(u32, Option<Configuration>)>,
    free: Vec<u32>,
    /// Cached node ids, oldest first (the root is not in it).
    order: VecDeque<u32>,
    cap: usize,
}

impl ConfigCache {
    /// An empty cache holding at most `cap` configurations.
    pub fn new(cap: usize) -> Self {
        ConfigCache {
            slot_of: Vec::new(),
            slots: Vec::new(),
            free: Vec::new(),
            order: VecDeque::new(),
            cap: cap.max(2),
        }
    }

    /// Configurations held (lent ones included).
    pub fn len(&self) -> usize {
        self.slots.len() - self.free.len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn slot(&self, id: u32) -> Option<usize> {
        self.slot_of.get(id as usize).filter(|&&s| s != NOT_CACHED).map(|&s| s as usize)
    }

    /// The configuration of `id`, when cached and not lent out.
    pub fn get(&self, id: u32) -> Option<&Configuration> {
        self.slot(id).and_then(|s| self.slots[s].1.as_ref())
    }

    /// Caches the root's configuration, never to be evicted.
    pub fn insert_root(&mut self, id: u32, cfg: Configuration) {
        self.place(id, Some(cfg));
    }

    /// Caches `cfg` as the configuration of `id`, evicting the oldest when full.
    pub fn insert(&mut self, id: u32, cfg: Configuration) {
        if let Some(s) = self.slot(id) {
            self.slots[s].1 = Some(cfg);
            return;
        }
        self.evict_if_full();
        self.place(id, Some(cfg));
        self.order.push_back(id);
    }

    /// Takes out the configuration of `id` for an expansion, leaving its
    /// slot lent; `None` when not cached.
    pub fn lend(&mut self, id: u32) -> Option<Configuration> {
        self.slot(id).and_then(|s| self.slots[s].1.take())
    }

    /// Gives `id`, which is not cached, a lent slot: the caller rebuilds
    /// its configuration and gives it back.
    pub fn reserve_lent(&mut self, id: u32) {
        if self.slot(id).is_none() {
            self.evict_if_full();
            self.place(id, None);
            self.order.push_back(id);
        }
    }

    /// Gives back what [`ConfigCache::lend`] took (or its rebuilt configuration).
    pub fn give_back(&mut self, id: u32, cfg: Configuration) {
        match self.slot(id) {
            Some(s) => self.slots[s].1 = Some(cfg),
            None => self.insert(id, cfg),
        }
    }

    fn place(&mut self, id: u32, cfg: Option<Configuration>) {
        let s = match self.free.pop() {
            Some(s) => {
                self.slots[s as usize] = (id, cfg);
                s
            }
            None => {
                self.slots.push((id, cfg));
                (self.slots.len() - 1) as u32
            }
        };
        if self.slot_of.len() <= id as usize {
            self.slot_of.resize(id as usize + 1, NOT_CACHED);
        }
        self.slot_of[id as usize] = s;
    }

    fn evict_if_full(&mut self) {
        if self.len() < self.cap {
            return;
        }
        // A lent one goes to the back; only one is lent at a time, so this ends.
        while let Some(old) = self.order.pop_front() {
            let Some(s) = self.slot(old) else { continue };
            if self.slots[s].1.is_none() {
                self.order.push_back(old);
                continue;
            }
            self.slots[s].1 = None;
            self.slot_of[old as usize] = NOT_CACHED;
            self.free.push(s as u32);
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_core::{Bounds, Cell, Lattice};

    fn cfg(n: usize) -> Configuration {
        let mut l = Lattice::new(Bounds::new(Cell::new(0, 0, 0), Cell::new(9, 0, 0)));
        for x in 0..n as i32 {
            l.insert(Cell::new(x, 0, 0));
        }
        Configuration::new(l, Vec::new())
    }

    #[test]
    fn the_oldest_goes_first_but_never_the_root_nor_one_lent_out() {
        let mut c = ConfigCache::new(3);
        c.insert_root(0, cfg(0));
        c.insert(1, cfg(1));
        c.insert(2, cfg(2));
        let lent = c.lend(1).expect("cached");
        c.insert(3, cfg(3)); // full: 1 is lent, so 2 goes
        assert!(c.get(2).is_none());
        assert!(c.get(0).is_some() && c.get(3).is_some());
        c.give_back(1, lent);
        assert_eq!(c.get(1).map(|x| x.lattice.len()), Some(1));
        c.insert(4, cfg(4)); // now 1 is the oldest
        assert!(c.get(1).is_none() && c.get(0).is_some());
        assert_eq!(c.len(), 3);
    }
}
