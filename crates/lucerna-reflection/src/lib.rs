//! The Phong reflection model (and Blinn–Phong) with point, directional and
//! spot lights and distance attenuation, in linear light.
//!
//! This crate answers one question: *what colour leaves a surface point
//! towards the eye?*, given a [`Material`], some [`Light`]s, the point, its
//! normal and the eye position. It is the lighting half of Lucerna; the
//! shading strategies (flat, Gouraud, Phong) differ only in where they call
//! [`shade()`] (one point) or [`shade_x4`] (four points at once, e.g. a 2 × 2
//! pixel quad).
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
//! f(d) = clamp(1 − (d/range)⁴, 0, 1) / (a + b·d + c·d²)   with a range (Attenuation::with_range)
//! ```
//!
//! `n` the unit normal, `l` the unit direction to the light, `v` the unit
//! direction to the eye, `d` the distance to the light; `ka, kd, ks, α,
//! emission` from the [`Material`], `La, Ld, Ls` from the [`Light`],
//! `(a, b, c)` its [`Attenuation`], `spot` its cone falloff ([`LightKind`]).
//! This is the seed lecture's equation with the two usual extensions it does
//! not spell out (emission and spot lights), plus glTF's optional light
//! range (KHR_lights_punctual's recommended window, 0 at and beyond it).
//!
//! # Written once, for one point, four or eight
//!
//! The equation is written once, generic over a private lane type: `f32` for
//! [`shade()`] / [`shade_terms`] and a [`glam::Vec4`] (SSE2 on x86-64) for
//! [`shade_x4`] / [`shade_terms_x4`], which take four points and normals as a
//! [`Vec3x4`]. Every branch of the scalar model is a lane mask in the 4-lane
//! one, and work is skipped where no lane needs it, so lane `i` of
//! `shade_x4` equals `shade` of lane `i` **bit for bit**, for every input.
//! The 4-lane form pays off where the four points are neighbours (a pixel
//! quad): their lanes mostly agree on which lights and lobes they see.
//! [`shade_x8`] evaluates eight points (two [`Vec3x4`]s, e.g. a run of eight
//! pixels) through the same code on a pair of `Vec4`s per value, with the
//! same guarantee: the per-light set-up is shared by eight lanes and the two
//! halves are independent chains the processor overlaps.
//!
//! # The specular power
//!
//! `max(r·v, 0)^α` uses the crate's own `pow`, not the platform's `powf`
//! (which is scalar and may differ between platforms): `2^(α·log2 x)` in
//! `f64`, with 16- and 32-entry tables and short polynomials, branch-free and
//! shared by both lane types. Its relative error against `f64::powf` is at
//! most 6.5e-8 (measured 5.94e-8, i.e. `x^α` correctly rounded to `f32`
//! except near ties) for `x ∈ (0, 1]`, `α ∈ [0, 10⁴]` wherever the result is
//! ≥ 1e-30; results below 2^-150 are 0. A test pins the bound and shows an
//! all-`f32` `exp2(α·log2 x)` failing it (6.2e-6).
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
//! Validation happens once, in [`Material::new`], [`Attenuation::new`],
//! [`Attenuation::with_range`] and [`Light::new`], which reject negative or
//! non-finite values, an attenuation that could divide by zero (`a = 0`), a
//! range that is not finite and positive, zero-length directions and bad
//! cone angles, each with a [`ReflectionError`] naming the field. After that,
//! [`shade()`] and [`shade_x4`] cannot fail; they never allocate, and a
//! material with `ks = 0` or a light with `Ls = 0` skips the specular power
//! (for the whole call); a light facing away from every point, or out of
//! range or outside its cone for all of them, costs no more than its ambient
//! term and the test.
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
//!
//! // Four points at once, bit for bit the same as four calls.
//! use lucerna_reflection::{Vec3x4, shade_x4};
//! let points = [Vec3::ZERO, Vec3::X, Vec3::Z, Vec3::new(1.0, 0.0, 1.0)];
//! let four = shade_x4(
//!     &material,
//!     &[lamp],
//!     Specular::Reflect,
//!     Vec3x4::from_array(points),
//!     Vec3x4::splat(Vec3::Y),
//!     Vec3::new(0.0, 5.0, 0.0),
//! );
//! assert_eq!(four.lane(0), color);
//! # Ok(())
//! # }
//! ```

#![forbid(unsafe_code)]

mod error;
mod lanes;
mod light;
mod material;
mod pow;
mod shade;

pub use error::ReflectionError;
pub use lanes::Vec3x4;
pub use light::{Attenuation, Light, LightKind};
pub use material::Material;
pub use shade::{ShadeTerms, Specular, shade, shade_terms, shade_terms_x4, shade_x4, shade_x8};
