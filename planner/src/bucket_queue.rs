//! Exact mode's open list: states by f, then h, newest first, in buckets.
//!
//! f and h are small integers (a few hundred at most on these scenarios),
//! so a bucket per (f, h) with a stack in each pops in O(1) where a binary
//! heap of a million entries pays a cache miss per level. Ids are pushed in increasing order, so each
//! stack's top is the newest: the same order as the heap's
//! `(f, h, Reverse(id))`, and the same search.

use std::collections::BTreeMap;

/// Keys with f below this and h below [`DENSE_H`] go in buckets; the rest
/// in a sorted map. A bound near the heuristic's "unreachable" (about 2^20,
/// times 16 for the weighted key) would otherwise allocate a bucket row for
/// every f below it, hundreds of megabytes for one state.
const DENSE_F: usize = 1 << 14;
const DENSE_H: usize = 1 << 10;

/// A min-queue of ids keyed by `(f, h)`, the largest id first on a tie.
#[derive(Default)]
pub struct BucketQueue {
    /// `buckets[f][h]`: the ids pushed with that key, oldest first.
    buckets: Vec<Vec<Vec<u32>>>,
    /// The keys beyond the buckets, each with its ids, oldest first.
    far: BTreeMap<(u32, u32), Vec<u32>>,
    /// No bucket below this f holds an id.
    low: usize,
    len: usize,
}

impl BucketQueue {
    /// An empty queue.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `id` with key `(f, h)`.
    pub fn push(&mut self, f: u32, h: u32, id: u32) {
        self.len += 1;
        if f as usize >= DENSE_F || h as usize >= DENSE_H {
            self.far.entry((f, h)).or_default().push(id);
            return;
        }
        let (f, h) = (f as usize, h as usize);
        if self.buckets.len() <= f {
            self.buckets.resize_with(f + 1, Vec::new);
        }
        let row = &mut self.buckets[f];
        if row.len() <= h {
            row.resize_with(h + 1, Vec::new);
        }
        row[h].push(id);
        self.low = self.low.min(f);
    }

    /// Removes the id of the least key (the newest on a tie) with its f.
    pub fn pop(&mut self) -> Option<(u32, u32)> {
        while self.low < self.buckets.len() && self.buckets[self.low].iter().all(Vec::is_empty) {
            self.low += 1;
        }
        let near = self.buckets.get(self.low).and_then(|row| row.iter().position(|s| !s.is_empty()));
        let near = near.map(|h| (self.low as u32, h as u32));
        let far = self.far.first_key_value().map(|(k, _)| *k);
        let popped = match (near, far) {
            (Some(n), Some(f)) if f < n => self.pop_far(),
            (Some((f, h)), _) => self.buckets[f as usize][h as usize].pop().map(|id| (f, id)),
            (None, Some(_)) => self.pop_far(),
            (None, None) => None,
        }?;
        self.len -= 1;
        Some(popped)
    }

    /// The newest id of the least far key, with its f.
    fn pop_far(&mut self) -> Option<(u32, u32)> {
        let mut first = self.far.first_entry()?;
        let f = first.key().0;
        let id = first.get_mut().pop()?;
        if first.get().is_empty() {
            first.remove();
        }
        Some((f, id))
    }

    /// The ids queued.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        let stacks: usize = self.buckets.iter().flatten().map(|s| s.capacity() * 4 + 24).sum();
        let far: usize = self.far.values().map(|s| s.capacity() * 4 + 56).sum();
        stacks + self.buckets.len() * 24 + far
    }

    /// Whether none is queued.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;

    proptest! {
        #[test]
        fn pops_in_the_order_of_the_binary_heap_it_replaces(
            ops in proptest::collection::vec((0u32..12, 0u32..6, any::<bool>()), 1..200),
            far in proptest::collection::vec(any::<bool>(), 200),
        ) {
            let mut q = BucketQueue::new();
            let mut heap = BinaryHeap::new();
            let mut next = 0u32;
            for (k, (f, h, push)) in ops.into_iter().enumerate() {
                // Some keys beyond the buckets, in f or in h, to mix with theirs.
                let (f, h) = match (far[k], k % 3) {
                    (true, 0) => (f + DENSE_F as u32 - 6, h),
                    (true, 1) => (f, h + DENSE_H as u32 - 3),
                    _ => (f, h),
                };
                if push {
                    q.push(f, h, next);
                    heap.push(Reverse((f, h, Reverse(next))));
                    next += 1;
                } else {
                    let want = heap.pop().map(|Reverse((f, _, Reverse(id)))| (f, id));
                    prop_assert_eq!(q.pop(), want);
                }
                prop_assert_eq!(q.len(), heap.len());
            }
        }
    }
}
