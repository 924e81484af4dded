//! The trace file (JSON Lines): a header, one line a step, a summary.
//!
//! Reading streams line by line, so a trace of any length is validated in
//! constant memory. Writing goes to a temporary file beside the target that
//! is renamed into place when the trace is finished, so a run that fails
//! half-way never leaves a truncated file where a good one was.

use crate::action::{Event, RobotAction};
use crate::scenario::ScenarioFile;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The `format` field of every trace header.
pub const TRACE_FORMAT: &str = "trellis-trace";
/// The trace format version written.
pub const TRACE_VERSION: u32 = 2;
/// The oldest version read: version 1 has no `clear` and no `cleared`.
pub const TRACE_VERSION_MIN: u32 = 1;

/// Line 1 of a trace.
#[derive(Clone, PartialEq, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// Always `trellis-trace`.
    pub format: String,
    /// [`TRACE_VERSION`] when written; 1 or 2 when read.
    pub version: u32,
    /// The resolved scenario (cells listed, robots explicit, bounds present).
    pub scenario: ScenarioFile,
    /// Which algorithm produced the trace (`astar`, `gradient`, `hand`, ...).
    pub algorithm: String,
    /// The algorithm's parameters.
    #[serde(default)]
    pub params: serde_json::Value,
    /// The run's seed.
    #[serde(default)]
    pub seed: u64,
}

impl Header {
    /// A header for `scenario`.
    pub fn new(scenario: ScenarioFile, algorithm: &str, params: serde_json::Value, seed: u64) -> Self {
        Header {
            format: TRACE_FORMAT.into(),
            version: TRACE_VERSION,
            scenario,
            algorithm: algorithm.into(),
            params,
            seed,
        }
    }
}

/// One step line.
#[derive(Clone, PartialEq, Eq, Debug, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StepRecord {
    /// The step number, from 1.
    pub t: u64,
    /// The actions; robots not listed wait.
    #[serde(default)]
    pub actions: Vec<RobotAction>,
    /// What happened at the start of the step.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<Event>,
}

/// The metrics of a run (the last line).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// Whether the target was reached with no voxel carried.
    pub complete: bool,
    /// Steps until complete (or all steps, when not complete).
    pub makespan: u64,
    /// Total `move` actions.
    pub distance: u64,
    /// Effective detaches.
    pub detaches: u64,
    /// Effective attaches.
    pub attaches: u64,
    /// Give/take pairs and takes from failed robots.
    pub handoffs: u64,
    /// Failed robots cleared off the structure (0 in version 1 traces,
    /// which have no such field).
    #[serde(default)]
    pub cleared: u64,
    /// Waits of live robots.
    pub waits: u64,
    /// Attaches, detaches and clears voided by connection failures.
    pub failed_actions: u64,
    /// Wall-clock time of the run that wrote the trace.
    #[serde(default)]
    pub wall_ms: u64,
}

#[derive(Serialize, Deserialize)]
struct SummaryLine {
    summary: Summary,
}

/// A line after the header.
#[derive(Clone, PartialEq, Eq, Debug)]
pub enum Record {
    /// A step.
    Step(StepRecord),
    /// The summary.
    Summary(Summary),
}

// Parsed as one struct with optional parts, not an untagged enum, so that a
// malformed line gets serde's precise message instead of "no variant matched".
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AnyLine {
    t: Option<u64>,
    actions: Option<Vec<RobotAction>>,
    events: Option<Vec<Event>>,
    summary: Option<Summary>,
}

