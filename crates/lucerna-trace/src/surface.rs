//! Surfaces: analytic quadrics and tori with exact normals, and meshes.

use glam::{DMat3, DMat4, DVec3, Mat4, Vec3};
use lucerna_mesh::Mesh;
use lucerna_reflection::Material;

use crate::TraceError;
use crate::ray::Ray;
use crate::roots::real_roots;

/// The geometry of a [`Surface`], in object space.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere; exact normal `(p − centre) / radius`.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius (> 0).
        radius: f32,
    },
    /// An axis-aligned ellipsoid; exact normal ∝ `(x/a², y/b², z/c²)` with
    /// `(x, y, z) = p − centre`.
    Ellipsoid {
        /// Centre.
        center: Vec3,
        /// Semi-axes `(a, b, c)` along x, y, z (each > 0).
        semi_axes: Vec3,
    },
    /// A ring torus around the y axis through the origin (the convention of
    /// `lucerna_mesh::shapes::torus`): the points at distance
    /// `minor_radius` from the circle of radius `major_radius` in `y = 0`.
    Torus {
        /// Radius of the centre circle, `R` (> `minor_radius`).
        major_radius: f32,
        /// Radius of the tube, `r` (> 0).
        minor_radius: f32,
    },
    /// A triangle mesh: ray cast through a BVH, shading normal interpolated
    /// from the vertex normals with the hit's barycentrics and renormalised
    /// (the mesh's own normals, or, like the rasterizer, the default
    /// weighting's when it has none).
    Mesh(Mesh),
}

/// One object of a traced scene: a [`Shape`], its [`Material`] and its
/// object-to-world transform (any finite invertible affine matrix; normals
/// go through its inverse transpose).
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    shape: Shape,
    material: Material,
    world_from_object: Mat4,
}

impl Surface {
    /// Validates the shape's parameters and the transform.
    ///
    /// # Errors
    /// [`TraceError::InvalidShape`] for a non-finite or non-positive radius
    /// or semi-axis, or a torus with `minor_radius >= major_radius`;
    /// [`TraceError::SingularTransform`] for a transform that is not finite,
    /// not affine or not invertible.
    pub fn new(
        shape: Shape,
        material: Material,
        world_from_object: Mat4,
    ) -> Result<Surface, TraceError> {
        fn positive(field: &'static str, value: f32) -> Result<(), TraceError> {
            if !value.is_finite() {
                return Err(TraceError::InvalidShape {
                    field,
                    reason: "is not finite",
                });
            }
            if value <= 0.0 {
                return Err(TraceError::InvalidShape {
                    field,
                    reason: "must be greater than zero",
                });
            }
            Ok(())
        }
        fn finite(field: &'static str, value: Vec3) -> Result<(), TraceError> {
            if value.is_finite() {
                Ok(())
            } else {
                Err(TraceError::InvalidShape {
                    field,
                    reason: "is not finite",
                })
            }
        }
        match &shape {
            Shape::Sphere { center, radius } => {
                finite("center", *center)?;
                positive("radius", *radius)?;
            }
            Shape::Ellipsoid { center, semi_axes } => {
                finite("center", *center)?;
                positive("semi_axes.x", semi_axes.x)?;
                positive("semi_axes.y", semi_axes.y)?;
                positive("semi_axes.z", semi_axes.z)?;
            }
            Shape::Torus {
                major_radius,
                minor_radius,
            } => {
                positive("major_radius", *major_radius)?;
                positive("minor_radius", *minor_radius)?;
                if minor_radius >= major_radius {
                    return Err(TraceError::InvalidShape {
                        field: "minor_radius",
                        reason: "must be smaller than major_radius (ring torus)",
                    });
                }
            }
            Shape::Mesh(_) => {}
        }
        let m = world_from_object.as_dmat4();
        let affine = m.row(3) == glam::DVec4::new(0.0, 0.0, 0.0, 1.0);
        let det = DMat3::from_mat4(m).determinant();
        if !m.is_finite() || !affine || !det.is_finite() || det == 0.0 {
            return Err(TraceError::SingularTransform);
        }
        if !m.inverse().is_finite() {
            return Err(TraceError::SingularTransform);
        }
        Ok(Surface {
            shape,
            material,
            world_from_object,
        })
    }

