//! `trellis topics`: every message of a run, decoded, one line each.

use anyhow::anyhow;
use std::process::ExitCode;
use std::time::Duration;
use trellis_core::Action;
use trellis_wire::gossip::Round1Msg;
use trellis_wire::ViewMsg;
use trellis_wire::{decode, EventsMsg, IntentMsg, Keys, StateMsg, StepMsg};
use zenoh::sample::SampleKind;

/// `trellis topics`.
#[derive(clap::Args, Debug, Clone)]
pub struct TopicsCmd {
    /// Only this run (default: every run, `trellis/**`).
    #[arg(long)]
    pub run: Option<String>,
    /// The router to join (the lattice-server's --listen endpoint, or a zenohd).
    #[arg(long, value_name = "ENDPOINT", default_value = trellis_wire::args::DEFAULT_ENDPOINT)]
    pub connect: Vec<String>,
    /// Leave out views and intents (the per-robot traffic).
    #[arg(long)]
    pub quiet_robots: bool,
    /// Stop after this many lines.
    #[arg(long, value_name = "N")]
    pub count: Option<u64>,
    /// A credential of the run (a watcher's: `trellis credentials` writes
    /// watcher.toml): it lets this process in, and each line then says who
    /// sealed the message, or why its seal fails.
    #[command(flatten)]
    pub auth: trellis_wire::AuthArgs,
}

/// Runs the subcommand.
pub fn run(a: &TopicsCmd) -> anyhow::Result<ExitCode> {
    trellis_wire::runtime(1)?.block_on(watch(a))
}

async fn watch(a: &TopicsCmd) -> anyhow::Result<ExitCode> {
    let mut shutdown = trellis_wire::Shutdown::listen()?;
    let pattern = match &a.run {
        Some(r) => format!("trellis/{}/**", Keys::new(r).map_err(|e| anyhow!("--run: {e}"))?.run()),
        None => "trellis/**".to_string(),
    };
    let guard = a.auth.guard().map_err(|e| anyhow!(e))?;
    let login = trellis_wire::Login::of(&guard);
    let session =
        trellis_wire::open(&trellis_wire::Endpoints::Connect(a.connect.clone()), &login, Duration::from_secs(10))
            .await
            .map_err(|e| anyhow!("joining {}: {e}", a.connect.join(", ")))?;
    let z = |e: zenoh::Error| anyhow!("zenoh: {e}");
    let sub = session.declare_subscriber(&pattern).await.map_err(z)?;
    let live = session.liveliness().declare_subscriber(&pattern).history(true).await.map_err(z)?;
    eprintln!("listening on {pattern} (and its liveliness tokens); Ctrl-C to stop");
    let mut n = 0;
    loop {
        let line = tokio::select! {
            s = sub.recv_async() => {
                let Ok(s) = s else { break };
                let key = s.key_expr().as_str().to_string();
                if a.quiet_robots && key.contains("/robot/") {
                    continue;
                }
                let (payload, seal) = trellis_wire::opened(&s);
                format!("{key} {}{}", describe(&key, &payload), sealed_by(&guard, &key, &payload, seal.as_deref()))
            }
            s = live.recv_async() => {
                let Ok(s) = s else { break };
                let what = if s.kind() == SampleKind::Put { "alive" } else { "GONE" };
                format!("{} liveliness {what}", s.key_expr())
            }
            _ = shutdown.recv() => break,
        };
        println!("{line}");
        n += 1;
        if a.count.is_some_and(|c| n >= c) {
            break;
        }
    }
    let _ = session.close().await;
    Ok(ExitCode::SUCCESS)
}

/// Who sealed a message, or why its seal fails (nothing without a credential).
fn sealed_by(guard: &trellis_wire::Guard, key: &str, payload: &[u8], seal: Option<&[u8]>) -> String {
    match guard.credential() {
        None => String::new(),
        Some(c) => match trellis_wire::seal::open(c, key, payload, seal) {
            Ok(who) => format!(" [sealed by {who}]"),
            Err(r) => format!(" [REJECTED: {}]", r.name()),
        },
    }
}

/// One message, decoded by the last chunk of its key.
pub fn describe(key: &str, bytes: &[u8]) -> String {
    let last = key.rsplit('/').next().unwrap_or("");
    let r = match last {
        "step" => decode::<StepMsg>(bytes, "step").map(|m| match m {
            StepMsg::Begin { t, deadline_ms, scenario_hash } => {
                format!("begin t={t} deadline={deadline_ms}ms scenario={scenario_hash:016x}")
            }
            StepMsg::End(e) => format!(
                "end t={} complete={} makespan={} distance={}{}",
                e.t,
                e.summary.complete,
                e.summary.makespan,
                e.summary.distance,
                e.stopped.map(|s| format!(" ({s})")).unwrap_or_default()
            ),
            StepMsg::Cleared { t, robots } => format!("cleared t={t} robots={robots:?}"),
            StepMsg::Failed { robots } => format!("failed while away (robot, step)={robots:?}"),
        }),
        "view" => decode::<ViewMsg>(bytes, "view").map(|m| {
            let v = &m.view;
            format!(
                "t={} me={} at {:?} {}{} cells={} robots={:?} hears={:?}{}",
                v.t,
                v.me.id,
                v.me.pose.foot,
                v.me.pose.normal,
                if v.me.carrying { " carrying" } else { "" },
                v.cells.len(),
                v.robots.iter().map(|r| r.id).collect::<Vec<_>>(),
                m.hears,
                if m.oracle.is_some() { " oracle" } else { "" }
            )
        }),
        "intent" => decode::<Round1Msg>(bytes, "round-1 intent").map(|i| {
            format!(
                "t={} round=1 robot={} {} news: {} done, {} failed",
                i.t,
                i.robot,
                i.action,
                i.news.done.len(),
                i.news.failed.len()
            )
        }),
        "final" => decode::<IntentMsg>(bytes, "intent")
            .map(|i| format!("t={} round={} robot={} {}", i.t, i.round, i.robot, i.action)),
        "events" => decode::<EventsMsg>(bytes, "events").map(|e| {
            let rej: Vec<String> =
                e.rejected.iter().map(|(r, a, rule): &(u32, Action, u8)| format!("{r}:{a}(rule {rule})")).collect();
            format!(
                "{}{}{}{}",
                e.record,
                if rej.is_empty() { String::new() } else { format!(" rejected {}", rej.join(" ")) },
                if e.lost.is_empty() { String::new() } else { format!(" lost {:?}", e.lost) },
                if e.missing.is_empty() { String::new() } else { format!(" missing {:?}", e.missing) },
            )
        }),
        "state" => decode::<StateMsg>(bytes, "state")
            .map(|s| format!("t={} voxels={} robots={} complete={}", s.t, s.cells.len(), s.robots.len(), s.complete)),
        "map" => trellis_compiler::GradientMap::from_bytes(bytes)
            .map(|m| format!("map of {} ({:?}), hash {:016x}", m.name, m.ordering, m.scenario_hash))
            .map_err(|e| trellis_wire::WireError { what: "map", detail: e.to_string() }),
        _ => return format!("{} bytes", bytes.len()),
    };
    r.unwrap_or_else(|e| e.to_string())
}
