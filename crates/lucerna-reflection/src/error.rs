//! The one error type of the crate: every way a material or light can be invalid.

use core::fmt;

use glam::Vec3;

/// Why a [`Material`](crate::Material), [`Attenuation`](crate::Attenuation) or
/// [`Light`](crate::Light) could not be built.
///
/// Every variant names the offending field, spelled as the constructor's
/// parameter (`"ka"`, `"diffuse"`, `"quadratic"`, `"outer_angle"`, ...), and
/// carries the rejected value.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ReflectionError {
    /// A colour or reflectance coefficient has a negative or non-finite component.
    InvalidColor {
        /// The parameter, e.g. `"kd"` or `"specular"`.
        field: &'static str,
        /// The rejected value.
        value: Vec3,
    },
    /// The shininess exponent α is negative or non-finite.
    InvalidShininess {
        /// The rejected value.
        value: f32,
    },
    /// An attenuation coefficient is negative or non-finite, or a range is
    /// not finite and positive.
    InvalidAttenuation {
        /// `"constant"`, `"linear"`, `"quadratic"` or `"range"`.
        field: &'static str,
        /// The rejected value.
        value: f32,
    },
    /// The constant attenuation coefficient `a` is zero, so `1/(a + b·d + c·d²)`
    /// is infinite where the light touches the surface (d = 0).
    ZeroConstantAttenuation,
    /// A light position has a non-finite component.
    InvalidPosition {
        /// The parameter, `"position"`.
        field: &'static str,
        /// The rejected value.
        value: Vec3,
    },
    /// A light direction is zero-length or non-finite, so it has no unit direction.
    InvalidDirection {
        /// The parameter, `"direction"`.
        field: &'static str,
        /// The rejected value.
        value: Vec3,
    },
    /// A spot cone half-angle is outside its range: `outer_angle` must lie in
    /// (0, π/2] and `inner_angle` in [0, π/2] (radians).
    InvalidSpotAngle {
        /// `"inner_angle"` or `"outer_angle"`.
        field: &'static str,
        /// The rejected value, in radians.
        value: f32,
    },
    /// The spot's inner half-angle is larger than its outer half-angle.
    SpotInnerExceedsOuter {
        /// The inner half-angle, radians.
        inner_angle: f32,
        /// The outer half-angle, radians.
        outer_angle: f32,
    },
}

impl fmt::Display for ReflectionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::InvalidColor { field, value } => write!(
                f,
                "invalid {field} {value}: every component must be finite and non-negative"
            ),
            Self::InvalidShininess { value } => write!(
                f,
                "invalid shininess {value}: it must be finite and non-negative"
            ),
            Self::InvalidAttenuation {
                field: "range",
                value,
            } => write!(
                f,
                "invalid attenuation range {value}: it must be finite and positive"
            ),
            Self::InvalidAttenuation { field, value } => write!(
                f,
                "invalid {field} attenuation coefficient {value}: it must be finite and non-negative"
            ),
            Self::ZeroConstantAttenuation => write!(
                f,
                "invalid constant attenuation coefficient 0: it must be positive, \
                 or 1/(a + b·d + c·d²) is infinite where the light touches the surface"
            ),
            Self::InvalidPosition { field, value } => {
                write!(f, "invalid light {field} {value}: it must be finite")
            }
            Self::InvalidDirection { field, value } => write!(
                f,
                "invalid light {field} {value}: it must be finite and not zero-length"
            ),
            Self::InvalidSpotAngle { field, value } => write!(
                f,
                "invalid spot {field} {value} rad: outer_angle must lie in (0, π/2] and inner_angle in [0, π/2]"
            ),
            Self::SpotInnerExceedsOuter {
                inner_angle,
                outer_angle,
            } => write!(
                f,
                "invalid spot cone: inner_angle {inner_angle} rad exceeds outer_angle {outer_angle} rad"
            ),
        }
    }
}

impl std::error::Error for ReflectionError {}

/// Checks that every component of a colour is finite and non-negative.
pub(crate) fn check_color(field: &'static str, value: Vec3) -> Result<Vec3, ReflectionError> {
    if value.is_finite() && value.cmpge(Vec3::ZERO).all() {
        Ok(value)
    } else {
        Err(ReflectionError::InvalidColor { field, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_field() {
        let error = check_color("kd", Vec3::new(0.5, -1.0, 0.0)).unwrap_err();
        assert!(error.to_string().contains("kd"), "{error}");
        let error = ReflectionError::InvalidSpotAngle {
            field: "outer_angle",
            value: 2.0,
        };
        assert!(error.to_string().contains("outer_angle"), "{error}");
        let error = crate::Attenuation::NONE.with_range(-2.0).unwrap_err();
        assert_eq!(
            error.to_string(),
            "invalid attenuation range -2: it must be finite and positive"
        );
    }

    #[test]
    fn colors_reject_negative_and_non_finite() {
        assert!(check_color("ka", Vec3::new(0.0, 1.0, 1e30)).is_ok());
        assert!(check_color("ka", Vec3::new(-0.0, 0.0, 0.0)).is_ok());
        for bad in [
            Vec3::new(-1e-9, 0.0, 0.0),
            Vec3::new(0.0, f32::NAN, 0.0),
            Vec3::new(0.0, 0.0, f32::INFINITY),
        ] {
            assert!(check_color("ka", bad).is_err(), "{bad} accepted");
        }
    }
}
