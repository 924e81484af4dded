//! Opening a zenoh session the way every Trellis process does.

use std::time::{Duration, Instant};

/// Where a process meets the others.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Endpoints {
    /// Be the meeting point: a router listening on these endpoints (the
    /// lattice-server in the embedded default, so no zenohd is needed).
    Listen(Vec<String>),
    /// Join a router (the embedded server's, or a `zenohd`) as a client.
    Connect(Vec<String>),
}

/// How a process joins the run's router: how it proves that it belongs
/// to the run (zenoh's user-password authentication: a router without it
/// takes anyone who reaches its endpoint), and how soon a silent peer is
/// given up.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Login {
    /// This process's user and password.
    pub user: Option<(String, String)>,
    /// The router's dictionary of every process's (`user:password` lines).
    pub dictionary: Option<std::path::PathBuf>,
    /// The router's access control (see [`crate::acl`]), as JSON.
    pub acl: Option<String>,
    /// The zenoh lease in milliseconds (default [`DEFAULT_LEASE_MS`]): a
    /// process silent for this long is taken for dead, its liveliness
    /// token withdrawn.
    pub lease_ms: Option<u64>,
}

/// The zenoh lease when told nothing: a hung process is noticed in 2 s
/// instead of zenoh's default 10 s.
pub const DEFAULT_LEASE_MS: u64 = 2_000;

impl Login {
    /// The login of the process `guard` is of (none in an insecure run).
    pub fn of(guard: &crate::Guard) -> Self {
        Login { user: guard.credential().map(|c| c.zenoh_login()), ..Login::default() }
    }

    /// The same, with a lease of `lease_ms`.
    pub fn with_lease(self, lease_ms: u64) -> Self {
        Login { lease_ms: Some(lease_ms), ..self }
    }
}

