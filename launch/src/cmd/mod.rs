//! One module a subcommand.

pub mod bench;
pub mod credentials;
pub mod experiments;
pub mod plan;
pub mod process;
pub mod run;
pub mod scenario;
pub mod simulate;
pub mod topics;
pub mod validate;
pub mod view;

use trellis_core::Scenario;
use trellis_wire::ScenarioArgs;

/// The `--kill ID@STEP` list as (robot, step) pairs, each robot one of `s`'s.
pub fn kills(s: &Scenario, kill: &[run::KillAt]) -> anyhow::Result<Vec<(u32, u64)>> {
    kill.iter()
        .map(|k| match s.robots.iter().any(|r| r.id == k.robot) {
            true => Ok((k.robot, k.step)),
            false => anyhow::bail!("--kill {}@{}: the scenario has no robot {}", k.robot, k.step, k.robot),
        })
        .collect()
}

/// Loads the scenario of `a`, applying `--robots` and `--placement-seed`.
pub fn load_scenario(a: &ScenarioArgs) -> anyhow::Result<Scenario> {
    Ok(a.load()?)
}

/// Where a command writes its trace: `given`, or `out/<scenario>.<kind>.jsonl`
/// (the scenario's name kept to letters, digits, `.`, `-` and `_`), so that
/// runs of different scenarios do not overwrite each other. A trace that
/// is there already is replaced, and the command says so.
pub fn trace_path(given: Option<&std::path::Path>, s: &Scenario, kind: &str) -> std::path::PathBuf {
    let p = given.map(std::path::Path::to_path_buf).unwrap_or_else(|| {
        let name: String =
            s.name.chars().map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' }).collect();
        std::path::Path::new("out").join(format!("{name}.{kind}.jsonl"))
    });
    if p.exists() {
        eprintln!("replacing {}", p.display());
    }
    p
}

/// `s` with every control character (ESC, a line break, ...) written as
/// a `\u{..}` escape, so that text from an untrusted file cannot move the
/// cursor, recolour or retitle the terminal it is printed on, nor split a
/// one-line error.
pub fn printable(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { c.escape_unicode().to_string() } else { c.to_string() }).collect()
}

/// `n` and the word, plural unless `n` is 1 (`1 robot`, `2 robots`).
pub fn count(n: impl Into<u64>, word: &str) -> String {
    counted(n, word, &format!("{word}s"))
}

/// `n` and `one` or `many` (`1 search`, `2 searches`).
pub fn counted(n: impl Into<u64>, one: &str, many: &str) -> String {
    match n.into() {
        1 => format!("1 {one}"),
        n => format!("{n} {many}"),
    }
}

/// A spinner on stderr when it is a terminal and `quiet` is off.
pub fn spinner(quiet: bool) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let pb = indicatif::ProgressBar::new_spinner();
    pb.set_style(indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}").expect("valid template"));
    Some(pb)
}

/// Resident memory of a process, from /proc (0 where there is none).
pub(crate) fn rss_kib(pid: u32) -> u64 {
    status_kib(&pid.to_string(), "VmRSS:")
}

/// A process's own share of memory, in KiB: its proportional set size,
/// which splits each page it shares among the processes that map it (the
/// code of the `trellis` binary, which every agent maps, counts once over
/// all of them). From /proc's `smaps_rollup`; 0 where there is none.
pub(crate) fn pss_kib(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/smaps_rollup"))
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("Pss:")).and_then(|l| l.split_whitespace().nth(1)?.parse().ok()))
        .unwrap_or(0)
}

/// The CPU time (user and system, in milliseconds) and the context
/// switches (voluntary and not) of a process so far, from /proc (zeros
/// where there is none): `who` a pid or `self`.
pub(crate) fn usage_of(who: &str) -> (f64, u64) {
    let stat = std::fs::read_to_string(format!("/proc/{who}/stat")).unwrap_or_default();
    // pid (comm) state ...: comm may hold spaces, so count after ')'.
    let fields: Vec<&str> = stat.rsplit_once(')').map_or(vec![], |x| x.1.split_whitespace().collect());
    let ticks = |k: usize| fields.get(k).and_then(|v| v.parse::<u64>().ok()).unwrap_or(0);
    // SAFETY: sysconf reads a constant of the system.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as f64;
    // utime and stime are the 14th and 15th fields, the 12th and 13th after comm.
    let cpu_ms = (ticks(11) + ticks(12)) as f64 * 1e3 / hz;
    let switches = status_kib(who, "voluntary_ctxt_switches:") + status_kib(who, "nonvoluntary_ctxt_switches:");
    (cpu_ms, switches)
}

/// Field `key` (in KiB) of `/proc/<who>/status`, `who` a pid or `self`
/// (0 where there is none).
pub(crate) fn status_kib(who: &str, key: &str) -> u64 {
    std::fs::read_to_string(format!("/proc/{who}/status"))
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with(key)).and_then(|l| l.split_whitespace().nth(1)?.parse().ok()))
        .unwrap_or(0)
}

/// The robots whose word others found false, and the suspects among them.
pub fn suspicion_line(s: &trellis_simulator::Suspicion) -> String {
    let each: Vec<String> = s
        .contradicted
        .iter()
        .map(|(o, n)| format!("robot {o}: {n} (suspected by {})", s.suspected_by.get(o).copied().unwrap_or(0)))
        .collect();
    let suspects: Vec<String> = s.suspects().iter().map(|o| o.to_string()).collect();
    format!(
        "facts found false or digests refused, per sender: {}; suspects (caught by two robots or more): {}",
        each.join(", "),
        if suspects.is_empty() { "none".into() } else { suspects.join(", ") }
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn control_characters_are_escaped_and_the_rest_kept() {
        assert_eq!(super::printable("a\u{1b}]0;title\u{7}b\nc é"), "a\\u{1b}]0;title\\u{7}b\\u{a}c é");
        assert_eq!(super::count(1u64, "robot"), "1 robot");
        assert_eq!(super::count(2u64, "robot"), "2 robots");
        assert_eq!(super::counted(1u64, "search", "searches"), "1 search");
    }
}
