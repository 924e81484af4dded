//! The authoritative state and the step clock.

use crate::oracle_guide::Guide;
use crate::progress::Progress;
use rustc_hash::FxHashMap;
use trellis_compiler::in_order;
use trellis_compiler::GradientMap;
use trellis_core::Information;
use trellis_core::{
    Action, Cell, Configuration, Event, FailureDraw, FailureRates, Metrics, Pose, Rejection, RobotAction, RobotId,
    Scenario, StepRecord, Stepper,
};
use trellis_wire::{Guidance, View, ViewMsg};

/// The lattice-server's state.
pub struct Authority {
    /// The scenario.
    pub scenario: Scenario,
    cfg: Configuration,
    stepper: Stepper,
    draw: FailureDraw,
    metrics: Metrics,
    t: u64,
    radius: i32,
    last_change: u64,
    bodies: FxHashMap<trellis_core::Cell, usize>,
    /// The map whose order the views announce.
    map: GradientMap,
    progress: Progress,
    /// The live guide over the current lattice, until the lattice changes.
    guide: Option<Guide>,
    /// The order's window now (see `trellis_wire::Front`).
    window: u32,
    /// Robots failed so far (drawn, or lost with their agent).
    failed: usize,
    /// The robots cleared off the structure by the last step.
    last_cleared: Vec<RobotId>,
    /// What the robots may know beyond their views.
    information: Information,
    /// How far their messages carry (0: none).
    comm_radius: i32,
}

/// Steps without a voxel moving after which the order's window doubles.
pub const WIDEN_AFTER: u64 = 500;

impl Authority {
    /// The authority over `scenario`'s initial configuration, announcing
    /// in every view where `map`'s order stands.
    pub fn new(scenario: Scenario, map: &GradientMap, failures: FailureRates, seed: u64, radius: i32) -> Self {
        let cfg = scenario.configuration();
        let metrics = Metrics::new(cfg.is_complete(&scenario.target));
        let window = (cfg.robots().len() as u32).max(1);
        Authority {
            progress: Progress::new(map, &cfg.lattice),
            map: map.clone(),
            guide: None,
            window,
            scenario,
            cfg,
            stepper: Stepper::new(),
            draw: FailureDraw::new(failures, seed),
            metrics,
            t: 0,
            radius,
            last_change: 0,
            bodies: FxHashMap::default(),
            failed: 0,
            last_cleared: Vec::new(),
            information: Information::Oracle,
            comm_radius: 0,
        }
    }

    /// Runs with `information`, messages carrying `comm_radius` (L∞ between
    /// body cells) under `gossip`. Without this call the authority is the
    /// oracle.
    pub fn inform(mut self, information: Information, comm_radius: i32) -> Self {
        self.information = information;
        self.comm_radius = if information == Information::Gossip { comm_radius } else { 0 };
        self
    }

    /// The robots the last committed step cleared off the structure (gone
    /// from the configuration for good).
    pub fn last_cleared(&self) -> &[RobotId] {
        &self.last_cleared
    }

    /// Robots failed so far, drawn or lost with their agent (cleared ones included).
    pub fn failed(&self) -> usize {
        self.failed
    }

    /// The current configuration.
    pub fn configuration(&self) -> &Configuration {
        &self.cfg
    }

    /// Steps committed so far.
    pub fn t(&self) -> u64 {
        self.t
    }

    /// Whether the target is reached with nothing carried.
    pub fn is_complete(&self) -> bool {
        self.cfg.is_complete(&self.scenario.target)
    }

    /// Steps since the lattice or any carrying bit last changed.
    pub fn idle_steps(&self) -> u64 {
        self.t - self.last_change
    }

    /// The messages of every robot for the next step (failed robots
    /// included: they are given a view but only wait): its view, and under
    /// the oracle the oracle's guidance.
    pub fn views(&mut self) -> Vec<ViewMsg> {
        self.bodies.clear();
        for (i, r) in self.cfg.robots().iter().enumerate() {
            self.bodies.insert(r.body(), i);
        }
        let is_oracle = self.information == Information::Oracle;
        if is_oracle {
            self.build_oracle_guide();
        }
        let oracle = self.guide.as_ref().filter(|_| is_oracle);
        let (cfg, radius, t, bodies) = (&self.cfg, self.radius, self.t + 1, &self.bodies);
        let (front, plane, comm_radius) = (self.progress.front(self.window), self.scenario.plane, self.comm_radius);
        // Who is in radio range, only where messages carry (`local` and
        // `oracle` have none).
        let buckets = (comm_radius > 0).then(|| Buckets::of(cfg));
        crate::parallel::map(cfg.robots(), |i, r| {
            let view = View::of(cfg, i, radius, t, bodies);
            let oracle = oracle.map(|g| {
                let here = r.pose;
                let at = |p: Pose| {
                    let (d, a) = g.at(p);
                    (p, d, a)
                };
                let mut guide: Vec<(Pose, u16, u16)> =
                    std::iter::once(at(here)).chain(here.all_moves(&cfg.lattice, plane).map(|m| at(m.to))).collect();
                guide.extend(view.robots.iter().map(|o| at(o.pose)));
                Guidance { front, guide }
            });
            let hears = buckets.as_ref().map_or_else(Vec::new, |b| b.in_range(cfg, i, comm_radius));
            ViewMsg { view, hears, comm_radius, oracle }
        })
    }

