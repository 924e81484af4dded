//! The agent's spatial subscription to its neighbours' round-1 intents.
//!
//! Listening to every robot's intents costs every agent a wake-up per robot
//! per step (measured: 32 agents on 2 cores peaked near 100 steps/s, the
//! agents' CPU being the bound). Intents are therefore published per zone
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
use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver, UnboundedSender};
use trellis_core::Cell;
use trellis_wire::keys::{zone_of, Keys};
use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;

/// The zone subscriptions of one agent, feeding one queue.
pub struct Zones {
    tx: UnboundedSender<Sample>,
    rx: UnboundedReceiver<Sample>,
    zones: BTreeMap<[i32; 3], Subscriber<()>>,
    everything: Option<Subscriber<()>>,
}

impl Zones {
    /// Listens to every zone of the run until [`Zones::follow`] narrows it.
    pub async fn new(session: &zenoh::Session, keys: &Keys) -> zenoh::Result<Self> {
        let (tx, rx) = unbounded_channel();
        let t = tx.clone();
        let everything = session.declare_subscriber(keys.zone_intents()).callback(move |s| drop(t.send(s))).await?;
        Ok(Zones { tx, rx, zones: BTreeMap::new(), everything: Some(everything) })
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
        let inside = |z: &[i32; 3]| (0..3).all(|k| lo[k] <= z[k] && z[k] <= hi[k]);
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    if !self.zones.contains_key(&[x, y, z]) {
                        let t = self.tx.clone();
                        let s = session
                            .declare_subscriber(keys.zone_intent([x, y, z]))
                            .callback(move |s| drop(t.send(s)))
                            .await?;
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
}
