//! Flat, Gouraud and Phong shading of triangle meshes on the lucerna
//! rasterizer, with cameras, supersampling and sRGB output.
//!
//! This crate turns a render-ready [`Scene`] (meshes in object space with
//! materials and world transforms, lights, an optional [`Camera`]) into a
//! [`Frame`]: [`render()`] runs the vertex stage, one draw call on
//! `lucerna_raster` and the fragment stage, and returns 8-bit pixels plus
//! per-stage [`StageTimings`]. The three [`Method`]s differ only in *where*
//! they call the one reflection function, [`lucerna_reflection::shade`]:
//! once per face (flat), once per vertex (Gouraud) or once per visible pixel
//! (Phong, through the rasterizer's deferred visibility mode).
//!
//! Colour is linear `glam::Vec3` until the output encoding ([`Encoding`]:
//! the exact piecewise sRGB curve by default, or linear). Without
//! supersampling the fragment stage writes the encoded pixel directly;
//! supersampling (2×2, 3×3, 4×4) and [`render_linear`] go through a linear
//! f32 frame. [`render_into`] renders into an existing [`Frame`], reusing
//! its memory (frame after frame without a fresh 8 MB allocation at 1080p).
//!
//! What this crate is NOT: it parses no files (that is `lucerna-scene`),
//! writes no images (the `lucerna` CLI), rasterizes nothing itself
//! (`lucerna-raster`) and writes the reflection equation nowhere
//! (`lucerna-reflection`). It does no shadows, textures or global
//! illumination.
//!
//! ```
//! use lucerna_shading::{bench_scenes::AnchorSphere, render, Method, RenderOptions};
//!
//! let scene = AnchorSphere::LowPoly.scene();
//! let options = RenderOptions { width: 64, height: 36, method: Method::Phong, ..RenderOptions::default() };
//! let frame = render(&scene, &options);
//! assert_eq!(frame.pixels.len(), 64 * 36);
//! ```

#![forbid(unsafe_code)]

mod adaptive;
pub mod bench_scenes;
mod camera;
mod encode;
mod frame;
mod options;
mod render;
mod scene;

pub use camera::{Camera, DEFAULT_FOV_Y_DEGREES};
pub use encode::{Encoding, linear_from_srgb, linear8, srgb_from_linear, srgb8, srgb8_reference};
pub use frame::{Frame, StageTimings};
pub use options::{
    FlatNormal, MAX_DIMENSION, MAX_SSAA, Method, OptionsError, ParseMethodError, RenderOptions,
};
pub use render::{
    Variant, encode_frame, render, render_into, render_linear, render_linear_into, render_variant,
    scene_camera,
};
pub use scene::{Object, Scene};

#[cfg(test)]
mod tests;
