//! Ground truth for lucerna: a ray caster that renders the same scene,
//! through the same camera and with the same reflection function as the
//! rasterizer, so that its images can be compared with the rasterizer's
//! pixel for pixel.
//!
//! * **Surfaces** ([`Shape`]): a sphere, an ellipsoid and a ring torus with
//!   *exact* normals (the torus through a robust quartic solver in `f64`:
//!   roots isolated by the derivatives' roots, then safeguarded Newton), and
//!   arbitrary triangle meshes through an [obvhs](https://docs.rs/obvhs)
//!   CWBVH (built once) with a watertight `f64` ray–triangle test
//!   (Woop–Benthin–Wald, as in pbrt-v4) and the vertex normals interpolated
//!   at the hit with its barycentrics and renormalised. Each surface has a
//!   `lucerna_reflection::Material` and an object-to-world transform.
//! * **Camera**: the ray through image position `(px, py)` is the
//!   unprojection of NDC `(2·px/w − 1, 1 − 2·py/h)` at z = −1 and z = +1 by
//!   the inverse of `lucerna_shading::Camera::clip_from_world(w / h)`;
//!   pixel `(x, y)`'s centre is `(x + 0.5, y + 0.5)` and `y = 0` is the top
//!   row ([`PrimaryRays`]). Hits are limited to the segment between the
//!   near and far planes, exactly what the rasterizer's clipping keeps.
//! * **Shading**: `lucerna_reflection::shade` at the hit with the camera's
//!   eye, the same call the rasterizer's Phong path makes; two-sided
//!   lighting and culling mean what they mean there.
//! * **Sampling** ([`TraceOptions`]): k × k stratified samples per pixel,
//!   k = 1..=16, centred in their cells by default (the rasterizer's
//!   supersampling points) or jittered from a seed. Each sample is shaded,
//!   clamped to [0, 1] and box-filtered in linear light; [`TraceImage`]
//!   holds the linear image and a per-pixel count of the samples that hit,
//!   whose "all samples hit" mask is the interior of the accuracy protocol.
//!   Rows run in parallel with rayon; the result is bit-identical for any
//!   thread count.
//! * [`difference`] measures linear and sRGB-code RMSE and maxima on all
//!   pixels and on an interior mask; [`protocol`] builds the reference scene
//!   of the accuracy notes (§2.1).
//!
//! What this crate is NOT: not a path tracer. It computes direct lighting
//! only, with no shadows, no reflections, no indirect light and no area
//! lights: the same local model as the rasterizer, so that a difference
//! between the two images is geometry and interpolation, nothing else. It
//! is built for accuracy, not speed (everything in `f64`, one ray per
//! sample), and it reads and writes no files.
//!
//! ```
//! use lucerna_trace::{protocol, TraceOptions};
//!
//! let tracer = protocol::analytic_sphere();
//! let options = TraceOptions { width: 32, height: 32, samples_per_axis: 2, ..TraceOptions::default() };
//! let image = tracer.render(&options).unwrap();
//! assert!(image.is_interior(16, 16) && !image.is_interior(0, 0));
//! ```

#![forbid(unsafe_code)]

mod compare;
mod error;
mod mesh;
pub mod protocol;
mod ray;
mod roots;
mod surface;
mod tracer;

pub use compare::{Difference, difference};
pub use error::TraceError;
pub use ray::{PrimaryRays, Ray};
pub use surface::{Shape, Surface};
pub use tracer::{Hit, SamplePattern, TraceImage, TraceOptions, Tracer, interior_in_both};

/// The largest number of samples per pixel along each axis (16 × 16 = 256
/// samples per pixel).
pub const MAX_SAMPLES_PER_AXIS: u32 = 16;

/// The distance from `point` to the torus `(major_radius, minor_radius)`
/// around the y axis through the origin: the residual by which a torus hit
/// is judged (the solver keeps it below 1e-9 of the major radius).
#[must_use]
pub fn torus_residual(point: glam::DVec3, major_radius: f64, minor_radius: f64) -> f64 {
    surface::torus_distance(point, major_radius, minor_radius)
}

#[cfg(test)]
mod tests;
