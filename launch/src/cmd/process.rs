//! `trellis server`, `trellis agent`, `trellis compiler`: the processes of a
//! run, as the launcher starts them (it runs its own executable, so the
//! processes of one run are always built from the same sources).

use std::process::ExitCode;

/// A tokio runtime as zenoh needs it (multi-threaded; it refuses the
/// current-thread flavour).
pub fn runtime(workers: usize) -> anyhow::Result<tokio::runtime::Runtime> {
    Ok(tokio::runtime::Builder::new_multi_thread().worker_threads(workers).enable_all().build()?)
}

/// `trellis server`.
pub fn server(a: &trellis_lattice_server::process::ServerArgs) -> anyhow::Result<ExitCode> {
    trellis_wire::logging::init();
    let r = runtime(2)?.block_on(trellis_lattice_server::process::serve(a));
    Ok(trellis_lattice_server::process::exit(r))
}

/// `trellis agent`.
pub fn agent(a: &trellis_robot_agent::process::AgentArgs) -> anyhow::Result<ExitCode> {
    trellis_wire::logging::init();
    runtime(1)?.block_on(trellis_robot_agent::process::run(a))?;
    Ok(ExitCode::SUCCESS)
}

/// `trellis compiler`.
pub fn compiler(a: &trellis_compiler::process::CompilerArgs) -> anyhow::Result<ExitCode> {
    trellis_wire::logging::init();
    runtime(1)?.block_on(trellis_compiler::process::serve(a))?;
    Ok(ExitCode::SUCCESS)
}
