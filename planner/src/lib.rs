//! # trellis-planner
//!
//! The centralized planner (memory-bounded A* over joint configurations with
//! the bipartite-matching heuristic). Not implemented yet: this crate holds
//! no planner until its issue lands, and nothing calls it.
