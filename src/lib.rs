//! flexcurve: a terminal curve editor in which a planar curve bends like an
//! elastic rod, after R. Zayer, "A nonlinear static approach for curve
//! editing".
//!
//! Data flows one way: scene file -> [`model`] -> [`solver`] -> view. The
//! model and the solver are headless: they build and test with
//! `--no-default-features`, without any terminal crate or serde_json.

pub mod model;
pub mod solver;
pub mod bench;
/// Image warping along the curve (headless; PNG files with `app`).
pub mod warp;

#[cfg(feature = "app")]
pub mod scene;
#[cfg(feature = "app")]
pub mod cli;
#[cfg(feature = "app")]
pub mod playback;
#[cfg(feature = "app")]
pub mod app;
#[cfg(feature = "app")]
pub mod svg;
