//! Unit tests that need crate internals (the deliberately broken edge rules).

mod outcode;
mod paths;
mod support;
mod watertight;
