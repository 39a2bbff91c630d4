//! Lights: [`Attenuation`], [`LightKind`] and [`Light`].

use core::f32::consts::FRAC_PI_2;

use glam::Vec3;

use crate::error::{ReflectionError, check_color};
use crate::lanes::{Direction, Lanes, Mask, V3, unit_and_length};

/// Distance attenuation `f(d) = 1/(a + b·d + c·d²)` with constant `a`,
/// linear `b` and quadratic `c` coefficients, optionally cut off at a range
/// (KHR_lights_punctual's `range`): then
/// `f(d) = clamp(1 − (d/range)⁴, 0, 1) / (a + b·d + c·d²)`, the window the
/// extension recommends, which is 1 at the light and reaches 0 smoothly at
/// `range` (and stays 0 beyond it).
///
/// [`Attenuation::new`] requires all three to be finite and non-negative and
/// `a > 0`. Then the denominator is at least `a > 0` for every d ≥ 0, so the
/// factor is finite, positive at every finite distance (inside the range, if
/// one is set) and non-increasing in d. (With `a = 0` the denominator is 0 at
/// d = 0, where a light touches the surface, so it is rejected even when `b`
/// or `c` is positive.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    constant: f32,
    linear: f32,
    quadratic: f32,
    range: Option<f32>,
}

impl Attenuation {
    /// No attenuation: `(a, b, c) = (1, 0, 0)`, `f(d) = 1`. OpenGL's default.
    pub const NONE: Self = Self {
        constant: 1.0,
        linear: 0.0,
        quadratic: 0.0,
        range: None,
    };

    /// Builds `1/(constant + linear·d + quadratic·d²)`.
    ///
    /// # Errors
    /// [`ReflectionError::InvalidAttenuation`] naming the coefficient that is
    /// negative or non-finite, or [`ReflectionError::ZeroConstantAttenuation`]
    /// when `constant` is zero.
    pub fn new(constant: f32, linear: f32, quadratic: f32) -> Result<Self, ReflectionError> {
        for (field, value) in [
            ("constant", constant),
            ("linear", linear),
            ("quadratic", quadratic),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ReflectionError::InvalidAttenuation { field, value });
            }
        }
        if constant == 0.0 {
            return Err(ReflectionError::ZeroConstantAttenuation);
        }
        Ok(Self {
            constant,
            linear,
            quadratic,
            range: None,
        })
    }

    /// The same attenuation, cut off at `range`: the factor is multiplied by
    /// the window `clamp(1 − (d/range)⁴, 0, 1)`, so it is 0 at and beyond
    /// `range` (a light with a range skips every point it cannot reach).
    ///
    /// # Errors
    /// [`ReflectionError::InvalidAttenuation`] naming `"range"` when `range`
    /// is not finite and positive.
    pub fn with_range(self, range: f32) -> Result<Self, ReflectionError> {
        if !(range.is_finite() && range > 0.0) {
            return Err(ReflectionError::InvalidAttenuation {
                field: "range",
                value: range,
            });
        }
        Ok(Self {
            range: Some(range),
            ..self
        })
    }

    /// The constant coefficient `a` (> 0).
    #[must_use]
    pub fn constant(&self) -> f32 {
        self.constant
    }

    /// The linear coefficient `b` (≥ 0).
    #[must_use]
    pub fn linear(&self) -> f32 {
        self.linear
    }

    /// The quadratic coefficient `c` (≥ 0).
    #[must_use]
    pub fn quadratic(&self) -> f32 {
        self.quadratic
    }

    /// The distance at which the light is cut off ([`Attenuation::with_range`]),
    /// if any: finite and positive.
    #[must_use]
    pub fn range(&self) -> Option<f32> {
        self.range
    }

    /// `1/(a + b·d + c·d²)` at `distance`, or with a range
    /// `clamp(1 − (d/range)⁴, 0, 1)/(a + b·d + c·d²)`.
    ///
    /// Never NaN and never infinite: a negative or NaN distance counts as 0,
    /// an infinite one as `f32::MAX`; the result lies in `[0, f32::MAX]`
    /// (0 only where the denominator overflows, i.e. for astronomically
    /// distant lights).
    #[must_use]
    #[inline]
    pub fn factor(&self, distance: f32) -> f32 {
        self.factor_lanes(distance)
    }

    /// [`Attenuation::factor`] per lane.
    #[inline]
    pub(crate) fn factor_lanes<L: Lanes>(&self, distance: L) -> L {
        // `d >= 0.0` is false for NaN, which therefore becomes 0.
        let d = L::select(
            distance.ge(L::splat(0.0)),
            distance.min(L::splat(f32::MAX)),
            L::splat(0.0),
        );
        // Every product is of non-negative finite numbers: no 0·∞, no NaN.
        let denominator =
            L::splat(self.constant) + L::splat(self.linear) * d + L::splat(self.quadratic) * d * d;
        let numerator = match self.range {
            None => L::splat(1.0),
            // q is finite or +inf (then the window is 0); never NaN.
            Some(range) => {
                let q = d / L::splat(range);
                let q2 = q * q;
                (L::splat(1.0) - q2 * q2)
                    .max(L::splat(0.0))
                    .min(L::splat(1.0))
            }
        };
        (numerator / denominator).min(L::splat(f32::MAX))
    }
}

