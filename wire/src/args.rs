//! Command-line options every process of a run shares, so that the
//! launcher can hand them on unchanged.

use clap::Args;
use std::path::PathBuf;
use trellis_core::{Scenario, ScenarioError};

/// The scenario, and an optional random re-placement of its robots.
#[derive(Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Replace the scenario's robots by N robots placed at random on valid
    /// faces of the initial lattice.
    #[arg(long, value_name = "N")]
    pub robots: Option<usize>,
    /// The seed of the random placement (with --robots).
    #[arg(long, value_name = "S", default_value_t = 0, requires = "robots")]
    pub placement_seed: u64,
}

impl ScenarioArgs {
    /// Loads the scenario, applying `--robots` and `--placement-seed`.
    pub fn load(&self) -> Result<Scenario, ScenarioError> {
        let s = Scenario::load(&self.scenario)?;
        match self.robots {
            None => Ok(s),
            Some(n) => s.with_random_robots(n, self.placement_seed).map_err(|mut e| {
                e.source_name = self.scenario.display().to_string();
                e.field = format!("--robots {n}: {}", e.field);
                e
            }),
        }
    }

    /// The same options as arguments, to hand to a child process.
    pub fn to_args(&self) -> Vec<String> {
        let mut v = vec![self.scenario.display().to_string()];
        if let Some(n) = self.robots {
            v.extend(["--robots".into(), n.to_string(), "--placement-seed".into(), self.placement_seed.to_string()]);
        }
        v
    }
}

/// Who the process is in its run: its credential, or none at all.
#[derive(Args, Debug, Clone, Default)]
pub struct AuthArgs {
    /// This process's credential file (the launcher writes one per process;
    /// `trellis credentials` writes them for runs across hosts).
    #[arg(long, value_name = "FILE")]
    pub credential: Option<PathBuf>,
    /// Run without credentials: nothing signed or checked, the router open
    /// to anyone who reaches it. A baseline to measure their cost.
    #[arg(long, conflicts_with = "credential")]
    pub insecure: bool,
}

impl AuthArgs {
    /// The process's guard; an error names the credential file and field.
    pub fn guard(&self) -> Result<crate::Guard, String> {
        match (&self.credential, self.insecure) {
            (Some(p), _) => crate::Credential::load(p).map(crate::Guard::new),
            (None, true) => Ok(crate::Guard::insecure()),
            (None, false) => Err("--credential FILE is required (or --insecure, to run without credentials)".into()),
        }
    }
}

/// How long a process of a run waits for the router, the map and (the
/// server) every agent, in seconds, when told nothing.
pub const DEFAULT_START_TIMEOUT_S: u64 = 60;

/// Where a lattice-server listens when told nothing (zenoh's usual port).
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// The run and where its processes meet.
#[derive(Args, Debug, Clone)]
pub struct NetArgs {
    /// The run's name: every key of the run lives under `trellis/RUN/`.
    #[arg(long, value_name = "RUN", default_value = "default")]
    pub run: String,
    /// Join a zenoh router (a `zenohd`, or the lattice-server's) at these
    /// endpoints, e.g. tcp/127.0.0.1:7447.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Listen on these endpoints as the run's router (the lattice-server, when
    /// no --connect is given).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// When a process counts as gone.
    #[command(flatten)]
    pub patience: Patience,
}

/// When the processes of a run take one another for gone: every process
/// of a run, and the launcher that hands them on, share these options.
#[derive(Args, Debug, Clone)]
pub struct Patience {
    /// The zenoh lease: a process silent for this long (hung, stopped,
    /// cut off) is taken for dead and its liveliness token withdrawn; the
    /// server then fails its robot.
    #[arg(long, value_name = "MS", default_value_t = crate::session::DEFAULT_LEASE_MS,
          value_parser = clap::value_parser!(u64).range(100..=600_000))]
    pub lease_ms: u64,
    /// How long a process that joins the run (an agent, the compiler)
    /// waits for a lattice-server that went away to come back (resumed
    /// from its trace) before it leaves, in seconds.
    #[arg(long, value_name = "SECS", default_value_t = DEFAULT_SERVER_GRACE_S)]
    pub server_grace: u64,
}

/// How long the processes that join a run wait for its server's return
/// when told nothing, in seconds.
pub const DEFAULT_SERVER_GRACE_S: u64 = 30;

impl NetArgs {
    /// The endpoints of a process that joins the run: --connect, or the
    /// lattice-server's default endpoint.
    pub fn joining(&self) -> crate::Endpoints {
        if self.connect.is_empty() {
            crate::Endpoints::Connect(vec![DEFAULT_ENDPOINT.into()])
        } else {
            crate::Endpoints::Connect(self.connect.clone())
        }
    }

    /// The endpoints of the process that hosts the run (the lattice-server):
    /// a client of the router given by --connect, or itself the router.
    pub fn hosting(&self) -> crate::Endpoints {
        if !self.connect.is_empty() {
            crate::Endpoints::Connect(self.connect.clone())
        } else if !self.listen.is_empty() {
            crate::Endpoints::Listen(self.listen.clone())
        } else {
            crate::Endpoints::Listen(vec![DEFAULT_ENDPOINT.into()])
        }
    }

    /// How `guard`'s process logs in to the run's router, with this lease.
    pub fn login(&self, guard: &crate::Guard) -> crate::Login {
        crate::Login::of(guard).with_lease(self.patience.lease_ms)
    }

    /// How long to wait for a server that went away.
    pub fn grace(&self) -> std::time::Duration {
        std::time::Duration::from_secs(self.patience.server_grace)
    }

    /// The run's keys.
    pub fn keys(&self) -> Result<crate::Keys, String> {
        crate::Keys::new(&self.run)
    }

    /// The same options as arguments, to hand to a child process.
    pub fn to_args(&self) -> Vec<String> {
        let mut v = vec!["--run".to_string(), self.run.clone()];
        for c in &self.connect {
            v.extend(["--connect".into(), c.clone()]);
        }
        for l in &self.listen {
            v.extend(["--listen".into(), l.clone()]);
        }
        v.extend(["--lease-ms".into(), self.patience.lease_ms.to_string()]);
        v.extend(["--server-grace".into(), self.patience.server_grace.to_string()]);
        v
    }
}
