//! The pinhole camera: look-at plus an OpenGL perspective projection.

use glam::{Mat4, Vec3};
use lucerna_mesh::Aabb;

/// Default vertical field of view of a fitted camera, in degrees.
pub const DEFAULT_FOV_Y_DEGREES: f32 = 45.0;

/// A perspective camera looking from `eye` at `target`.
///
/// The projection is OpenGL's (`glam::camera::rh::proj::opengl::perspective`, glam 0.34's
/// `perspective_rh_gl`): right-handed
/// view space looking down -z, NDC z in [-1, 1]. The aspect ratio is not
/// stored: it comes from the image at render time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Centre of projection, in world space. Lighting uses it as the eye.
    pub eye: Vec3,
    /// The point the camera looks at.
    pub target: Vec3,
    /// The world direction that appears upwards in the image.
    pub up: Vec3,
    /// Vertical field of view, in degrees (0 < fov < 180).
    pub fov_y_degrees: f32,
    /// Distance of the near clipping plane (> 0).
    pub near: f32,
    /// Distance of the far clipping plane (> near).
    pub far: f32,
}

impl Default for Camera {
    /// The anchors' camera: eye (0, 0, 3) looking at the origin, +y up,
    /// 45° vertical field of view, near 0.1, far 100.
    fn default() -> Self {
        Camera {
            eye: Vec3::new(0.0, 0.0, 3.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_degrees: DEFAULT_FOV_Y_DEGREES,
            near: 0.1,
            far: 100.0,
        }
    }
}

impl Camera {
    /// A camera on the +z side of `bounds`, looking at its centre along -z,
    /// +y up, 45° vertical field of view, far enough away that the bounding
    /// sphere of the box fits both the vertical and the horizontal field of
    /// view of an image with the given `aspect` (width / height).
    ///
    /// Near and far enclose the bounding sphere with a margin (near = half
    /// the distance to the sphere, far = 1.5 × the distance past it), so the
    /// far/near ratio stays below about 10 whatever the scene's scale.
    /// Empty, non-finite or zero-size bounds fall back to a unit sphere at
    /// the (finite part of the) centre.
    #[must_use]
    pub fn fit(bounds: Aabb, aspect: f32) -> Camera {
        let mut center = bounds.center();
        if !center.is_finite() {
            center = Vec3::ZERO;
        }
        let mut radius = 0.5 * bounds.size().length();
        if !radius.is_finite() || radius <= f32::MIN_POSITIVE * 1.0e6 {
            radius = 1.0;
        }
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let half_y = 0.5 * DEFAULT_FOV_Y_DEGREES.to_radians();
        let half_x = (aspect * half_y.tan()).atan();
        let half = half_y.min(half_x);
        let distance = radius / half.sin();
        Camera {
            eye: center + Vec3::new(0.0, 0.0, distance),
            target: center,
            up: Vec3::Y,
            fov_y_degrees: DEFAULT_FOV_Y_DEGREES,
            near: 0.5 * (distance - radius),
            far: 1.5 * (distance + radius),
        }
    }

    /// World space to view space (`glam::camera::rh::view::look_to_mat4`).
    ///
    /// A degenerate camera (eye = target, or up parallel to the view
    /// direction) gets a substitute direction instead of NaNs.
    #[must_use]
    pub fn view_from_world(&self) -> Mat4 {
        let mut forward = self.target - self.eye;
        if forward.length_squared() <= f32::MIN_POSITIVE || !forward.is_finite() {
            forward = Vec3::NEG_Z;
        }
        let forward = forward.normalize();
        let mut up = self.up;
        if !up.is_finite() || up.cross(forward).length_squared() <= 1.0e-12 * up.length_squared() {
            up = if forward.y.abs() < 0.9 {
                Vec3::Y
            } else {
                Vec3::Z
            };
        }
        glam::camera::rh::view::look_to_mat4(self.eye, forward, up)
    }

    /// View space to clip space: OpenGL's `gluPerspective`
    /// (`glam::camera::rh::proj::opengl::perspective`) with this
    /// camera's field of view, near and far. Out-of-range values are
    /// clamped to something usable (fov in [0.01°, 179°], near > 0,
    /// far > near).
    #[must_use]
    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        let fov = if self.fov_y_degrees.is_finite() {
            self.fov_y_degrees.clamp(0.01, 179.0)
        } else {
            DEFAULT_FOV_Y_DEGREES
        };
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let near = if self.near.is_finite() && self.near > 0.0 {
            self.near
        } else {
            1.0e-3
        };
        let far = if self.far.is_finite() && self.far > near {
            self.far
        } else {
            near * 1.0e4
        };
        glam::camera::rh::proj::opengl::perspective(fov.to_radians(), aspect, near, far)
    }

