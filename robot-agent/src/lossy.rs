//! Fault injection on the messages an agent process sends (`--drop`,
//! `--delay`): a lossy, slow radio, drawn from the run's seed and the
//! robot's id so that one seed drops the same messages of the same robot.

use rand::Rng;
use std::time::Duration;
use trellis_core::RobotId;

/// What becomes of one message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fate {
    /// Sent at once.
    Send,
    /// Never sent.
    Drop,
    /// Sent after this long.
    Delay(Duration),
}

/// The drops and delays of one agent's messages.
#[derive(Clone, Debug)]
pub struct Lossy {
    drop: f64,
    delay: (f64, Duration),
    rng: rand_chacha::ChaCha8Rng,
    /// Messages dropped so far.
    pub dropped: u64,
    /// Messages delayed so far.
    pub delayed: u64,
}

impl Lossy {
    /// Drops the fraction `drop` of robot `id`'s messages and delays the
    /// fraction `delay.0` of the others by `delay.1`, in a run seeded by `seed`.
    pub fn new(drop: f64, delay: (f64, Duration), seed: u64, id: RobotId) -> Self {
        // Mixed as the robots' own generators are: a plain `seed ^ id` gives
        // seeds 1 and 4 the same streams, dealt to other robots.
        let rng = crate::robot_rng(seed ^ 0xD209_0000_0000_0000, id);
        Lossy { drop, delay, rng, dropped: 0, delayed: 0 }
    }

    /// Whether it injects anything.
    pub fn any(&self) -> bool {
        self.drop > 0.0 || self.delay.0 > 0.0
    }

    /// The fate of the next message.
    pub fn fate(&mut self) -> Fate {
        if !self.any() {
            return Fate::Send;
        }
        let (u, v): (f64, f64) = (self.rng.gen(), self.rng.gen());
        if u < self.drop {
            self.dropped += 1;
            Fate::Drop
        } else if v < self.delay.0 {
            self.delayed += 1;
            Fate::Delay(self.delay.1)
        } else {
            Fate::Send
        }
    }
}

/// The most a message may be delayed, in milliseconds.
pub const MAX_DELAY_MS: u64 = 60_000;

/// A fraction between 0 and 1, as `--drop` and `--chaos` read one.
pub fn parse_fraction(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(p) if (0.0..=1.0).contains(&p) => Ok(p),
        _ => Err(format!("`{s}`: expected a fraction between 0 and 1")),
    }
}

/// `P:MS`, a fraction of the messages and their delay, as `--delay` and
/// `--chaos delay=` read it.
pub fn parse_delay(s: &str) -> Result<(f64, u64), String> {
    let (p, ms) = s.split_once(':').ok_or_else(|| format!("`{s}`: expected P:MS, e.g. 0.05:100"))?;
    let ms = ms.trim().parse::<u64>().ok().filter(|&m| m <= MAX_DELAY_MS);
    let ms = ms.ok_or_else(|| format!("`{s}`: expected 0 to {MAX_DELAY_MS} ms after `:`"))?;
    Ok((parse_fraction(p)?, ms))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fractions_hold_and_the_seed_decides() {
        let ms = Duration::from_millis(5);
        let mut a = Lossy::new(0.1, (0.2, ms), 7, 3);
        let fates: Vec<Fate> = (0..10_000).map(|_| a.fate()).collect();
        let drops = fates.iter().filter(|f| **f == Fate::Drop).count();
        let delays = fates.iter().filter(|f| **f == Fate::Delay(ms)).count();
        assert!((800..1200).contains(&drops), "{drops}");
        assert!((1600..2000).contains(&delays), "{delays}");
        assert_eq!((a.dropped, a.delayed), (drops as u64, delays as u64));
        let mut b = Lossy::new(0.1, (0.2, ms), 7, 3);
        assert_eq!(fates, (0..10_000).map(|_| b.fate()).collect::<Vec<_>>());
        // The robots' streams of one seed, as a set: another seed must not
        // deal the same streams to other robots.
        let streams = |seed| {
            let mut v: Vec<Vec<Fate>> = (0..32)
                .map(|id| {
                    let mut l = Lossy::new(0.5, (0.0, ms), seed, id);
                    (0..16).map(|_| l.fate()).collect()
                })
                .collect();
            v.sort_by_key(|f| format!("{f:?}"));
            v
        };
        assert_ne!(streams(1), streams(4), "seeds do not share streams");
        let mut none = Lossy::new(0.0, (0.0, ms), 7, 3);
        assert!((0..100).all(|_| none.fate() == Fate::Send));
    }
}
