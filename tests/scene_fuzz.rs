//! Whatever the bytes, reading a scene never panics: random bytes and
//! mutated valid scenes go through `Scene::parse_bytes`, `Scene::read`
//! (parse + build) and the solver's construction; each either succeeds or
//! returns an error with a non-empty message.

use flexcurve::scene::Scene;
use flexcurve::solver::Solver;
use proptest::prelude::*;

const SEEDS: &[&str] = &[
    include_str!("data/contract.json"),
    r#"{ "version": 1, "curve": { "shape": "star", "vertices": 20, "tips": 5, "outer": 3, "inner": 1 },
  "constraints": [ { "vertex": 3, "x": 1 } ], "extra": { "a": [1, 2] } }"#,
    r#"{ "version": 1, "curve": { "shape": "spiral", "vertices": 30, "outer": 4, "turns": 2 },
  "state": { "points": [[0, 0]], "theta": [0] }, "report": { "converged": true, "iterations": 1, "residual": 0 } }"#,
    r#"{ "version": 1, "curve": { "shape": "polygon", "vertices": 12, "sides": 4, "radius": 2, "rotation": 0.3 } }"#,
    r#"{ "version": 1, "curve": { "shape": "sine", "vertices": 25, "length": 10, "amplitude": 1, "periods": 3 },
  "loads": [ { "vertex": 24, "moment": 2 } ] }"#,
];

const TOKENS: &[&str] = &[
    "1e999",
    "-1e999",
    "1e308",
    "-0",
    "0",
    "-1",
    "18446744073709551616",
    "999999",
    "1e6",
    "\"",
    "[",
    "]",
    "{",
    "}",
    ",",
    ":",
    "null",
    "true",
    "\"NaN\"",
    "\"x\"",
    "3.5",
    "\\u0000",
    "\u{00e9}",
    "2",
    "100000000",
];

fn exercise(bytes: &[u8]) {
    match Scene::parse_bytes(bytes) {
        Err(e) => assert!(!e.to_string().is_empty()),
        Ok(_) => {
            let text = std::str::from_utf8(bytes).expect("parsed, so UTF-8");
            match Scene::read(text) {
                Err(e) => assert!(!e.to_string().is_empty()),
                Ok((scene, loaded)) => {
                    let _ = Solver::for_problem(&loaded.problem);
                    // Whatever was accepted writes and reads back the same.
                    let again = Scene::parse(&scene.to_json()).expect("a written scene reads back");
                    assert_eq!(again, scene);
                }
            }
        }
    }
}

#[derive(Clone, Debug)]
enum Mutation {
    Insert(usize, usize),
    Replace(usize, usize, usize),
    Delete(usize, usize),
    Duplicate(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(a, t)| Mutation::Insert(a, t)),
        (any::<usize>(), 1..6usize, 0..TOKENS.len())
            .prop_map(|(a, l, t)| Mutation::Replace(a, l, t)),
        (any::<usize>(), 1..12usize).prop_map(|(a, l)| Mutation::Delete(a, l)),
        (any::<usize>(), 1..30usize).prop_map(|(a, l)| Mutation::Duplicate(a, l)),
    ]
}

fn apply(text: &str, muts: &[Mutation]) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    for m in muts {
        let n = b.len().max(1);
        match *m {
            Mutation::Insert(a, t) => {
                let at = a % n;
                b.splice(at..at, TOKENS[t].bytes());
            }
            Mutation::Replace(a, l, t) => {
                let at = a % n;
                let end = (at + l).min(b.len());
                b.splice(at.min(b.len())..end, TOKENS[t].bytes());
            }
            Mutation::Delete(a, l) => {
                let at = (a % n).min(b.len());
                let end = (at + l).min(b.len());
                b.drain(at..end);
            }
            Mutation::Duplicate(a, l) => {
                let at = (a % n).min(b.len());
                let end = (at + l).min(b.len());
                let piece: Vec<u8> = b[at..end].to_vec();
                b.splice(end..end, piece);
            }
        }
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        exercise(&bytes);
    }

    #[test]
    fn mutated_scenes_never_panic(seed in 0..SEEDS.len(), muts in proptest::collection::vec(mutation(), 1..6)) {
        exercise(&apply(SEEDS[seed], &muts));
    }
}

#[test]
fn the_seeds_themselves_are_accepted_or_cleanly_refused() {
    for s in SEEDS {
        exercise(s.as_bytes());
    }
    // The first four are valid; the spiral's state has the wrong size.
    assert!(Scene::read(SEEDS[0]).is_ok());
    assert!(Scene::read(SEEDS[1]).is_ok());
    assert!(
        Scene::read(SEEDS[2])
            .unwrap_err()
            .to_string()
            .contains("state.points")
    );
    assert!(Scene::read(SEEDS[3]).is_ok());
    assert!(Scene::read(SEEDS[4]).is_ok());
}