impl Default for Attenuation {
    /// [`Attenuation::NONE`].
    fn default() -> Self {
        Self::NONE
    }
}

/// Where light comes from.
///
/// The fields are public so a kind can be written as a literal, but only a
/// [`Light`] built by [`Light::new`] is validated; [`Light::kind`] returns
/// the validated kind, with unit directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// A point light radiating equally in all directions, attenuated with distance.
    Point {
        /// World-space position.
        position: Vec3,
        /// Distance attenuation.
        attenuation: Attenuation,
    },
    /// A light at infinity (the sun): parallel rays, no attenuation.
    Directional {
        /// The direction the light *travels* (so the direction to the light is
        /// `-direction`); normalised by [`Light::new`].
        direction: Vec3,
    },
    /// A point light restricted to a cone, with a smooth edge.
    ///
    /// Inside `inner_angle` of the axis the spot factor is 1, beyond
    /// `outer_angle` it is 0, and between the two it falls off as
    /// `smoothstep(cos outer, cos inner, cos θ)` (θ the angle between the axis
    /// and the ray from the light to the point; the smoothstep is the cubic
    /// `3t² − 2t³`, the same curve three.js uses for its penumbra). With
    /// `inner_angle == outer_angle` the edge is hard.
    Spot {
        /// World-space position of the apex.
        position: Vec3,
        /// The axis of the cone, the direction the light travels; normalised by
        /// [`Light::new`].
        direction: Vec3,
        /// Distance attenuation.
        attenuation: Attenuation,
        /// Half-angle of the fully lit cone, radians, in [0, `outer_angle`].
        inner_angle: f32,
        /// Half-angle beyond which nothing is lit, radians, in (0, π/2].
        outer_angle: f32,
    },
}

/// One light source: where it is ([`LightKind`]) and its own ambient, diffuse
/// and specular colours `La`, `Ld`, `Ls` (linear RGB, unbounded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    kind: LightKind,
    ambient: Vec3,
    diffuse: Vec3,
    specular: Vec3,
    /// Spot only: cos(outer_angle).
    cos_outer: f32,
    /// Spot only: 1/(cos inner − cos outer), or 0 for a hard edge.
    inverse_band: f32,
}

