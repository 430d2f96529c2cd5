use thiserror::Error;

/// Why a curve, material, constraint set or state was refused.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ModelError {
    #[error("{what} is not a finite number (NaN or infinite)")]
    NonFinite { what: String },
    #[error("a {} curve needs at least {min} vertices, found {count}", if *.closed { "closed" } else { "open" })]
    TooFewVertices { count: usize, closed: bool, min: usize },
    #[error("segment {segment} (vertex {from} to vertex {to}) has zero length: remove the repeated point")]
    ZeroLengthSegment { segment: usize, from: usize, to: usize },
    #[error("{what} names vertex {vertex}, but the curve has {count} vertices (0 to {})", .count.saturating_sub(1))]
    VertexOutOfRange { vertex: usize, count: usize, what: &'static str },
    #[error("contradictory constraints: {dof} of vertex {vertex} is held at {first} and at {second}")]
    Contradictory { vertex: usize, dof: &'static str, first: f64, second: f64 },
    #[error("material constant {name} must be a positive number, found {value}")]
    NonPositiveMaterial { name: &'static str, value: f64 },
    #[error("the state has {found} vertices, the curve {expected}")]
    StateSize { expected: usize, found: usize },
}
