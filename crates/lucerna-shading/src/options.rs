//! Per-frame options: image size, shading method, specular term, culling,
//! supersampling and output encoding.

use std::fmt;
use std::str::FromStr;

use glam::Vec3;
use lucerna_raster::CullMode;
use lucerna_reflection::Specular;

use crate::Encoding;

/// The largest image width or height [`crate::render()`] accepts (larger
/// values are clamped), and the largest supersampled width or height.
pub const MAX_DIMENSION: u32 = 16384;

/// The largest supersampling factor per axis.
pub const MAX_SSAA: u32 = 4;

/// Where the reflection model is evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Method {
    /// Once per face at its centroid, one colour over the whole face.
    Flat,
    /// Once per vertex, clamped, the colour interpolated across the face.
    Gouraud,
    /// Once per visible pixel with the interpolated, renormalised normal.
    #[default]
    Phong,
    /// Per triangle the cheapest of flat, Gouraud and Phong that stays
    /// within [`RenderOptions::tolerance_codes`] of Phong, decided from the
    /// triangle's own lighting (vertices, edge midpoints, centroid) and the
    /// specular lobe width against the spread of its normals.
    Adaptive,
}

impl Method {
    /// The seed's three methods, in its order (flat, Gouraud, Phong): the
    /// set the goldens and contact sheets cover.
    pub const ALL: [Method; 3] = [Method::Flat, Method::Gouraud, Method::Phong];

    /// Every method, [`Method::Adaptive`] included.
    pub const EVERY: [Method; 4] = [
        Method::Flat,
        Method::Gouraud,
        Method::Phong,
        Method::Adaptive,
    ];

    /// The lower-case name used by files and the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Method::Flat => "flat",
            Method::Gouraud => "gouraud",
            Method::Phong => "phong",
            Method::Adaptive => "adaptive",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A string that names no [`Method`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseMethodError(pub String);

impl fmt::Display for ParseMethodError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown shading method `{}` (expected flat, gouraud, phong or adaptive)",
            self.0
        )
    }
}

impl std::error::Error for ParseMethodError {}

impl FromStr for Method {
    type Err = ParseMethodError;

    /// Parses `flat`, `gouraud`, `phong` or `adaptive` (ASCII
    /// case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::EVERY
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| ParseMethodError(s.to_owned()))
    }
}

/// Which normal flat shading lights a face with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum FlatNormal {
    /// The normalised mean of the face's three vertex normals (the seed's
    /// rule, and the anchors'). The default.
    #[default]
    VertexMean,
    /// The geometric normal `(b − a) × (c − a)`, normalised.
    Geometric,
}

/// Options for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Output width in pixels (1..=[`MAX_DIMENSION`]).
    pub width: u32,
    /// Output height in pixels (1..=[`MAX_DIMENSION`]).
    pub height: u32,
    /// The shading method.
    pub method: Method,
    /// The specular term of the reflection model.
    pub specular: Specular,
    /// Light back faces with the flipped normal.
    pub two_sided: bool,
    /// Which faces the rasterizer discards.
    pub cull: CullMode,
    /// The normal flat shading uses.
    pub flat_normal: FlatNormal,
    /// Supersampling factor per axis (1 = off, 2, 3 or 4: 4, 9 or 16
    /// samples per pixel, box-filtered in linear light).
    pub ssaa: u32,
    /// Background colour, linear RGB.
    pub background: Vec3,
    /// Output encoding of the 8-bit image.
    pub encoding: Encoding,
    /// [`Method::Adaptive`]'s error budget per triangle, in 8-bit codes of
    /// the output encoding (finite, ≥ 0; default 1). Other methods ignore it.
    pub tolerance_codes: f32,
}

impl Default for RenderOptions {
    /// 800 × 600, Phong, the seed's `r·v` specular, one-sided, no culling,
    /// vertex-mean flat normals, no supersampling, black, sRGB, an adaptive
    /// tolerance of 1 code.
    fn default() -> Self {
        RenderOptions {
            width: 800,
            height: 600,
            method: Method::Phong,
            specular: Specular::default(),
            two_sided: false,
            cull: CullMode::None,
            flat_normal: FlatNormal::VertexMean,
            ssaa: 1,
            background: Vec3::ZERO,
            encoding: Encoding::Srgb,
            tolerance_codes: 1.0,
        }
    }
}

/// A [`RenderOptions`] value out of range.
#[derive(Clone, Debug, PartialEq)]
pub enum OptionsError {
    /// Width or height is 0 or above [`MAX_DIMENSION`].
    Size {
        /// The requested width.
        width: u32,
        /// The requested height.
        height: u32,
    },
    /// The supersampling factor is 0 or above [`MAX_SSAA`].
    Ssaa(u32),
    /// The supersampled image would exceed [`MAX_DIMENSION`] on a side.
    SupersampledSize {
        /// The supersampled width.
        width: u64,
        /// The supersampled height.
        height: u64,
    },
    /// The background colour has a negative or non-finite channel.
    Background(Vec3),
    /// The adaptive tolerance is negative or not finite.
    Tolerance(f32),
}