impl Light {
    /// Builds a light, normalising its direction.
    ///
    /// # Errors
    /// [`ReflectionError::InvalidColor`] naming `"ambient"`, `"diffuse"` or
    /// `"specular"`; [`ReflectionError::InvalidPosition`] for a non-finite
    /// position; [`ReflectionError::InvalidDirection`] for a zero-length or
    /// non-finite direction; [`ReflectionError::InvalidSpotAngle`] or
    /// [`ReflectionError::SpotInnerExceedsOuter`] for a bad cone. (An
    /// [`Attenuation`] is valid by construction.)
    pub fn new(
        kind: LightKind,
        ambient: Vec3,
        diffuse: Vec3,
        specular: Vec3,
    ) -> Result<Self, ReflectionError> {
        let ambient = check_color("ambient", ambient)?;
        let diffuse = check_color("diffuse", diffuse)?;
        let specular = check_color("specular", specular)?;
        let mut cos_outer = 0.0;
        let mut inverse_band = 0.0;
        let kind = match kind {
            LightKind::Point {
                position,
                attenuation,
            } => LightKind::Point {
                position: check_position(position)?,
                attenuation,
            },
            LightKind::Directional { direction } => LightKind::Directional {
                direction: check_direction(direction)?,
            },
            LightKind::Spot {
                position,
                direction,
                attenuation,
                inner_angle,
                outer_angle,
            } => {
                if !(outer_angle > 0.0 && outer_angle <= FRAC_PI_2) {
                    return Err(ReflectionError::InvalidSpotAngle {
                        field: "outer_angle",
                        value: outer_angle,
                    });
                }
                if !(0.0..=FRAC_PI_2).contains(&inner_angle) {
                    return Err(ReflectionError::InvalidSpotAngle {
                        field: "inner_angle",
                        value: inner_angle,
                    });
                }
                if inner_angle > outer_angle {
                    return Err(ReflectionError::SpotInnerExceedsOuter {
                        inner_angle,
                        outer_angle,
                    });
                }
                cos_outer = outer_angle.cos();
                let band = inner_angle.cos() - cos_outer;
                let inverse = 1.0 / band;
                if band > 0.0 && inverse.is_finite() {
                    inverse_band = inverse;
                }
                LightKind::Spot {
                    position: check_position(position)?,
                    direction: check_direction(direction)?,
                    attenuation,
                    inner_angle,
                    outer_angle,
                }
            }
        };
        Ok(Self {
            kind,
            ambient,
            diffuse,
            specular,
            cos_outer,
            inverse_band,
        })
    }

    /// A point light without attenuation and without ambient: `La` = 0,
    /// `Ld` = `Ls` = `color`.
    ///
    /// # Errors
    /// As [`Light::new`].
    pub fn point(position: Vec3, color: Vec3) -> Result<Self, ReflectionError> {
        Self::new(
            LightKind::Point {
                position,
                attenuation: Attenuation::NONE,
            },
            Vec3::ZERO,
            color,
            color,
        )
    }

    /// A directional light travelling along `direction`, without ambient:
    /// `La` = 0, `Ld` = `Ls` = `color`.
    ///
    /// # Errors
    /// As [`Light::new`].
    pub fn directional(direction: Vec3, color: Vec3) -> Result<Self, ReflectionError> {
        Self::new(
            LightKind::Directional { direction },
            Vec3::ZERO,
            color,
            color,
        )
    }

    /// The validated kind; its directions are unit length.
    #[must_use]
    pub fn kind(&self) -> &LightKind {
        &self.kind
    }

    /// The ambient colour `La`.
    #[must_use]
    pub fn ambient(&self) -> Vec3 {
        self.ambient
    }

    /// The diffuse colour `Ld`.
    #[must_use]
    pub fn diffuse(&self) -> Vec3 {
        self.diffuse
    }

    /// The specular colour `Ls`.
    #[must_use]
    pub fn specular(&self) -> Vec3 {
        self.specular
    }

    /// Whether the light has any specular colour (`Ls` is not zero).
    /// [`shade()`](crate::shade()) skips the specular power when it is false.
    #[must_use]
    pub fn has_specular(&self) -> bool {
        self.specular.cmpgt(Vec3::ZERO).any()
    }

    /// The unit direction from `position` towards the light, and the distance
    /// to it.
    ///
    /// A directional light is at infinite distance (`f32::INFINITY`). When
    /// the light sits at `position` (closer than about 1e-19, where the
    /// direction cannot be formed) the direction is `Vec3::ZERO` and the
    /// distance 0; [`shade()`](crate::shade()) then lights the point head-on along
    /// its normal. For finite input the result has no NaN.
    #[must_use]
    #[inline]
    pub fn to_light(&self, position: Vec3) -> (Vec3, f32) {
        let to_light = self.toward_light_lanes(V3::from(position));
        (to_light.unit.into(), to_light.length)
    }

    /// [`Light::to_light`] per lane.
    #[inline]
    pub(crate) fn toward_light_lanes<L: Lanes>(&self, position: V3<L>) -> Direction<L> {
        match self.kind {
            LightKind::Directional { direction } => Direction {
                unit: V3::splat(-direction),
                length: L::splat(f32::INFINITY),
                defined: L::Mask::splat(true),
            },
            LightKind::Point {
                position: light, ..
            }
            | LightKind::Spot {
                position: light, ..
            } => unit_and_length(V3::splat(light) - position),
        }
    }

