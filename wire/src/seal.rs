//! Seals: what travels in a message's zenoh attachment to say which of the
//! run's processes sent it, in one of two forms.
//!
//! - **Signed**: the sender's identity and its Ed25519 signature, which
//!   every process can check against the run's public keys. For what
//!   anyone may ask for later (the map, the state) and for what more than
//!   [`MAX_PAIRED`] processes read.
//! - **Paired**: the sender's identity and, per recipient, a 16-byte
//!   HMAC-SHA256 tag under the key the sender shares with that recipient
//!   alone ([`Credential::pair_key`]), over the SHA-256 of what the seal
//!   covers, hashed once for all the tags. For everything else: a view
//!   (server to robot), a round-2 intent (robot to server), a round-1
//!   intent (robot to the robots in its view and radio range: the only ones
//!   that use it), the step announcements and events (server to every
//!   process). A tag costs under a microsecond to make or check, a
//!   signature tens of microseconds to check, which every reader of a
//!   message broadcast to a swarm would pay each step. A
//!   recipient can check its tag but cannot make another's, so no robot
//!   can speak for another.
//!
//! Both cover a domain tag, the key the message goes on (so a message
//! cannot be replayed on another key; the run's name is in it) and the
//! payload. The message itself carries its step, which receivers check.

use crate::credential::{Credential, Identity};
use hmac::{Hmac, Mac};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// The most recipients a paired seal has tags for; more are sent a
/// signed seal instead, so that a seal stays bounded whatever the swarm.
/// A tag takes 21 bytes of every copy of the message, so past about a
/// thousand recipients the copies' bytes cost every reader more than one
/// signature check (tens of microseconds); below, a step announcement to
/// every agent of a run checks in a microsecond each.
pub const MAX_PAIRED: usize = 1024;

/// The bytes of a tag.
const TAG: usize = 16;

/// What a seal covers.
fn sealed_bytes(key: &str, payload: &[u8]) -> Vec<u8> {
    let mut m = Vec::with_capacity(24 + key.len() + payload.len());
    m.extend_from_slice(b"trellis-seal-v2\0");
    m.extend_from_slice(&(key.len() as u64).to_le_bytes());
    m.extend_from_slice(key.as_bytes());
    m.extend_from_slice(payload);
    m
}

/// What a paired seal's tags cover: the SHA-256 of [`sealed_bytes`],
/// hashed once however many recipients the tags are for.
fn tagged(key: &str, payload: &[u8]) -> [u8; 32] {
    Sha256::digest(sealed_bytes(key, payload)).into()
}

/// The HMAC of `digest` under the key shared with `peer`, if it is one of
/// the run's.
fn mac_of(c: &Credential, peer: Identity, digest: &[u8; 32]) -> Option<Hmac<Sha256>> {
    let mut mac = c.pair_mac(peer)?;
    mac.update(digest);
    Some(mac)
}

/// A signed seal of `payload` on `key`.
pub fn signed(c: &Credential, key: &str, payload: &[u8]) -> Vec<u8> {
    let mut s = Vec::with_capacity(1 + 5 + 64);
    s.push(b'S');
    s.extend_from_slice(&c.who().to_bytes());
    s.extend_from_slice(&c.sign(&sealed_bytes(key, payload)));
    s
}

/// A paired seal of `payload` on `key` for `to` (signed when they are more
/// than [`MAX_PAIRED`]); recipients not in the run get no tag.
pub fn paired(c: &Credential, to: &[Identity], key: &str, payload: &[u8]) -> Vec<u8> {
    if to.len() > MAX_PAIRED {
        return signed(c, key, payload);
    }
    let digest = tagged(key, payload);
    let mut s = Vec::with_capacity(8 + to.len() * (5 + TAG));
    s.push(b'P');
    s.extend_from_slice(&c.who().to_bytes());
    s.extend_from_slice(&0u16.to_le_bytes());
    let mut n: u16 = 0;
    for &r in to {
        if let Some(mac) = mac_of(c, r, &digest) {
            s.extend_from_slice(&r.to_bytes());
            s.extend_from_slice(&mac.finalize().into_bytes()[..TAG]);
            n += 1;
        }
    }
    s[6..8].copy_from_slice(&n.to_le_bytes());
    s
}