    /// The shape.
    #[must_use]
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The material.
    #[must_use]
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// The object-to-world transform.
    #[must_use]
    pub fn world_from_object(&self) -> Mat4 {
        self.world_from_object
    }
}

/// Which faces a ray may hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Facing {
    Any,
    FrontOnly,
    BackOnly,
}

impl Facing {
    #[inline]
    pub(crate) fn accepts(self, front_facing: bool) -> bool {
        match self {
            Facing::Any => true,
            Facing::FrontOnly => front_facing,
            Facing::BackOnly => !front_facing,
        }
    }
}

/// An analytic shape, prepared: parameters in `f64`, the transform and its
/// inverse in `f64`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Analytic {
    kind: AnalyticKind,
    world_from_object: DMat4,
    object_from_world: DMat4,
    /// Inverse transpose of the linear part (object normal → world normal).
    normal_to_world: DMat3,
}

#[derive(Clone, Copy, Debug)]
enum AnalyticKind {
    /// Centre and semi-axes (a sphere has equal ones).
    Ellipsoid {
        center: DVec3,
        semi_axes: DVec3,
    },
    Torus {
        major: f64,
        minor: f64,
    },
}

/// An analytic hit, in world space.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AnalyticHit {
    pub(crate) t: f64,
    pub(crate) position: DVec3,
    pub(crate) normal: DVec3,
    pub(crate) front_facing: bool,
}

impl Analytic {
    /// `None` for a mesh.
    pub(crate) fn prepare(surface: &Surface) -> Option<Analytic> {
        let kind = match surface.shape {
            Shape::Sphere { center, radius } => AnalyticKind::Ellipsoid {
                center: center.as_dvec3(),
                semi_axes: DVec3::splat(f64::from(radius)),
            },
            Shape::Ellipsoid { center, semi_axes } => AnalyticKind::Ellipsoid {
                center: center.as_dvec3(),
                semi_axes: semi_axes.as_dvec3(),
            },
            Shape::Torus {
                major_radius,
                minor_radius,
            } => AnalyticKind::Torus {
                major: f64::from(major_radius),
                minor: f64::from(minor_radius),
            },
            Shape::Mesh(_) => return None,
        };
        let world_from_object = surface.world_from_object.as_dmat4();
        let object_from_world = world_from_object.inverse();
        let normal_to_world = DMat3::from_mat4(object_from_world).transpose();
        Some(Analytic {
            kind,
            world_from_object,
            object_from_world,
            normal_to_world,
        })
    }

