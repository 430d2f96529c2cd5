//! Whatever the bytes, SVG import never panics: random documents, random
//! path data and random transforms either import or return an error.

use flexcurve::svg::{ImportOptions, import};
use proptest::prelude::*;

const PIECES: &[&str] = &[
    "M",
    "m",
    "L",
    "l",
    "H",
    "v",
    "C",
    "c",
    "S",
    "Q",
    "q",
    "T",
    "A",
    "a",
    "Z",
    "z",
    " ",
    ",",
    "0",
    "1",
    "-2.5",
    "1e999",
    "-1e308",
    "1e-320",
    "NaN",
    "10",
    "0 0",
    "1 1 0 1 0",
    "3,4",
    ".5",
    "-",
    "e",
];
const TRANSFORMS: &[&str] = &[
    "",
    "translate(3 4)",
    "scale(0)",
    "scale(1e308)",
    "rotate(90)",
    "matrix(0 0 0 0 0 0)",
    "skewX(90)",
    "matrix(1 0 0 1 1e308 0)",
    "scale(-1, 2)",
    "rotate(45 1 1)",
];

fn exercise(doc: &str, n: usize) {
    for vertices in [0, 1, 2, 3, n] {
        match import(doc, &ImportOptions::new(vertices)) {
            Ok(c) => {
                assert_eq!(c.points.len(), vertices);
                assert!(c.points.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_path_data_never_panics(
        pieces in proptest::collection::vec(0..PIECES.len(), 0..30),
        t in 0..TRANSFORMS.len(),
        n in 2..200usize,
    ) {
        let d: Vec<&str> = pieces.iter().map(|&i| PIECES[i]).collect();
        let doc = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\"><g transform=\"{}\"><path d=\"M0 0 {}\"/></g></svg>",
            TRANSFORMS[t],
            d.join(" ")
        );
        exercise(&doc, n);
    }

    #[test]
    fn random_documents_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let mut doc = b"<svg><path d=\"".to_vec();
        doc.extend_from_slice(&bytes);
        exercise(&String::from_utf8_lossy(&doc), 10);
        exercise(&String::from_utf8_lossy(&bytes), 10);
    }
}