/// Checks the seal of `payload` on `key` with this process's credential:
/// made by one of the run's processes (returned), valid, and (paired) with
/// a tag for this process. Whether the sender may speak on this key is the
/// caller's rule.
pub fn open(c: &Credential, key: &str, payload: &[u8], seal: Option<&[u8]>) -> Result<Identity, Reject> {
    let seal = seal.ok_or(Reject::Unsealed)?;
    let (&form, rest) = seal.split_first().ok_or(Reject::Unsealed)?;
    let who = rest.get(..5).ok_or(Reject::Unsealed)?;
    let who = Identity::from_bytes(who.try_into().expect("five bytes")).ok_or(Reject::UnknownSender)?;
    let body = &rest[5..];
    match form {
        b'S' if body.len() == 64 => {
            let public = c.publics().of(who).ok_or(Reject::UnknownSender)?;
            let sig = ed25519_dalek::Signature::from_slice(body).map_err(|_| Reject::BadSignature)?;
            public.verify_strict(&sealed_bytes(key, payload), &sig).map_err(|_| Reject::BadSignature)?;
            Ok(who)
        }
        b'P' => {
            let (n, tags) = body.split_first_chunk::<2>().ok_or(Reject::Unsealed)?;
            if tags.len() != u16::from_le_bytes(*n) as usize * (5 + TAG) {
                return Err(Reject::Unsealed);
            }
            let me = c.who().to_bytes();
            let mine = tags.chunks_exact(5 + TAG).find(|t| t[..5] == me).ok_or(Reject::NotAddressed)?;
            // Compared in constant time (the hmac crate's own check): a tag
            // must not be guessable byte by byte from how fast it is refused.
            let mac = mac_of(c, who, &tagged(key, payload)).ok_or(Reject::UnknownSender)?;
            mac.verify_truncated_left(&mine[5..]).map(|()| who).map_err(|_| Reject::BadSignature)
        }
        _ => Err(Reject::Unsealed),
    }
}

/// Checks that `who` may speak as `expected`; [`Reject::NotEntitled`] if not.
pub fn entitled(who: Identity, expected: Identity) -> Result<(), Reject> {
    if who == expected {
        Ok(())
    } else {
        Err(Reject::NotEntitled)
    }
}

/// Why a message was not taken. Counted per kind ([`Rejections`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Reject {
    /// No seal, or one of the wrong form.
    Unsealed,
    /// A paired seal with no tag for this process (a round-1 intent meant
    /// for other robots is not counted).
    NotAddressed,
    /// A seal of an identity that is not one of the run's processes.
    UnknownSender,
    /// Signed by a process not entitled to speak on this key.
    NotEntitled,
    /// The signature does not match.
    BadSignature,
    /// The payload does not decode (wrong version, trailing bytes, garbage).
    Undecodable,
    /// Of a step already over.
    Stale,
    /// Of a step too far ahead.
    Ahead,
    /// Of a robot not in the run, or not the one its key or seal names.
    UnknownRobot,
    /// Over a bound: a queue full, or one more of what a sender sends once.
    OverBound,
}

impl Reject {
    /// Every kind, in the order counters print.
    pub const ALL: [Reject; 10] = [
        Reject::Unsealed,
        Reject::NotAddressed,
        Reject::UnknownSender,
        Reject::NotEntitled,
        Reject::BadSignature,
        Reject::Undecodable,
        Reject::Stale,
        Reject::Ahead,
        Reject::UnknownRobot,
        Reject::OverBound,
    ];

    /// The kind's name in counters and logs.
    pub fn name(self) -> &'static str {
        match self {
            Reject::Unsealed => "unsealed",
            Reject::NotAddressed => "not_addressed",
            Reject::UnknownSender => "unknown_sender",
            Reject::NotEntitled => "not_entitled",
            Reject::BadSignature => "bad_signature",
            Reject::Undecodable => "undecodable",
            Reject::Stale => "stale",
            Reject::Ahead => "ahead",
            Reject::UnknownRobot => "unknown_robot",
            Reject::OverBound => "over_bound",
        }
    }
}

/// Counters of rejected messages by kind, with what was already reported,
/// so that a process logs one summary line per step, not one per message.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Rejections {
    counts: [u64; Reject::ALL.len()],
    reported: [u64; Reject::ALL.len()],
}

impl Rejections {
    /// Counts one rejection.
    pub fn count(&mut self, r: Reject) {
        let i = Reject::ALL.iter().position(|k| *k == r).expect("every kind is in ALL");
        self.counts[i] = self.counts[i].saturating_add(1);
    }

    /// The count of kind `r`.
    pub fn of(&self, r: Reject) -> u64 {
        self.counts[Reject::ALL.iter().position(|k| *k == r).expect("every kind is in ALL")]
    }

