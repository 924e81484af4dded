//! A process's gate on the network: it seals what the process sends and
//! checks what it receives, counting what it turns away.
//!
//! Plain data over bytes: the process hands it a message's key, payload and
//! attachment. In an insecure run (`--insecure`, a measurement baseline)
//! it seals nothing and takes every message.

use crate::credential::{Credential, Identity};
use crate::seal::{entitled, open, paired, signed, Reject, Rejections};
use trellis_core::RobotId;

/// One process's seal and checks.
#[derive(Debug, Default)]
pub struct Guard {
    credential: Option<Credential>,
    /// What it turned away, by kind.
    pub rejected: Rejections,
}

impl Guard {
    /// A guard that seals with `credential` and checks against its public keys.
    pub fn new(credential: Credential) -> Self {
        credential.agree_all();
        Guard { credential: Some(credential), rejected: Rejections::default() }
    }

    /// A guard that seals nothing and takes everything.
    pub fn insecure() -> Self {
        Guard::default()
    }

    /// The credential, in a secure run.
    pub fn credential(&self) -> Option<&Credential> {
        self.credential.as_ref()
    }

    /// The attachment for `payload` on `key` that every process can check
    /// (a signed seal), or none in an insecure run.
    pub fn seal(&self, key: &str, payload: &[u8]) -> Option<Vec<u8>> {
        self.credential.as_ref().map(|c| signed(c, key, payload))
    }

    /// The attachment for `payload` on `key` that the processes `to` can
    /// check (a paired seal), or none in an insecure run.
    pub fn seal_for(&self, to: &[Identity], key: &str, payload: &[u8]) -> Option<Vec<u8>> {
        self.credential.as_ref().map(|c| paired(c, to, key, payload))
    }

    /// Whether `payload` on `key` is sealed by `expected`, nothing counted.
    pub fn check(&self, key: &str, payload: &[u8], seal: Option<&[u8]>, expected: Identity) -> Result<(), Reject> {
        let Some(c) = &self.credential else { return Ok(()) };
        open(c, key, payload, seal).and_then(|who| entitled(who, expected))
    }

    /// Whether `payload` on `key` is sealed by `expected`; a rejection is
    /// counted.
    pub fn admits(&mut self, key: &str, payload: &[u8], seal: Option<&[u8]>, expected: Identity) -> bool {
        match self.check(key, payload, seal, expected) {
            Ok(()) => true,
            Err(r) => {
                self.rejected.count(r);
                false
            }
        }
    }

    /// Whether robot `id` is one of the run's (always, in an insecure run:
    /// the scenario decides there).
    pub fn knows_robot(&self, id: RobotId) -> bool {
        self.credential.as_ref().is_none_or(|c| c.publics().has_robot(id))
    }

    /// Counts a rejection found by the caller's own rules (steps, runs,
    /// decoding).
    pub fn reject(&mut self, r: Reject) {
        self.rejected.count(r);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::credential::RunSecret;
    use crate::seal::Reject;

    #[test]
    fn a_guard_takes_only_what_the_entitled_sender_sealed() {
        let s = RunSecret::from_bytes([1; 32]);
        let publics = s.publics([0, 1]);
        let server = Guard::new(s.credential(Identity::Server, publics.clone()));
        let mut agent = Guard::new(s.credential(Identity::Robot(0), publics.clone()));
        let other = Guard::new(s.credential(Identity::Robot(1), publics));
        let key = "trellis/r/step";
        let seal = server.seal(key, b"begin");
        let to_me = server.seal_for(&[Identity::Robot(0)], key, b"view");
        assert!(agent.admits(key, b"view", to_me.as_deref(), Identity::Server));
        assert_eq!(other.check(key, b"view", to_me.as_deref(), Identity::Server), Err(Reject::NotAddressed));
        assert!(agent.admits(key, b"begin", seal.as_deref(), Identity::Server));
        // Robot 1 may sign, but not as the server.
        let forged = other.seal(key, b"end");
        assert!(!agent.admits(key, b"end", forged.as_deref(), Identity::Server));
        assert!(!agent.admits(key, b"end", None, Identity::Server));
        assert_eq!(agent.rejected.of(Reject::NotEntitled), 1);
        assert_eq!(agent.rejected.of(Reject::Unsealed), 1);
        assert!(agent.knows_robot(1) && !agent.knows_robot(2));
        let mut open = Guard::insecure();
        assert!(open.admits(key, b"anything", None, Identity::Server) && open.seal(key, b"x").is_none());
        assert!(open.knows_robot(99));
    }
}
