//! The lattice-server's process as the launcher supervises it: started,
//! and started again resumed from the trace when it dies before the end.

use anyhow::Context;
use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use tokio::io::AsyncReadExt;
use tokio::process::Child;

/// The lattice-server's process, and how to start it again.
pub struct Server {
    /// The running process.
    pub child: Child,
    /// Its process id.
    pub pid: u32,
    /// Its stdout, read to its end (its report is the last line).
    reader: tokio::task::JoinHandle<String>,
    exe: PathBuf,
    args: Vec<String>,
    logs: PathBuf,
    /// What it reads from its descriptors, each time it starts.
    inputs: super::Inputs,
    /// Deaths so far, each followed by a restart: the last step begun.
    pub restarts: Vec<u64>,
}

/// How a server process ended.
pub struct Ended {
    /// Its exit status.
    pub status: ExitStatus,
    /// What it printed: its report, when it lived to write one.
    pub out: String,
}

impl Ended {
    /// The report line, if the server wrote one (it ran the run to its end).
    pub fn report(&self) -> Option<&str> {
        self.out.lines().rev().find(|l| l.starts_with('{'))
    }
}

impl Server {
    /// Starts `exe` with `args` in the server role, its log in `logs`,
    /// `inputs` on its descriptors.
    pub fn start(exe: &Path, args: Vec<String>, logs: &Path, inputs: super::Inputs) -> anyhow::Result<Self> {
        let (child, pid, reader) = spawn(exe, &args, &logs.join("server.log"), inputs.clone())?;
        let (exe, logs) = (exe.to_path_buf(), logs.to_path_buf());
        Ok(Server { child, pid, reader, exe, args, logs, inputs, restarts: Vec::new() })
    }

    /// Waits for the process to end, and reads what it printed.
    pub async fn ended(&mut self) -> anyhow::Result<Ended> {
        let status = self.child.wait().await?;
        let out = (&mut self.reader).await.unwrap_or_default();
        Ok(Ended { status, out })
    }

    /// Starts the server again, resumed from `trace`, after its death
    /// past step `t`; its log goes to `server.N.log` for the N-th restart.
    pub fn restart(&mut self, trace: &Path, t: u64) -> anyhow::Result<()> {
        self.restarts.push(t);
        let mut args = self.args.clone();
        if !args.iter().any(|a| a == "--resume") {
            args.extend(["--resume".to_string(), trace.display().to_string()]);
        }
        let log = self.logs.join(format!("server.{}.log", self.restarts.len()));
        (self.child, self.pid, self.reader) = spawn(&self.exe, &args, &log, self.inputs.clone())?;
        Ok(())
    }
}

fn spawn(
    exe: &Path,
    args: &[String],
    log: &Path,
    inputs: super::Inputs,
) -> anyhow::Result<(Child, u32, tokio::task::JoinHandle<String>)> {
    let mut child = super::spawn(exe, args, log, true, inputs)?;
    let mut out = child.stdout.take().context("the server's stdout")?;
    let pid = child.id().unwrap_or(0);
    let reader = tokio::spawn(async move {
        let mut s = String::new();
        let _ = out.read_to_string(&mut s).await;
        s
    });
    Ok((child, pid, reader))
}
