//! How a Byzantine robot lies: the digest it sends under its
//! [`Lie`] (the fault a run injects, `trellis_core::liars`), its moves
//! honest. What the others make of its word is [`crate::belief`]'s to
//! weigh.

use crate::worklist::WorkList;
use trellis_compiler::GradientMap;
use trellis_core::liars::Lie;
use trellis_wire::gossip::{Claim, Digest, FailedFact, Stranded, MAX_DONE, MAX_FAILED};
use trellis_wire::view::View;

/// The digest robot `view.me` sends in place of its honest one under `lie`.
pub fn lie(lie: Lie, view: &View, map: &GradientMap, work: &WorkList) -> Digest {
    let me = view.me.id;
    let mut d = Digest::default();
    if matches!(lie, Lie::Done | Lie::All) {
        let all: Vec<_> = work.items(true).iter().chain(work.items(false)).map(|i| i.1).collect();
        let start = (view.t as usize).wrapping_mul(MAX_DONE) % all.len().max(1);
        d.done = all
            .iter()
            .cycle()
            .skip(start)
            .take(MAX_DONE.min(all.len()))
            .map(|&cell| Claim { cell, origin: me })
            .collect();
    }
    let fact = |id, pose| FailedFact { id, pose, state: Stranded::Empty, origin: me };
    if matches!(lie, Lie::Neighbours | Lie::All) {
        let live = view.robots.iter().filter(|r| !r.failed).take(MAX_FAILED);
        d.failed.extend(live.map(|r| fact(r.id, r.pose)));
    }
    if matches!(lie, Lie::Phantom | Lie::All) {
        let past = map.robot_ids.iter().max().map_or(0, |m| m.saturating_add(1));
        let room = MAX_FAILED - d.failed.len();
        d.failed.extend((0..room as u32).map(|k| fact(past.saturating_add(k), view.me.pose)));
    }
    d
}
