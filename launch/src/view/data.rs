//! The data a viewer page replays: the cells that ever matter, the robots
//! at the start, and per step only what changed (the page undoes a step by
//! remembering what it overwrote), all replayed and checked by the core.

use serde::Serialize;
use std::io::BufRead;
use trellis_core::{Action, Cell, Event, Robot, TraceReader};

/// One robot state: index (among the trace's robots at the start), x, y,
/// z, normal (0..6 as `Dir::ALL`), carrying, failed, and the step at which
/// it was cleared off the structure (0 while it is on it).
pub type RobotState = [i32; 8];

/// What changed in one step.
#[derive(Clone, Debug, Default, Serialize)]
pub struct StepDiff {
    /// Robots whose state changed, new state.
    pub r: Vec<RobotState>,
    /// Cells (indices into `cells`) that received a voxel.
    pub a: Vec<u32>,
    /// Cells whose voxel was removed.
    pub d: Vec<u32>,
    /// Handoffs: the taker's robot index and the giver's.
    pub h: Vec<[u32; 2]>,
    /// Robots that failed at this step.
    pub f: Vec<u32>,
    /// Robots whose attach, detach or clear failed (connection failure).
    pub c: Vec<u32>,
    /// Clears: the clearing robot's index and the cleared one's.
    pub x: Vec<[u32; 2]>,
    /// Moves in this step.
    pub m: u32,
}

/// Everything a page needs.
#[derive(Clone, Debug, Serialize)]
pub struct ViewData {
    /// The scenario's name.
    pub name: String,
    /// The algorithm of the trace.
    pub algorithm: String,
    /// Lowest and highest corner of the bounds.
    pub bounds: [[i32; 3]; 2],
    /// Every cell that ever matters: x, y, z, kind (0 intersection, 1
    /// assembly, 2 disassembly, 3 any other cell a voxel was put in: a
    /// scaffold, drawn in its own colour).
    pub cells: Vec<[i32; 4]>,
    /// Which cells hold a voxel at the start.
    pub present: Vec<u8>,
    /// Robot ids, by index.
    pub ids: Vec<u32>,
    /// The robots at the start.
    pub robots: Vec<RobotState>,
    /// Step by step.
    pub steps: Vec<StepDiff>,
    /// The summary line's makespan, if the trace has one.
    pub makespan: Option<u64>,
    /// Whether the trace says it completed.
    pub complete: Option<bool>,
    /// Voxels at the end.
    pub final_voxels: usize,
    /// Whether the trace is still being written (a live run).
    pub live: bool,
}

fn state(k: usize, r: &Robot, cleared_at: u64) -> RobotState {
    let f = r.pose.foot;
    let t = i32::try_from(cleared_at).unwrap_or(i32::MAX);
    [k as i32, f.x, f.y, f.z, r.pose.normal.index() as i32, r.carrying as i32, r.failed as i32, t]
}

