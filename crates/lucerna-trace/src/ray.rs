//! Rays, and primary rays generated with exactly the rasterizer's camera
//! conventions.

use glam::{DMat4, DVec3, DVec4};
use lucerna_shading::Camera;

/// A ray segment `origin + t·direction`, `t` in `[t_min, t_max]`, in `f64`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where `t = 0` is.
    pub origin: DVec3,
    /// Unit direction.
    pub direction: DVec3,
    /// Smallest accepted `t`.
    pub t_min: f64,
    /// Largest accepted `t`.
    pub t_max: f64,
}

impl Ray {
    /// The point at parameter `t`.
    #[inline]
    #[must_use]
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + t * self.direction
    }
}

/// Primary rays of one image: the inverse of the rasterizer's
/// `Camera::clip_from_world(width / height)` (computed in `f32` exactly as
/// the rasterizer computes it, then inverted in `f64`).
///
/// A sample at image position `(px, py)` (pixels, `y = 0` the top edge, so
/// pixel `(x, y)`'s centre is `(x + 0.5, y + 0.5)`) has NDC
/// `(2·px/width − 1, 1 − 2·py/height)`; its ray runs from the unprojected
/// point at NDC z = −1 (the near plane) to the one at z = +1 (the far
/// plane), so exactly what the rasterizer's near/far clipping keeps can be
/// hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimaryRays {
    world_from_clip: DMat4,
    width: f64,
    height: f64,
}

impl PrimaryRays {
    /// The primary rays of `camera` for a `width` × `height` image (both at
    /// least 1; smaller values are treated as 1).
    #[must_use]
    pub fn new(camera: &Camera, width: u32, height: u32) -> PrimaryRays {
        let (width, height) = (width.max(1), height.max(1));
        let clip_from_world = camera.clip_from_world(width as f32 / height as f32);
        let inverse = clip_from_world.as_dmat4().inverse();
        // Camera sanitises its inputs, so the matrix is invertible; guard anyway.
        let world_from_clip = if inverse.is_finite() {
            inverse
        } else {
            DMat4::IDENTITY
        };
        PrimaryRays {
            world_from_clip,
            width: f64::from(width),
            height: f64::from(height),
        }
    }

    /// The ray through image position `(px, py)` in pixels (see the type's
    /// documentation), from the near plane (`t = 0`) to the far plane
    /// (`t = t_max`), unit direction.
    #[must_use]
    pub fn through(&self, px: f64, py: f64) -> Ray {
        let ndc_x = 2.0 * px / self.width - 1.0;
        let ndc_y = 1.0 - 2.0 * py / self.height;
        let near = self.unproject(ndc_x, ndc_y, -1.0);
        let far = self.unproject(ndc_x, ndc_y, 1.0);
        let span = far - near;
        let length = span.length();
        let direction = if length > 0.0 && length.is_finite() {
            span / length
        } else {
            DVec3::NEG_Z
        };
        Ray {
            origin: near,
            direction,
            t_min: 0.0,
            t_max: if length.is_finite() { length } else { 0.0 },
        }
    }

    fn unproject(&self, x: f64, y: f64, z: f64) -> DVec3 {
        let p = self.world_from_clip * DVec4::new(x, y, z, 1.0);
        p.truncate() / p.w
    }
}
