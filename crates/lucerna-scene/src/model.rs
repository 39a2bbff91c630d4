//! What a model file (OBJ, glTF, built-in shape) turns into before it joins a
//! scene: objects with their materials and node transforms, lights and
//! cameras in the model's own space, and user-facing notes.

use std::path::Path;

use glam::{Mat4, Vec3};
use lucerna_mesh::{Aabb, Mesh};
use lucerna_reflection::{Attenuation, Light, LightKind, Material};
use lucerna_shading::Camera;

use crate::SceneError;

/// One drawable piece of a model.
#[derive(Clone, Debug)]
pub(crate) struct ModelObject {
    /// Name for messages and `info` (file stem, group, node or shape).
    pub name: String,
    /// The mesh in object space (normals only where the file has them).
    pub mesh: Mesh,
    /// The Phong material.
    pub material: Material,
    /// Name of the file's material, if it has one.
    pub material_name: Option<String>,
    /// Object space to model space (glTF node transforms; identity for OBJ).
    pub model_from_object: Mat4,
}

/// A light with the name the file gave it.
#[derive(Clone, Debug)]
pub(crate) struct NamedLight {
    /// Name for `info`.
    pub name: String,
    /// The light in model space.
    pub light: Light,
}

/// A camera of the file, as placed by one node of the drawn scene.
#[derive(Clone, Debug)]
pub(crate) struct NamedCamera {
    /// Its index in the file's camera list (glTF `cameras`).
    pub index: usize,
    /// The file's name for it (`camera <index>` when it has none).
    pub name: String,
    /// The camera in model space, or why it cannot be used (e.g. an
    /// orthographic projection).
    pub camera: Result<Camera, String>,
}

/// A material as the file defines it, for `info`.
#[derive(Clone, Debug)]
pub(crate) struct NamedMaterial {
    /// The file's name for it.
    pub name: String,
    /// The mapped Phong material.
    pub material: Material,
}

/// Everything one model file contributes.
#[derive(Clone, Debug, Default)]
pub(crate) struct LoadedModel {
    pub objects: Vec<ModelObject>,
    pub lights: Vec<NamedLight>,
    pub cameras: Vec<NamedCamera>,
    pub materials: Vec<NamedMaterial>,
    pub notes: Vec<String>,
}

impl LoadedModel {
    /// Model-space bounds over every object (after its node transform),
    /// or `None` when the model has no vertices.
    pub fn bounds(&self) -> Option<Aabb> {
        bounds_of(self.objects.iter().map(|o| (&o.mesh, o.model_from_object)))
    }
}

/// Bounds of the transformed positions of several meshes.
pub(crate) fn bounds_of<'a>(meshes: impl Iterator<Item = (&'a Mesh, Mat4)>) -> Option<Aabb> {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    let mut any = false;
    for (mesh, matrix) in meshes {
        if matrix == Mat4::IDENTITY {
            if mesh.vertex_count() > 0 {
                let b = mesh.bounds();
                min = min.min(b.min);
                max = max.max(b.max);
                any = true;
            }
        } else {
            for &p in mesh.positions() {
                let p = matrix.transform_point3(p);
                min = min.min(p);
                max = max.max(p);
                any = true;
            }
        }
    }
    (any && min.is_finite() && max.is_finite()).then_some(Aabb { min, max })
}

/// The `fit` transform: bounding-box centre to the origin, uniform scale so
/// that the largest extent becomes 2. A zero-size box is only translated.
pub(crate) fn fit_matrix(bounds: Aabb) -> Mat4 {
    let center = 0.5 * (bounds.min + bounds.max);
    let extent = (bounds.max - bounds.min).max_element();
    let scale = if extent.is_finite() && extent > 0.0 {
        2.0 / extent
    } else {
        1.0
    };
    Mat4::from_scale(Vec3::splat(scale)) * Mat4::from_translation(-center)
}