/// Builds the view of the trace in `input` (named `path` in errors). A
/// trace still being written may end in a partial line; pass `live` and
/// only its complete lines are read.
pub fn build<R: BufRead>(input: R, path: &str, live: bool) -> anyhow::Result<ViewData> {
    let reader = TraceReader::new(input, path)?;
    let scenario = trellis_core::Scenario::resolve(&reader.header().scenario)?;
    let algorithm = reader.header().algorithm.clone();
    let mut index: rustc_hash::FxHashMap<Cell, u32> = Default::default();
    let mut cells = Vec::new();
    let mut add = |c: Cell, kind: i32, cells: &mut Vec<[i32; 4]>| -> u32 {
        *index.entry(c).or_insert_with(|| {
            cells.push([c.x, c.y, c.z, kind]);
            cells.len() as u32 - 1
        })
    };
    for c in scenario.initial.iter() {
        let kind = if scenario.target.contains(c) { 0 } else { 2 };
        add(c, kind, &mut cells);
    }
    for c in scenario.target.iter() {
        add(c, 1, &mut cells);
    }
    let present: Vec<u8> = cells.iter().map(|c| scenario.initial.contains(Cell::new(c[0], c[1], c[2])) as u8).collect();
    let cfg0 = scenario.configuration();
    let ids: Vec<u32> = cfg0.robots().iter().map(|r| r.id).collect();
    let robots: Vec<RobotState> = cfg0.robots().iter().enumerate().map(|(k, r)| state(k, r, 0)).collect();
    // By index among the robots at the start, which stays a robot's index
    // after others are cleared off the structure.
    let mut prev: Vec<Robot> = cfg0.robots().to_vec();
    let mut steps = Vec::new();
    let mut extra: Vec<(Cell, bool)> = Vec::new();
    let validation = trellis_core::validate::replay(reader, |rec, cfg| {
        let mut d = StepDiff::default();
        let idx = |id: u32| ids.binary_search(&id).unwrap_or(0) as u32;
        for ra in &rec.actions {
            let k = idx(ra.robot) as usize;
            let before = prev[k];
            match ra.action {
                Action::Move(_) => d.m += 1,
                Action::Detach(dir) | Action::Attach(dir) => {
                    let c = before.pose.foot.step(dir);
                    let now = cfg.lattice.contains(c);
                    if matches!(ra.action, Action::Attach(_)) == now {
                        extra.push((c, now));
                    }
                }
                Action::Take(from) if cfg.robot(ra.robot).is_some_and(|r| r.carrying) && !before.carrying => {
                    d.h.push([k as u32, idx(from)]);
                }
                Action::Clear(whom) if cfg.robot(whom).is_none() => {
                    let j = idx(whom);
                    d.x.push([k as u32, j]);
                    d.r.push(state(j as usize, &prev[j as usize], rec.t));
                }
                _ => {}
            }
        }
        note_failures(&rec.events, &idx, &mut d);
        for r in cfg.robots() {
            let k = idx(r.id) as usize;
            if *r != prev[k] {
                d.r.push(state(k, r, 0));
                prev[k] = *r;
            }
        }
        steps.push((d, std::mem::take(&mut extra)));
    });
    let validation = validation?;
    let mut out_steps = Vec::with_capacity(steps.len());
    for (mut d, changes) in steps {
        for (c, now) in changes {
            let k = add(c, 3, &mut cells);
            if now {
                d.a.push(k);
            } else {
                d.d.push(k);
            }
        }
        out_steps.push(d);
    }
    let mut present = present;
    present.resize(cells.len(), 0);
    let b = scenario.bounds;
    Ok(ViewData {
        name: scenario.name.clone(),
        algorithm,
        bounds: [[b.min.x, b.min.y, b.min.z], [b.max.x, b.max.y, b.max.z]],
        cells,
        present,
        ids,
        robots,
        steps: out_steps,
        makespan: validation.recorded.map(|s| s.makespan),
        complete: validation.recorded.map(|s| s.complete),
        final_voxels: validation.last.lattice.len(),
        live,
    })
}

/// A step's failures into its diff (robots by their index at the start).
fn note_failures(events: &[Event], idx: &dyn Fn(u32) -> u32, d: &mut StepDiff) {
    for e in events {
        match e {
            Event::RobotFailed { robot } => d.f.push(idx(*robot)),
            Event::ConnectionFailed { robot } => d.c.push(idx(*robot)),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cleared_robot_keeps_its_index_and_leaves_at_its_step() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let s = trellis_core::Scenario::load(&root.join("tests/scenarios/failed-on-the-last-voxel.toml")).unwrap();
        let map = trellis_compiler::compile(&s, trellis_compiler::Ordering::Auto);
        let p = trellis_lattice_server::SimParams { kills: vec![(0, 1)], ..Default::default() };
        let out = trellis_simulator::simulate(&s, &map, &p, &mut |_| {});
        let header = trellis_core::Header::new(s.to_file(), "gradient", serde_json::json!({}), 0);
        let mut w = trellis_core::TraceWriter::new(Vec::new(), &header).unwrap();
        for r in &out.records {
            w.step(r).unwrap();
        }
        let bytes = w.finish(&out.summary).unwrap();
        let v = build(&bytes[..], "mem", false).unwrap();
        let (t, d) = v.steps.iter().enumerate().find(|(_, d)| !d.x.is_empty()).expect("a clear");
        assert_eq!(d.x, vec![[1, 0]], "robot 1 (index 1) clears robot 0 (index 0)");
        let gone = d.r.iter().find(|r| r[0] == 0).expect("robot 0's last state");
        assert_eq!(gone[7] as usize, t + 1, "marked cleared at its step");
        assert_eq!(gone[6], 1, "failed");
        // Robot 1 keeps index 1 in every later step.
        assert!(v.steps[t + 1..].iter().flat_map(|d| &d.r).all(|r| r[0] == 1));
    }
}
