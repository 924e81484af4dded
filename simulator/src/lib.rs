//! # trellis-simulator
//!
//! The in-process simulator (`trellis simulate`): the lattice-server's
//! authority and one robot mind per robot in one process, following the
//! protocol's announce, propose, resolve, commit, as a process run does
//! (the same minds, the same arbitration: a seeded run gives the same
//! trace in both). It sits above both the robot's mind and the authority,
//! so that neither links the other.

#![warn(missing_docs)]

pub mod profile;

use profile::{timed, Profile};
use trellis_compiler::GradientMap;
use trellis_core::{Action, RobotAction, RobotId, Scenario, StepRecord, Summary};
use trellis_lattice_server::{parallel, Authority, SimParams};
use trellis_robot_agent::own_guide::SearchWork;
use trellis_robot_agent::{liar, policy, Mind, Proposal, WorkList};
use trellis_wire::{Digest, ViewMsg};

/// A finished simulation.
#[derive(Clone, Debug)]
pub struct SimOutcome {
    /// Every step.
    pub records: Vec<StepRecord>,
    /// The summary (`wall_ms` 0).
    pub summary: Summary,
    /// Why it stopped before completing, if it did.
    pub stopped: Option<String>,
    /// Robots that failed during the run (the summary counts those cleared).
    pub failed: usize,
    /// What the robots said to each other.
    pub gossip: GossipStats,
    /// Who was caught lying, by every robot of the run (those cleared off
    /// the structure as they left).
    pub suspicion: Suspicion,
    /// Where the run's time went, by stage.
    pub profile: Profile,
}

/// What the robots found of each other's word.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Suspicion {
    /// Per robot: its facts that others' sensing found false, and digests
    /// of it refused, summed over the robots.
    pub contradicted: std::collections::BTreeMap<RobotId, u64>,
    /// Per robot: how many robots suspect it.
    pub suspected_by: std::collections::BTreeMap<RobotId, u32>,
}

impl Suspicion {
    /// Adds what `mind` found.
    fn add(&mut self, mind: &Mind) {
        let b = mind.belief();
        for (&o, &n) in b.contradicted() {
            *self.contradicted.entry(o).or_default() += n as u64;
        }
        for &o in b.suspects() {
            *self.suspected_by.entry(o).or_default() += 1;
        }
    }

    /// The suspects: robots that at least two robots caught lying.
    pub fn suspects(&self) -> Vec<RobotId> {
        self.suspected_by.iter().filter(|(_, &n)| n >= 2).map(|(&o, _)| o).collect()
    }
}

/// The digests of a run and the searches of the robots' own guides.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GossipStats {
    /// Robot-steps (one robot deciding one step).
    pub robot_steps: u64,
    /// Digests sent (a robot with nothing to tell, or no one in range, sends none).
    pub digests: u64,
    /// Their encoded bytes.
    pub bytes: u64,
    /// The largest digest, in bytes.
    pub max_bytes: usize,
    /// The facts they carried.
    pub facts: u64,
    /// The work of the robots' own guides on their fields.
    pub fields: SearchWork,
}

impl GossipStats {
    fn count(&mut self, said: &[(Proposal, Digest)]) {
        self.robot_steps += said.len() as u64;
        for (_, d) in said.iter().filter(|s| !s.1.is_empty()) {
            let n = trellis_wire::encode(d).len();
            self.digests += 1;
            self.bytes += n as u64;
            self.max_bytes = self.max_bytes.max(n);
            self.facts += (d.done.len() + d.failed.len()) as u64;
        }
    }
}

