use thiserror::Error;

/// Why a curve, material, constraint set or state was refused.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ModelError {
    #[error("{what} is not a finite number (NaN or infinite)")]
    NonFinite { what: String },
    #[error("{} curve needs at least {min} vertices, found {count}", if *.closed { "a closed" } else { "an open" })]
    TooFewVertices { count: usize, closed: bool, min: usize },
    #[error("segment {segment} (vertex {from} to vertex {to}) has zero length{}: remove the repeated point", if *.length > 0.0 { format!(" against the curve's size ({:e} long, the curve {:e} across)", .length, .size) } else { String::new() })]
    ZeroLengthSegment { segment: usize, from: usize, to: usize, length: f64, size: f64 },
    #[error("segment {segment} (vertex {from} to vertex {to}) is too long to compute with: its length overflows")]
    OverflowingSegment { segment: usize, from: usize, to: usize },
    #[error("the state puts vertices {from} and {to} at the same point: their element's chord has zero length, its turn and forces are undefined; move one of them")]
    CoincidentState { from: usize, to: usize },
    #[error("the constraints hold vertices {from} and {to} at the same point: the segment joining them cannot shrink to nothing; move one of them")]
    CoincidentConstraints { from: usize, to: usize },
    /// A coordinate or rotation so large that its rounding (a few `eps`
    /// of it) is not small against what it must resolve.
    #[error("{what} is {value:e}: beyond ±{limit:.1e} {why}")]
    Unresolvable { what: String, value: f64, limit: f64, why: &'static str },
    #[error("{what} names vertex {vertex}, but the curve has {count} vertices (0 to {})", .count.saturating_sub(1))]
    VertexOutOfRange { vertex: usize, count: usize, what: &'static str },
    #[error("contradictory constraints: {dof} of vertex {vertex} is held at {first} and at {second}")]
    Contradictory { vertex: usize, dof: &'static str, first: f64, second: f64 },
    #[error("material constant {name} must be a positive number, found {value}")]
    NonPositiveMaterial { name: &'static str, value: f64 },
    #[error("the state has {found} vertices, the curve {expected}")]
    StateSize { expected: usize, found: usize },
}
