//! Unit tests that need crate internals (the deliberately broken edge rules).

mod depth;
mod edges;
mod outcode;
mod packed;
mod paths;
mod reorder;
mod resolve_rows;
mod support;
mod watertight;
