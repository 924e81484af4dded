//! The agent's spatial subscription to its neighbours' round-1 intents.
//!
//! Listening to every robot's intents costs every agent a wake-up per robot
//! per step, so the agents' CPU bounds the step rate as the swarm grows.
//! Intents are therefore published per zone
//! of the proposer's body cell, and an agent listens to the zones its view
//! can reach. The subscriptions for step t+1 are declared while step t is
//! still open (before the round-2 intent goes out): the body moves at most
//! one cell per axis a step, so the zones of the box grown by one cover the
//! next view, and the server's next view cannot start before our round-2
//! intent, which the router sees after our declarations. So no intent is
//! published before the subscription that must hear it. Before the first
//! view the agent does not know where it is, so it listens to every zone
//! until then.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use tokio::sync::mpsc::{channel, Receiver, Sender};
use trellis_core::Cell;
use trellis_wire::keys::{zone_of, Keys};
use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;

/// The most intents waiting to be read. Past it an intent is dropped (and
/// counted): a flood cannot grow the agent's memory, and a dropped
/// neighbour's intent only makes the agent treat it as waiting.
pub const QUEUE: usize = 8192;

/// The most recipients a round-1 message has paired tags for: past it (a
/// robot with more robots in view and radio range, which only a crowd
/// gives) it is signed, so that it stays within [`MAX_ROUND1_BYTES`].
pub const MAX_ROUND1_TAGS: usize = 150;

/// The most bytes a round-1 message may take, payload and seal: a digest
/// is at most 674 bytes and a paired seal at most 3,158 ([`MAX_ROUND1_TAGS`]
/// tags; past that it is a 70-byte signature), so an honest one fits. A
/// larger one is refused before it is queued, so the queue holds at most
/// [`QUEUE`] times this (32 MiB) whatever a flood sends.
pub const MAX_ROUND1_BYTES: usize = 4096;

/// Cells a zone stays subscribed past the box that needs it: declaring and
/// undeclaring a subscription is a round of routing in the router, and a
/// robot that steps to and fro over a zone's edge would do both every step.
const KEEP: i32 = 2;

/// The zone subscriptions of one agent, feeding one bounded queue.
pub struct Zones {
    tx: Sender<Sample>,
    rx: Receiver<Sample>,
    /// Intents dropped because the queue was full.
    dropped: Arc<AtomicU64>,
    /// Messages refused for their size.
    oversized: Arc<AtomicU64>,
    zones: BTreeMap<[i32; 3], Subscriber<()>>,
    everything: Option<Subscriber<()>>,
}

impl Zones {
    /// Listens to every zone of the run until [`Zones::follow`] narrows it.
    pub async fn new(session: &zenoh::Session, keys: &Keys) -> zenoh::Result<Self> {
        let (tx, rx) = channel(QUEUE);
        let (dropped, oversized) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
        let feed = feeder(&tx, &dropped, &oversized);
        let everything = session.declare_subscriber(keys.zone_intents()).callback(feed).await?;
        Ok(Zones { tx, rx, dropped, oversized, zones: BTreeMap::new(), everything: Some(everything) })
    }

    /// Listens to the zones of the box of radius `radius + 1` around `body`
    /// (the next view's reach) and to no other.
    pub async fn follow(
        &mut self,
        session: &zenoh::Session,
        keys: &Keys,
        body: Cell,
        radius: i32,
    ) -> zenoh::Result<()> {
        let r = radius + 1;
        let lo = zone_of(body - Cell::new(r, r, r));
        let hi = zone_of(body + Cell::new(r, r, r));
        let h = r + KEEP;
        let (klo, khi) = (zone_of(body - Cell::new(h, h, h)), zone_of(body + Cell::new(h, h, h)));
        let inside = |z: &[i32; 3]| (0..3).all(|k| klo[k] <= z[k] && z[k] <= khi[k]);
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    if !self.zones.contains_key(&[x, y, z]) {
                        let feed = feeder(&self.tx, &self.dropped, &self.oversized);
                        let s = session.declare_subscriber(keys.zone_intent([x, y, z])).callback(feed).await?;
                        self.zones.insert([x, y, z], s);
                    }
                }
            }
        }
        // Dropping a subscriber undeclares it.
        self.zones.retain(|z, _| inside(z));
        self.everything = None;
        Ok(())
    }

    /// The next intent heard.
    pub async fn recv(&mut self) -> Option<Sample> {
        self.rx.recv().await
    }

    /// Intents dropped so far because the queue was full.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Messages refused so far for their size ([`MAX_ROUND1_BYTES`]).
    pub fn oversized(&self) -> u64 {
        self.oversized.load(Ordering::Relaxed)
    }
}

/// A subscription's callback: the sample into the queue, or counted as
/// dropped when the queue is full, or as oversized past [`MAX_ROUND1_BYTES`].
fn feeder(
    tx: &Sender<Sample>,
    dropped: &Arc<AtomicU64>,
    oversized: &Arc<AtomicU64>,
) -> impl Fn(Sample) + Send + Sync + 'static {
    let (tx, dropped, oversized) = (tx.clone(), dropped.clone(), oversized.clone());
    move |s| {
        if !fits(s.payload().len(), s.attachment().map_or(0, |a| a.len())) {
            oversized.fetch_add(1, Ordering::Relaxed);
        } else if tx.try_send(s).is_err() {
            dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// Whether a message of `payload` and `attachment` bytes fits
/// [`MAX_ROUND1_BYTES`].
fn fits(payload: usize, attachment: usize) -> bool {
    payload.saturating_add(attachment) <= MAX_ROUND1_BYTES
}

#[cfg(test)]
mod tests {
    use super::*;
    use trellis_wire::gossip::{Digest, Round1Msg};
    use trellis_wire::{Credential, Identity, RunSecret};

    #[test]
    fn the_largest_honest_round_1_message_fits_and_a_flood_s_does_not() {
        // A full digest, sealed for as many robots as a round-1 seal holds.
        let pose = trellis_core::Pose::new(trellis_core::Cell::new(1 << 20, 1 << 20, 1 << 20), trellis_core::Dir::NegZ);
        let failed = |i| trellis_wire::gossip::FailedFact {
            id: u32::MAX - i,
            pose,
            state: trellis_wire::gossip::Stranded::Holding,
            origin: u32::MAX - i,
        };
        let news = Digest {
            done: (0..32)
                .map(|i| trellis_wire::gossip::Claim {
                    cell: trellis_core::Cell::new(i, -i, 1 << 20),
                    origin: u32::MAX,
                })
                .collect(),
            failed: (0..8).map(failed).collect(),
            accused: vec![u32::MAX; trellis_wire::gossip::MAX_ACCUSED],
        };
        let m =
            trellis_wire::encode(&Round1Msg { t: u64::MAX, robot: u32::MAX, action: trellis_core::Action::Wait, news });
        let s = RunSecret::from_bytes([9; 32]);
        let robots: Vec<u32> = (0..MAX_ROUND1_TAGS as u32 + 1).collect();
        let c: Credential = s.credential(Identity::Robot(0), s.publics(robots.iter().copied()));
        let to: Vec<Identity> = robots[1..].iter().map(|&r| Identity::Robot(r)).collect();
        let seal = trellis_wire::seal::paired(&c, &to, "trellis/r/zone/0/0/0/intent", &m);
        assert!(fits(m.len(), seal.len()), "{} + {} bytes", m.len(), seal.len());
        assert!(!fits(15 << 20, 0) && !fits(usize::MAX, 1));
    }
}
