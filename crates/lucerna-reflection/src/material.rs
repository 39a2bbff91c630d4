//! [`Material`]: the surface side of the reflection model.

use glam::Vec3;

use crate::error::{ReflectionError, check_color};

/// The reflectances of a surface: ambient `ka`, diffuse `kd`, specular `ks`
/// (each per RGB channel, linear), the shininess exponent α and an emitted
/// colour.
///
/// Built through [`Material::new`], which rejects negative or non-finite
/// values; a `Material` is therefore always safe to [`shade()`](crate::shade())
/// with. Reflectances above 1 are allowed (the model is unclamped).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    ka: Vec3,
    kd: Vec3,
    ks: Vec3,
    shininess: f32,
    emission: Vec3,
    /// [`crate::pow::zero_below`] of `shininess`: specular cosines at or
    /// below it give a lobe of exactly 0, so the power is skipped there.
    lobe_cutoff: f32,
}

impl Material {
    /// Builds a material, checking that every colour component and the
    /// shininess are finite and non-negative.
    ///
    /// # Errors
    /// [`ReflectionError::InvalidColor`] naming `"ka"`, `"kd"`, `"ks"` or
    /// `"emission"`, or [`ReflectionError::InvalidShininess`].
    pub fn new(
        ka: Vec3,
        kd: Vec3,
        ks: Vec3,
        shininess: f32,
        emission: Vec3,
    ) -> Result<Self, ReflectionError> {
        if !(shininess.is_finite() && shininess >= 0.0) {
            return Err(ReflectionError::InvalidShininess { value: shininess });
        }
        Ok(Self {
            ka: check_color("ka", ka)?,
            kd: check_color("kd", kd)?,
            ks: check_color("ks", ks)?,
            shininess,
            emission: check_color("emission", emission)?,
            lobe_cutoff: crate::pow::zero_below(shininess),
        })
    }

    /// The ambient reflectance `ka`.
    #[must_use]
    pub fn ka(&self) -> Vec3 {
        self.ka
    }

    /// The diffuse reflectance `kd`.
    #[must_use]
    pub fn kd(&self) -> Vec3 {
        self.kd
    }

    /// The specular reflectance `ks`.
    #[must_use]
    pub fn ks(&self) -> Vec3 {
        self.ks
    }

    /// The shininess exponent α of the specular lobe.
    #[must_use]
    pub fn shininess(&self) -> f32 {
        self.shininess
    }

    /// The emitted colour, added once per shaded point whatever the lights.
    #[must_use]
    pub fn emission(&self) -> Vec3 {
        self.emission
    }

    /// Whether the material reflects any specular light (`ks` is not zero).
    ///
    /// [`shade()`](crate::shade()) skips the specular power entirely when this is
    /// false; strategies may use it to skip work of their own (e.g. an eye
    /// vector).
    #[must_use]
    pub fn has_specular(&self) -> bool {
        self.ks.cmpgt(Vec3::ZERO).any()
    }

    /// The specular cosine at or below which the lobe `cos^α` is exactly 0
    /// in the crate's `pow` (it underflows below 2^-150); 0 for small α.
    #[inline]
    pub(crate) fn lobe_cutoff(&self) -> f32 {
        self.lobe_cutoff
    }
}

impl Default for Material {
    /// OpenGL's fixed-function default material (`glMaterial`): `ka` = 0.2,
    /// `kd` = 0.8, `ks` = 0, shininess 0, no emission: a matte light grey.
    fn default() -> Self {
        Self {
            ka: Vec3::splat(0.2),
            kd: Vec3::splat(0.8),
            ks: Vec3::ZERO,
            shininess: 0.0,
            emission: Vec3::ZERO,
            lobe_cutoff: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn getters_return_what_was_given() {
        let m = Material::new(
            Vec3::new(0.1, 0.2, 0.3),
            Vec3::new(0.4, 0.5, 0.6),
            Vec3::new(0.7, 0.8, 0.9),
            32.0,
            Vec3::new(0.0, 0.01, 0.02),
        )
        .unwrap();
        assert_eq!(m.ka(), Vec3::new(0.1, 0.2, 0.3));
        assert_eq!(m.kd(), Vec3::new(0.4, 0.5, 0.6));
        assert_eq!(m.ks(), Vec3::new(0.7, 0.8, 0.9));
        assert_eq!(m.shininess(), 32.0);
        assert_eq!(m.emission(), Vec3::new(0.0, 0.01, 0.02));
        assert!(m.has_specular());
        assert!(!Material::default().has_specular());
    }

    #[test]
    fn invalid_values_are_rejected_by_name() {
        let ok = Vec3::splat(0.5);
        let bad = Vec3::new(0.5, -0.1, 0.5);
        let cases = [
            (Material::new(bad, ok, ok, 1.0, ok), "ka"),
            (Material::new(ok, bad, ok, 1.0, ok), "kd"),
            (Material::new(ok, ok, bad, 1.0, ok), "ks"),
            (Material::new(ok, ok, ok, 1.0, bad), "emission"),
        ];
        for (result, field) in cases {
            assert_eq!(
                result,
                Err(ReflectionError::InvalidColor { field, value: bad })
            );
        }
        for shininess in [-1.0, f32::NAN, f32::INFINITY] {
            assert!(matches!(
                Material::new(ok, ok, ok, shininess, ok),
                Err(ReflectionError::InvalidShininess { .. })
            ));
        }
        assert!(Material::new(ok, ok, ok, 0.0, ok).is_ok());
        assert!(Material::new(ok, ok, ok, 1e4, ok).is_ok());
    }
}
