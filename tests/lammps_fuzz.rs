//! Property test over the LAMMPS data reader: no input makes it panic. 3 x 1000 cases per run
//! (arbitrary text, character-level mutations of a real data file, random numbers in every
//! numeric token of it); every refusal names the file and a line within it (0: the file as a
//! whole), and every accepted file either fits the quick scenario or is refused the same way.

use grainspread::io::lammps_data;
use grainspread::scenario::{parse_str, QUICK_RON};
use proptest::prelude::*;

mod common;

const SMALL: &str = include_str!("data/small_pile.data");

fn check(text: &str) {
    let lines = text.lines().count();
    match lammps_data::parse(text, "fuzz.data") {
        Ok(d) => {
            let s = parse_str(QUICK_RON, "quick.ron").unwrap();
            if let Err(e) = d.to_scene_parts(&s, "fuzz.data") {
                assert_eq!(e.file, "fuzz.data");
                assert!(e.line <= lines, "line {} of {lines}: {e}", e.line);
                assert!(!e.message.is_empty());
            }
            // Whatever was accepted writes out and reads back.
            lammps_data::parse(&d.to_text(), "again.data").expect("our own output parses");
        }
        Err(e) => {
            assert_eq!(e.file, "fuzz.data");
            assert!(e.line <= lines, "line {} of {lines}: {e}", e.line);
            assert!(!e.message.is_empty());
        }
    }
}

text_fuzz_tests!(check, SMALL, 20_000, mutated_data_file_never_panics);

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn random_numbers_in_the_header_and_atoms_never_panic(
        picks in proptest::collection::vec((0usize..3000, common::fuzz_numbers()), 1..8)
    ) {
        // Replace whole numeric tokens, so the file keeps its shape and the values reach the checks.
        let mut tokens: Vec<Vec<String>> = SMALL
            .lines()
            .map(|l| l.split_whitespace().map(str::to_string).collect())
            .collect();
        let numeric: Vec<(usize, usize)> = tokens
            .iter()
            .enumerate()
            .flat_map(|(i, l)| {
                l.iter()
                    .enumerate()
                    .filter(|(_, t)| t.parse::<f64>().is_ok())
                    .map(move |(j, _)| (i, j))
            })
            .collect();
        for (k, v) in picks {
            let (i, j) = numeric[k % numeric.len()];
            tokens[i][j] = v;
        }
        let text: Vec<String> = tokens.iter().map(|l| l.join(" ")).collect();
        check(&text.join("\n"));
    }
}

#[test]
fn the_seed_file_itself_is_accepted() {
    // The mutations start from a file the reader accepts, so they probe the checks, not only the
    // first line.
    let d = lammps_data::parse(SMALL, "small_pile.data").unwrap();
    assert_eq!(d.atoms.len(), 296);
}
