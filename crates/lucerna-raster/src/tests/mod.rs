//! Unit tests that need crate internals (the deliberately broken edge rules).

mod support;
mod watertight;
