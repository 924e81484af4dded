//! # trellis-core
//!
//! The reconfiguration model that every Trellis tool shares: cells and
//! directions, the lattice, robots and their poses, actions, configurations,
//! regions, connectivity, **the one definition of a legal time step**
//! ([`step`]), shapes and scenario files, traces and their validation.
//!
//! What it must not do: any I/O beyond reading and writing the files it
//! defines (scenarios, traces), any networking, threads or clocks, and any
//! algorithmic decision about where robots should go. Planners, the
//! simulator and the lattice-server call it; it calls none of them.

#![warn(missing_docs)]

pub mod action;
pub mod bfs;
pub mod cell;
pub mod config;
pub mod connectivity;
pub mod dead_end;
pub mod exposure;
pub mod failures;
pub mod foothold;
pub mod front;
pub mod incremental;
pub mod information;
pub mod isometry;
pub mod key_values;
pub mod lattice;
pub mod liars;
pub mod metrics;
pub mod moves;
pub mod region;
pub mod render;
pub mod robot;
pub mod scenario;
pub mod shape;
pub mod step;
pub mod trace;
pub mod validate;

pub use action::{Action, Event, RobotAction};
pub use cell::{Cell, Dir, Plane};
pub use config::Configuration;
pub use failures::{infeasibility, FailureDraw, FailureRates};
pub use information::Information;
pub use lattice::{Bounds, Lattice};
pub use liars::{Liar, Lie};
pub use metrics::Metrics;
pub use moves::{Move, MoveGraph};
pub use region::{Region, RegionCounts};
pub use robot::{Pose, Robot, RobotId};
pub use scenario::{Scenario, ScenarioError, ScenarioFile};
pub use shape::Shape;
pub use step::{next_configuration, Arbitration, Rejection, Rules, StepError, StepStats, Stepper};
pub use trace::{Header, Record, StepRecord, Summary, TraceFile, TraceReader, TraceWriter};
