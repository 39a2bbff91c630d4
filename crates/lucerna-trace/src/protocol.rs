//! The reference scene of the accuracy protocol (accuracy notes §2.1 and
//! §6(2)): a unit sphere at the origin, seen from (0, 0, 3.5) along −z with
//! a 35° vertical field of view, lit by one point light at (2.5, 2.5, 3) of
//! intensity 1.6 with attenuation (1, 0.09, 0.032); albedo
//! (1, 0.55, 0.3), ka 0.08, kd 0.7, ks 0.5 (white), Phong exponent 60 on
//! `r·v`; 256 × 256 pixels, 4 × 4 samples per pixel.
//!
//! Interpretation (the notes leave it open): the light's ambient colour is
//! white at intensity 1, so the ambient term is `0.08 · albedo`; its diffuse
//! and specular colours are both 1.6 (white).

use glam::{Mat4, Vec3};
use lucerna_mesh::Mesh;
use lucerna_reflection::{Attenuation, Light, LightKind, Material};
use lucerna_shading::{Camera, Object, Scene};

use crate::{Shape, Surface, Tracer};

/// Image width and height of the protocol, in pixels.
pub const SIZE: u32 = 256;

/// Samples per pixel along each axis in the protocol's accuracy runs.
pub const SAMPLES_PER_AXIS: u32 = 4;

/// The sphere's material: albedo (1, 0.55, 0.3), ka 0.08, kd 0.7, ks 0.5
/// white, shininess 60, no emission.
#[must_use]
pub fn material() -> Material {
    let albedo = Vec3::new(1.0, 0.55, 0.3);
    Material::new(
        0.08 * albedo,
        0.7 * albedo,
        Vec3::splat(0.5),
        60.0,
        Vec3::ZERO,
    )
    .expect("the protocol material is valid")
}

/// The point light at (2.5, 2.5, 3): ambient 1, diffuse and specular 1.6,
/// attenuation (1, 0.09, 0.032).
#[must_use]
pub fn light() -> Light {
    Light::new(
        LightKind::Point {
            position: Vec3::new(2.5, 2.5, 3.0),
            attenuation: Attenuation::new(1.0, 0.09, 0.032).expect("valid attenuation"),
        },
        Vec3::ONE,
        Vec3::splat(1.6),
        Vec3::splat(1.6),
    )
    .expect("the protocol light is valid")
}

/// The camera: eye (0, 0, 3.5) looking at the origin, +y up, 35° vertical
/// field of view, near 0.1, far 100.
#[must_use]
pub fn camera() -> Camera {
    Camera {
        eye: Vec3::new(0.0, 0.0, 3.5),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_degrees: 35.0,
        near: 0.1,
        far: 100.0,
    }
}

/// The analytic truth: the exact unit sphere.
#[must_use]
pub fn analytic_sphere() -> Tracer {
    let sphere = Surface::new(
        Shape::Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        },
        material(),
        Mat4::IDENTITY,
    )
    .expect("the unit sphere is valid");
    Tracer::new(vec![sphere], vec![light()], camera())
}

/// The protocol scene around any mesh (in world space already), for the
/// rasterizer (`lucerna_shading::render`) or for [`Tracer::from_scene`].
#[must_use]
pub fn mesh_scene(mesh: Mesh) -> Scene {
    Scene {
        objects: vec![Object {
            name: "protocol mesh".to_owned(),
            mesh,
            material: material(),
            world_from_object: Mat4::IDENTITY,
        }],
        lights: vec![light()],
        camera: Some(camera()),
    }
}