impl Endpoints {
    /// The zenoh configuration.
    pub fn config(&self, login: &Login) -> zenoh::Result<zenoh::Config> {
        let mut c = zenoh::Config::default();
        if let Some((user, password)) = &login.user {
            c.insert_json5("transport/auth/usrpwd/user", &format!("{user:?}"))?;
            c.insert_json5("transport/auth/usrpwd/password", &format!("{password:?}"))?;
        }
        if let Some(d) = &login.dictionary {
            c.insert_json5("transport/auth/usrpwd/dictionary_file", &format!("{:?}", d.display().to_string()))?;
        }
        if let Some(acl) = &login.acl {
            c.insert_json5("access_control", acl)?;
        }
        let list = |v: &[String]| serde_json_list(v);
        match self {
            Endpoints::Listen(l) => {
                c.insert_json5("mode", r#""router""#)?;
                c.insert_json5("listen/endpoints", &list(l))?;
            }
            Endpoints::Connect(l) => {
                c.insert_json5("mode", r#""client""#)?;
                c.insert_json5("connect/endpoints", &list(l))?;
            }
        }
        // Explicit endpoints keep runs and tests on loopback and deterministic.
        c.insert_json5("scouting/multicast/enabled", "false")?;
        // No message larger than the largest a process decodes is taken off
        // the wire (zenoh's default is 1 GiB): what a flood can make a
        // process hold is bounded by it and the queues' counts.
        c.insert_json5("transport/link/rx/max_message_size", &(crate::msg::MAX_MESSAGE + (1 << 20)).to_string())?;
        let lease = login.lease_ms.unwrap_or(DEFAULT_LEASE_MS);
        c.insert_json5("transport/link/tx/lease", &lease.to_string())?;
        // A client whose router went (a lattice-server that died and is
        // being resumed) tries again every second, not up to every 4 s.
        c.insert_json5(
            "connect/retry",
            r#"{"period_init_ms": 250, "period_max_ms": 1000, "period_increase_factor": 2}"#,
        )?;
        Ok(c)
    }
}

fn serde_json_list(v: &[String]) -> String {
    let quoted: Vec<String> = v.iter().map(|e| format!("{e:?}")).collect();
    format!("[{}]", quoted.join(","))
}

/// Opens a session. A client retries until `patience` has passed, because
/// the router it joins may still be starting (client mode fails at once
/// when nothing listens yet).
pub async fn open(e: &Endpoints, login: &Login, patience: Duration) -> zenoh::Result<zenoh::Session> {
    let start = Instant::now();
    loop {
        match zenoh::open(e.config(login)?).await {
            Ok(s) => return Ok(s),
            Err(err) if matches!(e, Endpoints::Connect(_)) && start.elapsed() < patience => {
                tracing::debug!("waiting for the router: {err}");
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
            Err(err) => return Err(err),
        }
    }
}

/// Sleeps until `at`; never wakes when there is no `at` (a timer branch of
/// a `select!` that is off).
pub async fn sleep_until_some(at: Option<tokio::time::Instant>) {
    match at {
        Some(at) => tokio::time::sleep_until(at).await,
        None => std::future::pending().await,
    }
}

/// A free TCP port on loopback (bound, read, released: another process may
/// take it in between, which loopback tests accept).
pub fn free_port() -> std::io::Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}

/// A sample's payload and the seal attached to it.
pub fn opened(s: &zenoh::sample::Sample) -> (Vec<u8>, Option<Vec<u8>>) {
    (s.payload().to_bytes().into_owned(), s.attachment().map(|a| a.to_bytes().into_owned()))
}

/// The message of kind `what` in sample `s` on `key`, if `from` sealed it
/// and it decodes; what is neither is counted in `guard`.
pub fn take<T: serde::de::DeserializeOwned>(
    guard: &mut crate::Guard,
    key: &str,
    s: &zenoh::sample::Sample,
    from: crate::Identity,
    what: &'static str,
) -> Option<T> {
    let (payload, seal) = opened(s);
    if !guard.admits(key, &payload, seal.as_deref(), from) {
        return None;
    }
    let m = crate::decode(&payload, what).ok();
    if m.is_none() {
        guard.reject(crate::Reject::Undecodable);
    }
    m
}

/// How long one ask of [`fetch`] waits for its replies. A query that no
/// queryable matches ends at once, so this bounds only a reply under way:
/// 200 agents fetching a 1.8 MB map at once wait tens of seconds for it
/// behind the others, and a shorter wait threw away replies half sent and
/// asked again, which only added to the queue.
pub const FETCH_TIMEOUT: Duration = Duration::from_secs(30);

/// The first reply to a get on `key` that `take` accepts (given the
/// payload and its seal), if one comes within [`FETCH_TIMEOUT`]: a reply
/// from a process not entitled to answer does not hide the right one.
pub async fn fetch(
    session: &zenoh::Session,
    key: &str,
    mut take: impl FnMut(&[u8], Option<&[u8]>) -> bool,
) -> Option<Vec<u8>> {
    // Every queryable, not the best matching one, and every reply as it
    // comes: a process that declares one on the same key must not stand
    // between the asker and the right one. zenoh's default consolidation
    // keeps one reply per key (the last to arrive, when they carry no
    // timestamps) and holds it until every queryable has finished, so a
    // forged reply arriving after the right one would replace it.
    let replies = session
        .get(key)
        .target(zenoh::query::QueryTarget::All)
        .consolidation(zenoh::query::ConsolidationMode::None)
        .timeout(FETCH_TIMEOUT)
        .await
        .ok()?;
    while let Ok(reply) = replies.recv_async().await {
        if let Ok(sample) = reply.result() {
            let (payload, seal) = opened(sample);
            if take(&payload, seal.as_deref()) {
                return Some(payload);
            }
        }
    }
    None
}

/// How zenoh lays out its own threads in a Trellis process, unless
/// `ZENOH_RUNTIME` says otherwise: its application tasks on its receiving
/// threads, so that a message handed from one to the other wakes no third
/// thread (docs/design.md, "Layers", has the measurements).
pub const ZENOH_THREADS: &str = "(app: (handover: rx))";

/// Lays zenoh's threads out as [`ZENOH_THREADS`] has them, unless the
/// environment's `ZENOH_RUNTIME` chooses: zenoh reads the variable once,
/// when its first session starts. Each Trellis binary calls it first thing
/// in `main`; the launcher's processes inherit it.
///
/// # Safety
///
/// It sets an environment variable, which is sound only while no other
/// thread may read or write the environment: call it before the process
/// starts any thread.
pub unsafe fn choose_zenoh_threads() {
    if std::env::var_os("ZENOH_RUNTIME").is_none() {
        std::env::set_var("ZENOH_RUNTIME", ZENOH_THREADS);
    }
}

/// Keeps this process off transparent huge pages (Linux; elsewhere
/// nothing). For the agents, of which a run starts hundreds: their heap
/// is a few MiB, and with huge pages the allocator's arena takes 2 MiB at
/// a time, several times an agent's heap (and zeroing them is
/// most of its start-up).
pub fn without_huge_pages() {
    #[cfg(target_os = "linux")]
    // SAFETY: PR_SET_THP_DISABLE takes plain integers and touches no
    // memory of the caller's; a refusal (an old kernel) leaves things as
    // they were, which is harmless.
    unsafe {
        libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0);
    }
}

/// A tokio runtime as zenoh needs it (multi-threaded; it refuses the
/// current-thread flavour), with `workers` threads.
pub fn runtime(workers: usize) -> std::io::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread().worker_threads(workers).enable_all().build()
}

/// A process's whole life: logs installed, `body` run on a runtime of
/// `workers` threads, an error printed as one line (`error: ...`, with its
/// causes) and turned into exit status 1, a result into the status `done`
/// gives. The standalone binaries and the `trellis` subcommands of the
/// same process both call it, through their crate's `process::main`.
pub fn run_process<T, E: std::fmt::Display>(
    workers: usize,
    body: impl std::future::Future<Output = Result<T, E>>,
    done: impl FnOnce(T) -> std::process::ExitCode,
) -> std::process::ExitCode {
    crate::logging::init();
    let result = match runtime(workers) {
        Ok(rt) => rt.block_on(body),
        Err(e) => {
            eprintln!("error: starting the runtime: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    match result {
        Ok(v) => done(v),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
