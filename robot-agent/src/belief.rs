//! What one robot believes of the structure: the compiler's map, corrected
//! by what it has seen and what its neighbours told it.
//!
//! A belief starts as the map's start shape with every work item still to
//! do. Sensing ([`Belief::sense`]) and digests ([`Belief::absorb`]) mark
//! items done and record failed robots; each new fact goes to the outbox,
//! from which the next digests are drawn ([`Belief::digest`]), so news is
//! relayed hop by hop. The front of the order ([`Belief::front`]) is the
//! oracle's rule applied to the belief: the lowest ranks believed left,
//! and a window of the first `window` items believed still to do.

use crate::worklist::WorkList;
use std::collections::BTreeSet;
use trellis_compiler::map::NO_RANK;
use trellis_compiler::GradientMap;
use trellis_core::{Cell, Lattice, RobotId};
use trellis_wire::gossip::{Digest, FailedFact, Stranded, MAX_DONE, MAX_FAILED};
use trellis_wire::view::View;
use trellis_wire::Front;

/// The most facts a robot keeps to relay. Past it the highest-ranked
/// cells are dropped: the lowest ranks are the ones that move the front,
/// and a dropped fact is found again by the robots that go to the work and
/// see it done.
pub const OUTBOX: usize = 512;

/// Steps without news after which a robot doubles its window (the
/// oracle's rule, `lattice_server::authority::WIDEN_AFTER`, on what the
/// robot knows: work done out of order can leave work in the window that
/// only work past it frees).
pub const WIDEN_AFTER: u64 = 500;

/// A fact waiting in the outbox: failed robots first, then cells by rank.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum News {
    Failed(RobotId),
    Done(u32, Cell),
}

/// One robot's belief.
#[derive(Clone, Debug)]
pub struct Belief {
    /// The voxels believed there.
    lattice: Lattice,
    /// Per kind (0 additions, 1 removals), per item: believed done.
    done: [Vec<bool>; 2],
    /// Per kind: the first item believed still to do.
    lo: [usize; 2],
    /// Per kind: one past the last item of the window.
    end: [usize; 2],
    /// Per kind: items believed still to do in `lo..end`.
    open: [u32; 2],
    /// The window's size, in items still to do.
    window: u32,
    /// Failed robots known, by id.
    failed: Vec<FailedFact>,
    /// Facts to relay.
    outbox: BTreeSet<News>,
    /// Cells whose belief changed (work done, items entering the window,
    /// failed robots' bodies) since [`Belief::take_changes`].
    changed: Vec<Cell>,
    /// Whether the window was rebuilt since [`Belief::take_changes`].
    rebuilt: bool,
    /// The step of the last new fact.
    last_news: u64,
}

impl Belief {
    /// The belief of a robot that knows only `map`.
    pub fn new(map: &GradientMap, work: &WorkList) -> Self {
        let (adds, removes) = work.len();
        let mut b = Belief {
            lattice: work.start().clone(),
            done: [vec![false; adds], vec![false; removes]],
            lo: [0; 2],
            end: [0; 2],
            open: [0; 2],
            window: map.robots.max(1),
            failed: Vec::new(),
            outbox: BTreeSet::new(),
            changed: Vec::new(),
            rebuilt: false,
            last_news: 0,
        };
        b.rebuild(work);
        b
    }

    /// The voxels believed there.
    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    /// The failed robots known, with how far each has been dealt with.
    pub fn failed(&self) -> &[FailedFact] {
        &self.failed
    }

    /// Where the order stands, as far as the robot knows.
    pub fn front(&self, work: &WorkList) -> Front {
        let side = |removal: bool| {
            let k = removal as usize;
            let items = work.items(removal);
            let first = items.get(self.lo[k]).map_or(NO_RANK, |i| i.0);
            let end = if self.end[k] >= items.len() { NO_RANK } else { items[self.end[k] - 1].0.saturating_add(1) };
            (first, end)
        };
        let (remove, remove_end) = side(true);
        let (add, add_end) = side(false);
        Front { remove, add, remove_end, add_end }
    }

    /// The work items of one kind in the window believed still to do (those
    /// of the window's last rank past `end` included, as the front's ranks
    /// say), lowest rank first.
    pub fn window_items<'a>(&'a self, work: &'a WorkList, removal: bool) -> impl Iterator<Item = Cell> + 'a {
        let k = removal as usize;
        let end_rank = if removal { self.front(work).remove_end } else { self.front(work).add_end };
        work.items(removal)[self.lo[k]..]
            .iter()
            .enumerate()
            .take_while(move |(_, i)| i.0 < end_rank)
            .filter(move |(j, _)| !self.done[k][self.lo[k] + j])
            .map(|(_, i)| i.1)
    }

    /// Marks what `view` shows: work found done (or, against every rule of
    /// the policy, found undone: sensing wins), failed robots and the ones
    /// cleared. Returns whether anything was new.
    pub fn sense(&mut self, view: &View, work: &WorkList) -> bool {
        let l = view.lattice();
        let mut news = false;
        for c in view.window().cells() {
            let Some((removal, _)) = work.place(c) else { continue };
            let filled = l.contains(c);
            if self.lattice.contains(c) != filled {
                news |= if filled != removal { self.learn_done(work, c) } else { self.undo(work, c) };
            }
        }
        for r in view.robots.iter().filter(|r| r.failed) {
            let state = if r.carrying { Stranded::Holding } else { Stranded::Empty };
            news |= self.learn_failed(FailedFact { id: r.id, pose: r.pose, state });
        }
        let seen = view.window();
        let gone: Vec<FailedFact> = self
            .failed
            .iter()
            .filter(|f| f.state != Stranded::Cleared && seen.contains(f.pose.body()))
            .filter(|f| f.id != view.me.id && !view.robots.iter().any(|r| r.id == f.id))
            .copied()
            .collect();
        for f in gone {
            news |= self.learn_failed(FailedFact { state: Stranded::Cleared, ..f });
        }
        if news {
            self.last_news = view.t;
        }
        news
    }

