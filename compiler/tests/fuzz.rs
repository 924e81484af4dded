//! The map decoder on arbitrary bytes and on a real map changed anywhere:
//! an error or a map, never a panic.

use proptest::prelude::*;
use trellis_compiler::{compile, GradientMap, Ordering};
use trellis_core::Scenario;

/// A real map's bytes, compiled once.
fn map_bytes() -> Vec<u8> {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES
        .get_or_init(|| {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/test3-translation-2robots-2dof.toml");
            compile(&Scenario::load(std::path::Path::new(path)).unwrap(), Ordering::Auto).to_bytes()
        })
        .clone()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_are_no_map(b in proptest::collection::vec(any::<u8>(), 0..1024)) {
        prop_assert!(GradientMap::from_bytes(&b).is_err());
    }

    #[test]
    fn a_map_changed_anywhere_decodes_or_fails_cleanly(i in any::<prop::sample::Index>(), x in 1u8..=255, cut in any::<bool>()) {
        let mut b = map_bytes();
        let at = i.index(b.len());
        if cut {
            prop_assert!(GradientMap::from_bytes(&b[..at]).is_err());
        } else {
            b[at] ^= x;
            let _ = GradientMap::from_bytes(&b);
        }
    }
}
