//! A min-cost assignment solved one row at a time.
//!
//! The Hungarian algorithm in its shortest-augmenting-path form (rows are
//! added one by one, each with one Dijkstra-like pass over the columns,
//! keeping row and column potentials). Written here rather than taken from
//! `pathfinding::kuhn_munkres` because exact mode's bound needs what that
//! lacks: a partial solution to resume from. The rows that depend only on
//! the lattice are solved once per lattice and kept; each state then adds
//! its few robot rows to a copy, in O(rows × columns) each instead of a
//! solve from scratch (`kuhn_munkres_min` was the largest item of the exact
//! search's profile).
//!
//! Costs are given by a function of (row, column) rather than a matrix, so
//! a kept solution holds only its potentials and its matching.

/// A partial min-cost assignment of rows into distinct columns.
#[derive(Debug, Default)]
pub struct Assignment {
    cols: usize,
    rows: usize,
    /// Row potentials, 1-based (index 0 is the algorithm's virtual row).
    u: Vec<i64>,
    /// Column potentials, 1-based (index 0 is the virtual column).
    v: Vec<i64>,
    /// `p[j]`: the 1-based row matched to column `j`, 0 when free.
    p: Vec<usize>,
    way: Vec<usize>,
    minv: Vec<i64>,
    used: Vec<bool>,
}

impl Clone for Assignment {
    fn clone(&self) -> Self {
        let mut a = Assignment::default();
        a.clone_from(self);
        a
    }

    // Reuses the buffers: a kept solution is copied into scratch per state.
    fn clone_from(&mut self, src: &Self) {
        self.cols = src.cols;
        self.rows = src.rows;
        self.u.clone_from(&src.u);
        self.v.clone_from(&src.v);
        self.p.clone_from(&src.p);
    }
}

impl Assignment {
    /// An empty assignment into `cols` columns.
    pub fn new(cols: usize) -> Self {
        let mut a = Assignment::default();
        a.reset(cols);
        a
    }

    /// Empties it, for `cols` columns.
    pub fn reset(&mut self, cols: usize) {
        self.cols = cols;
        self.rows = 0;
        self.u.clear();
        self.u.push(0);
        self.v.clear();
        self.v.resize(cols + 1, 0);
        self.p.clear();
        self.p.resize(cols + 1, 0);
    }

