//! When the server asks again for what a step misses, and whom it asks.
//!
//! A message lost on the radio must cost a resend, not the step's
//! deadline. The server cannot tell a lost round-2 intent from a slow one,
//! so it asks again when one is late by the run's own measure
//! ([`Typical`]: how long the last intent of a step takes to arrive after
//! the views went out, the median over the last [`WINDOW`] steps): the
//! first ask goes out [`FIRST_ASK_HALVES`] halves of that after the views (at
//! least [`MIN_ASK`]), the next ones after twice the previous interval
//! each, so a silent agent costs a handful of asks per step whatever the
//! deadline. The deadline stays the bound for an agent that says nothing.
//!
//! Asking is sending the same view again (the same bytes and seal) to
//! the robots whose intent is missing: an agent that gets its current
//! view once more sends again what it sent for the step. One that cannot
//! answer yet, because a neighbour's round-1 intent was lost, answers
//! with a waiting note naming whom it waits for ([`trellis_wire::WaitingMsg`]),
//! and the server asks those robots too, so a lost round-1 intent costs
//! a message to the server and one resend, not every neighbour's round 1
//! again. Plain data: the process keeps the clock and sends.

use std::time::Duration;

/// The shortest interval before the first ask: below it a resend would
/// mostly repeat messages still on their way.
pub const MIN_ASK: Duration = Duration::from_millis(2);

/// The first ask waits this many halves of the typical arrival: late
/// enough that a step as slow as the typical one asks nothing, early
/// enough that a lost message costs about half a step more.
pub const FIRST_ASK_HALVES: u32 = 3;

/// The first step of a run asks first after the deadline over this.
pub const FIRST_STEP_ASK_DIVISOR: u32 = 16;

/// How many steps [`Typical`] remembers.
pub const WINDOW: usize = 16;

/// How long a step's intents take to arrive, as the asks measure it: per
/// step, the last arrival before the step's first ask (every arrival, in
/// a step with none). Arrivals after an ask are left out: they are late
/// because something was lost, and counting them would make the next
/// asks later and later on a lossy radio. A machine that slows down still
/// raises it, by the arrivals just before the first ask; a run's first
/// step, which asks late ([`FIRST_STEP_ASK_DIVISOR`]), gives it the run's
/// pace at once.
#[derive(Clone, Debug, Default)]
pub struct Typical {
    recent: std::collections::VecDeque<Duration>,
}

impl Typical {
    /// Notes one step's last arrival before its first ask, if any came.
    pub fn record(&mut self, last_before_ask: Option<Duration>) {
        let Some(d) = last_before_ask else { return };
        if self.recent.len() == WINDOW {
            self.recent.pop_front();
        }
        self.recent.push_back(d);
    }

    /// The median of the steps remembered (`None` before any).
    pub fn get(&self) -> Option<Duration> {
        let mut v: Vec<Duration> = self.recent.iter().copied().collect();
        median(&mut v)
    }
}

/// The asks of one step: when the next one is due, measured from the
/// moment the step's views went out.
#[derive(Clone, Debug)]
pub struct Asks {
    next: Duration,
    interval: Duration,
    /// Asks made this step.
    pub made: u32,
}

impl Asks {
    /// The asks of a step whose intents typically all arrive `typical`
    /// after its views went out, in a run whose deadline is `deadline`.
    /// A run's first step, which knows no typical arrival yet (`None`),
    /// asks first after a sixteenth of the deadline: its agents are still
    /// warming up, and early asks would only load them.
    pub fn new(typical: Option<Duration>, deadline: Duration) -> Self {
        let first = match typical {
            Some(t) => (t * FIRST_ASK_HALVES / 2).max(MIN_ASK),
            None => deadline / FIRST_STEP_ASK_DIVISOR,
        };
        Asks { next: first, interval: first, made: 0 }
    }

    /// When the next ask is due, from the moment the views went out.
    pub fn due(&self) -> Duration {
        self.next
    }

    /// Notes an ask made: the next waits twice as long as this one did.
    pub fn asked(&mut self) {
        self.made += 1;
        self.interval *= 2;
        self.next += self.interval;
    }
}

/// The median of `arrivals` (how long after the views each intent came),
/// or `None` when none came.
pub fn median(arrivals: &mut [Duration]) -> Option<Duration> {
    if arrivals.is_empty() {
        return None;
    }
    let mid = arrivals.len() / 2;
    Some(*arrivals.select_nth_unstable(mid).1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn asks_start_at_one_and_a_half_typical_arrivals_and_back_off() {
        let two_s = Duration::from_secs(2);
        let mut a = Asks::new(Some(Duration::from_millis(4)), two_s);
        assert_eq!(a.due(), Duration::from_millis(6));
        a.asked();
        assert_eq!(a.due(), Duration::from_millis(18));
        a.asked();
        assert_eq!(a.due(), Duration::from_millis(42));
        assert_eq!(a.made, 2);
        // Over a 2 s deadline a silent agent is asked 8 times.
        let mut b = Asks::new(Some(Duration::from_millis(5)), two_s);
        while b.due() < Duration::from_secs(2) {
            b.asked();
        }
        assert!(b.made <= 8, "{}", b.made);
        assert_eq!(Asks::new(Some(Duration::ZERO), two_s).due(), MIN_ASK);
        assert_eq!(Asks::new(None, two_s).due(), Duration::from_millis(125), "the first step");
    }

    #[test]
    fn the_typical_arrival_is_a_median_of_the_last_steps() {
        let ms = Duration::from_millis;
        let mut t = Typical::default();
        assert_eq!(t.get(), None);
        for d in [4, 5, 6] {
            t.record(Some(ms(d)));
        }
        t.record(None);
        assert_eq!(t.get(), Some(ms(5)));
        for _ in 3..WINDOW {
            t.record(Some(ms(5)));
        }
        // A long run of slower steps moves it; old fast ones are forgotten.
        for _ in 0..WINDOW {
            t.record(Some(ms(40)));
        }
        assert_eq!(t.get(), Some(ms(40)));
    }

    #[test]
    fn the_median_of_arrivals() {
        let ms = Duration::from_millis;
        assert_eq!(median(&mut [ms(9), ms(1), ms(5)]), Some(ms(5)));
        assert_eq!(median(&mut []), None);
    }
}
