//! Logs of every process: tracing to stderr, filtered by `RUST_LOG`.

/// Installs the subscriber: `info` for Trellis and `warn` for zenoh unless
/// `RUST_LOG` says otherwise.
pub fn init() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn,trellis=info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_target(false)
        .try_init();
}
