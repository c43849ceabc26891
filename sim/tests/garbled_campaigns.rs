//! Property test over garbled campaign specs (random byte edits, edge numbers, deleted and
//! duplicated lines, truncation; see `tests/fuzz/mutate.rs`) of every built-in campaign:
//! nothing panics, a rejected spec names the file, and an accepted one builds its first and
//! last samples or rejects them with an error that names the file and the sample.
//!
//! Cases: 256.

#[path = "../../tests/fuzz/mutate.rs"]
mod mutate;

use proptest::prelude::*;
use sim::sweep::spec::{BUILTIN_CAMPAIGNS, Campaign, SpecSource};

fn garbled_spec() -> impl Strategy<Value = String> {
    proptest::sample::select(BUILTIN_CAMPAIGNS)
        .prop_flat_map(|(_, text)| mutate::garbled_text(text))
}

proptest! {
    #![proptest_config(mutate::config(256))]

    #[test]
    fn garbled_spec_is_an_error_naming_the_file_never_a_panic(text in garbled_spec()) {
        let source = SpecSource::Builtin("garbled".into());
        match Campaign::from_toml_str(&text, "garbled.toml", "garbled", None, source, None) {
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains("garbled.toml"), "{msg}");
                prop_assert!(e.is_input_error(), "{msg}");
            }
            Ok(c) => {
                for s in [0, c.samples() - 1] {
                    if let Err(e) = c.sample(s) {
                        let msg = e.to_string();
                        prop_assert!(msg.contains("garbled.toml"), "{msg}");
                        prop_assert!(msg.contains(&format!("sample {s}")), "{msg}");
                    }
                }
            }
        }
    }
}
