//! The reference study's comparison: which runs (`runs`), their tables
//! (`report`) and charts (`charts`); and the campaign of faults on the
//! multi-process swarm (`campaign`).

pub mod campaign;
pub mod charts;
pub mod report;
pub mod runs;

use anyhow::Context;
use std::path::Path;

/// The rows of a results file written by [`open_csv`]'s writer; an error
/// names the file and the row.
pub fn read_rows<T: serde::de::DeserializeOwned>(csv: &Path) -> anyhow::Result<Vec<T>> {
    let mut r = csv::Reader::from_path(csv).with_context(|| csv.display().to_string())?;
    let mut v = Vec::new();
    for (i, row) in r.deserialize().enumerate() {
        v.push(row.with_context(|| format!("{}: row {}", csv.display(), i + 2))?);
    }
    Ok(v)
}

/// A writer of rows to `csv`: appending to the rows there, or a fresh file
/// with its header when there is none or `force`.
pub fn open_csv(csv: &Path, force: bool) -> anyhow::Result<csv::Writer<std::fs::File>> {
    let fresh = force || !csv.exists();
    let f = std::fs::OpenOptions::new()
        .create(true)
        .append(!fresh)
        .write(true)
        .truncate(fresh)
        .open(csv)
        .with_context(|| csv.display().to_string())?;
    Ok(csv::WriterBuilder::new().has_headers(fresh).from_writer(f))
}
