//! The search's bounded cache of full configurations, by node id, packed.
//!
//! Node ids are dense, so a node finds its slot by index, not by hashing
//! (the hash map it replaces was a tenth of the exact search's profile).
//! The oldest configuration goes first when the cache is full; the root's
//! is never evicted, so every replay has somewhere to start.
//!
//! A configuration is kept as what a step can change: the lattice words
//! that hold a cell to remove or fill, masked to those cells (the others
//! are as at the root: no step of the search detaches an intersection
//! voxel or fills a void cell), and the robots, in two flat arenas.
//! Test1's configurations took about 270 bytes each as `Configuration`s (a
//! lattice of 19 words and two heap blocks), two thirds of its exact
//! search's memory; packed they take a few words. A configuration is
//! unpacked into a copy when it is asked for, so nothing is lent out.
//! (Whole words are copied, not looped over bit by bit: packing a bit per
//! cell costs a measurable share of a bounded search.)

use std::collections::VecDeque;
use trellis_core::{Cell, Configuration, Lattice, Robot};

const NOT_CACHED: u32 = u32::MAX;

/// The id that fills the slots of robots cleared off the structure on the
/// way from the root (a configuration has at most the root's robots).
const GONE: trellis_core::RobotId = trellis_core::RobotId::MAX;

/// Configurations of some nodes, at most `cap` of them.
pub struct ConfigCache {
    /// The root's lattice, which every configuration shares off the spans.
    template: Lattice,
    /// The lattice words that hold cells a step can change, and which
    /// bits of each are such cells.
    spans: Vec<(usize, u64)>,
    /// Robots per configuration.
    robots: usize,
    /// Per node id: its slot, or `NOT_CACHED`.
    slot_of: Vec<u32>,
    /// Per slot: its node id.
    ids: Vec<u32>,
    /// Per slot: one word a span.
    bits: Vec<u64>,
    /// Per slot: `robots` robots.
    crew: Vec<Robot>,
    free: Vec<u32>,
    /// Cached node ids, oldest first (the root is not in it).
    order: VecDeque<u32>,
    cap: usize,
}

impl ConfigCache {
    /// An empty cache for configurations of the search from `root`, which
    /// differ from it at most in `changeable` cells, holding as many as fit
    /// in `budget` bytes (at least 64, at most 2^24).
    pub fn new(budget: usize, root: &Configuration, changeable: &[Cell]) -> Self {
        let mut masks = std::collections::BTreeMap::<usize, u64>::new();
        for i in changeable.iter().filter_map(|&c| root.lattice.index(c)) {
            *masks.entry(i / 64).or_default() |= 1 << (i % 64);
        }
        let spans: Vec<(usize, u64)> = masks.into_iter().collect();
        let mut cache = ConfigCache {
            template: root.lattice.clone(),
            spans,
            robots: root.robots().len(),
            slot_of: Vec::new(),
            ids: Vec::new(),
            bits: Vec::new(),
            crew: Vec::new(),
            free: Vec::new(),
            order: VecDeque::new(),
            cap: 0,
        };
        cache.cap = (budget / cache.bytes_per_entry()).clamp(64, 1 << 24);
        cache
    }

    /// The bytes one configuration takes in the cache (its slot, its id's
    /// index and its place in the eviction order).
    pub fn bytes_per_entry(&self) -> usize {
        self.spans.len() * 8 + self.robots * std::mem::size_of::<Robot>() + 12
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.bits.capacity() * 8
            + self.crew.capacity() * std::mem::size_of::<Robot>()
            + (self.ids.capacity() + self.slot_of.capacity() + self.free.capacity() + self.order.capacity()) * 4
    }

