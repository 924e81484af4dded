//! # trellis-planner
//!
//! The centralized planner of the reference study: A* over joint
//! configurations of voxels and robots, guided by a min-cost bipartite
//! matching heuristic, memory-bounded (only state hashes and move steps are
//! kept; states are rebuilt by replay), in an exact mode (admissible lower
//! bound, minimum makespan) and the study's bounded approximation; and the
//! windowed replanning loop that executes plans under failures.
//!
//! It owns search and heuristics. It must not define what a legal step is
//! (every step it produces is checked by `trellis_core::step`), do terminal
//! or file I/O (the `trellis` command does), or read a clock for anything
//! but limits and statistics.

#![warn(missing_docs)]

pub mod assignment;
pub mod astar;
pub mod bucket_queue;
pub mod clear_way;
pub mod closed;
pub mod config_cache;
pub mod cost;
pub use trellis_core::dead_end;
pub mod dist_table;
pub mod hash;
pub mod heuristic;
pub mod lacam;
pub mod order;
pub mod outcome;
pub mod params;
pub mod pibt;
pub mod post_processing;
pub mod reach;
pub mod relaxed;
pub mod replan;
pub mod search;
pub mod split;
pub mod successors;
pub mod symmetry;

pub use cost::Weights;
pub use heuristic::HeuristicKind;
pub use outcome::{Engine, Plan, Progress, SearchError, SearchStats, SuboptimalityBound};
pub use params::{Mode, SearchParams};
pub use search::search;