/// Runs the swarm on `scenario` with `map`; `each` sees every step as it is committed.
pub fn simulate(
    scenario: &Scenario,
    map: &GradientMap,
    p: &SimParams,
    each: &mut dyn FnMut(&StepRecord),
) -> SimOutcome {
    let mut auth =
        Authority::new(scenario.clone(), map, p.failures, p.seed, p.radius).inform(p.information, p.comm_radius);
    let work = WorkList::new(map);
    // One mind per robot on the structure, in id order as the robots are: a
    // cleared robot's mind leaves with it.
    let mut ids: Vec<RobotId> = auth.configuration().robots().iter().map(|r| r.id).collect();
    let mut minds: Vec<Mind> =
        ids.iter().map(|&id| Mind::new(id, p.seed, map, &work).with_repair(p.repair_fields)).collect();
    let mut records = Vec::new();
    let mut stopped = None;
    let mut gossip = GossipStats::default();
    // The searches of the minds cleared off the structure, and what they
    // found of others' word.
    let mut fields = SearchWork::default();
    let mut suspicion = Suspicion::default();
    let mut prof = Profile::default();
    while !auth.is_complete() {
        if let Some(why) = auth.stop_reason(p.max_steps, p.stall_steps) {
            stopped = Some(why);
            break;
        }
        let msgs = timed(&mut prof.views, || auth.views());
        let mut said: Vec<(Proposal, Digest)> =
            timed(&mut prof.propose, || parallel::zip_map(&msgs, &mut minds, |m, mind| mind.propose(m, map, &work)));
        // A liar lies whenever it speaks.
        for (m, s) in msgs.iter().zip(&mut said).filter(|(m, _)| trellis_robot_agent::mind::speaks(m)) {
            if let Some(l) = p.liars.iter().find(|l| l.robot == m.view.me.id) {
                s.1 = liar::lie(l.lie, &m.view, map, &work);
            }
        }
        // A robot killed at this step is an agent gone when its view came:
        // it says nothing in round 1, so no neighbour hears its intent or
        // its digest (as in a process run).
        let t_next = auth.t() + 1;
        let mut lost: Vec<RobotId> = p.kills.iter().filter(|k| k.1 == t_next).map(|k| k.0).collect();
        // In id order, as a server records the agents it lost.
        lost.sort_unstable();
        let intents: Vec<(RobotId, Action)> =
            ids.iter().zip(&said).filter(|(id, _)| !lost.contains(id)).map(|(&id, s)| (id, s.0.first())).collect();
        let pairs: Vec<(&ViewMsg, &Proposal)> = msgs.iter().zip(said.iter().map(|s| &s.0)).collect();
        let finals: Vec<Action> = timed(&mut prof.resolve, || {
            parallel::map(&pairs, |_, (m, pr)| {
                let local: Vec<(RobotId, Action)> = m
                    .view
                    .robots
                    .iter()
                    // A robot not heard is taken to wait, as an agent takes it.
                    .map(|o| intents.binary_search_by_key(&o.id, |x| x.0).map_or((o.id, Action::Wait), |k| intents[k]))
                    .collect();
                policy::resolve(&m.view, pr, &local)
            })
        });
        gossip.count(&said);
        timed(&mut prof.deliver, || deliver(&msgs, &said, &ids, &lost, &mut minds, map, &work));
        let requested: Vec<RobotAction> = ids
            .iter()
            .zip(&finals)
            .filter(|(_, a)| **a != Action::Wait)
            .map(|(&id, &a)| RobotAction::new(id, a))
            .collect();
        let before: Vec<trellis_core::Robot> = auth.configuration().robots().to_vec();
        let rec = timed(&mut prof.commit, || auth.commit_with(&requested, &lost).0);
        let observed = std::time::Instant::now();
        let t = rec.t;
        let after = auth.configuration().robots();
        let mut k_after = 0;
        let mut kept = vec![true; minds.len()];
        for (k, mind) in minds.iter_mut().enumerate() {
            match after.get(k_after) {
                Some(a) if a.id == before[k].id => {
                    mind.observe(&before[k], a, finals[k], map, t);
                    k_after += 1;
                }
                _ => kept[k] = false,
            }
        }
        if kept.contains(&false) {
            for (m, _) in minds.iter().zip(&kept).filter(|(_, k)| !**k) {
                fields.add(m.search_work());
                prof.minds.add(m.times());
                suspicion.add(m);
            }
            let mut k = 0;
            minds.retain(|_| {
                k += 1;
                kept[k - 1]
            });
            ids = after.iter().map(|r| r.id).collect();
        }
        prof.observe += observed.elapsed();
        each(&rec);
        records.push(rec);
    }
    for m in &minds {
        fields.add(m.search_work());
        prof.minds.add(m.times());
    }
    gossip.fields = fields;
    for m in &minds {
        suspicion.add(m);
    }
    let (summary, failed) = (auth.metrics().summary(0), auth.failed());
    SimOutcome { records, summary, stopped, failed, gossip, suspicion, profile: prof }
}

/// Round 1's digests to the robots that hear them, as an agent hears them:
/// from the robots its message says are in range, in id order, but the
/// `silent` ones.
fn deliver(
    msgs: &[ViewMsg],
    said: &[(Proposal, Digest)],
    ids: &[RobotId],
    silent: &[RobotId],
    minds: &mut [Mind],
    map: &GradientMap,
    work: &WorkList,
) {
    parallel::zip_map(msgs, minds, |m, mind| {
        for &o in m.hears.iter().filter(|o| !silent.contains(o)) {
            if let Ok(k) = ids.binary_search(&o) {
                // Digests built by this process's own minds are within the caps.
                let _ = mind.hear(m, o, said[k].1.clone(), map, work);
            }
        }
    });
}
