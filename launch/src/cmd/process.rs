//! `trellis server`, `trellis agent`, `trellis compiler`: the processes of a
//! run, as the launcher starts them (it runs its own executable, so the
//! processes of one run are always built from the same sources).

use std::process::ExitCode;

/// `trellis server`.
pub fn server(a: &trellis_lattice_server::process::ServerArgs) -> anyhow::Result<ExitCode> {
    Ok(trellis_lattice_server::process::main(a))
}

/// `trellis agent`.
pub fn agent(a: &trellis_robot_agent::process::AgentArgs) -> anyhow::Result<ExitCode> {
    Ok(trellis_robot_agent::process::main(a))
}

/// `trellis compiler`.
pub fn compiler(a: &trellis_compiler::process::CompilerArgs) -> anyhow::Result<ExitCode> {
    Ok(trellis_compiler::process::main(a))
}

/// `trellis router`.
#[derive(clap::Args, Debug, Clone)]
pub struct RouterArgs {
    /// Where to listen.
    #[arg(long, value_name = "ENDPOINT", default_value = trellis_wire::args::DEFAULT_ENDPOINT)]
    pub listen: Vec<String>,
    /// Admit only the processes in this zenoh user dictionary (`user:password`
    /// lines, as `trellis credentials` writes it); without it the router
    /// admits anyone who reaches it.
    #[arg(long, value_name = "FILE")]
    pub zenoh_users: Option<std::path::PathBuf>,
    /// Let each process say only what is its to say: the access control
    /// `trellis credentials` writes (zenoh-acl.json5).
    #[arg(long, value_name = "FILE", requires = "zenoh_users")]
    pub acl: Option<std::path::PathBuf>,
}

/// `trellis router`: a bare zenoh router, for runs whose processes join one
/// (`--connect`) when no `zenohd` is at hand. It stops on Ctrl-C or SIGTERM.
pub fn router(a: &RouterArgs) -> anyhow::Result<ExitCode> {
    trellis_wire::logging::init();
    trellis_wire::runtime(1)?.block_on(async {
        // Before the session opens: zenoh serves clients before `open`
        // returns, and a run through the router can be over by then (in
        // release builds it was, and the SIGTERM that followed killed the
        // router by default, exit 143, instead of closing it).
        let mut shutdown = trellis_wire::Shutdown::listen()?;
        let e = trellis_wire::Endpoints::Listen(a.listen.clone());
        let acl = match &a.acl {
            Some(p) => Some(std::fs::read_to_string(p).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?),
            None => None,
        };
        let login = trellis_wire::Login { dictionary: a.zenoh_users.clone(), acl, ..Default::default() };
        let session = trellis_wire::open(&e, &login, std::time::Duration::ZERO)
            .await
            .map_err(|e| anyhow::anyhow!("listening on {}: {e}", a.listen.join(", ")))?;
        eprintln!("zenoh router listening on {}", a.listen.join(", "));
        tokio::select! {
            _ = shutdown.recv() => {},
        }
        session.close().await.map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
        Ok(ExitCode::SUCCESS)
    })
}