    /// All rejections so far.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// The kinds and counts, nonzero ones only.
    pub fn nonzero(&self) -> BTreeMap<&'static str, u64> {
        Reject::ALL.iter().zip(self.counts).filter(|(_, n)| *n > 0).map(|(k, n)| (k.name(), n)).collect()
    }

    /// The rejections since the last call, as `kind=n` pairs, if any: the
    /// one line a process logs per step.
    pub fn news(&mut self) -> Option<String> {
        let parts: Vec<String> = Reject::ALL
            .iter()
            .zip(self.counts.iter().zip(self.reported))
            .filter(|(_, (n, r))| **n > *r)
            .map(|(k, (n, r))| format!("{}={}", k.name(), n - r))
            .collect();
        self.reported = self.counts;
        (!parts.is_empty()).then(|| parts.join(" "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::credential::RunSecret;

    fn run() -> (Credential, Credential, Credential, Credential) {
        let s = RunSecret::from_bytes([7; 32]);
        let p = s.publics([0, 1, 2]);
        let c = |w| s.credential(w, p.clone());
        (c(Identity::Server), c(Identity::Robot(0)), c(Identity::Robot(1)), c(Identity::Robot(2)))
    }

    #[test]
    fn a_signed_seal_opens_for_its_key_and_payload_only() {
        let (server, r0, r1, _) = run();
        let k = "trellis/x/step";
        let seal = signed(&server, k, b"begin");
        assert_eq!(open(&r0, k, b"begin", Some(&seal)), Ok(Identity::Server));
        assert_eq!(open(&r1, k, b"begin", Some(&seal)), Ok(Identity::Server));
        assert_eq!(open(&r0, "trellis/x/events", b"begin", Some(&seal)), Err(Reject::BadSignature));
        assert_eq!(open(&r0, k, b"end", Some(&seal)), Err(Reject::BadSignature));
        // Robot 1 signing as the server: not the server's signature.
        let mut forged = signed(&r1, k, b"end");
        forged[1..6].copy_from_slice(&Identity::Server.to_bytes());
        assert_eq!(open(&r0, k, b"end", Some(&forged)), Err(Reject::BadSignature));
        forged[1..6].copy_from_slice(&Identity::Robot(9).to_bytes());
        assert_eq!(open(&r0, k, b"end", Some(&forged)), Err(Reject::UnknownSender));
        assert_eq!(open(&r0, k, b"p", None), Err(Reject::Unsealed));
        assert_eq!(open(&r0, k, b"begin", Some(&seal[..seal.len() - 1])), Err(Reject::Unsealed));
        assert_eq!(open(&r0, k, b"p", Some(b"")), Err(Reject::Unsealed));
        assert_eq!(entitled(Identity::Robot(1), Identity::Server), Err(Reject::NotEntitled));
    }

    #[test]
    fn a_paired_seal_opens_for_its_recipients_only_and_cannot_be_made_by_them() {
        let (server, r0, r1, r2) = run();
        let k = "trellis/x/zone/0/0/0/intent";
        let seal = paired(&r0, &[Identity::Robot(1), Identity::Server], k, b"move");
        assert_eq!(open(&r1, k, b"move", Some(&seal)), Ok(Identity::Robot(0)));
        assert_eq!(open(&server, k, b"move", Some(&seal)), Ok(Identity::Robot(0)));
        assert_eq!(open(&r2, k, b"move", Some(&seal)), Err(Reject::NotAddressed));
        assert_eq!(open(&r1, k, b"wait", Some(&seal)), Err(Reject::BadSignature));
        // Robot 1 holds its key with robot 0, not robot 2's: what it seals
        // as robot 0 for robot 2 does not open.
        let mut forged = paired(&r1, &[Identity::Robot(2)], k, b"wait");
        forged[1..6].copy_from_slice(&Identity::Robot(0).to_bytes());
        assert_eq!(open(&r2, k, b"wait", Some(&forged)), Err(Reject::BadSignature));
        let mut cut = seal.clone();
        cut.pop();
        assert_eq!(open(&r1, k, b"move", Some(&cut)), Err(Reject::Unsealed));
        // Past the bound, a signed seal that every process opens.
        let many: Vec<Identity> = (0..=MAX_PAIRED as u32).map(Identity::Robot).collect();
        let big = paired(&r0, &many, k, b"move");
        assert_eq!(big[0], b'S');
        assert_eq!(open(&r2, k, b"move", Some(&big)), Ok(Identity::Robot(0)));
    }

    #[test]
    fn a_step_announcement_to_every_agent_of_a_swarm_is_paired() {
        // 300 robots: past a byte of tag count, within MAX_PAIRED.
        let s = RunSecret::from_bytes([5; 32]);
        let p = s.publics(0..300);
        let server = s.credential(Identity::Server, p.clone());
        let all: Vec<Identity> = (0..300).map(Identity::Robot).collect();
        let k = "trellis/x/step";
        let seal = paired(&server, &all, k, b"begin");
        assert_eq!(seal[0], b'P');
        assert_eq!(seal.len(), 8 + 300 * (5 + TAG));
        for r in [0, 255, 256, 299] {
            let robot = s.credential(Identity::Robot(r), p.clone());
            assert_eq!(open(&robot, k, b"begin", Some(&seal)), Ok(Identity::Server));
            assert_eq!(open(&robot, k, b"end", Some(&seal)), Err(Reject::BadSignature));
        }
        // A count that does not match the tags is no seal.
        let mut lie = seal.clone();
        lie[6] ^= 1;
        let robot = s.credential(Identity::Robot(7), p);
        assert_eq!(open(&robot, k, b"begin", Some(&lie)), Err(Reject::Unsealed));
    }

    #[test]
    fn rejections_report_news_once() {
        let mut r = Rejections::default();
        assert_eq!(r.news(), None);
        r.count(Reject::Stale);
        r.count(Reject::Stale);
        r.count(Reject::BadSignature);
        assert_eq!(r.news().as_deref(), Some("bad_signature=1 stale=2"));
        assert_eq!(r.news(), None);
        r.count(Reject::Stale);
        assert_eq!(r.news().as_deref(), Some("stale=1"));
        assert_eq!(r.total(), 4);
        assert_eq!(r.of(Reject::Stale), 3);
    }
}
