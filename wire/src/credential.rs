//! Who may speak in a run: per process an Ed25519 signing key, an X25519
//! agreement key and a zenoh password, all derived from the run's secret,
//! and the public keys every process checks against.
//!
//! A run's secret (32 random bytes, made by the launcher or read from a
//! file) derives the keys of each [`Identity`]: the lattice-server, the
//! compiler, the watcher and each robot. The launcher hands each process
//! only its own keys, with the public keys of all ([`Publics`]), in a
//! credential file; so a robot's process can speak as that robot and no
//! other, and checks what others say without being able to say it for
//! them. How messages are sealed with these keys is [`crate::seal`]'s.
//!
//! The derivation is SHA-512 over a domain tag, the secret and the
//! identity: deterministic, so that the hosts of a run across machines get
//! the same keys from the same secret file (`trellis credentials`).

use curve25519_dalek::montgomery::MontgomeryPoint;
use ed25519_dalek::{Signer, SigningKey, VerifyingKey};
use hmac::{Hmac, Mac};
use sha2::{Digest, Sha256, Sha512};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;
use trellis_core::RobotId;

/// Who signs a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Identity {
    /// The lattice-server: steps, views, events, the state.
    Server,
    /// The compiler: the map.
    Compiler,
    /// One robot's agent: its intents.
    Robot(RobotId),
    /// The launcher or a watcher (`trellis topics`): it only listens, and
    /// no message is taken from it.
    Watcher,
}

impl Identity {
    /// The fixed-size form inside a seal: a tag byte and the robot id.
    pub(crate) fn to_bytes(self) -> [u8; 5] {
        let (tag, id) = match self {
            Identity::Server => (0, 0),
            Identity::Compiler => (1, 0),
            Identity::Robot(id) => (2, id),
            Identity::Watcher => (3, 0),
        };
        let mut b = [tag, 0, 0, 0, 0];
        b[1..].copy_from_slice(&id.to_le_bytes());
        b
    }

    pub(crate) fn from_bytes(b: [u8; 5]) -> Option<Identity> {
        let id = u32::from_le_bytes([b[1], b[2], b[3], b[4]]);
        match (b[0], id) {
            (0, 0) => Some(Identity::Server),
            (1, 0) => Some(Identity::Compiler),
            (2, id) => Some(Identity::Robot(id)),
            (3, 0) => Some(Identity::Watcher),
            _ => None,
        }
    }
}

impl Identity {
    /// The processes of a run of `robots`.
    pub fn of_run(robots: impl IntoIterator<Item = RobotId>) -> Vec<Identity> {
        let mut who = vec![Identity::Server, Identity::Compiler, Identity::Watcher];
        who.extend(robots.into_iter().map(Identity::Robot));
        who
    }

    /// Its user name for zenoh's authentication: `server`, `compiler`,
    /// `robot-<id>`.
    pub fn zenoh_user(self) -> String {
        self.to_string().replace('/', "-")
    }
}

impl std::fmt::Display for Identity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Identity::Server => write!(f, "server"),
            Identity::Compiler => write!(f, "compiler"),
            Identity::Robot(id) => write!(f, "robot/{id}"),
            Identity::Watcher => write!(f, "watcher"),
        }
    }
}

impl std::str::FromStr for Identity {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "server" => Ok(Identity::Server),
            "compiler" => Ok(Identity::Compiler),
            "watcher" => Ok(Identity::Watcher),
            _ => s
                .strip_prefix("robot/")
                .and_then(|id| id.parse().ok())
                .map(Identity::Robot)
                .ok_or_else(|| format!("identity `{s}`: server, compiler, watcher or robot/<id>")),
        }
    }
}

/// A run's secret: what every key of the run is derived from.
#[derive(Clone, PartialEq, Eq)]
pub struct RunSecret([u8; 32]);

impl std::fmt::Debug for RunSecret {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RunSecret(..)")
    }
}

impl RunSecret {
    /// A secret from 32 bytes (the launcher's come from the OS's generator).
    pub fn from_bytes(b: [u8; 32]) -> Self {
        RunSecret(b)
    }

