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
    zones: BTreeMap<[i32; 3], Subscriber<()>>,
    everything: Option<Subscriber<()>>,
}

impl Zones {
    /// Listens to every zone of the run until [`Zones::follow`] narrows it.
    pub async fn new(session: &zenoh::Session, keys: &Keys) -> zenoh::Result<Self> {
        let (tx, rx) = channel(QUEUE);
        let dropped = Arc::new(AtomicU64::new(0));
        let feed = feeder(&tx, &dropped);
        let everything = session.declare_subscriber(keys.zone_intents()).callback(feed).await?;
        Ok(Zones { tx, rx, dropped, zones: BTreeMap::new(), everything: Some(everything) })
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
                        let feed = feeder(&self.tx, &self.dropped);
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
}

/// A subscription's callback: the sample into the queue, or counted as
/// dropped when the queue is full.
fn feeder(tx: &Sender<Sample>, dropped: &Arc<AtomicU64>) -> impl Fn(Sample) + Send + Sync + 'static {
    let (tx, dropped) = (tx.clone(), dropped.clone());
    move |s| {
        if tx.try_send(s).is_err() {
            dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}