    /// [`Light::falloff_lanes`] for one point.
    #[cfg(test)]
    pub(crate) fn falloff(&self, position: Vec3) -> f32 {
        self.falloff_lanes(&self.toward_light_lanes(V3::from(position)))
    }

    /// The factor `f(d)·spot` that scales the diffuse and specular terms for
    /// the direction and distance to the light given by
    /// [`Light::toward_light_lanes`] (the ambient term is not scaled). It lies
    /// in `[0, f32::MAX]`.
    ///
    /// Where the light coincides with the point (no direction) the factor
    /// is `f(0) = 1/a`: a spot counts as fully on at its own apex.
    #[inline]
    pub(crate) fn falloff_lanes<L: Lanes>(&self, to_light: &Direction<L>) -> L {
        let distance = to_light.length;
        match self.kind {
            LightKind::Directional { .. } => L::splat(1.0),
            LightKind::Point { attenuation, .. } => attenuation.factor_lanes(distance),
            LightKind::Spot {
                direction,
                attenuation,
                ..
            } => {
                let spot = L::select(
                    to_light.defined,
                    self.spot_factor(-to_light.unit.dot(V3::splat(direction))),
                    L::splat(1.0),
                );
                let on = spot.gt(L::splat(0.0));
                if !on.any() {
                    return L::splat(0.0);
                }
                L::select(on, attenuation.factor_lanes(distance) * spot, L::splat(0.0))
            }
        }
    }

    /// The spot falloff for a ray at `cos_angle` from the axis: 1 inside the
    /// inner cone, 0 outside the outer one, smoothstep in between.
    #[inline]
    fn spot_factor<L: Lanes>(&self, cos_angle: L) -> L {
        let cos_outer = L::splat(self.cos_outer);
        if self.inverse_band == 0.0 {
            return L::select(cos_angle.ge(cos_outer), L::splat(1.0), L::splat(0.0));
        }
        let t = ((cos_angle - cos_outer) * L::splat(self.inverse_band))
            .max(L::splat(0.0))
            .min(L::splat(1.0));
        t * t * (L::splat(3.0) - L::splat(2.0) * t)
    }
}

fn check_position(value: Vec3) -> Result<Vec3, ReflectionError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ReflectionError::InvalidPosition {
            field: "position",
            value,
        })
    }
}

