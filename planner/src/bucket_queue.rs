//! Exact mode's open list: states by f, then h, newest first, in buckets.
//!
//! f and h are small integers (test1's f runs from 54 to 119), so a bucket
//! per (f, h) with a stack in each pops in O(1) where a binary heap of a
//! million entries paid a cache miss per level (its `pop` was a twentieth
//! of test1's exact profile). Ids are pushed in increasing order, so each
//! stack's top is the newest: the same order as the heap's
//! `(f, h, Reverse(id))`, and the same search.

/// A min-queue of ids keyed by `(f, h)`, the largest id first on a tie.
#[derive(Default)]
pub struct BucketQueue {
    /// `buckets[f][h]`: the ids pushed with that key, oldest first.
    buckets: Vec<Vec<Vec<u32>>>,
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
        self.len += 1;
    }

    /// Removes the id of the least key (the newest on a tie) with its f.
    pub fn pop(&mut self) -> Option<(u32, u32)> {
        while self.low < self.buckets.len() {
            let f = self.low;
            if let Some(stack) = self.buckets[f].iter_mut().find(|s| !s.is_empty()) {
                let id = stack.pop().expect("a non-empty stack");
                self.len -= 1;
                return Some((f as u32, id));
            }
            self.low += 1;
        }
        None
    }

    /// The ids queued.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        let stacks: usize = self.buckets.iter().flatten().map(|s| s.capacity() * 4 + 24).sum();
        stacks + self.buckets.len() * 24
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
            ops in proptest::collection::vec((0u32..12, 0u32..6, any::<bool>()), 1..200)
        ) {
            let mut q = BucketQueue::new();
            let mut heap = BinaryHeap::new();
            let mut next = 0u32;
            for (f, h, push) in ops {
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
