//! The Phong reflection model (and Blinn–Phong) with point, directional and
//! spot lights and distance attenuation, in linear light.
//!
//! This crate answers one question: *what colour leaves a surface point
//! towards the eye?*, given a [`Material`], some [`Light`]s, the point, its
//! normal and the eye position. It is the lighting half of Lucerna; the
//! shading strategies (flat, Gouraud, Phong) differ only in where they call
//! [`shade`].
//!
//! It is **not** a renderer: it knows nothing of triangles, interpolation,
//! images, clamping or sRGB. And like every local reflection model it cannot
//! represent shadows or penumbra, indirect reflections (global illumination),
//! heterogeneous materials, rough and irregular surfaces, depth of field,
//! motion blur, optical distortions, natural phenomena or natural lighting:
//! each light reaches every point that faces it.
//!
//! # The model
//!
//! Per RGB channel, in linear light, summed over the lights:
//!
//! ```text
//! I = emission + Σ_lights [ ka·La + f(d)·spot·( kd·Ld·max(n·l, 0) + ks·Ls·max(r·v, 0)^α ) ]
//!
//! f(d) = 1 / (a + b·d + c·d²)      r = 2(n·l)n − l      (Specular::Reflect, the default)
//!                                  or max(n·h, 0)^α, h = normalize(l + v)   (Specular::Halfway)
//! ```
//!
//! `n` the unit normal, `l` the unit direction to the light, `v` the unit
//! direction to the eye, `d` the distance to the light; `ka, kd, ks, α,
//! emission` from the [`Material`], `La, Ld, Ls` from the [`Light`],
//! `(a, b, c)` its [`Attenuation`], `spot` its cone falloff ([`LightKind`]).
//! This is the seed lecture's equation with the two usual extensions it does
//! not spell out (emission and spot lights).
//!
//! # Conventions
//!
//! * **Ambient is per light and not attenuated**, exactly as the seed writes
//!   it; this holds for point and spot lights alike (OpenGL, unlike the seed,
//!   attenuates it). There is no separate scene ambient: give a light an
//!   ambient colour, or use emission.
//! * **Emission is added once** per point, not per light.
//! * **The specular term is zero where n·l ≤ 0**: a light behind the surface
//!   contributes exactly its ambient term.
//! * **Directional lights are not attenuated**; [`LightKind::Directional`]'s
//!   direction is the way the light *travels*.
//! * **Spot falloff** is `smoothstep(cos outer, cos inner, cos θ)`, the cubic
//!   `3t² − 2t³`; a hard edge when the two angles are equal.
//! * **The output is unclamped linear RGB** ([`glam::Vec3`]); clamping,
//!   exposure and encoding belong to whoever writes the image.
//! * The diffuse term is Lambert's `kd·Ld·(n·l)` without a 1/π factor and the
//!   specular lobe is not normalised: this is the classic model, not a
//!   physically based one.
//!
//! # Degenerate cases (all defined, none NaN)
//!
//! * **Light on the surface (d = 0)**: the direction to the light is
//!   undefined, so the point is lit head-on along its normal (`n·l = 1` for a
//!   unit normal, `r = n`) with `f(0) = 1/a`, and a spot counts as fully on
//!   at its apex.
//! * **Zero normal**: ambient and emission only. The normal is used as given,
//!   never renormalised (so a caller can measure the cost of not
//!   renormalising).
//! * **Eye on the surface point**: `v` is undefined, so there is no specular.
//! * **α = 0**: `max(r·v, 0)^0 = 1` wherever n·l > 0 (IEEE `0^0 = 1`), i.e.
//!   the specular term becomes `ks·Ls·f(d)·spot`. Any finite α ≥ 0 is fine;
//!   the cosine is clamped to [0, 1] so the power never exceeds 1.
//! * Values too large for f32 become `+inf`, never NaN: for finite arguments
//!   the result never contains a NaN.
//!
//! Validation happens once, in [`Material::new`], [`Attenuation::new`] and
//! [`Light::new`], which reject negative or non-finite values, an attenuation
//! that could divide by zero (`a = 0`), zero-length directions and bad cone
//! angles, each with a [`ReflectionError`] naming the field. After that,
//! [`shade`] cannot fail; it never allocates, and a material with `ks = 0` or
//! a light with `Ls = 0` skips the specular power.
//!
//! # Example
//!
//! ```
//! use glam::Vec3;
//! use lucerna_reflection::{Attenuation, Light, LightKind, Material, Specular, shade};
//!
//! # fn main() -> Result<(), lucerna_reflection::ReflectionError> {
//! let material = Material::new(
//!     Vec3::splat(0.1),            // ka
//!     Vec3::new(0.8, 0.4, 0.2),    // kd
//!     Vec3::splat(0.5),            // ks
//!     32.0,                        // shininess α
//!     Vec3::ZERO,                  // emission
//! )?;
//! let lamp = Light::new(
//!     LightKind::Point {
//!         position: Vec3::new(0.0, 2.0, 0.0),
//!         attenuation: Attenuation::new(1.0, 0.09, 0.032)?,
//!     },
//!     Vec3::splat(0.2), // La
//!     Vec3::ONE,        // Ld
//!     Vec3::ONE,        // Ls
//! )?;
//! // A horizontal surface under the lamp, seen from straight above.
//! let color = shade(
//!     &material,
//!     &[lamp],
//!     Specular::Reflect,
//!     Vec3::ZERO,
//!     Vec3::Y,
//!     Vec3::new(0.0, 5.0, 0.0),
//! );
//! // ka·La + (kd·Ld + ks·Ls) / (1 + 0.09·2 + 0.032·4)
//! let expected = 0.1 * 0.2 + (0.8 + 0.5) / 1.308;
//! assert!((color.x - expected).abs() < 1e-6);
//! # Ok(())
//! # }
//! ```

#![forbid(unsafe_code)]

mod error;
mod light;
mod material;
mod shade;

pub use error::ReflectionError;
pub use light::{Attenuation, Light, LightKind};
pub use material::Material;
pub use shade::{ShadeTerms, Specular, shade, shade_terms};
