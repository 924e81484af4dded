//! Policy evaluations spread over the cores: every robot's decision is a
//! pure function of its own view, memory and generator, so chunks of robots
//! can be decided on separate threads and the results put back in robot
//! order; the outcome is the same as one thread's, bit for bit.
//!
//! The threads are rayon's pool, started once and kept: a robot's search
//! keeps a dense scratch array per thread (see the robot agent's
//! `own_guide`), which a thread made afresh each step would allocate and
//! zero again, megabytes a step on a large structure.

use rayon::prelude::*;

/// Below this many robots one thread is faster than handing work to the
/// pool.
pub const PARALLEL_FROM: usize = 16;

/// Whether `n` items are decided on the calling thread alone.
fn one_thread(n: usize) -> bool {
    n < PARALLEL_FROM || rayon::current_num_threads() < 2
}

/// `f` over `a` zipped with `b`, in order, on the pool's threads when there
/// are at least [`PARALLEL_FROM`] items.
pub fn zip_map<A: Sync, B: Send, R: Send>(a: &[A], b: &mut [B], f: impl Fn(&A, &mut B) -> R + Sync) -> Vec<R> {
    if one_thread(a.len()) {
        return a.iter().zip(b.iter_mut()).map(|(x, y)| f(x, y)).collect();
    }
    // Chunks of several robots: a robot's decision is microseconds, about
    // what handing one item to another thread costs.
    a.par_iter().zip(b.par_iter_mut()).with_min_len(4).map(|(x, y)| f(x, y)).collect()
}

/// `f` over `a` with each item's index, in order, split as [`zip_map`]
/// splits (the views of a step, and the resolutions: each reads shared
/// state only).
pub fn map<A: Sync, R: Send>(a: &[A], f: impl Fn(usize, &A) -> R + Sync) -> Vec<R> {
    if one_thread(a.len()) {
        return a.iter().enumerate().map(|(i, x)| f(i, x)).collect();
    }
    a.par_iter().enumerate().with_min_len(4).map(|(i, x)| f(i, x)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parallel_map_keeps_order_and_state() {
        let a: Vec<u64> = (0..1000).collect();
        let mut b: Vec<u64> = vec![0; 1000];
        let r = zip_map(&a, &mut b, |x, y| {
            *y = x * 2;
            x + 1
        });
        assert_eq!(r, (1..=1000).collect::<Vec<u64>>());
        assert!(b.iter().enumerate().all(|(i, y)| *y == 2 * i as u64));
        assert_eq!(map(&a, |i, x| (i as u64, x * 3)), a.iter().map(|x| (*x, x * 3)).collect::<Vec<_>>());
    }
}
