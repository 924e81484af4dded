//! Round 1 over zenoh: each robot puts its round-1 intent once per robot
//! that waits for it (those in its view and in radio range: both relations
//! are symmetric among live robots, so the sender knows them), on
//! `robot/<to>/from/<from>/intent`, and reads its own inbox
//! `robot/<me>/from/*/intent`. An agent thus receives only the intents it
//! needs, from one subscription declared before its liveliness token, so
//! before any step: no intent can be put before the subscription that
//! must hear it.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use tokio::sync::mpsc::{channel, Receiver, Sender};
use trellis_core::RobotId;
use trellis_wire::keys::Keys;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::Sample;

/// The most intents waiting to be read. Past it an intent is dropped (and
/// counted): a flood cannot grow the agent's memory, and a dropped
/// neighbour's intent only makes the agent treat it as waiting.
pub const QUEUE: usize = 8192;

/// One agent's subscription to its round-1 intents, feeding one bounded
/// queue (zenoh's own channel handlers block the session's receiving task
/// when full; this one drops instead).
pub struct Inbox {
    rx: Receiver<Sample>,
    /// Intents dropped because the queue was full.
    dropped: Arc<AtomicU64>,
    _subscriber: Subscriber<()>,
}

impl Inbox {
    /// Listens to robot `me`'s round-1 intents.
    pub async fn new(session: &zenoh::Session, keys: &Keys, me: RobotId) -> zenoh::Result<Self> {
        let (tx, rx) = channel(QUEUE);
        let dropped = Arc::new(AtomicU64::new(0));
        let feed = feeder(tx, dropped.clone());
        let subscriber = session.declare_subscriber(keys.inbox(me)).callback(feed).await?;
        Ok(Inbox { rx, dropped, _subscriber: subscriber })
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

/// The subscription's callback: the sample into the queue, or counted as
/// dropped when the queue is full.
fn feeder(tx: Sender<Sample>, dropped: Arc<AtomicU64>) -> impl Fn(Sample) + Send + Sync + 'static {
    move |s| {
        if tx.try_send(s).is_err() {
            dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// The most neighbours a robot keeps a publisher for.
pub const SENDERS: usize = 64;

/// Declared publishers to the neighbours' inboxes, the least recently used
/// undeclared past [`SENDERS`]: a declared key travels as a number and its
/// route is kept, where a put on a plain key is matched against the
/// routing tables in the agent and again in the router.
#[derive(Default)]
pub struct Senders {
    /// Neighbour -> its publisher and the last step it was used at.
    to: BTreeMap<RobotId, (Publisher<'static>, u64)>,
}

impl Senders {
    /// The publisher from robot `me` to robot `to`, used at step `t`.
    pub async fn to(
        &mut self,
        session: &zenoh::Session,
        keys: &Keys,
        me: RobotId,
        to: RobotId,
        t: u64,
    ) -> zenoh::Result<&Publisher<'static>> {
        if !self.to.contains_key(&to) {
            if self.to.len() >= SENDERS {
                let oldest = self.to.iter().min_by_key(|(_, (_, used))| *used).map(|(&id, _)| id);
                self.to.retain(|&id, _| Some(id) != oldest);
            }
            let key = keys.first_intent(to, me);
            let p = session.declare_publisher(key).congestion_control(CongestionControl::Block).await?;
            self.to.insert(to, (p, t));
        }
        let (p, used) = self.to.get_mut(&to).expect("inserted");
        *used = t;
        Ok(p)
    }
}