    /// The secret in a file: 64 hexadecimal digits, surrounding white space
    /// ignored.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let bytes = hex32(text.trim()).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(RunSecret(bytes))
    }

    /// The secret as it is stored in a file.
    pub fn to_hex(&self) -> String {
        hex::encode(self.0)
    }

    /// 32 bytes of `who`'s, for the purpose `tag`.
    fn derive(&self, tag: &[u8], who: Identity) -> [u8; 32] {
        let mut h = Sha512::new();
        h.update(tag);
        h.update(self.0);
        h.update(who.to_bytes());
        let mut out = [0u8; 32];
        out.copy_from_slice(&h.finalize()[..32]);
        out
    }

    /// The signing key of `who` in this run.
    pub fn key_of(&self, who: Identity) -> SigningKey {
        SigningKey::from_bytes(&self.derive(b"trellis-credential-v1\0", who))
    }

    /// The X25519 secret of `who` in this run, from which it agrees a pair
    /// key with each process it talks to alone (see [`Credential::pair_key`]).
    fn agreement_of(&self, who: Identity) -> [u8; 32] {
        self.derive(b"trellis-agreement-v1\0", who)
    }

    /// The password of `who` as a zenoh user of this run (see
    /// [`Identity::zenoh_user`]): what lets its process connect at all.
    pub fn zenoh_password(&self, who: Identity) -> String {
        hex::encode(&self.derive(b"trellis-zenoh-password-v1\0", who)[..16])
    }

    /// The router's user dictionary (zenoh's `usrpwd` `dictionary_file`
    /// form: one `user:password` line per process).
    pub fn zenoh_users(&self, robots: impl IntoIterator<Item = RobotId>) -> String {
        let who = Identity::of_run(robots);
        who.iter().map(|&w| format!("{}:{}\n", w.zenoh_user(), self.zenoh_password(w))).collect()
    }

    /// The public keys of the server, the compiler, the watcher and `robots`.
    pub fn publics(&self, robots: impl IntoIterator<Item = RobotId>) -> Publics {
        let public = |who| Public {
            sign: self.key_of(who).verifying_key(),
            agree: MontgomeryPoint::mul_base_clamped(self.agreement_of(who)).to_bytes(),
        };
        Publics { keys: Identity::of_run(robots).into_iter().map(|w| (w, public(w))).collect() }
    }

    /// The credential of `who`, with `publics`.
    pub fn credential(&self, who: Identity, publics: Publics) -> Credential {
        Credential {
            who,
            key: self.key_of(who),
            agree: self.agreement_of(who),
            zenoh_password: self.zenoh_password(who),
            publics,
            run: None,
            pairs: Mutex::default(),
        }
    }
}

fn hex32(s: &str) -> Result<[u8; 32], String> {
    let v = hex::decode(s).map_err(|e| format!("not hexadecimal: {e}"))?;
    v.try_into().map_err(|v: Vec<u8>| format!("{} bytes, not 32", v.len()))
}

/// One process's public keys: to check its signatures, and to agree a pair
/// key with it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Public {
    sign: VerifyingKey,
    agree: [u8; 32],
}

/// The public keys of a run's processes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Publics {
    keys: BTreeMap<Identity, Public>,
}

impl Publics {
    /// The signature key of `who`, if it is one of the run's processes.
    pub fn of(&self, who: Identity) -> Option<&VerifyingKey> {
        self.keys.get(&who).map(|p| &p.sign)
    }

    /// Whether robot `id` is one of the run's.
    pub fn has_robot(&self, id: RobotId) -> bool {
        self.keys.contains_key(&Identity::Robot(id))
    }

    /// Every process of the run.
    pub fn identities(&self) -> impl Iterator<Item = Identity> + '_ {
        self.keys.keys().copied()
    }
}

/// One process's credential: who it is, its signing and agreement keys,
/// everyone's public keys, and the pair keys agreed so far.
#[derive(Debug)]
pub struct Credential {
    who: Identity,
    key: SigningKey,
    agree: [u8; 32],
    zenoh_password: String,
    publics: Publics,
    /// The run it was written for, when the file names one: its keys are
    /// the secret's in any run, but the router's access control names the
    /// run's keys, so a watcher must listen to that run's.
    run: Option<String>,
    /// Pair keys by peer: one X25519 agreement per peer, the first time,
    /// and the HMAC keyed with it (keying hashes two blocks, which a clone
    /// of the keyed state saves on every tag).
    pairs: Mutex<BTreeMap<Identity, Pair>>,
}

/// A pair key and the HMAC keyed with it.
type Pair = ([u8; 32], Hmac<Sha256>);

impl Credential {
    /// Who this credential speaks for.
    pub fn who(&self) -> Identity {
        self.who
    }

    /// The run's public keys.
    pub fn publics(&self) -> &Publics {
        &self.publics
    }

    /// The run it was written for, if its file names one.
    pub fn run(&self) -> Option<&str> {
        self.run.as_deref()
    }

    /// The same credential, written for run `run`.
    pub fn for_run(self, run: &str) -> Self {
        Credential { run: Some(run.to_string()), ..self }
    }