    /// Configurations held.
    pub fn len(&self) -> usize {
        self.ids.len() - self.free.len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn slot(&self, id: u32) -> Option<usize> {
        self.slot_of.get(id as usize).filter(|&&s| s != NOT_CACHED).map(|&s| s as usize)
    }

    /// Whether the configuration of `id` is cached.
    pub fn contains(&self, id: u32) -> bool {
        self.slot(id).is_some()
    }

    /// A copy of the configuration of `id`, when cached.
    pub fn get(&self, id: u32) -> Option<Configuration> {
        let s = self.slot(id)?;
        let w = self.spans.len();
        let bits = &self.bits[s * w..(s + 1) * w];
        let mut l = self.template.clone();
        for (&(i, mask), &w) in self.spans.iter().zip(bits) {
            l.set_word_masked(i, mask, w);
        }
        let crew = &self.crew[s * self.robots..(s + 1) * self.robots];
        Some(Configuration::new(l, crew.iter().filter(|r| r.id != GONE).copied().collect()))
    }

    /// Caches the root's configuration, never to be evicted.
    pub fn insert_root(&mut self, id: u32, cfg: &Configuration) {
        self.place(id, cfg);
    }

    /// Caches `cfg` as the configuration of `id`, evicting the oldest when full.
    pub fn insert(&mut self, id: u32, cfg: &Configuration) {
        if let Some(s) = self.slot(id) {
            self.pack(s, cfg);
            return;
        }
        self.evict_if_full();
        self.place(id, cfg);
        self.order.push_back(id);
    }

    fn pack(&mut self, s: usize, cfg: &Configuration) {
        let w = self.spans.len();
        let bits = &mut self.bits[s * w..(s + 1) * w];
        let words = cfg.lattice.words();
        for (b, &(i, mask)) in bits.iter_mut().zip(&self.spans) {
            *b = words[i] & mask;
        }
        let crew = &mut self.crew[s * self.robots..(s + 1) * self.robots];
        let (present, gone) = crew.split_at_mut(cfg.robots().len());
        present.copy_from_slice(cfg.robots());
        for r in gone {
            r.id = GONE;
        }
        debug_assert!(
            self.get(self.ids[s]).as_ref() == Some(cfg),
            "the configuration differs off the changeable cells"
        );
    }

    fn place(&mut self, id: u32, cfg: &Configuration) {
        let s = match self.free.pop() {
            Some(s) => {
                self.ids[s as usize] = id;
                s as usize
            }
            None => {
                self.ids.push(id);
                self.bits.resize(self.ids.len() * self.spans.len(), 0);
                let filler = cfg.robots().first().copied().unwrap_or(Robot::new(
                    GONE,
                    trellis_core::Pose::new(Cell::new(0, 0, 0), trellis_core::Dir::PosZ),
                    false,
                ));
                self.crew.resize(self.crew.len() + self.robots, filler);
                self.ids.len() - 1
            }
        };
        if self.slot_of.len() <= id as usize {
            self.slot_of.resize(id as usize + 1, NOT_CACHED);
        }
        self.slot_of[id as usize] = s as u32;
        self.pack(s, cfg);
    }

    fn evict_if_full(&mut self) {
        if self.len() < self.cap {
            return;
        }
        if let Some(old) = self.order.pop_front() {
            if let Some(s) = self.slot(old) {
                self.slot_of[old as usize] = NOT_CACHED;
                self.free.push(s as u32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_core::{Bounds, Dir, Pose};

    /// A row of `n` voxels from x = 0 and a robot at x = `at`.
    fn cfg(n: usize, at: i32) -> Configuration {
        let mut l = Lattice::new(Bounds::new(Cell::new(0, 0, 0), Cell::new(9, 0, 1)));
        for x in 0..n as i32 {
            l.insert(Cell::new(x, 0, 0));
        }
        Configuration::new(l, vec![Robot::new(0, Pose::new(Cell::new(at, 0, 0), Dir::PosZ), false)])
    }

    fn cache(cap: usize) -> ConfigCache {
        let changeable: Vec<Cell> = (0..10).map(|x| Cell::new(x, 0, 0)).collect();
        let mut c = ConfigCache::new(0, &cfg(0, 0), &changeable);
        c.cap = cap;
        c
    }

    #[test]
    fn a_configuration_comes_back_as_it_went_in() {
        let mut c = cache(8);
        c.insert_root(0, &cfg(0, 0));
        for n in 1..6 {
            c.insert(n as u32, &cfg(n, n as i32 - 1));
        }
        for n in 1..6 {
            assert_eq!(c.get(n as u32), Some(cfg(n, n as i32 - 1)));
        }
        assert_eq!(c.get(0), Some(cfg(0, 0)));
    }

    #[test]
    fn the_oldest_goes_first_but_never_the_root() {
        let mut c = cache(3);
        c.insert_root(0, &cfg(0, 0));
        c.insert(1, &cfg(1, 0));
        c.insert(2, &cfg(2, 0));
        c.insert(3, &cfg(3, 0)); // full: 1 goes
        assert!(!c.contains(1));
        assert!(c.contains(0) && c.contains(2) && c.contains(3));
        c.insert(4, &cfg(4, 0)); // then 2, whose slot 4 takes
        assert!(!c.contains(2) && c.contains(0));
        assert_eq!(c.get(4), Some(cfg(4, 0)));
        assert_eq!(c.len(), 3);
    }
}
