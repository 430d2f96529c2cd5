//! The SVG `transform` attribute: a list of `matrix(a b c d e f)`,
//! `translate(x [y])`, `scale(x [y])`, `rotate(angle [cx cy])` (degrees),
//! `skewX(angle)` and `skewY(angle)`, separated by spaces or commas, applied
//! right to left (the last one acts first), as in SVG 1.1 section 7.6.
//! kurbo parses path data but not this list, and the grammar is small.

use kurbo::Affine;

/// Parses a transform list into one affine map.
pub fn parse_transform(text: &str) -> Result<Affine, String> {
    let mut total = Affine::IDENTITY;
    let mut rest = text.trim_start_matches(|c: char| c.is_whitespace() || c == ',');
    while !rest.is_empty() {
        let open = rest
            .find('(')
            .ok_or_else(|| format!("expected `name(...)` at \"{rest}\""))?;
        let name = rest[..open].trim();
        let close = rest[open..]
            .find(')')
            .ok_or_else(|| format!("missing `)` after \"{name}(\""))?
            + open;
        let args: Vec<f64> = rest[open + 1..close]
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.parse::<f64>()
                    .map_err(|_| format!("\"{s}\" is not a number in {name}(...)"))
            })
            .collect::<Result<_, _>>()?;
        if let Some(bad) = args.iter().find(|v| !v.is_finite()) {
            return Err(format!("{bad} is not a finite number in {name}(...)"));
        }
        let count = |ok: &[usize]| {
            if ok.contains(&args.len()) {
                Ok(())
            } else {
                Err(format!(
                    "{name}(...) takes {ok:?} numbers, found {}",
                    args.len()
                ))
            }
        };
        let t = match name {
            "matrix" => {
                count(&[6])?;
                Affine::new([args[0], args[1], args[2], args[3], args[4], args[5]])
            }
            "translate" => {
                count(&[1, 2])?;
                Affine::translate((args[0], args.get(1).copied().unwrap_or(0.0)))
            }
            "scale" => {
                count(&[1, 2])?;
                Affine::scale_non_uniform(args[0], args.get(1).copied().unwrap_or(args[0]))
            }
            "rotate" => {
                count(&[1, 3])?;
                let a = args[0].to_radians();
                if args.len() == 3 {
                    Affine::rotate_about(a, (args[1], args[2]))
                } else {
                    Affine::rotate(a)
                }
            }
            "skewX" => {
                count(&[1])?;
                Affine::skew(args[0].to_radians().tan(), 0.0)
            }
            "skewY" => {
                count(&[1])?;
                Affine::skew(0.0, args[0].to_radians().tan())
            }
            _ => return Err(format!("unknown transform \"{name}\"")),
        };
        total *= t;
        rest = rest[close + 1..].trim_start_matches(|c: char| c.is_whitespace() || c == ',');
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::Point;

    fn close(a: Point, b: Point) -> bool {
        (a - b).hypot() < 1e-12
    }

    #[test]
    fn lists_apply_right_to_left() {
        // translate(10,0) scale(2): scale first, then translate.
        let t = parse_transform("translate(10,0) scale(2)").unwrap();
        assert!(close(t * Point::new(1.0, 1.0), Point::new(12.0, 2.0)));
        let t = parse_transform("matrix(1 0 0 1 5 6)").unwrap();
        assert!(close(t * Point::new(1.0, 1.0), Point::new(6.0, 7.0)));
        // rotate 90 degrees about (1, 0): (2, 0) -> (1, 1)
        let t = parse_transform(" rotate(90, 1 0) ").unwrap();
        assert!(close(t * Point::new(2.0, 0.0), Point::new(1.0, 1.0)));
        let t = parse_transform("skewX(45)").unwrap();
        assert!(close(t * Point::new(0.0, 1.0), Point::new(1.0, 1.0)));
        let t = parse_transform("scale(2, 3)").unwrap();
        assert!(close(t * Point::new(1.0, 1.0), Point::new(2.0, 3.0)));
        assert_eq!(parse_transform("").unwrap(), Affine::IDENTITY);
    }

    #[test]
    fn errors_say_what_is_wrong() {
        assert!(
            parse_transform("wobble(1)")
                .unwrap_err()
                .contains("unknown transform")
        );
        assert!(
            parse_transform("scale(1 2 3)")
                .unwrap_err()
                .contains("takes")
        );
        assert!(
            parse_transform("translate(1e999)")
                .unwrap_err()
                .contains("finite")
        );
        assert!(
            parse_transform("translate(1")
                .unwrap_err()
                .contains("missing")
        );
        assert!(
            parse_transform("translate(a)")
                .unwrap_err()
                .contains("not a number")
        );
    }
}
