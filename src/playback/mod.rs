//! Key scripts and headless playback: a script of keys and directives
//! (see [`script`]) replayed through the editor's own run loop on a
//! ratatui `TestBackend`.

pub mod script;

pub use script::{Script, ScriptError, Step};
