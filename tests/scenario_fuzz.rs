//! Property test over the scenario parser: no input makes it panic. 3 x 1000 cases per run
//! (arbitrary text, byte-level mutations of quick.ron, random numbers in every numeric field);
//! every refusal names the file, and every accepted scenario round-trips.

use grainspread::scenario::{parse_str, QUICK_RON};
use proptest::prelude::*;

mod common;

fn check(text: &str) {
    match parse_str(text, "fuzz.ron") {
        Ok(s) => {
            let again =
                parse_str(&s.to_ron(), "resolved").expect("an accepted scenario round-trips");
            assert_eq!(s, again);
        }
        Err(e) => {
            assert!(e.to_string().starts_with("fuzz.ron"), "{e}");
            assert!(!e.message.is_empty());
        }
    }
}

text_fuzz_tests!(
    check,
    QUICK_RON,
    10_000,
    mutated_quick_scenario_never_panics
);

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn random_numbers_in_every_field_never_panic(values in proptest::collection::vec(common::fuzz_numbers(), 40)) {
        // Replace the k-th numeric literal of quick.ron by values[k].
        let mut out = String::new();
        let mut k = 0;
        let mut chars = QUICK_RON.char_indices().peekable();
        let bytes = QUICK_RON.as_bytes();
        while let Some((i, c)) = chars.next() {
            let prev_ident = i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
            if c.is_ascii_digit() && !prev_ident && !in_comment(QUICK_RON, i) {
                while let Some(&(_, d)) = chars.peek() {
                    if d.is_ascii_digit() || d == '.' || d == 'e' || d == '-' { chars.next(); } else { break; }
                }
                out.push_str(&values[k % values.len()]);
                k += 1;
            } else {
                out.push(c);
            }
        }
        check(&out);
    }
}

fn in_comment(text: &str, i: usize) -> bool {
    let line_start = text[..i].rfind('\n').map_or(0, |p| p + 1);
    text[line_start..i].contains("//")
}
