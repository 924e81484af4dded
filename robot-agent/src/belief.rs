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
//!
//! What it is told is weighed by who said it (docs/security.md, "Robots
//! that lie"). Each fact keeps its originator. When the robot's own
//! sensing finds a fact false, its originator's word is counted against
//! it; after [`SUSPECT_AFTER`] such, the robot suspects it: everything it
//! believes on that robot's word alone is undone, it takes in nothing more
//! from it or with its name, and it accuses it in its digests. A robot
//! that [`BLOCK_AFTER`] distinct neighbours accuse is taken as suspect too
//! (each accusation comes from its sender, whose seal the message bears).

use crate::worklist::WorkList;
use std::collections::{BTreeMap, BTreeSet};
use trellis_compiler::map::NO_RANK;
use trellis_compiler::GradientMap;
use trellis_core::{Cell, Lattice, RobotId};
use trellis_wire::gossip::{Claim, Digest, FailedFact, Stranded, MAX_ACCUSED, MAX_DIGEST_BYTES, MAX_DONE, MAX_FAILED};
use trellis_wire::msg::encoded_len;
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

/// Facts of one originator that the robot's own sensing must find false
/// before it suspects that originator. More than one: an honest robot's
/// claim can be overtaken (a voxel taken away is put back as a scaffold,
/// a cell filled is borrowed), and so can the work an honest claim
/// implies when failures made robots work out of order.
pub const SUSPECT_AFTER: u32 = 2;

/// Distinct neighbours whose accusations make a robot a suspect: two, so
/// that one liar cannot silence an honest robot by accusing it.
pub const BLOCK_AFTER: usize = 2;

/// The most claims of one originator a digest carries: one robot cannot
/// crowd the rest out of the digests.
pub const QUOTA: usize = MAX_DONE / 2;

/// Stands for "no one" as an originator (work not believed done).
const NOBODY: RobotId = RobotId::MAX;

/// The most facts of one other originator the outbox keeps: past it its
/// highest-ranked go, so that one robot's flood cannot crowd the others'
/// news out of the outbox (a robot's own facts are not capped).
pub const OUTBOX_QUOTA: usize = OUTBOX / 4;

/// A fact waiting in the outbox: failed robots first, then cells by rank
/// (with the originator they were relayed for, which the quota counts).
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum News {
    Failed(RobotId),
    Done(u32, Cell, RobotId),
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
    /// Per originator: its facts in the outbox ([`OUTBOX_QUOTA`]).
    held: BTreeMap<RobotId, usize>,
    /// Cells whose belief changed (work done, items entering the window,
    /// failed robots' bodies) since [`Belief::take_changes`].
    changed: Vec<Cell>,
    /// Whether the window was rebuilt since [`Belief::take_changes`].
    rebuilt: bool,
    /// The step of the last new fact.
    last_news: u64,
    /// The robot whose belief this is.
    me: RobotId,
    /// Per kind, per item: on whose word it is believed done ([`NOBODY`]
    /// when it is not; `me` when sensed).
    origin: [Vec<RobotId>; 2],
    /// Per originator: its facts that this robot's sensing found false.
    contradicted: BTreeMap<RobotId, u32>,
    /// The robots this robot caught lying ([`SUSPECT_AFTER`]).
    suspects: BTreeSet<RobotId>,
    /// Per accused robot: the neighbours that accused it.
    accusers: BTreeMap<RobotId, BTreeSet<RobotId>>,
}