impl fmt::Display for OptionsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OptionsError::Size { width, height } => write!(
                f,
                "image size {width}x{height} is out of range (1 to {MAX_DIMENSION} on each side)"
            ),
            OptionsError::Ssaa(n) => {
                write!(
                    f,
                    "supersampling factor {n} is out of range (1 to {MAX_SSAA})"
                )
            }
            OptionsError::SupersampledSize { width, height } => write!(
                f,
                "supersampled image {width}x{height} exceeds {MAX_DIMENSION} on a side"
            ),
            OptionsError::Background(c) => {
                write!(f, "background colour {c} must be finite and non-negative")
            }
            OptionsError::Tolerance(t) => {
                write!(f, "adaptive tolerance {t} must be finite and non-negative")
            }
        }
    }
}

impl std::error::Error for OptionsError {}

impl RenderOptions {
    /// Checks every field; [`crate::render()`] clamps what this rejects.
    ///
    /// # Errors
    /// The first out-of-range field.
    pub fn validate(&self) -> Result<(), OptionsError> {
        if self.width == 0
            || self.height == 0
            || self.width > MAX_DIMENSION
            || self.height > MAX_DIMENSION
        {
            return Err(OptionsError::Size {
                width: self.width,
                height: self.height,
            });
        }
        if self.ssaa == 0 || self.ssaa > MAX_SSAA {
            return Err(OptionsError::Ssaa(self.ssaa));
        }
        let (w, h) = (
            u64::from(self.width) * u64::from(self.ssaa),
            u64::from(self.height) * u64::from(self.ssaa),
        );
        if w > u64::from(MAX_DIMENSION) || h > u64::from(MAX_DIMENSION) {
            return Err(OptionsError::SupersampledSize {
                width: w,
                height: h,
            });
        }
        if !self.background.is_finite() || self.background.min_element() < 0.0 {
            return Err(OptionsError::Background(self.background));
        }
        if !self.tolerance_codes.is_finite() || self.tolerance_codes < 0.0 {
            return Err(OptionsError::Tolerance(self.tolerance_codes));
        }
        Ok(())
    }

    /// A copy with every field clamped into range (what `render` uses).
    #[must_use]
    pub fn clamped(&self) -> RenderOptions {
        let mut o = *self;
        o.width = o.width.clamp(1, MAX_DIMENSION);
        o.height = o.height.clamp(1, MAX_DIMENSION);
        o.ssaa = o.ssaa.clamp(1, MAX_SSAA);
        while o.ssaa > 1 && (o.width * o.ssaa > MAX_DIMENSION || o.height * o.ssaa > MAX_DIMENSION)
        {
            o.ssaa -= 1;
        }
        o.background = if o.background.is_finite() {
            o.background.max(Vec3::ZERO)
        } else {
            Vec3::ZERO
        };
        o.tolerance_codes = if o.tolerance_codes.is_nan() {
            1.0
        } else {
            o.tolerance_codes.clamp(0.0, f32::MAX)
        };
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_names_round_trip() {
        for m in Method::EVERY {
            assert_eq!(m.to_string().parse::<Method>(), Ok(m));
        }
        assert_eq!("PHONG".parse::<Method>(), Ok(Method::Phong));
        assert!("blinn".parse::<Method>().is_err());
    }

    #[test]
    fn validation_and_clamping_agree() {
        let good = RenderOptions::default();
        assert_eq!(good.validate(), Ok(()));
        assert_eq!(good.clamped(), good);
        let bad = [
            RenderOptions { width: 0, ..good },
            RenderOptions {
                height: MAX_DIMENSION + 1,
                ..good
            },
            RenderOptions { ssaa: 0, ..good },
            RenderOptions { ssaa: 5, ..good },
            RenderOptions {
                width: 8000,
                ssaa: 3,
                ..good
            },
            RenderOptions {
                background: Vec3::new(f32::NAN, 0.0, 0.0),
                ..good
            },
            RenderOptions {
                background: Vec3::new(-1.0, 0.0, 0.0),
                ..good
            },
            RenderOptions {
                tolerance_codes: f32::NAN,
                ..good
            },
            RenderOptions {
                tolerance_codes: -1.0,
                ..good
            },
        ];
        for b in bad {
            assert!(b.validate().is_err(), "{b:?}");
            assert_eq!(b.clamped().validate(), Ok(()), "{b:?}");
        }
    }
}
