//! `trellis topics`: every message of a run, decoded, one line each.

use anyhow::anyhow;
use std::process::ExitCode;
use std::time::Duration;
use trellis_core::Action;
use trellis_wire::gossip::Round1Msg;
use trellis_wire::ViewMsg;
use trellis_wire::{decode, EventsMsg, IntentMsg, Keys, StateMsg, StepMsg, WaitingMsg};
use zenoh::sample::SampleKind;

/// `trellis topics`.
#[derive(clap::Args, Debug, Clone)]
pub struct TopicsCmd {
    /// The run to watch (default: the run the credential was written for;
    /// without one, every run, `trellis/**`, which only a router without
    /// access control lets a watcher see).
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
    let guard = a.auth.guard().map_err(|e| anyhow!(e))?;
    let run = run_to_watch(a.run.as_deref(), guard.credential().and_then(|c| c.run()))?;
    let pattern = match &run {
        Some(r) => format!("trellis/{}/**", Keys::new(r).map_err(|e| anyhow!("--run: {e}"))?.run()),
        None => "trellis/**".to_string(),
    };
    let login = trellis_wire::Login::of(&guard);
    let joining = a.connect.join(", ");
    let session = trellis_wire::open(&trellis_wire::Endpoints::Connect(a.connect.clone()), &login, JOINING)
        .await
        .map_err(|e| {
            // zenoh's message ends with where in zenoh it was raised.
            let e = e.to_string();
            let cause = e.split(" at /").next().unwrap_or(&e).trim();
            anyhow!("joining {joining}: {}: {cause}", why_not_joined(guard.credential().is_some()))
        })?;
    let z = |e: zenoh::Error| anyhow!("zenoh: {e}");
    let sub = session.declare_subscriber(&pattern).await.map_err(z)?;
    let live = session.liveliness().declare_subscriber(&pattern).history(true).await.map_err(z)?;
    eprintln!("listening on {pattern} (and its liveliness tokens); Ctrl-C to stop");
    let mut n = 0;
    let silence = tokio::time::sleep(SILENCE);
    tokio::pin!(silence);
    let mut heard = false;
    loop {
        let line = tokio::select! {
            s = sub.recv_async() => {
                let Ok(s) = s else { break };
                heard = true;
                let key = s.key_expr().as_str().to_string();
                if a.quiet_robots && key.contains("/robot/") {
                    continue;
                }
                let (payload, seal) = trellis_wire::opened(&s);
                format!("{key} {}{}", describe(&key, &payload), sealed_by(&guard, &key, &payload, seal.as_deref()))
            }
            s = live.recv_async() => {
                let Ok(s) = s else { break };
                heard = true;
                let what = if s.kind() == SampleKind::Put { "alive" } else { "GONE" };
                format!("{} liveliness {what}", s.key_expr())
            }
            _ = &mut silence, if !heard => {
                heard = true;
                eprintln!("{}", silent(run.as_deref(), &pattern, guard.credential().is_some()));
                continue;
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

/// How long `topics` tries to join the router before it says why it could not.
const JOINING: Duration = Duration::from_secs(5);

/// How long `topics` listens before it says that it hears nothing.
const SILENCE: Duration = Duration::from_secs(3);

/// The run to watch: `--run`, else the credential's. A `--run` that is not
/// the credential's is refused: the router grants the credential its own
/// run's keys only, so nothing of the other would ever be heard.
fn run_to_watch(flag: Option<&str>, credential: Option<&str>) -> anyhow::Result<Option<String>> {
    match (flag, credential) {
        (Some(f), Some(c)) if f != c => Err(anyhow!(
            "--run {f}: the credential was written for run {c}, and a router with the run's access control \
             lets it watch that run only (leave out --run, or pass the credential of run {f})"
        )),
        (Some(r), _) | (None, Some(r)) => Ok(Some(r.to_string())),
        (None, None) => Ok(None),
    }
}

/// Why a session could not join the router.
fn why_not_joined(with_credential: bool) -> &'static str {
    if with_credential {
        "nothing listens there, or the router refused the login (is the credential of this run's secret?)"
    } else {
        "nothing listens there, or the router admits only a run's processes (pass --credential FILE)"
    }
}

/// What `topics` says when nothing came for [`SILENCE`] after it subscribed.
fn silent(run: Option<&str>, pattern: &str, with_credential: bool) -> String {
    let secs = SILENCE.as_secs();
    match run {
        Some(r) => format!(
            "nothing heard on {pattern} for {secs} s: no process of run {r} is up (not even the server's liveliness \
             token trellis/{r}/server/alive); is the run named {r}? (`trellis run --run {r}`); still listening"
        ),
        None if with_credential => format!(
            "nothing heard on {pattern} for {secs} s: a router with a run's access control grants a watcher that \
             run's keys only; pass --run R, or a credential written for the run (`trellis credentials --run R`); \
             still listening"
        ),
        None => format!("nothing heard on {pattern} for {secs} s: no run is up on this router; still listening"),
    }
}

/// Who sealed a message, or why its seal fails (nothing without a credential).
fn sealed_by(guard: &trellis_wire::Guard, key: &str, payload: &[u8], seal: Option<&[u8]>) -> String {
    match guard.credential() {
        None => String::new(),
        Some(c) => match trellis_wire::seal::open(c, key, payload, seal) {
            Ok(who) => format!(" [sealed by {who}]"),
            // Tagged for its recipients alone (a view, a zone's round 1):
            // nothing wrong with it, but the watcher cannot check it.
            Err(trellis_wire::Reject::NotAddressed) => " [not for the watcher: sealed for its recipients]".into(),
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
        "waiting" => decode::<WaitingMsg>(bytes, "waiting note")
            .map(|w| format!("t={} robot={} waits for {:?}", w.t, w.robot, w.waits_for)),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_run_comes_from_the_credential_unless_told_and_must_agree_with_it() {
        assert_eq!(run_to_watch(None, Some("demo")).unwrap().as_deref(), Some("demo"));
        assert_eq!(run_to_watch(Some("demo"), Some("demo")).unwrap().as_deref(), Some("demo"));
        assert_eq!(run_to_watch(Some("x"), None).unwrap().as_deref(), Some("x"));
        assert_eq!(run_to_watch(None, None).unwrap(), None);
        let e = run_to_watch(Some("other"), Some("demo")).unwrap_err().to_string();
        assert!(e.contains("written for run demo"), "{e}");
    }

    #[test]
    fn silence_says_why_where_it_can_tell() {
        assert!(silent(Some("demo"), "trellis/demo/**", true).contains("no process of run demo is up"));
        assert!(silent(None, "trellis/**", true).contains("grants a watcher that run's keys only"));
        assert!(silent(None, "trellis/**", false).contains("no run is up"));
    }
}
