//! Unit tests that need crate internals (the deliberately broken edge rules).

mod batches;
mod binning;
mod bounds;
mod depth;
mod edges;
mod outcode;
mod packed;
mod paths;
mod per_primitive;
mod reorder;
mod resolve_rows;
mod support;
mod tile_rows;
mod tiny;
mod watertight;