/// A trace that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// I/O failed.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        error: std::io::Error,
    },
    /// The last line stops short of its end (no line break) and does not
    /// parse: a line being written when the writer stopped.
    #[error("{path}:{line}: a torn last line")]
    Torn {
        /// The file.
        path: String,
        /// 1-based line number.
        line: u64,
    },
    /// A line is not what the format says.
    #[error("{path}:{line}: {message}")]
    Format {
        /// The file.
        path: String,
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

/// serde_json's message for a line of the file, without its "at line 1
/// column C" (the line is the file's, named before it): the column only.
fn without_position(e: &serde_json::Error) -> String {
    let m = e.to_string();
    let m = match m.rfind(" at line ") {
        Some(at) => format!("{} (column {})", &m[..at], e.column()),
        None => m,
    };
    one_line(&m)
}

/// `m` with its control characters escaped: serde_json quotes what the
/// file held (a field's name, say), and a line break or carriage return
/// there would break the error's one line.
fn one_line(m: &str) -> String {
    m.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}

/// Why a first line is no trace header: a file that is not a Trellis trace
/// at all says so, a header that is one but broken says what is wrong.
fn header_error(line: &str, e: &serde_json::Error) -> String {
    let format = serde_json::from_str::<serde_json::Value>(line.trim_end())
        .ok()
        .and_then(|v| v.get("format").and_then(|f| f.as_str()).map(String::from));
    match format {
        Some(f) if f == TRACE_FORMAT => format!("header: {}", without_position(e)),
        _ => format!(
            "not a Trellis trace: its first line is not a trace header (a JSON object with \"format\": \"{TRACE_FORMAT}\")"
        ),
    }
}

/// Streams a trace: the header first, then records.
pub struct TraceReader<R> {
    input: R,
    path: String,
    line_no: u64,
    buf: String,
    header: Header,
    /// Bytes of the file up to the end of the last whole line read.
    whole: u64,
}

impl TraceReader<BufReader<File>> {
    /// Opens a trace file and reads its header.
    pub fn open(path: &Path) -> Result<Self, TraceError> {
        let name = path.display().to_string();
        let f = File::open(path).map_err(|e| TraceError::Io { path: name.clone(), error: e })?;
        TraceReader::new(BufReader::new(f), &name)
    }
}

impl<R: BufRead> TraceReader<R> {
    /// Reads the header from `input`; `path` names it in errors.
    pub fn new(mut input: R, path: &str) -> Result<Self, TraceError> {
        let mut buf = String::new();
        let fmt_err = |line, message: String| TraceError::Format { path: path.to_string(), line, message };
        let n = input.read_line(&mut buf).map_err(|e| TraceError::Io { path: path.into(), error: e })?;
        if n == 0 {
            return Err(fmt_err(1, "empty file: no header line".into()));
        }
        let header: Header = serde_json::from_str(buf.trim_end()).map_err(|e| fmt_err(1, header_error(&buf, &e)))?;
        if header.format != TRACE_FORMAT {
            return Err(fmt_err(1, format!("header: format is `{}`, expected `{TRACE_FORMAT}`", header.format)));
        }
        if !(TRACE_VERSION_MIN..=TRACE_VERSION).contains(&header.version) {
            return Err(fmt_err(
                1,
                format!(
                    "header: version {} is not supported (expected {TRACE_VERSION_MIN} to {TRACE_VERSION})",
                    header.version
                ),
            ));
        }
        let whole = n as u64;
        Ok(TraceReader { input, path: path.to_string(), line_no: 1, buf, header, whole })
    }

    /// The header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The file name given at opening.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The line number of the last record read.
    pub fn line_no(&self) -> u64 {
        self.line_no
    }

    /// The length of the file up to the end of the last line read that
    /// ended in a newline (where a torn last line begins).
    pub fn whole_bytes(&self) -> u64 {
        self.whole
    }

    /// The next record, `None` at the end.
    pub fn next_record(&mut self) -> Result<Option<Record>, TraceError> {
        loop {
            self.buf.clear();
            let n = self
                .input
                .read_line(&mut self.buf)
                .map_err(|e| TraceError::Io { path: self.path.clone(), error: e })?;
            if n == 0 {
                return Ok(None);
            }
            self.line_no += 1;
            if self.buf.ends_with('\n') {
                self.whole += n as u64;
            }
            let line = self.buf.trim();
            if line.is_empty() {
                continue;
            }
            let err = |message: String| TraceError::Format { path: self.path.clone(), line: self.line_no, message };
            let torn = !self.buf.ends_with('\n');
            let any: AnyLine = serde_json::from_str(line).map_err(|e| match torn {
                true => TraceError::Torn { path: self.path.clone(), line: self.line_no },
                false => err(without_position(&e)),
            })?;
            return match any {
                AnyLine { summary: Some(s), t: None, actions: None, events: None } => Ok(Some(Record::Summary(s))),
                AnyLine { summary: None, t: Some(t), actions, events } => Ok(Some(Record::Step(StepRecord {
                    t,
                    actions: actions.unwrap_or_default(),
                    events: events.unwrap_or_default(),
                }))),
                AnyLine { summary: Some(_), .. } => Err(err("a summary line must hold only `summary`".into())),
                _ => Err(err("a step line needs `t`".into())),
            };
        }
    }
}

/// Writes a trace: header, steps, summary.
pub struct TraceWriter<W: Write> {
    out: W,
}

impl<W: Write> TraceWriter<W> {
    /// Writes the header to `out`.
    pub fn new(mut out: W, header: &Header) -> std::io::Result<Self> {
        serde_json::to_writer(&mut out, header)?;
        out.write_all(b"\n")?;
        Ok(TraceWriter { out })
    }

    /// Appends one step.
    pub fn step(&mut self, s: &StepRecord) -> std::io::Result<()> {
        serde_json::to_writer(&mut self.out, s)?;
        self.out.write_all(b"\n")
    }

    /// Flushes what was written.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Appends the summary and flushes; returns the writer.
    pub fn finish(mut self, s: &Summary) -> std::io::Result<W> {
        serde_json::to_writer(&mut self.out, &SummaryLine { summary: *s })?;
        self.out.write_all(b"\n")?;
        self.out.flush()?;
        Ok(self.out)
    }
}

/// A trace file being written: a temporary beside `path`, renamed onto
/// `path` by [`TraceFile::commit`]; dropped uncommitted, it is removed.
pub struct TraceFile {
    writer: Option<TraceWriter<BufWriter<File>>>,
    tmp: PathBuf,
    path: PathBuf,
    /// Whether the temporary stays when dropped uncommitted: the log of a
    /// run that may be resumed.
    keep: bool,
}

/// The temporary a trace at `path` is written to until it is finished (the
/// durable log of a lattice-server's run).
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_else(|| "trace".into());
    name.push(".partial");
    path.with_file_name(name)
}