    /// World space to clip space: `clip_from_view(aspect) * view_from_world()`.
    #[must_use]
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        self.clip_from_view(aspect) * self.view_from_world()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    #[test]
    fn default_matches_look_at_and_gl_perspective() {
        let camera = Camera::default();
        let expected =
            glam::camera::rh::proj::opengl::perspective(45f32.to_radians(), 16.0 / 9.0, 0.1, 100.0)
                * glam::camera::rh::view::look_at_mat4(
                    Vec3::new(0.0, 0.0, 3.0),
                    Vec3::ZERO,
                    Vec3::Y,
                );
        let got = camera.clip_from_world(16.0 / 9.0);
        assert!(got.abs_diff_eq(expected, 1e-6));
    }

    fn inside(clip: Vec4) -> bool {
        clip.w > 0.0
            && clip.x.abs() <= clip.w * (1.0 + 1e-5)
            && clip.y.abs() <= clip.w * (1.0 + 1e-5)
            && clip.z.abs() <= clip.w * (1.0 + 1e-5)
    }

    #[test]
    fn fit_contains_every_corner_for_many_aspects_and_boxes() {
        let boxes = [
            Aabb {
                min: Vec3::splat(-1.0),
                max: Vec3::splat(1.0),
            },
            Aabb {
                min: Vec3::new(3.0, -2.0, 10.0),
                max: Vec3::new(30.0, 0.5, 11.0),
            },
            Aabb {
                min: Vec3::new(-1e-3, -1e-3, -5e-4),
                max: Vec3::new(0.0, 1e-3, 0.0),
            },
            Aabb {
                min: Vec3::new(-500.0, 0.0, -500.0),
                max: Vec3::new(500.0, 20.0, 500.0),
            },
        ];
        for bounds in boxes {
            for aspect in [0.25f32, 0.75, 1.0, 16.0 / 9.0, 4.0] {
                let camera = Camera::fit(bounds, aspect);
                let m = camera.clip_from_world(aspect);
                for i in 0..8 {
                    let corner = Vec3::new(
                        if i & 1 == 0 {
                            bounds.min.x
                        } else {
                            bounds.max.x
                        },
                        if i & 2 == 0 {
                            bounds.min.y
                        } else {
                            bounds.max.y
                        },
                        if i & 4 == 0 {
                            bounds.min.z
                        } else {
                            bounds.max.z
                        },
                    );
                    let clip = m * corner.extend(1.0);
                    assert!(
                        inside(clip),
                        "{bounds:?} aspect {aspect}: {corner} -> {clip}"
                    );
                }
                assert!(camera.far / camera.near < 20.0);
            }
        }
    }

    #[test]
    fn fit_is_tight_on_the_limiting_axis() {
        // A sphere-ish box seen at aspect 1: the bounding sphere touches the
        // frustum, so a point on it just beyond the centre plane leaves it.
        let bounds = Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        };
        let camera = Camera::fit(bounds, 1.0);
        let r = 3f32.sqrt();
        let half = 22.5f32.to_radians();
        // The tangent point of the upper frustum plane on the sphere.
        let d = camera.eye.z;
        let tangent = Vec3::new(0.0, r * half.cos(), r * half.sin());
        let m = camera.clip_from_world(1.0);
        let clip = m * (tangent * 1.01).extend(1.0);
        assert!(clip.y > clip.w, "{d} {clip}");
    }

    #[test]
    fn degenerate_inputs_never_make_nan() {
        let camera = Camera {
            eye: Vec3::ONE,
            target: Vec3::ONE,
            up: Vec3::ZERO,
            fov_y_degrees: f32::NAN,
            near: -1.0,
            far: 0.0,
        };
        assert!(camera.clip_from_world(f32::NAN).is_finite());
        let fitted = Camera::fit(
            Aabb {
                min: Vec3::splat(f32::INFINITY),
                max: Vec3::splat(f32::NEG_INFINITY),
            },
            1.0,
        );
        assert!(fitted.clip_from_world(1.0).is_finite());
    }
}