    /// The oracle's live guide over the current configuration, built when
    /// the lattice last changed.
    fn build_oracle_guide(&mut self) {
        let front = self.progress.front(self.window);
        let (cfg, map, progress) = (&self.cfg, &self.map, &self.progress);
        self.guide.get_or_insert_with(|| {
            // Failed robots that hold a voxel, or block work, are work for
            // the empty robots: the guide leads to the faces beside them.
            let stranded: Vec<Cell> = cfg
                .robots()
                .iter()
                .filter(|r| in_order::must_be_dealt_with(map, &cfg.lattice, r))
                .map(|r| r.body())
                .collect();
            let mut failed: Vec<Cell> = cfg.robots().iter().filter(|r| r.failed).map(|r| r.body()).collect();
            failed.sort_unstable();
            let filled = |c: Cell| Some(cfg.lattice.contains(c));
            let kept = in_order::kept_work(map, &filled, cfg.robots().iter().filter(|r| r.failed).map(|r| r.pose));
            let work = progress.window(front, &cfg.lattice);
            Guide::build(map, &cfg.lattice, front, &stranded, &work, &failed, &kept)
        });
    }

    /// Commits the next step: draws its failures, arbitrates the requests
    /// (offending ones become waits), applies it and records it.
    pub fn commit(&mut self, requested: &[RobotAction]) -> StepRecord {
        self.commit_with(requested, &[]).0
    }

    /// [`Authority::commit`], where the robots in `lost` (whose agents went
    /// away) also fail at the start of the step; returns the rejected requests too.
    pub fn commit_with(&mut self, requested: &[RobotAction], lost: &[RobotId]) -> (StepRecord, Vec<Rejection>) {
        // The draw comes first and always happens, so that a lost agent does
        // not shift the failure stream of the others.
        let mut events: Vec<Event> = self.draw.draw(&self.cfg, requested);
        for &id in lost {
            let live = self.cfg.robot_index(id).is_some_and(|k| !self.cfg.robots()[k].failed);
            if live && !events.contains(&Event::RobotFailed { robot: id }) {
                events.push(Event::RobotFailed { robot: id });
            }
        }
        self.apply(requested, events)
    }

    /// Replays step `rec` of this run's own trace, as a resumed server
    /// rebuilds its state: the failure stream is drawn as the step drew it
    /// (it draws the same numbers whatever the requests), the step's events
    /// are taken from the record, and the record's actions must all be
    /// accepted again. An error says how the record departs from this run.
    pub fn replay(&mut self, rec: &StepRecord) -> Result<(), String> {
        if rec.t != self.t + 1 {
            return Err(format!("step {} follows step {}", rec.t, self.t));
        }
        let drawn = self.draw.draw(&self.cfg, &rec.actions);
        let drawn_failed = drawn.iter().filter(|e| matches!(e, Event::RobotFailed { .. }));
        if let Some(e) = drawn_failed.clone().find(|e| !rec.events.contains(e)) {
            return Err(format!("t={}: this run's seed draws {e:?}, which the record lacks", rec.t));
        }
        let (again, rejected) = self.apply(&rec.actions, rec.events.clone());
        match rejected.first() {
            Some(r) => Err(format!("t={}: robot {}'s {:?} is refused now ({:?})", rec.t, r.robot, r.action, r.rule)),
            None if again.actions != rec.actions => Err(format!("t={}: the step does not replay as recorded", rec.t)),
            None => Ok(()),
        }
    }

