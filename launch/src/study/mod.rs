//! The reference study's comparison: which runs (`runs`), their tables
//! (`report`) and charts (`charts`).

pub mod charts;
pub mod report;
pub mod runs;
