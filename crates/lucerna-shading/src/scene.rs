//! The render-ready scene: objects in world space, lights and an optional camera.
//!
//! This is the contract between `lucerna-scene` (which builds it from files)
//! and the strategies in this crate (which render it). Everything here is
//! already validated: meshes by `lucerna_mesh::Mesh::new`, materials and
//! lights by their constructors in `lucerna_reflection`.

use glam::{Mat4, Vec3};
use lucerna_mesh::Mesh;
use lucerna_reflection::{Light, Material};

use crate::Camera;

/// One drawable object: a mesh, its material and where it sits in the world.
#[derive(Clone, Debug)]
pub struct Object {
    /// A human-readable name (file name, glTF node name, built-in shape).
    pub name: String,
    /// The mesh in object space. It must carry vertex normals by the time it
    /// is rendered (`lucerna-scene` computes them when the file has none).
    pub mesh: Mesh,
    /// The Phong material.
    pub material: Material,
    /// Object space to world space. Normals use its inverse transpose.
    pub world_from_object: Mat4,
}

/// Everything one frame needs besides the per-frame options.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// The objects, drawn in this order.
    pub objects: Vec<Object>,
    /// The lights, in world space.
    pub lights: Vec<Light>,
    /// The camera; `None` means "fit one to the scene's bounds".
    pub camera: Option<Camera>,
}

impl Scene {
    /// World-space bounds of every object, or `None` for an empty scene.
    #[must_use]
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        let mut any = false;
        for object in &self.objects {
            for &p in object.mesh.positions() {
                let p = object.world_from_object.transform_point3(p);
                min = min.min(p);
                max = max.max(p);
                any = true;
            }
        }
        any.then_some((min, max))
    }

    /// Total triangle count over all objects.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.mesh.triangle_count()).sum()
    }
}
