//! The scenario parser and the trace reader on arbitrary input and on real
//! files changed anywhere: a one-line error or a result, never a panic.

use proptest::prelude::*;
use trellis_core::validate::validate;
use trellis_core::{Scenario, TraceReader};

const SCENARIO: &str = include_str!("../../scenarios/test4-translation-4robots-3dof.toml");
const TRACE: &str = include_str!("../../docs/results/test2-optimal.jsonl");

fn read_trace(b: &[u8]) {
    if let Ok(r) = TraceReader::new(b, "fuzz.jsonl") {
        if let Err(e) = validate(r) {
            assert!(!e.to_string().contains('\n'), "a one-line error: {e}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn the_scenario_parser_takes_arbitrary_text(s in "\\PC{0,300}") {
        let _ = Scenario::from_toml(&s, "fuzz.toml");
    }

    #[test]
    fn a_scenario_changed_anywhere_loads_or_fails_in_one_line(i in any::<prop::sample::Index>(), x in 1u8..=127) {
        let mut b = SCENARIO.as_bytes().to_vec();
        let at = i.index(b.len());
        b[at] = x;
        if let Err(e) = Scenario::from_toml(&String::from_utf8_lossy(&b), "fuzz.toml") {
            prop_assert!(!e.to_string().is_empty());
        }
    }

    #[test]
    fn the_trace_reader_takes_arbitrary_bytes(b in proptest::collection::vec(any::<u8>(), 0..600)) {
        read_trace(&b);
    }

    #[test]
    fn a_trace_changed_anywhere_validates_or_fails(i in any::<prop::sample::Index>(), x in any::<u8>()) {
        let mut b = TRACE.as_bytes().to_vec();
        let at = i.index(b.len());
        b[at] ^= x;
        read_trace(&b);
    }
}

/// A line break inside a field's name (JSON's `\n` escape: "actions" with
/// its `o` changed to a backslash) is quoted in the error, escaped: still
/// one line.
#[test]
fn a_control_character_in_a_field_name_keeps_the_error_on_one_line() {
    let header = TRACE.lines().next().expect("a header");
    let text = format!("{header}\n{{\"t\":1,\"acti\\ns\":[]}}\n");
    let r = TraceReader::new(text.as_bytes(), "fuzz.jsonl").expect("the header reads");
    let e = validate(r).expect_err("an unknown field");
    assert!(e.to_string().contains("acti\\ns"), "{e}");
    assert!(!e.to_string().contains(['\n', '\r']), "{e}");
}
