//! The one error type of the crate.

use std::fmt;

/// What was wrong with a surface, an option or a pair of images.
#[derive(Clone, Debug, PartialEq)]
pub enum TraceError {
    /// A shape parameter is not finite, or not strictly positive where it
    /// must be (`field` names it).
    InvalidShape {
        /// The offending parameter, e.g. `"radius"`.
        field: &'static str,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// The object-to-world transform is not finite or not invertible.
    SingularTransform,
    /// The image is empty or larger than `lucerna_shading::MAX_DIMENSION`.
    InvalidSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// Samples per axis outside `1..=`[`crate::MAX_SAMPLES_PER_AXIS`].
    InvalidSamples(u32),
    /// The background colour is not finite.
    InvalidBackground,
    /// Two images (or an image and a mask) that should match in size do not.
    SizeMismatch {
        /// Number of pixels expected.
        expected: usize,
        /// Number of pixels found.
        found: usize,
    },
}

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TraceError::InvalidShape { field, reason } => {
                write!(f, "invalid shape: {field} {reason}")
            }
            TraceError::SingularTransform => {
                f.write_str("world_from_object is not finite or not invertible")
            }
            TraceError::InvalidSize { width, height } => write!(
                f,
                "image size {width}x{height} is out of range (1 to {} per side)",
                lucerna_shading::MAX_DIMENSION
            ),
            TraceError::InvalidSamples(k) => write!(
                f,
                "samples per axis {k} is out of range (1 to {})",
                crate::MAX_SAMPLES_PER_AXIS
            ),
            TraceError::InvalidBackground => f.write_str("background colour is not finite"),
            TraceError::SizeMismatch { expected, found } => {
                write!(
                    f,
                    "size mismatch: expected {expected} pixels, found {found}"
                )
            }
        }
    }
}

impl std::error::Error for TraceError {}