    /// The nearest hit with `t` in `[ray.t_min, t_max]` whose facing is
    /// accepted.
    pub(crate) fn intersect(&self, ray: &Ray, t_max: f64, facing: Facing) -> Option<AnalyticHit> {
        let origin = self.object_from_world.transform_point3(ray.origin);
        let direction = self.object_from_world.transform_vector3(ray.direction);
        // Object space: unit direction, t scaled back to world parameters.
        let scale = direction.length();
        if scale.is_nan() || scale <= 0.0 || !scale.is_finite() {
            return None;
        }
        let unit = direction / scale;
        let (lo, hi) = (ray.t_min * scale, t_max * scale);
        let mut best: Option<AnalyticHit> = None;
        let mut consider = |t_object: f64, point: DVec3, normal_object: DVec3| -> bool {
            let normal = (self.normal_to_world * normal_object).normalize_or_zero();
            let front_facing = normal.dot(ray.direction) < 0.0;
            if !facing.accepts(front_facing) {
                return false;
            }
            best = Some(AnalyticHit {
                t: t_object / scale,
                position: self.world_from_object.transform_point3(point),
                normal,
                front_facing,
            });
            true
        };
        match self.kind {
            AnalyticKind::Ellipsoid { center, semi_axes } => {
                // Scale to the unit sphere, where the quadratic is solved
                // in its cancellation-free form (Ray Tracing Gems, ch. 7).
                let o = (origin - center) / semi_axes;
                let d = unit / semi_axes;
                let a = d.length_squared();
                let b = o.dot(d); // half the linear coefficient
                let f = o - (b / a) * d;
                let discriminant = a * (1.0 - f.length_squared());
                if discriminant < 0.0 {
                    return None;
                }
                let c = o.length_squared() - 1.0;
                let q = -b - b.signum() * discriminant.sqrt();
                let (mut t0, mut t1) = if q == 0.0 { (0.0, 0.0) } else { (c / q, q / a) };
                if t0 > t1 {
                    std::mem::swap(&mut t0, &mut t1);
                }
                for t in [t0, t1] {
                    if t < lo || t > hi {
                        continue;
                    }
                    // Project onto the exact surface.
                    let unit_point = (o + t * d).normalize_or_zero();
                    let point = center + unit_point * semi_axes;
                    let normal = unit_point / semi_axes;
                    if consider(t, point, normal) {
                        break;
                    }
                }
            }
            AnalyticKind::Torus { major, minor } => {
                // Restrict to the bounding sphere, re-centred on its entry
                // point so the quartic's coefficients stay well scaled.
                let bound = major + minor;
                let b = origin.dot(unit);
                let f = origin - b * unit;
                let discriminant = bound * bound - f.length_squared();
                if discriminant < 0.0 {
                    return None;
                }
                let half = discriminant.sqrt();
                let (enter, exit) = (-b - half, -b + half);
                let (lo, hi) = (lo.max(enter), hi.min(exit));
                if lo > hi {
                    return None;
                }
                let shift = lo;
                let o = origin + shift * unit;
                for t in torus_roots(o, unit, major, minor, hi - lo).as_slice() {
                    let point = o + *t * unit;
                    if consider(shift + t, point, torus_normal(point, major)) {
                        break;
                    }
                }
            }
        }
        best
    }
}

/// The roots in `[0, t_max]` of the torus quartic along `o + t·d` (`d` a
/// unit vector), ascending.
pub(crate) fn torus_roots(
    o: DVec3,
    d: DVec3,
    major: f64,
    minor: f64,
    t_max: f64,
) -> crate::roots::Roots {
    // (|p|² + R² − r²)² − 4R²(x² + z²) along the ray:
    // (t² + b·t + k)² − 4R²(e·t² + f·t + g).
    let b = 2.0 * o.dot(d);
    let k = o.length_squared() + major * major - minor * minor;
    let e = d.x * d.x + d.z * d.z;
    let f = 2.0 * (o.x * d.x + o.z * d.z);
    let g = o.x * o.x + o.z * o.z;
    let four_r2 = 4.0 * major * major;
    let coefficients = [
        k * k - four_r2 * g,
        2.0 * b * k - four_r2 * f,
        b * b + 2.0 * k - four_r2 * e,
        2.0 * b,
        1.0,
    ];
    real_roots(&coefficients, 0.0, t_max)
}

/// The torus's exact outward normal at (or near) `p`: from the nearest point
/// of the centre circle to `p`.
pub(crate) fn torus_normal(p: DVec3, major: f64) -> DVec3 {
    let radial = DVec3::new(p.x, 0.0, p.z);
    let rho = radial.length();
    let on_circle = if rho > 0.0 {
        radial * (major / rho)
    } else {
        DVec3::new(major, 0.0, 0.0)
    };
    (p - on_circle).normalize_or_zero()
}

/// Distance from `p` to the torus surface (the solver's residual).
pub(crate) fn torus_distance(p: DVec3, major: f64, minor: f64) -> f64 {
    let rho = (p.x * p.x + p.z * p.z).sqrt();
    ((rho - major).hypot(p.y) - minor).abs()
}