fn check_direction(value: Vec3) -> Result<Vec3, ReflectionError> {
    value
        .try_normalize()
        .ok_or(ReflectionError::InvalidDirection {
            field: "direction",
            value,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attenuation_is_validated() {
        assert_eq!(
            Attenuation::new(0.0, 0.0, 0.0),
            Err(ReflectionError::ZeroConstantAttenuation)
        );
        // a = 0 with b, c > 0 still divides by zero at d = 0.
        assert_eq!(
            Attenuation::new(0.0, 1.0, 1.0),
            Err(ReflectionError::ZeroConstantAttenuation)
        );
        assert_eq!(
            Attenuation::new(1.0, -0.1, 0.0),
            Err(ReflectionError::InvalidAttenuation {
                field: "linear",
                value: -0.1
            })
        );
        assert!(matches!(
            Attenuation::new(1.0, 0.0, f32::NAN),
            Err(ReflectionError::InvalidAttenuation {
                field: "quadratic",
                ..
            })
        ));
        assert!(matches!(
            Attenuation::new(f32::INFINITY, 0.0, 0.0),
            Err(ReflectionError::InvalidAttenuation {
                field: "constant",
                ..
            })
        ));
        let valid = Attenuation::new(1.0, 0.09, 0.032).unwrap();
        assert_eq!(
            (valid.constant(), valid.linear(), valid.quadratic()),
            (1.0, 0.09, 0.032)
        );
    }

    #[test]
    fn range_is_validated_and_kept() {
        let base = Attenuation::new(1.0, 0.09, 0.032).unwrap();
        assert_eq!(base.range(), None);
        assert_eq!(Attenuation::NONE.range(), None);
        let ranged = base.with_range(10.0).unwrap();
        assert_eq!(ranged.range(), Some(10.0));
        assert_eq!(
            (ranged.constant(), ranged.linear(), ranged.quadratic()),
            (1.0, 0.09, 0.032)
        );
        for bad in [0.0, -0.0, -1.0, f32::NAN, f32::INFINITY] {
            let error = base.with_range(bad).unwrap_err();
            assert!(
                matches!(
                    error,
                    ReflectionError::InvalidAttenuation { field: "range", .. }
                ),
                "{bad}: {error:?}"
            );
        }
    }

    #[test]
    fn a_range_windows_the_factor() {
        // a = 2, b = 0.5, c = 0.25, range 4: at d = 2 the window is
        // 1 − (1/2)⁴ = 15/16 and the denominator 2 + 1 + 1 = 4 (all exact).
        let attenuation = Attenuation::new(2.0, 0.5, 0.25)
            .unwrap()
            .with_range(4.0)
            .unwrap();
        assert_eq!(attenuation.factor(0.0), 0.5);
        assert_eq!(attenuation.factor(2.0), 15.0 / 16.0 / 4.0);
        assert_eq!(attenuation.factor(4.0), 0.0);
        for beyond in [4.0001, 5.0, 1e30, f32::MAX, f32::INFINITY] {
            assert_eq!(attenuation.factor(beyond), 0.0, "{beyond}");
        }
        // Just inside the range it is small but positive.
        assert!(attenuation.factor(3.999) > 0.0);
        // Non-increasing, and never above the unwindowed factor.
        let plain = Attenuation::new(2.0, 0.5, 0.25).unwrap();
        let mut previous = f32::INFINITY;
        for i in 0..=5000 {
            let d = i as f32 * 1e-3;
            let f = attenuation.factor(d);
            assert!(f <= previous && f <= plain.factor(d), "{d}");
            previous = f;
        }
        // Negative check: a window that forgot the clamp goes negative
        // beyond the range, which the tests above would catch.
        let unclamped = |d: f32| (1.0 - (d / 4.0).powi(4)) / plain.factor(d).recip();
        assert!(unclamped(5.0) < 0.0);
        // A tiny range: d/range overflows to +inf, the window is 0, no NaN.
        let tiny = Attenuation::NONE.with_range(f32::from_bits(1)).unwrap();
        assert_eq!(tiny.factor(1.0), 0.0);
        assert_eq!(tiny.factor(0.0), 1.0);
    }

    #[test]
    fn attenuation_factor_is_defined_everywhere() {
        let a = Attenuation::new(1e-38, 1.0, 1.0).unwrap();
        for d in [0.0, -1.0, f32::NAN, f32::INFINITY, f32::MAX, 1e-30, 1e20] {
            let f = a.factor(d);
            assert!((0.0..=f32::MAX).contains(&f), "factor({d}) = {f}");
        }
        let none = Attenuation::NONE;
        assert_eq!(none.factor(f32::INFINITY), 1.0);
        assert_eq!(none.factor(123.0), 1.0);
        let tiny = Attenuation::new(f32::from_bits(1), 0.0, 0.0).unwrap();
        assert_eq!(tiny.factor(0.0), f32::MAX);
    }

    #[test]
    fn light_directions_are_normalised_and_validated() {
        let light = Light::directional(Vec3::new(0.0, -3.0, 0.0), Vec3::ONE).unwrap();
        assert_eq!(
            *light.kind(),
            LightKind::Directional {
                direction: Vec3::NEG_Y
            }
        );
        assert_eq!(
            light.to_light(Vec3::new(5.0, 5.0, 5.0)),
            (Vec3::Y, f32::INFINITY)
        );
        for bad in [Vec3::ZERO, Vec3::new(f32::NAN, 1.0, 0.0)] {
            assert!(matches!(
                Light::directional(bad, Vec3::ONE),
                Err(ReflectionError::InvalidDirection {
                    field: "direction",
                    ..
                })
            ));
        }
        assert!(matches!(
            Light::point(Vec3::new(0.0, f32::INFINITY, 0.0), Vec3::ONE),
            Err(ReflectionError::InvalidPosition { .. })
        ));
        assert!(matches!(
            Light::point(Vec3::ZERO, Vec3::new(1.0, -1.0, 1.0)),
            Err(ReflectionError::InvalidColor {
                field: "diffuse",
                ..
            })
        ));
    }

    fn spot(inner_angle: f32, outer_angle: f32) -> Result<Light, ReflectionError> {
        Light::new(
            LightKind::Spot {
                position: Vec3::ZERO,
                direction: Vec3::NEG_Y,
                attenuation: Attenuation::NONE,
                inner_angle,
                outer_angle,
            },
            Vec3::ZERO,
            Vec3::ONE,
            Vec3::ONE,
        )
    }

    #[test]
    fn spot_angles_are_validated() {
        assert!(spot(0.0, 0.5).is_ok());
        assert!(spot(0.5, 0.5).is_ok());
        assert!(spot(FRAC_PI_2, FRAC_PI_2).is_ok());
        assert!(matches!(
            spot(0.1, 0.0),
            Err(ReflectionError::InvalidSpotAngle {
                field: "outer_angle",
                ..
            })
        ));
        assert!(matches!(
            spot(0.1, 1.6),
            Err(ReflectionError::InvalidSpotAngle {
                field: "outer_angle",
                ..
            })
        ));
        assert!(matches!(
            spot(-0.1, 0.5),
            Err(ReflectionError::InvalidSpotAngle {
                field: "inner_angle",
                ..
            })
        ));
        assert!(matches!(
            spot(f32::NAN, 0.5),
            Err(ReflectionError::InvalidSpotAngle {
                field: "inner_angle",
                ..
            })
        ));
        assert_eq!(
            spot(0.6, 0.5),
            Err(ReflectionError::SpotInnerExceedsOuter {
                inner_angle: 0.6,
                outer_angle: 0.5
            })
        );
    }

    fn falloff_at(light: &Light, position: Vec3) -> f32 {
        light.falloff(position)
    }

    #[test]
    fn spot_falloff_is_smooth_between_the_cones() {
        let light = spot(0.2, 0.6).unwrap();
        let at = |angle: f32| {
            let p = Vec3::new(angle.sin(), -angle.cos(), 0.0) * 3.0;
            falloff_at(&light, p)
        };
        assert_eq!(at(0.0), 1.0);
        assert_eq!(at(0.19), 1.0);
        assert_eq!(at(0.61), 0.0);
        assert_eq!(at(1.5), 0.0);
        let mut previous = 1.0;
        for i in 0..=100 {
            let f = at(0.2 + 0.4 * i as f32 / 100.0);
            assert!(f <= previous + 1e-6 && (0.0..=1.0).contains(&f));
            previous = f;
        }
        // Half-way in cosine the cubic is exactly one half.
        let mid = (0.5 * (0.2f32.cos() + 0.6f32.cos())).acos();
        assert!((at(mid) - 0.5).abs() < 1e-4, "{}", at(mid));

        let hard = spot(0.5, 0.5).unwrap();
        assert_eq!(
            falloff_at(&hard, Vec3::new(0.45f32.sin(), -0.45f32.cos(), 0.0)),
            1.0
        );
        assert_eq!(
            falloff_at(&hard, Vec3::new(0.55f32.sin(), -0.55f32.cos(), 0.0)),
            0.0
        );
        // At its own apex a spot counts as fully on.
        assert_eq!(light.to_light(Vec3::ZERO), (Vec3::ZERO, 0.0));
        assert_eq!(falloff_at(&light, Vec3::ZERO), 1.0);
    }

    #[test]
    fn unit_and_length_covers_the_f32_range() {
        let unit_and_length = |offset: Vec3| {
            let direction = unit_and_length(V3::from(offset));
            let unit = Vec3::from(direction.unit);
            assert_eq!(direction.defined, unit != Vec3::ZERO, "{offset}");
            (unit, direction.length)
        };
        assert_eq!(unit_and_length(Vec3::ZERO), (Vec3::ZERO, 0.0));
        assert_eq!(unit_and_length(Vec3::splat(1e-30)), (Vec3::ZERO, 0.0));
        let (unit, length) = unit_and_length(Vec3::new(3e38, -3e38, 0.0));
        assert!((unit.length() - 1.0).abs() < 1e-6 && length == f32::INFINITY);
        let (unit, length) = unit_and_length(Vec3::new(1e30, 0.0, 0.0));
        assert_eq!((unit, length), (Vec3::X, 1e30));
        let (unit, length) = unit_and_length(Vec3::new(0.0, 3.0, 4.0));
        assert!((unit - Vec3::new(0.0, 0.6, 0.8)).length() < 1e-7 && length == 5.0);
    }
}
