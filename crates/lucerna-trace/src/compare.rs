//! Image differences in linear light and in 8-bit sRGB codes, on all pixels
//! and on an interior mask: the RMSE side of the accuracy protocol (FLIP
//! lives in the xtask, which has nv-flip).

use glam::Vec3;
use lucerna_raster::Buffer2d;
use lucerna_shading::srgb8;

use crate::TraceError;

/// How far a test image is from a reference. RMSEs are over all three
/// channels of the pixels counted; code errors use the rasterizer's exact
/// sRGB encoder on the (clamped) linear values.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Difference {
    /// Number of pixels.
    pub pixels: usize,
    /// Number of interior pixels (`true` in the mask).
    pub interior_pixels: usize,
    /// Linear RMSE over all pixels.
    pub linear_rmse: f64,
    /// sRGB 8-bit code RMSE over all pixels.
    pub code_rmse: f64,
    /// Linear RMSE over interior pixels (0 if there are none).
    pub interior_linear_rmse: f64,
    /// Largest linear channel difference over interior pixels.
    pub interior_linear_max: f64,
    /// sRGB 8-bit code RMSE over interior pixels.
    pub interior_code_rmse: f64,
    /// Largest code difference over interior pixels.
    pub interior_code_max: u8,
    /// Share of interior pixels with some channel more than 2 codes off.
    pub interior_share_over_2_codes: f64,
}

/// Compares `test` against `reference` (same size), with `interior` the
/// row-major mask of pixels that count as interior.
///
/// # Errors
/// [`TraceError::SizeMismatch`] if the sizes differ.
pub fn difference(
    reference: &Buffer2d<Vec3>,
    test: &Buffer2d<Vec3>,
    interior: &[bool],
) -> Result<Difference, TraceError> {
    let (r, t) = (reference.as_slice(), test.as_slice());
    if reference.width() != test.width() || r.len() != t.len() {
        return Err(TraceError::SizeMismatch {
            expected: r.len(),
            found: t.len(),
        });
    }
    if interior.len() != r.len() {
        return Err(TraceError::SizeMismatch {
            expected: r.len(),
            found: interior.len(),
        });
    }
    let mut d = Difference {
        pixels: r.len(),
        ..Difference::default()
    };
    let (mut linear_all, mut code_all, mut linear_in, mut code_in) = (0.0, 0.0, 0.0, 0.0);
    let mut over_two = 0usize;
    for ((&a, &b), &inside) in r.iter().zip(t).zip(interior) {
        let mut pixel_code_max = 0u8;
        for c in 0..3 {
            let (x, y) = (a[c].clamp(0.0, 1.0), b[c].clamp(0.0, 1.0));
            let linear = f64::from(x) - f64::from(y);
            let code = srgb8(x).abs_diff(srgb8(y));
            linear_all += linear * linear;
            code_all += f64::from(code) * f64::from(code);
            if inside {
                linear_in += linear * linear;
                code_in += f64::from(code) * f64::from(code);
                d.interior_linear_max = d.interior_linear_max.max(linear.abs());
                pixel_code_max = pixel_code_max.max(code);
            }
        }
        if inside {
            d.interior_pixels += 1;
            d.interior_code_max = d.interior_code_max.max(pixel_code_max);
            if pixel_code_max > 2 {
                over_two += 1;
            }
        }
    }
    let rms = |sum: f64, n: usize| {
        if n == 0 {
            0.0
        } else {
            (sum / (3 * n) as f64).sqrt()
        }
    };
    d.linear_rmse = rms(linear_all, d.pixels);
    d.code_rmse = rms(code_all, d.pixels);
    d.interior_linear_rmse = rms(linear_in, d.interior_pixels);
    d.interior_code_rmse = rms(code_in, d.interior_pixels);
    d.interior_share_over_2_codes = if d.interior_pixels == 0 {
        0.0
    } else {
        over_two as f64 / d.interior_pixels as f64
    };
    Ok(d)
}