/// `light` moved by `matrix` (positions as points, directions as vectors,
/// renormalised). Distance attenuation is rescaled by the matrix's mean
/// scale `k` (the cube root of its determinant): `(a, b, c)` becomes
/// `(a, b/k, c/k²)` and a range `r` becomes `r·k`, so a light lights its
/// model the same after `fit` or `scale`. `None` when the matrix collapses a direction to zero.
pub(crate) fn transform_light(light: &Light, matrix: Mat4) -> Option<Light> {
    if matrix == Mat4::IDENTITY {
        return Some(*light);
    }
    let k = glam::Mat3::from_mat4(matrix).determinant().abs().cbrt();
    let rescale = |a: Attenuation| {
        if k.is_finite() && k > 0.0 {
            Attenuation::new(a.constant(), a.linear() / k, a.quadratic() / (k * k))
                .and_then(|scaled| match a.range() {
                    Some(range) => scaled.with_range(range * k),
                    None => Ok(scaled),
                })
                .unwrap_or(a)
        } else {
            a
        }
    };
    let direction = |d: Vec3| {
        let d = matrix.transform_vector3(d);
        (d.length_squared() > 0.0 && d.is_finite()).then(|| d.normalize())
    };
    let kind = match *light.kind() {
        LightKind::Point {
            position,
            attenuation,
        } => LightKind::Point {
            position: matrix.transform_point3(position),
            attenuation: rescale(attenuation),
        },
        LightKind::Directional { direction: d } => LightKind::Directional {
            direction: direction(d)?,
        },
        LightKind::Spot {
            position,
            direction: d,
            attenuation,
            inner_angle,
            outer_angle,
        } => LightKind::Spot {
            position: matrix.transform_point3(position),
            direction: direction(d)?,
            attenuation: rescale(attenuation),
            inner_angle,
            outer_angle,
        },
    };
    Light::new(kind, light.ambient(), light.diffuse(), light.specular()).ok()
}

/// Builds a material, naming `what` (e.g. "material 'red'") in errors.
pub(crate) fn make_material(
    file: &Path,
    what: &str,
    ka: Vec3,
    kd: Vec3,
    ks: Vec3,
    shininess: f32,
    emission: Vec3,
) -> Result<Material, SceneError> {
    Material::new(ka, kd, ks, shininess, emission)
        .map_err(|e| SceneError::new(file, format!("{what}: {e}")))
}

/// Turns a mesh construction error into a scene error about `what`.
pub(crate) fn mesh_error(file: &Path, what: &str, error: impl std::fmt::Display) -> SceneError {
    SceneError::new(file, format!("{what}: {error}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_centres_and_scales_the_largest_extent_to_two() {
        let m = fit_matrix(Aabb {
            min: Vec3::new(1.0, 2.0, 3.0),
            max: Vec3::new(11.0, 4.0, 5.0),
        });
        assert_eq!(m.transform_point3(Vec3::new(6.0, 3.0, 4.0)), Vec3::ZERO);
        assert_eq!(m.transform_point3(Vec3::new(11.0, 3.0, 4.0)), Vec3::X);
        // A point has no extent: translated only.
        let p = Aabb {
            min: Vec3::ONE,
            max: Vec3::ONE,
        };
        assert_eq!(fit_matrix(p), Mat4::from_translation(-Vec3::ONE));
    }

    #[test]
    fn transformed_lights_keep_their_falloff_under_uniform_scale() {
        let attenuation = Attenuation::new(1.0, 0.5, 0.25).unwrap();
        let light = Light::new(
            LightKind::Point {
                position: Vec3::new(4.0, 0.0, 0.0),
                attenuation,
            },
            Vec3::ZERO,
            Vec3::ONE,
            Vec3::ONE,
        )
        .unwrap();
        let scale = Mat4::from_scale(Vec3::splat(0.5));
        let moved = transform_light(&light, scale).unwrap();
        let LightKind::Point {
            position,
            attenuation: a,
        } = *moved.kind()
        else {
            panic!("still a point light")
        };
        assert_eq!(position, Vec3::new(2.0, 0.0, 0.0));
        // The factor at a scaled distance equals the factor at the original one.
        for d in [0.0, 1.0, 3.0] {
            assert!((a.factor(0.5 * d) - attenuation.factor(d)).abs() < 1.0e-6);
        }
        // A matrix that flattens the spot's direction drops the light.
        let spot = Light::new(
            LightKind::Spot {
                position: Vec3::ZERO,
                direction: Vec3::NEG_Z,
                attenuation,
                inner_angle: 0.1,
                outer_angle: 0.2,
            },
            Vec3::ZERO,
            Vec3::ONE,
            Vec3::ONE,
        )
        .unwrap();
        let flatten = Mat4::from_scale(Vec3::new(1.0, 1.0, 0.0));
        assert!(transform_light(&spot, flatten).is_none());
    }
}
