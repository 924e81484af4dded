//! The compiler process: compiles the scenario once and serves the map on
//! `trellis/R/map` as a queryable, so an agent that starts late or restarts
//! still gets it. It leaves when the run ends or its server goes.

use crate::{compile, Ordering};
use anyhow::anyhow;
use std::time::{Duration, Instant};
use trellis_wire::{AuthArgs, Guard, Identity, Keys, NetArgs, ScenarioArgs, StepMsg};
use zenoh::sample::SampleKind;

/// The options of `compiler` (and `trellis compiler`).
#[derive(clap::Args, Debug, Clone)]
pub struct CompilerArgs {
    /// The scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The run and its endpoints.
    #[command(flatten)]
    pub net: NetArgs,
    /// Its credential.
    #[command(flatten)]
    pub auth: AuthArgs,
    /// The ordering: frontier, skeleton, frep, safe or auto.
    #[arg(long, default_value = "auto")]
    pub ordering: Ordering,
    /// How long to wait for the router, in seconds.
    #[arg(long, value_name = "SECS", default_value_t = trellis_wire::args::DEFAULT_START_TIMEOUT_S)]
    pub start_timeout: u64,
}

/// Compiles and serves until the run ends; returns the number of map requests answered.
pub async fn serve(a: &CompilerArgs) -> anyhow::Result<u64> {
    let s = a.scenario.load()?;
    let keys: Keys = a.net.keys().map_err(|e| anyhow!(e))?;
    let mut guard = a.auth.guard().map_err(|e| anyhow!(e))?;
    let t0 = Instant::now();
    let map = compile(&s, a.ordering);
    let bytes = map.to_bytes();
    tracing::info!(
        "compiled {} ({:?}) in {} ms: {} bytes, hash {:016x}",
        s.name,
        map.ordering,
        t0.elapsed().as_millis(),
        bytes.len(),
        map.scenario_hash
    );
    let reply = map_reply(&bytes);
    let seal = guard.seal(&keys.map(), &reply);
    // One buffer that every reply shares (a clone counts a reference): the
    // map is megabytes at swarm size, and every agent asks for it.
    let bytes = zenoh::bytes::ZBytes::from(reply);
    let session = trellis_wire::open(&a.net.joining(), &a.net.login(&guard), Duration::from_secs(a.start_timeout))
        .await
        .map_err(|e| anyhow!("opening the zenoh session: {e}"))?;
    let z = |e: zenoh::Error| anyhow!("zenoh: {e}");
    let queries = session.declare_queryable(keys.map()).await.map_err(z)?;
    let steps = session.declare_subscriber(keys.step()).await.map_err(z)?;
    let server = session.liveliness().declare_subscriber(keys.server_alive()).history(true).await.map_err(z)?;
    let mut shutdown = trellis_wire::Shutdown::listen()?;
    let mut served = 0;
    let mut server_seen = false;
    // Since when the server has been away: it is waited for, for the
    // grace, as a resumed server asks for the map again.
    let mut server_lost: Option<tokio::time::Instant> = None;
    loop {
        let grace_ends = server_lost.map(|t| t + a.net.grace());
        tokio::select! {
            q = queries.recv_async() => {
                let Ok(q) = q else { break };
                if let Err(e) = q.reply(keys.map(), bytes.clone()).attachment(seal.clone()).await {
                    tracing::warn!("map reply: {e}");
                }
                served += 1;
            }
            s = steps.recv_async() => {
                let Ok(s) = s else { break };
                if is_end(&s, &keys, &mut guard) {
                    break;
                }
            }
            s = server.recv_async() => {
                let Ok(s) = s else { break };
                match s.kind() {
                    SampleKind::Put => (server_seen, server_lost) = (true, None),
                    SampleKind::Delete if server_seen => server_lost = server_lost.or(Some(tokio::time::Instant::now())),
                    SampleKind::Delete => {}
                }
            }
            _ = trellis_wire::sleep_until_some(grace_ends) => {
                tracing::warn!("the server did not come back within {:?}: leaving", a.net.grace());
                break;
            }
            _ = shutdown.recv() => break,
        }
    }
    if let Some(news) = guard.rejected.news() {
        tracing::warn!("messages rejected: {news}");
    }
    session.close().await.map_err(z)?;
    Ok(served)
}

/// The map as the compiler serves it: the run's protocol
/// ([`trellis_wire::PROTOCOL`], the version of its keys and messages),
/// then the map's bytes. Every process fetches the map first, so one of
/// another build learns it from the first thing it is told.
pub fn map_reply(map: &[u8]) -> Vec<u8> {
    let mut b = trellis_wire::encode(&trellis_wire::PROTOCOL);
    b.extend_from_slice(map);
    b
}

/// The map of a reply [`map_reply`] made, refused by name when the run
/// speaks another protocol, before the rest is decoded.
pub fn open_map_reply(b: &[u8]) -> Result<crate::GradientMap, String> {
    let (protocol, read): (u32, usize) =
        bincode::serde::decode_from_slice(b, bincode::config::standard()).map_err(|e| e.to_string())?;
    if protocol != trellis_wire::PROTOCOL {
        return Err(format!(
            "the run's compiler speaks protocol {protocol}, this build {}: run processes built from the same source",
            trellis_wire::PROTOCOL
        ));
    }
    crate::GradientMap::from_bytes(&b[read..])
}

/// Whether a step message is the server's End (one from anyone else is
/// counted and ignored).
fn is_end(s: &zenoh::sample::Sample, keys: &Keys, guard: &mut Guard) -> bool {
    matches!(trellis_wire::take(guard, &keys.step(), s, Identity::Server, "step"), Some(StepMsg::End(_)))
}

/// Fetches the run's map from the compiler's queryable (a reply not
/// sealed by the compiler is counted and passed over), trying again until
/// `patience` has passed (the compiler may still be compiling).
pub async fn fetch_map(
    session: &zenoh::Session,
    keys: &Keys,
    guard: &mut Guard,
    patience: Duration,
) -> anyhow::Result<crate::GradientMap> {
    let start = Instant::now();
    let key = keys.map();
    loop {
        let take = |p: &[u8], seal: Option<&[u8]>| guard.admits(&key, p, seal, Identity::Compiler);
        if let Some(bytes) = trellis_wire::fetch(session, &key, take).await {
            return open_map_reply(&bytes).map_err(|e| anyhow!("map: {e}"));
        }
        if start.elapsed() > patience {
            return Err(anyhow!("no map on {} after {} s: is the compiler running?", keys.map(), patience.as_secs()));
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// The compiler process, from its parsed options to its exit status (the
/// `compiler` binary and `trellis compiler`).
pub fn main(a: &CompilerArgs) -> std::process::ExitCode {
    trellis_wire::run_process(1, serve(a), |_| std::process::ExitCode::SUCCESS)
}
