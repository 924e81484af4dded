//! The decoders and the seal check on arbitrary bytes: an error, never a
//! panic, and no forged seal that opens. A short pass runs in the suite;
//! `PROPTEST_CASES=100000 cargo test -p trellis-wire --test fuzz` runs a
//! longer one.

use proptest::prelude::*;
use trellis_core::{Action, Dir};
use trellis_wire::gossip::Round1Msg;
use trellis_wire::seal::{open, paired, signed};
use trellis_wire::{decode, encode, EventsMsg, Identity, IntentMsg, RunSecret, StateMsg, StepMsg, ViewMsg};

fn decode_all(b: &[u8]) {
    let _ = decode::<StepMsg>(b, "step");
    let _ = decode::<IntentMsg>(b, "intent");
    let _ = decode::<Round1Msg>(b, "round-1 intent");
    let _ = decode::<ViewMsg>(b, "view");
    let _ = decode::<EventsMsg>(b, "events");
    let _ = decode::<StateMsg>(b, "state");
}

proptest! {
    #[test]
    fn every_decoder_takes_arbitrary_bytes(b in proptest::collection::vec(any::<u8>(), 0..512)) {
        decode_all(&b);
    }

    #[test]
    fn a_message_changed_anywhere_decodes_or_fails_cleanly(i in any::<prop::sample::Index>(), x in any::<u8>()) {
        let m = IntentMsg { t: 77, round: 2, robot: 3, action: Action::Move(Dir::NegY) };
        let mut b = encode(&m);
        let at = i.index(b.len());
        // Cut short, it never decodes as the whole message.
        prop_assert!(decode::<IntentMsg>(&b[..at], "intent").is_err());
        b[at] ^= x;
        decode_all(&b);
    }

    #[test]
    fn no_arbitrary_seal_opens(
        seal in proptest::collection::vec(any::<u8>(), 0..200),
        payload in proptest::collection::vec(any::<u8>(), 0..64),
    ) {
        let s = RunSecret::from_bytes([9; 32]);
        let c = s.credential(Identity::Robot(0), s.publics([0, 1]));
        prop_assert!(open(&c, "trellis/f/step", &payload, Some(&seal)).is_err());
    }

    #[test]
    fn a_sealed_message_changed_anywhere_does_not_open(
        i in any::<prop::sample::Index>(),
        x in 1u8..=255,
        in_seal in any::<bool>(),
    ) {
        let s = RunSecret::from_bytes([9; 32]);
        let p = s.publics([0, 1]);
        let (server, r0) = (s.credential(Identity::Server, p.clone()), s.credential(Identity::Robot(0), p));
        let key = "trellis/f/robot/0/view";
        let mut payload = encode(&StepMsg::Begin { t: 5, deadline_ms: 100, scenario_hash: 1 });
        let seals = [signed(&server, key, &payload), paired(&server, &[Identity::Robot(0)], key, &payload)];
        for mut seal in seals {
            prop_assert_eq!(open(&r0, key, &payload, Some(&seal)), Ok(Identity::Server));
            if in_seal {
                let at = i.index(seal.len());
                seal[at] ^= x;
                prop_assert!(open(&r0, key, &payload, Some(&seal)).is_err());
            } else {
                let at = i.index(payload.len());
                payload[at] ^= x;
                prop_assert!(open(&r0, key, &payload, Some(&seal)).is_err());
                payload[at] ^= x;
            }
        }
    }
}