    /// Adds the next row (number: the rows added so far) and re-solves. `cost(row, col)` must
    /// give the same costs for the rows already added as when they were.
    /// Panics when every column is taken already.
    pub fn add_row(&mut self, cost: &impl Fn(usize, usize) -> i64) {
        assert!(self.rows < self.cols, "more rows than columns");
        let m = self.cols;
        self.rows += 1;
        let i = self.rows;
        self.u.push(0);
        self.way.clear();
        self.way.resize(m + 1, 0);
        self.minv.clear();
        self.minv.resize(m + 1, i64::MAX);
        self.used.clear();
        self.used.resize(m + 1, false);
        self.p[0] = i;
        let mut j0 = 0;
        loop {
            self.used[j0] = true;
            let i0 = self.p[j0];
            let mut delta = i64::MAX;
            let mut j1 = 0;
            for j in 1..=m {
                if !self.used[j] {
                    let cur = cost(i0 - 1, j - 1) - self.u[i0] - self.v[j];
                    if cur < self.minv[j] {
                        self.minv[j] = cur;
                        self.way[j] = j0;
                    }
                    if self.minv[j] < delta {
                        delta = self.minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if self.used[j] {
                    self.u[self.p[j]] += delta;
                    self.v[j] -= delta;
                } else {
                    self.minv[j] -= delta;
                }
            }
            j0 = j1;
            if self.p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = self.way[j0];
            self.p[j0] = self.p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }

    /// Copies the kept solution `kept` into this one (reusing its buffers),
    /// adds rows up to `rows` and gives the total cost.
    pub fn complete_from(&mut self, kept: &Assignment, rows: usize, cost: &impl Fn(usize, usize) -> i64) -> i64 {
        self.clone_from(kept);
        while self.rows < rows {
            self.add_row(cost);
        }
        self.cost(cost)
    }

    /// Per column, the least reduced cost of a way from it to a free
    /// column (zero at a free one): from a matched column to its row, on
    /// to another column, and so on. With these kept, the optimum with
    /// one more row costs O(columns) ([`Assignment::plus_one_row`])
    /// instead of a pass of the solver.
    ///
    /// Why it holds: a new row's shortest augmenting path in reduced costs
    /// (cost less both potentials, never negative, zero on matched pairs)
    /// enters at some column and then follows exactly such a way; along
    /// it the potentials cancel but for the last column's, and a free
    /// column's potential is still zero (the solver only changes those of
    /// the columns it visits, and a free one ends a pass unvisited).
    pub fn exits(&self, cost: &impl Fn(usize, usize) -> i64) -> Vec<i64> {
        let m = self.cols;
        let mut dist: Vec<i64> = (1..=m).map(|j| if self.p[j] == 0 { 0 } else { i64::MAX }).collect();
        let mut done = vec![false; m];
        for _ in 0..m {
            let Some(k) = (0..m).filter(|&j| !done[j] && dist[j] < i64::MAX).min_by_key(|&j| dist[j]) else {
                break;
            };
            done[k] = true;
            for j in (0..m).filter(|&j| !done[j] && self.p[j + 1] != 0) {
                let i = self.p[j + 1];
                let reduced = cost(i - 1, k) - self.u[i] - self.v[k + 1];
                dist[j] = dist[j].min(dist[k].saturating_add(reduced));
            }
        }
        dist
    }

    /// The optimum's total cost with one more row of costs `row(col)`,
    /// given this solution's `total` and [`Assignment::exits`].
    pub fn plus_one_row(&self, total: i64, exits: &[i64], row: impl Fn(usize) -> i64) -> i64 {
        let step = (0..self.cols).map(|j| row(j) - self.v[j + 1] + exits[j]).min().unwrap_or(0);
        total + step
    }

    /// The rows added so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Bytes held (the potentials and the matching).
    pub fn bytes(&self) -> usize {
        8 * (self.u.capacity() + self.v.capacity() + self.p.capacity() + self.way.capacity() + self.minv.capacity())
            + self.used.capacity()
    }

    /// The total cost of the current assignment.
    pub fn cost(&self, cost: &impl Fn(usize, usize) -> i64) -> i64 {
        (1..=self.cols).filter(|&j| self.p[j] != 0).map(|j| cost(self.p[j] - 1, j - 1)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathfinding::kuhn_munkres::kuhn_munkres_min;
    use pathfinding::matrix::Matrix;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn rows_added_one_at_a_time_give_the_optimum_from_scratch(
            (rows, cols, costs) in (1usize..7, 0usize..4).prop_flat_map(|(r, extra)| {
                let c = r + extra;
                (Just(r), Just(c), proptest::collection::vec(0i64..50, r * c))
            }),
            split in 0usize..7,
        ) {
            let cost = |r: usize, c: usize| costs[r * cols + c];
            let (best, _) = kuhn_munkres_min(&Matrix::from_vec(rows, cols, costs.clone()).expect("sized"));
            // Part of the rows solved and kept, the rest added to a copy.
            let mut kept = Assignment::new(cols);
            for _ in 0..split.min(rows) {
                kept.add_row(&cost);
            }
            let mut a = Assignment::new(1);
            prop_assert_eq!(a.complete_from(&kept, rows, &cost), best);
        }

        #[test]
        fn one_more_row_from_the_exits_gives_the_optimum_from_scratch(
            (rows, cols, costs) in (1usize..7, 0usize..4).prop_flat_map(|(r, extra)| {
                let c = r + extra;
                (Just(r), Just(c), proptest::collection::vec(0i64..50, r * c))
            }),
        ) {
            let cost = |r: usize, c: usize| costs[r * cols + c];
            let (best, _) = kuhn_munkres_min(&Matrix::from_vec(rows, cols, costs.clone()).expect("sized"));
            let mut kept = Assignment::new(cols);
            for _ in 0..rows - 1 {
                kept.add_row(&cost);
            }
            let total = kept.cost(&cost);
            let exits = kept.exits(&cost);
            prop_assert_eq!(kept.plus_one_row(total, &exits, |c| cost(rows - 1, c)), best);
        }
    }
}