    /// Runs the next step with `events` (failures first): arbitrates the
    /// requests, applies them, records them.
    fn apply(&mut self, requested: &[RobotAction], events: Vec<Event>) -> (StepRecord, Vec<Rejection>) {
        self.t += 1;
        let carried_before: Vec<bool> = self.cfg.robots().iter().map(|r| r.carrying).collect();
        self.failed += events.iter().filter(|e| matches!(e, Event::RobotFailed { .. })).count();
        let touched: Vec<(Cell, bool)> = requested
            .iter()
            .filter_map(|ra| match ra.action {
                Action::Detach(d) | Action::Attach(d) => {
                    let r = self.cfg.robot_index(ra.robot).map(|k| self.cfg.robots()[k])?;
                    let c = r.pose.foot.step(d);
                    Some((c, self.cfg.lattice.contains(c)))
                }
                _ => None,
            })
            .collect();
        let ids_before: Vec<RobotId> = self.cfg.robots().iter().map(|r| r.id).collect();
        let arb = self
            .stepper
            .arbitrate(&mut self.cfg, &self.scenario.rules(), requested, &events)
            .expect("the authority's configuration is always valid");
        self.last_cleared.clear();
        self.last_cleared.extend(self.stepper.last_cleared().map(|i| ids_before[i]));
        // A clear is a change; without one the robots are as before, index
        // for index.
        let changed = arb.stats.detaches + arb.stats.attaches + arb.stats.cleared > 0
            || self.cfg.robots().iter().zip(&carried_before).any(|(r, c)| r.carrying != *c);
        if changed {
            self.last_change = self.t;
        }
        let idle = self.idle_steps();
        let widen = idle > 0 && idle.is_multiple_of(WIDEN_AFTER);
        if widen {
            self.window = self.window.saturating_mul(2);
        }
        if changed || widen || !events.is_empty() {
            self.guide = None;
        }
        for (c, was) in touched {
            let now = self.cfg.lattice.contains(c);
            if now != was {
                self.progress.changed(&self.map, c, now);
            }
        }
        self.metrics.record(self.t, &arb.stats, self.is_complete());
        (StepRecord { t: self.t, actions: arb.accepted, events }, arb.rejected)
    }

    /// Why the target can no longer be reached, if it cannot (see
    /// [`trellis_core::infeasibility`]).
    pub fn infeasible(&self) -> Option<String> {
        trellis_core::infeasibility(&self.scenario, &self.cfg)
    }

    /// Why a run that is not complete must stop now, if it must: the step
    /// limit, a failure that makes the target unreachable, or no voxel moved
    /// for `stall_steps` steps (a deadlock). Every runtime stops on the same
    /// conditions.
    pub fn stop_reason(&self, max_steps: u64, stall_steps: u64) -> Option<String> {
        if self.t >= max_steps {
            Some(format!("stopped at the step limit of {max_steps}"))
        } else if let Some(why) = self.infeasible() {
            Some(format!("{why} (at t={})", self.t))
        } else if self.idle_steps() >= stall_steps {
            Some(format!("deadlock: no voxel moved for {stall_steps} steps (at t={})", self.t))
        } else {
            None
        }
    }

    /// The run's metrics so far.
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }
}

/// The robots of a configuration by the [`BUCKET`]-cell cube their body is
/// in: who is within radio range of a robot is then looked up in the few
/// cubes its range touches, not cell by cell through the range (729 cells
/// at the default radius of 4).
struct Buckets(FxHashMap<[i32; 3], Vec<usize>>);

/// The edge of a [`Buckets`] cube, in cells.
const BUCKET: i32 = 8;

impl Buckets {
    fn of(cfg: &Configuration) -> Self {
        let mut m: FxHashMap<[i32; 3], Vec<usize>> = FxHashMap::default();
        for (i, r) in cfg.robots().iter().enumerate() {
            m.entry(r.body().cube(BUCKET)).or_default().push(i);
        }
        Buckets(m)
    }

    /// The live robots other than robot number `i` of `cfg` whose body
    /// cells are within `radius` (L∞) of its own, by id (none for radius 0).
    fn in_range(&self, cfg: &Configuration, i: usize, radius: i32) -> Vec<RobotId> {
        let me = cfg.robots()[i];
        if radius <= 0 || me.failed {
            return Vec::new();
        }
        let b = me.body();
        let r = Cell::new(radius, radius, radius);
        let (lo, hi) = ((b - r).cube(BUCKET), (b + r).cube(BUCKET));
        let mut ids = Vec::new();
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    let near = self.0.get(&[x, y, z]).into_iter().flatten().map(|&j| cfg.robots()[j]);
                    ids.extend(
                        near.filter(|o| o.id != me.id && !o.failed && (o.body() - b).chebyshev() <= radius)
                            .map(|o| o.id),
                    );
                }
            }
        }
        ids.sort_unstable();
        ids
    }
}
