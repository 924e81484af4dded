//! `trellis credentials`: the credential files of a run, one per process,
//! the router's zenoh user dictionary and its access control, from the
//! run's secret; and the same files as the launcher writes them for the
//! processes it starts ([`RunCredentials`]). For a run across hosts, each
//! host gets only the files of its own processes.

use anyhow::{anyhow, Context};
use rand::RngCore;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use trellis_core::RobotId;
use trellis_wire::ScenarioArgs;
use trellis_wire::{Guard, Identity, NetArgs, RunSecret};

/// `trellis credentials`.
#[derive(clap::Args, Debug, Clone)]
pub struct CredentialsCmd {
    /// The scenario (its robots are the run's).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The run's secret: 64 hexadecimal digits. Made (readable by its owner
    /// only) when the file does not exist.
    #[arg(long, value_name = "FILE")]
    pub secret: PathBuf,
    /// Where to write the files (made readable by its owner only).
    #[arg(long, value_name = "DIR", default_value = "out/credentials")]
    pub out: PathBuf,
    /// The run's name (for the router's access control, whose rules name
    /// the run's keys).
    #[arg(long, value_name = "RUN", default_value = "default")]
    pub run: String,
}

/// Runs the subcommand.
pub fn run(a: &CredentialsCmd) -> anyhow::Result<ExitCode> {
    let scenario = a.scenario.load()?;
    let secret = if a.secret.exists() {
        RunSecret::load(&a.secret).map_err(|e| anyhow!(e))?
    } else {
        let s = new_secret();
        write_private(&a.secret, &(s.to_hex() + "\n"))?;
        println!("new secret: {}", a.secret.display());
        s
    };
    let keys = trellis_wire::Keys::new(&a.run).map_err(|e| anyhow!("--run: {e}"))?;
    let ids: Vec<RobotId> = scenario.robots.iter().map(|r| r.id).collect();
    write_all(&secret, &ids, &a.out, keys.run())?;
    let acl = trellis_wire::acl::access_control(&keys, &Identity::of_run(ids.iter().copied()));
    write_private(&a.out.join(ACL), &(acl + "\n"))?;
    println!(
        "credentials of {} processes in {} (server.toml, compiler.toml, watcher.toml, robot-<id>.toml), \
         and for a router of run {}: {USERS} and {ACL}",
        ids.len() + 3,
        a.out.display(),
        a.run,
    );
    Ok(ExitCode::SUCCESS)
}

/// The file of the router's zenoh user dictionary in a credentials folder.
pub const USERS: &str = "zenoh-users.txt";

/// The file of the router's access control of the run.
pub const ACL: &str = "zenoh-acl.json5";

/// A fresh secret from the operating system's generator.
pub fn new_secret() -> RunSecret {
    let mut b = [0u8; 32];
    rand::rngs::OsRng.fill_bytes(&mut b);
    RunSecret::from_bytes(b)
}

/// The credential file of `who` in `dir`.
pub fn file_of(dir: &Path, who: Identity) -> PathBuf {
    dir.join(format!("{}.toml", who.zenoh_user()))
}

/// Writes every process's credential for run `run` and the router's
/// dictionary to `dir`.
pub fn write_all(secret: &RunSecret, ids: &[RobotId], dir: &Path, run: &str) -> anyhow::Result<()> {
    make_private_dir(dir)?;
    for (w, text) in credential_files(secret, ids, run) {
        write_private(&file_of(dir, w), &text)?;
    }
    write_private(&dir.join(USERS), &secret.zenoh_users(ids.iter().copied()))
}

/// Every process's credential file for run `run` of the robots `ids`, as text.
fn credential_files(secret: &RunSecret, ids: &[RobotId], run: &str) -> std::collections::BTreeMap<Identity, String> {
    let publics = secret.publics(ids.iter().copied());
    Identity::of_run(ids.iter().copied())
        .into_iter()
        .map(|w| (w, secret.credential(w, publics.clone()).for_run(run).to_toml()))
        .collect()
}

fn make_private_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700))
            .with_context(|| dir.display().to_string())?;
    }
    Ok(())
}

/// Writes `text` to `path`, readable and writable by its owner only (from
/// its creation, so that no one else can open it in between).
fn write_private(path: &Path, text: &str) -> anyhow::Result<()> {
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create(true).truncate(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(0o600);
    }
    let mut f = o.open(path).with_context(|| path.display().to_string())?;
    f.write_all(text.as_bytes()).with_context(|| path.display().to_string())
}

/// The descriptor on which a child of the launcher reads its credential.
pub const CREDENTIAL_FD: i32 = 3;

/// The descriptor on which the server reads the router's user dictionary.
pub const USERS_FD: i32 = 4;

/// What a child reads from inherited descriptors: (descriptor, text).
pub type Inputs = Vec<(i32, String)>;

/// The credentials of a run's processes, kept in the launcher's memory and
/// handed to each child over a pipe on an inherited descriptor (the child
/// reads `/dev/fd/N` as its file): no secret is ever on the disk, so none
/// outlives the run, however the launcher ends (a SIGKILL included).
pub struct RunCredentials {
    secrets: Option<Secrets>,
}

struct Secrets {
    /// Each process's credential file, as text.
    files: std::collections::BTreeMap<Identity, String>,
    /// The router's user dictionary, as text.
    users: String,
}

impl RunCredentials {
    /// Makes them for run `run`, from `secret` or a fresh one (none when
    /// `insecure`).
    pub fn make(insecure: bool, secret: Option<&Path>, ids: &[RobotId], run: &str) -> anyhow::Result<Self> {
        if insecure {
            return Ok(RunCredentials { secrets: None });
        }
        let secret = match secret {
            Some(p) => RunSecret::load(p).map_err(|e| anyhow!("--secret {e}"))?,
            None => new_secret(),
        };
        let files = credential_files(&secret, ids, run);
        Ok(RunCredentials { secrets: Some(Secrets { files, users: secret.zenoh_users(ids.iter().copied()) }) })
    }

    /// The options that give a process its credential (the one
    /// [`RunCredentials::inputs`] hands it).
    pub fn args(&self) -> Vec<String> {
        match &self.secrets {
            Some(_) => vec!["--credential".into(), format!("/dev/fd/{CREDENTIAL_FD}")],
            None => vec!["--insecure".into()],
        }
    }

    /// The router's user dictionary, when the server is the router.
    pub fn users_args(&self, host: &NetArgs) -> Vec<String> {
        match &self.secrets {
            Some(_) if host.connect.is_empty() => vec!["--zenoh-users".into(), format!("/dev/fd/{USERS_FD}")],
            _ => vec![],
        }
    }

    /// What process `who` reads from its descriptors (with the router's
    /// dictionary when `users`): what [`RunCredentials::args`] and
    /// [`RunCredentials::users_args`] point it to.
    pub fn inputs(&self, who: Identity, users: bool) -> Inputs {
        let Some(s) = &self.secrets else { return Vec::new() };
        let mut v: Inputs = s.files.get(&who).map(|f| (CREDENTIAL_FD, f.clone())).into_iter().collect();
        if users {
            v.push((USERS_FD, s.users.clone()));
        }
        v
    }

    /// The launcher's own guard: a watcher that checks the server's seal.
    pub fn watcher(&self) -> anyhow::Result<Guard> {
        match self.secrets.as_ref().and_then(|s| s.files.get(&Identity::Watcher)) {
            Some(text) => {
                let c =
                    trellis_wire::Credential::from_toml(text).map_err(|e| anyhow!("the watcher's credential: {e}"))?;
                Ok(Guard::new(c))
            }
            None => Ok(Guard::insecure()),
        }
    }
}
