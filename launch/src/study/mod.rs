//! The reference study's comparison: which runs (`runs`), their tables
//! (`report`) and charts (`charts`); and the campaign of faults on the
//! multi-process swarm (`campaign`).

pub mod campaign;
pub mod charts;
pub mod report;
pub mod runs;