    /// The user and password its process connects to the run's router with.
    pub fn zenoh_login(&self) -> (String, String) {
        (self.who.zenoh_user(), self.zenoh_password.clone())
    }

    /// Signs `m`.
    pub(crate) fn sign(&self, m: &[u8]) -> [u8; 64] {
        self.key.sign(m).to_bytes()
    }

    /// The key this process shares with `peer` alone: X25519 between its
    /// agreement key and the peer's public one, hashed with both
    /// identities. `None` when `peer` is not one of the run's.
    pub fn pair_key(&self, peer: Identity) -> Option<[u8; 32]> {
        self.pair(peer).map(|p| p.0)
    }

    /// The HMAC-SHA256 keyed with [`Credential::pair_key`], ready to take
    /// a message.
    pub(crate) fn pair_mac(&self, peer: Identity) -> Option<Hmac<Sha256>> {
        self.pair(peer).map(|p| p.1)
    }

    /// The pair key with `peer` and its keyed HMAC, agreed the first time.
    fn pair(&self, peer: Identity) -> Option<Pair> {
        let mut pairs = self.pairs.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = pairs.get(&peer) {
            return Some(p.clone());
        }
        let theirs = MontgomeryPoint(self.publics.keys.get(&peer)?.agree);
        let shared = theirs.mul_clamped(self.agree).to_bytes();
        let (a, b) = if self.who <= peer { (self.who, peer) } else { (peer, self.who) };
        let mut h = Sha512::new();
        h.update(b"trellis-pair-v1\0");
        h.update(shared);
        h.update(a.to_bytes());
        h.update(b.to_bytes());
        let mut k = [0u8; 32];
        k.copy_from_slice(&h.finalize()[..32]);
        let mac = <Hmac<Sha256> as Mac>::new_from_slice(&k).expect("HMAC takes any key length");
        pairs.insert(peer, (k, mac.clone()));
        Some((k, mac))
    }

    /// Agrees the pair keys with every process of the run now (an X25519
    /// multiplication each, tens of microseconds): done before the run
    /// starts, so that no step pays for the first message to a new
    /// neighbour.
    pub fn agree_all(&self) {
        let peers: Vec<Identity> = self.publics.identities().filter(|&w| w != self.who).collect();
        for w in peers {
            self.pair_key(w);
        }
    }

    /// The credential file's text (TOML). It holds the secret keys: the
    /// launcher writes it readable by its owner only.
    pub fn to_toml(&self) -> String {
        let mut t = String::new();
        t.push_str("# A Trellis credential: the secret keys of one process of one run, and\n");
        t.push_str("# the public keys of all of them. Keep it secret.\n");
        t.push_str(&format!("identity = \"{}\"\n", self.who));
        if let Some(run) = &self.run {
            t.push_str(&format!("run = {run:?}\n"));
        }
        t.push_str(&format!("key = \"{}\"\n", hex::encode(self.key.to_bytes())));
        t.push_str(&format!("agreement = \"{}\"\n", hex::encode(self.agree)));
        t.push_str(&format!("zenoh_password = \"{}\"\n", self.zenoh_password));
        t.push_str("\n# Per process: its signature key and its agreement key.\n[publics]\n");
        for (who, p) in &self.publics.keys {
            t.push_str(&format!("\"{who}\" = \"{} {}\"\n", hex::encode(p.sign.as_bytes()), hex::encode(p.agree)));
        }
        t
    }

    /// Reads a credential file; the error names the file and the field.
    pub fn load(path: &Path) -> Result<Self, String> {
        let name = path.display();
        let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
        Self::from_toml(&text).map_err(|e| format!("{name}: {e}"))
    }

    /// Reads a credential from its file's text; the error names the field.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            identity: String,
            #[serde(default)]
            run: Option<String>,
            key: String,
            agreement: String,
            zenoh_password: String,
            publics: BTreeMap<String, String>,
        }
        let f: File = toml::from_str(text).map_err(|e| e.message().to_string())?;
        let mut keys = BTreeMap::new();
        for (who, v) in &f.publics {
            let field = format!("publics.\"{who}\"");
            let id: Identity = who.parse().map_err(|e| format!("{field}: {e}"))?;
            keys.insert(id, public_of(v).map_err(|e| format!("{field}: {e}"))?);
        }
        let publics = Publics { keys };
        let who: Identity = f.identity.parse().map_err(|e| format!("identity: {e}"))?;
        let key = SigningKey::from_bytes(&hex32(&f.key).map_err(|e| format!("key: {e}"))?);
        let agree = hex32(&f.agreement).map_err(|e| format!("agreement: {e}"))?;
        let mine = publics.keys.get(&who).ok_or_else(|| format!("publics: no keys of {who}"))?;
        if mine.sign != key.verifying_key() {
            return Err(format!("key: not the key of {who} in this file's public keys"));
        }
        if mine.agree != MontgomeryPoint::mul_base_clamped(agree).to_bytes() {
            return Err(format!("agreement: not the key of {who} in this file's public keys"));
        }
        if f.zenoh_password.is_empty() || f.zenoh_password.contains([':', '\n']) {
            return Err("zenoh_password: empty, or with `:` or a line break".into());
        }
        if let Some(run) = &f.run {
            crate::Keys::new(run).map_err(|e| format!("run: {e}"))?;
        }
        let run = f.run;
        Ok(Credential { who, key, agree, zenoh_password: f.zenoh_password, publics, run, pairs: Mutex::default() })
    }
}