impl Belief {
    /// The belief of robot `me` that knows only `map`.
    pub fn new(me: RobotId, map: &GradientMap, work: &WorkList) -> Self {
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
            held: BTreeMap::new(),
            changed: Vec::new(),
            rebuilt: false,
            last_news: 0,
            me,
            origin: [vec![NOBODY; adds], vec![NOBODY; removes]],
            contradicted: BTreeMap::new(),
            suspects: BTreeSet::new(),
            accusers: BTreeMap::new(),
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

    /// Marks what `view` shows: work found done (or found undone: sensing
    /// wins, and the fact's originator is counted against), failed robots
    /// and the ones cleared, and robots believed failed seen alive. What it
    /// sees it knows on its own word. Returns whether anything was new.
    pub fn sense(&mut self, view: &View, work: &WorkList) -> bool {
        let l = view.lattice();
        let mut news = false;
        for c in view.window().cells() {
            let Some((removal, i)) = work.place(c) else { continue };
            let filled = l.contains(c);
            let (k, i) = (removal as usize, i as usize);
            if self.lattice.contains(c) != filled {
                news |= if filled != removal { self.learn_done(work, c, self.me) } else { self.undo(work, c) };
            } else if self.done[k][i] {
                self.origin[k][i] = self.me;
            }
        }
        for r in view.robots.iter().filter(|r| r.failed) {
            let state = if r.carrying { Stranded::Holding } else { Stranded::Empty };
            news |= self.learn_failed(FailedFact { id: r.id, pose: r.pose, state, origin: self.me });
        }
        let alive: Vec<RobotId> = view.robots.iter().chain([&view.me]).filter(|r| !r.failed).map(|r| r.id).collect();
        for f in self.failed.iter().filter(|f| alive.contains(&f.id)).copied().collect::<Vec<_>>() {
            self.failed.retain(|k| k.id != f.id);
            self.changed.push(f.pose.body());
            self.contradict(work, f.origin);
            news = true;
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

    /// Takes in the digest of neighbour `from` (checked with
    /// [`Digest::check`]) at step `t`: its accusations, and its facts but
    /// those of suspects (and all of a suspect's). Returns whether anything
    /// was new.
    pub fn absorb(&mut self, d: &Digest, from: RobotId, work: &WorkList, t: u64) -> bool {
        let me = self.me;
        for &a in d.accused.iter().filter(|&&a| a != me && a != from) {
            let before = self.is_suspect(a);
            self.accusers.entry(a).or_default().insert(from);
            if !before && self.is_suspect(a) {
                self.drop_word_of(work, a);
            }
        }
        if self.is_suspect(from) {
            return false;
        }
        let mut news = false;
        // What others say the robot saw, it knows better.
        let claims: Vec<Claim> = d.done.iter().filter(|c| self.takes_word_of(c.origin)).copied().collect();
        let failed: Vec<FailedFact> = d.failed.iter().filter(|f| self.takes_word_of(f.origin)).copied().collect();
        for c in claims {
            news |= self.learn_done(work, c.cell, c.origin);
        }
        for f in failed {
            news |= self.learn_failed(f);
        }
        if news {
            self.last_news = t;
        }
        news
    }

    /// The next digest: the lowest-ranked news in the outbox, failed robots
    /// first, within the caps and [`MAX_DIGEST_BYTES`] and at most [`QUOTA`]
    /// claims of one originator (even with no other news: a liar's flood
    /// relayed fills half a digest at most); what is sent leaves the outbox,
    /// and what waits stays for the next. It accuses this robot's suspects.
    pub fn digest(&mut self, work: &WorkList) -> Digest {
        let mut d = Digest { accused: self.accused().take(MAX_ACCUSED).collect(), ..Default::default() };
        let mut bytes = encoded_len(&d);
        let mut waiting = Vec::new();
        while d.done.len() < MAX_DONE && d.failed.len() < MAX_FAILED {
            let Some(n) = self.outbox.pop_first() else { break };
            self.forget(n);
            let (claim, fact) = match n {
                News::Failed(id) => (None, self.failed.iter().find(|f| f.id == id).copied()),
                News::Done(_, c, _) => {
                    let Some((removal, i)) = work.place(c) else { continue };
                    let origin = self.origin[removal as usize][i as usize];
                    if origin == NOBODY {
                        continue;
                    }
                    if d.done.iter().filter(|x| x.origin == origin).count() >= QUOTA {
                        waiting.push(n);
                        continue;
                    }
                    (Some(Claim { cell: c, origin }), None)
                }
            };
            let size = claim.map_or(0, |c| encoded_len(&c)) + fact.map_or(0, |f| encoded_len(&f));
            if bytes + size > MAX_DIGEST_BYTES {
                waiting.push(n);
                break;
            }
            bytes += size;
            d.done.extend(claim);
            d.failed.extend(fact);
        }
        for n in waiting {
            self.hold(n);
        }
        d
    }

    /// Facts of each originator that this robot's sensing found false.
    pub fn contradicted(&self) -> &BTreeMap<RobotId, u32> {
        &self.contradicted
    }

    /// Whether robot `o` is a suspect: caught lying by this robot, or
    /// accused by [`BLOCK_AFTER`] neighbours.
    pub fn is_suspect(&self, o: RobotId) -> bool {
        self.suspects.contains(&o) || self.accusers.get(&o).is_some_and(|a| a.len() >= BLOCK_AFTER)
    }

    /// Whether a fact said to be seen by `o` is taken in: not one said to
    /// be this robot's (it knows what it saw), nor a suspect's.
    fn takes_word_of(&self, o: RobotId) -> bool {
        o != self.me && !self.is_suspect(o)
    }

    /// Every robot this robot takes for a suspect ([`Belief::is_suspect`]),
    /// in id order: those it caught, and those its neighbours did. So an
    /// accusation travels hop by hop, each hop from a sender whose seal the
    /// message bears, and each needing [`BLOCK_AFTER`] accusers: one liar
    /// cannot start one against an honest robot.
    fn accused(&self) -> impl Iterator<Item = RobotId> + '_ {
        let blocked = self.accusers.iter().filter(|(_, a)| a.len() >= BLOCK_AFTER).map(|(&o, _)| o);
        let all: BTreeSet<RobotId> = self.suspects.iter().copied().chain(blocked).collect();
        all.into_iter()
    }

    /// The robots this robot caught lying.
    pub fn suspects(&self) -> &BTreeSet<RobotId> {
        &self.suspects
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

    /// Marks work `c` done on the word of `origin`, and the work it
    /// implies ([`WorkList::implied_by`]) on the same word; only `c` is
    /// relayed: a robot that hears of it infers the rest itself.
    fn learn_done(&mut self, work: &WorkList, c: Cell, origin: RobotId) -> bool {
        let Some((removal, i)) = work.place(c) else { return false };
        if !self.mark_done(work, c, origin) {
            return false;
        }
        self.relay(News::Done(work.items(removal)[i as usize].0, c, origin));
        let mut stack: Vec<Cell> = work.implied_by(c).to_vec();
        while let Some(x) = stack.pop() {
            if self.mark_done(work, x, origin) {
                stack.extend_from_slice(work.implied_by(x));
            }
        }
        true
    }

    /// Marks work `c` done on the word of `origin`; whether that was news.
    fn mark_done(&mut self, work: &WorkList, c: Cell, origin: RobotId) -> bool {
        let Some((removal, i)) = work.place(c) else { return false };
        let (k, i) = (removal as usize, i as usize);
        if self.done[k][i] {
            return false;
        }
        self.done[k][i] = true;
        self.origin[k][i] = origin;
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

    /// Sensing found undone work that the belief had done: taken back, not
    /// relayed, and counted against the word it was believed on.
    fn undo(&mut self, work: &WorkList, c: Cell) -> bool {
        let Some((removal, i)) = work.place(c) else { return false };
        let origin = self.origin[removal as usize][i as usize];
        self.unmark(work, c);
        self.rebuild(work);
        self.contradict(work, origin);
        true
    }

    /// Work `c` believed not done after all.
    fn unmark(&mut self, work: &WorkList, c: Cell) {
        let Some((removal, i)) = work.place(c) else { return };
        self.done[removal as usize][i as usize] = false;
        self.origin[removal as usize][i as usize] = NOBODY;
        if removal {
            self.lattice.insert(c);
        } else {
            self.lattice.remove(c);
        }
        self.changed.push(c);
    }

    /// Robot `o` sent what no honest robot sends (a digest the check
    /// refuses): a suspect at once.
    pub fn caught(&mut self, work: &WorkList, o: RobotId) {
        let known = self.is_suspect(o);
        *self.contradicted.entry(o).or_default() += 1;
        self.suspects.insert(o);
        if !known {
            self.drop_word_of(work, o);
        }
    }

    /// Sensing found a fact of `origin` false: counted, and past
    /// [`SUSPECT_AFTER`] its originator is a suspect.
    fn contradict(&mut self, work: &WorkList, origin: RobotId) {
        if origin == self.me || origin == NOBODY {
            return;
        }
        let n = self.contradicted.entry(origin).or_default();
        *n += 1;
        if *n < SUSPECT_AFTER {
            return;
        }
        let known = self.is_suspect(origin);
        self.suspects.insert(origin);
        if !known {
            self.drop_word_of(work, origin);
        }
    }

    /// Everything believed on the word of suspect `o` alone is undone (what
    /// the robot saw itself it keeps), and nothing of it is relayed.
    fn drop_word_of(&mut self, work: &WorkList, o: RobotId) {
        for removal in [false, true] {
            let k = removal as usize;
            let theirs: Vec<Cell> =
                (0..self.done[k].len()).filter(|&i| self.origin[k][i] == o).map(|i| work.items(removal)[i].1).collect();
            for c in theirs {
                self.unmark(work, c);
            }
        }
        let dropped: Vec<FailedFact> = self.failed.iter().filter(|f| f.origin == o).copied().collect();
        self.failed.retain(|f| f.origin != o);
        self.changed.extend(dropped.iter().map(|f| f.pose.body()));
        self.outbox.retain(|n| !matches!(n, News::Failed(id) if dropped.iter().any(|f| f.id == *id)));
        self.rebuild(work);
    }

    fn learn_failed(&mut self, f: FailedFact) -> bool {
        let new = match self.failed.iter_mut().find(|k| k.id == f.id) {
            Some(k) if k.state >= f.state => false,
            Some(k) => {
                k.state = f.state;
                k.origin = f.origin;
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

    /// Puts `n` in the outbox to relay: past [`OUTBOX`] the highest-ranked
    /// fact goes, and past [`OUTBOX_QUOTA`] of one other originator its
    /// highest-ranked.
    fn relay(&mut self, n: News) {
        self.hold(n);
        if let News::Done(_, _, o) = n {
            if o != self.me && self.held.get(&o).is_some_and(|&k| k > OUTBOX_QUOTA) {
                let last = self.outbox.iter().rev().find(|x| matches!(x, News::Done(_, _, p) if *p == o)).copied();
                if let Some(x) = last {
                    self.outbox.remove(&x);
                    self.forget(x);
                }
            }
        }
        if self.outbox.len() > OUTBOX {
            if let Some(x) = self.outbox.pop_last() {
                self.forget(x);
            }
        }
    }

    /// `n` enters the outbox.
    fn hold(&mut self, n: News) {
        if self.outbox.insert(n) {
            if let News::Done(_, _, o) = n {
                *self.held.entry(o).or_default() += 1;
            }
        }
    }

    /// `n` has left the outbox.
    fn forget(&mut self, n: News) {
        if let News::Done(_, _, o) = n {
            if let Some(k) = self.held.get_mut(&o) {
                *k -= 1;
                if *k == 0 {
                    self.held.remove(&o);
                }
            }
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