/// Creates the parent folder of an output file (the error names the folder).
pub fn create_parent(path: &Path) -> std::io::Result<()> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", dir.display())))
        }
        None => Ok(()),
    }
}

impl TraceFile {
    /// Starts writing the trace that will land at `path`.
    pub fn create(path: &Path, header: &Header) -> std::io::Result<Self> {
        let tmp = partial_path(path);
        let f = File::create(&tmp)?;
        let writer = TraceWriter::new(BufWriter::new(f), header)?;
        Ok(TraceFile { writer: Some(writer), tmp, path: path.to_path_buf(), keep: false })
    }

    /// Goes on writing the unfinished trace that will land at `path`: its
    /// temporary is cut to its first `whole` bytes (what a reader found in
    /// whole lines: a torn last line goes) and appended to. It stays when
    /// dropped, as after [`TraceFile::keep`].
    pub fn resume(path: &Path, whole: u64) -> std::io::Result<Self> {
        let tmp = partial_path(path);
        // In append mode every write goes to the end, which the cut moves.
        let f = std::fs::OpenOptions::new().append(true).open(&tmp)?;
        f.set_len(whole)?;
        f.sync_data()?;
        let writer = TraceWriter { out: BufWriter::new(f) };
        Ok(TraceFile { writer: Some(writer), tmp, path: path.to_path_buf(), keep: true })
    }

    /// Keeps the temporary when dropped uncommitted: it is the log a
    /// resumed run goes on from.
    pub fn keep(mut self) -> Self {
        self.keep = true;
        self
    }

    /// Appends one step.
    pub fn step(&mut self, s: &StepRecord) -> std::io::Result<()> {
        self.writer.as_mut().expect("not committed").step(s)
    }

    /// Pushes the lines written so far to the file (a live watcher, or a
    /// crash of the process, then sees every committed step).
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.writer.as_mut().expect("not committed").flush()
    }

    /// Pushes the lines written so far to the disk (a crash of the machine
    /// then loses no committed step): [`TraceFile::flush`] and fsync.
    pub fn sync(&mut self) -> std::io::Result<()> {
        let w = self.writer.as_mut().expect("not committed");
        w.flush()?;
        w.out.get_ref().sync_data()
    }

    /// Writes the summary and moves the file into place.
    pub fn commit(mut self, s: &Summary) -> std::io::Result<()> {
        let w = self.writer.take().expect("not committed");
        let buf = w.finish(s)?;
        buf.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&self.tmp, &self.path)
    }
}

impl Drop for TraceFile {
    fn drop(&mut self) {
        if self.writer.is_some() && !self.keep {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