/// A process's public keys from their file form: two hexadecimal keys.
fn public_of(v: &str) -> Result<Public, String> {
    let (s, a) = v.split_once(' ').ok_or("expected two keys, a space between")?;
    let s = hex32(s).map_err(|e| format!("signature key: {e}"))?;
    let sign = VerifyingKey::from_bytes(&s).map_err(|e| format!("signature key: not a public key: {e}"))?;
    let agree = hex32(a).map_err(|e| format!("agreement key: {e}"))?;
    Ok(Public { sign, agree })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn secret(b: u8) -> RunSecret {
        RunSecret::from_bytes([b; 32])
    }

    #[test]
    fn a_credential_file_round_trips_and_is_checked() {
        let s = secret(3);
        let c = s.credential(Identity::Robot(2), s.publics([0, 2, 5]));
        let back = Credential::from_toml(&c.to_toml()).unwrap();
        assert_eq!(back.who(), Identity::Robot(2));
        assert_eq!(back.publics(), c.publics());
        assert_eq!(back.sign(b"m"), c.sign(b"m"));
        assert_eq!(back.zenoh_login(), c.zenoh_login());
        assert_eq!(back.run(), None);
        let demo = Credential::from_toml(&c.for_run("demo").to_toml()).unwrap();
        assert_eq!(demo.run(), Some("demo"));
        let c = s.credential(Identity::Robot(2), s.publics([0, 2, 5]));
        let bad_run = c.to_toml().replace("identity = ", "run = \"a/b\"\nidentity = ");
        assert!(Credential::from_toml(&bad_run).unwrap_err().starts_with("run:"), "{bad_run}");
        // A key that is not the identity's in the file's public keys.
        let wrong = c.to_toml().replace("identity = \"robot/2\"", "identity = \"robot/5\"");
        assert!(Credential::from_toml(&wrong).unwrap_err().starts_with("key:"), "{wrong}");
        let bad = c.to_toml().replace("\"server\" = \"", "\"server\" = \"zz");
        assert!(Credential::from_toml(&bad).unwrap_err().starts_with("publics.\"server\": signature key"));
        assert!(Credential::from_toml("identity = 3").is_err());
    }

    #[test]
    fn a_pair_key_is_the_two_processes_alone() {
        let s = secret(4);
        let p = s.publics([0, 1, 2]);
        let c = |w| s.credential(w, p.clone());
        let (server, r0, r1) = (c(Identity::Server), c(Identity::Robot(0)), c(Identity::Robot(1)));
        assert_eq!(server.pair_key(Identity::Robot(0)), r0.pair_key(Identity::Server));
        assert_eq!(r0.pair_key(Identity::Robot(1)), r1.pair_key(Identity::Robot(0)));
        assert_ne!(server.pair_key(Identity::Robot(0)), server.pair_key(Identity::Robot(1)));
        assert_ne!(r0.pair_key(Identity::Server), r1.pair_key(Identity::Server));
        assert_eq!(r0.pair_key(Identity::Robot(7)), None);
        // Another run's secret gives other keys.
        let other = secret(5).credential(Identity::Server, secret(5).publics([0]));
        assert_ne!(other.pair_key(Identity::Robot(0)), server.pair_key(Identity::Robot(0)));
    }

    #[test]
    fn identities_parse_and_print() {
        for who in [Identity::Server, Identity::Compiler, Identity::Watcher, Identity::Robot(17)] {
            assert_eq!(who.to_string().parse::<Identity>(), Ok(who));
            assert_eq!(Identity::from_bytes(who.to_bytes()), Some(who));
        }
        assert!("robot/x".parse::<Identity>().is_err());
        assert_eq!(Identity::from_bytes([0, 1, 0, 0, 0]), None);
    }
}
