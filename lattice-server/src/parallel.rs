//! Policy evaluations spread over the cores: every robot's decision is a
//! pure function of its own view, memory and generator, so chunks of robots
//! can be decided on separate threads and the results put back in robot
//! order; the outcome is the same as one thread's, bit for bit.

/// Below this many robots one thread is faster than starting more.
pub const PARALLEL_FROM: usize = 256;

/// `f` over `a` zipped with `b`, in order, on scoped threads when there are
/// at least [`PARALLEL_FROM`] items.
pub fn zip_map<A: Sync, B: Send, R: Send>(a: &[A], b: &mut [B], f: impl Fn(&A, &mut B) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    if a.len() < PARALLEL_FROM || threads < 2 {
        return a.iter().zip(b.iter_mut()).map(|(x, y)| f(x, y)).collect();
    }
    let chunk = a.len().div_ceil(threads);
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = a
            .chunks(chunk)
            .zip(b.chunks_mut(chunk))
            .map(|(ca, cb)| s.spawn(move || ca.iter().zip(cb.iter_mut()).map(|(x, y)| f(x, y)).collect::<Vec<R>>()))
            .collect();
        handles.into_iter().flat_map(|h| h.join().expect("a policy thread panicked")).collect()
    })
}

/// `f` over `a` with each item's index, in order, split as [`zip_map`]
/// splits (the views of a step, and the resolutions: each reads shared
/// state only).
pub fn map<A: Sync, R: Send>(a: &[A], f: impl Fn(usize, &A) -> R + Sync) -> Vec<R> {
    let mut index: Vec<usize> = (0..a.len()).collect();
    zip_map(a, &mut index, |x, i| f(*i, x))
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