    /// Takes in a neighbour's digest (checked with [`Digest::check`]) at
    /// step `t`. Returns whether anything was new.
    pub fn absorb(&mut self, d: &Digest, work: &WorkList, t: u64) -> bool {
        let mut news = false;
        for &c in &d.done {
            news |= self.learn_done(work, c);
        }
        for &f in &d.failed {
            news |= self.learn_failed(f);
        }
        if news {
            self.last_news = t;
        }
        news
    }

    /// The next digest: the lowest-ranked news in the outbox, failed robots
    /// first, within the caps; what is sent leaves the outbox.
    pub fn digest(&mut self, work: &WorkList) -> Digest {
        let mut d = Digest::default();
        while d.done.len() < MAX_DONE && d.failed.len() < MAX_FAILED {
            let Some(n) = self.outbox.pop_first() else { break };
            match n {
                News::Failed(id) => d.failed.extend(self.failed.iter().find(|f| f.id == id)),
                News::Done(_, c) => {
                    if work.place(c).is_some() {
                        d.done.push(c)
                    }
                }
            }
        }
        d
    }

    /// Doubles the window after [`WIDEN_AFTER`] steps without news (at step `t`).
    pub fn tick(&mut self, work: &WorkList, t: u64) {
        let idle = t.saturating_sub(self.last_news);
        if idle > 0 && idle.is_multiple_of(WIDEN_AFTER) {
            self.window = self.window.saturating_mul(2);
            self.rebuild(work);
        }
    }

    /// The cells whose belief changed since the last call, and whether the
    /// whole window was rebuilt (then any cell may have).
    pub fn take_changes(&mut self) -> (Vec<Cell>, bool) {
        (std::mem::take(&mut self.changed), std::mem::take(&mut self.rebuilt))
    }

    /// Facts waiting to be relayed.
    pub fn outbox_len(&self) -> usize {
        self.outbox.len()
    }

    /// Marks work `c` done, and the work it implies
    /// ([`WorkList::implied_by`]); only `c` is relayed: a robot that hears
    /// of it infers the rest itself.
    fn learn_done(&mut self, work: &WorkList, c: Cell) -> bool {
        let Some((removal, i)) = work.place(c) else { return false };
        if !self.mark_done(work, c) {
            return false;
        }
        self.relay(News::Done(work.items(removal)[i as usize].0, c));
        let mut stack: Vec<Cell> = work.implied_by(c).to_vec();
        while let Some(x) = stack.pop() {
            if self.mark_done(work, x) {
                stack.extend_from_slice(work.implied_by(x));
            }
        }
        true
    }

    /// Marks work `c` done; whether that was news.
    fn mark_done(&mut self, work: &WorkList, c: Cell) -> bool {
        let Some((removal, i)) = work.place(c) else { return false };
        let (k, i) = (removal as usize, i as usize);
        if self.done[k][i] {
            return false;
        }
        self.done[k][i] = true;
        if removal {
            self.lattice.remove(c);
        } else {
            self.lattice.insert(c);
        }
        self.changed.push(c);
        if i >= self.lo[k] && i < self.end[k] {
            self.open[k] -= 1;
        }
        while self.lo[k] < self.done[k].len() && self.done[k][self.lo[k]] {
            self.lo[k] += 1;
        }
        self.end[k] = self.end[k].max(self.lo[k]);
        self.extend(work, removal);
        true
    }

    /// Sensing found work done that the belief had done: taken back, not relayed.
    fn undo(&mut self, work: &WorkList, c: Cell) -> bool {
        let Some((removal, i)) = work.place(c) else { return false };
        self.done[removal as usize][i as usize] = false;
        if removal {
            self.lattice.insert(c);
        } else {
            self.lattice.remove(c);
        }
        self.changed.push(c);
        self.rebuild(work);
        true
    }

    fn learn_failed(&mut self, f: FailedFact) -> bool {
        let new = match self.failed.iter_mut().find(|k| k.id == f.id) {
            Some(k) if k.state >= f.state => false,
            Some(k) => {
                k.state = f.state;
                true
            }
            None => {
                self.failed.push(f);
                self.failed.sort_by_key(|k| k.id);
                true
            }
        };
        if new {
            self.changed.push(f.pose.body());
            self.relay(News::Failed(f.id));
        }
        new
    }

    fn relay(&mut self, n: News) {
        self.outbox.insert(n);
        if self.outbox.len() > OUTBOX {
            self.outbox.pop_last();
        }
    }

    /// Grows the window of one kind to `window` items still to do.
    fn extend(&mut self, work: &WorkList, removal: bool) {
        let k = removal as usize;
        while self.open[k] < self.window && self.end[k] < self.done[k].len() {
            if !self.done[k][self.end[k]] {
                self.open[k] += 1;
                self.changed.push(work.items(removal)[self.end[k]].1);
            }
            self.end[k] += 1;
        }
    }

    /// Recomputes both windows from the done marks.
    fn rebuild(&mut self, work: &WorkList) {
        for removal in [false, true] {
            let k = removal as usize;
            self.lo[k] = self.done[k].iter().position(|d| !d).unwrap_or(self.done[k].len());
            self.end[k] = self.lo[k];
            self.open[k] = 0;
            self.extend(work, removal);
        }
        self.rebuilt = true;
    }
}
