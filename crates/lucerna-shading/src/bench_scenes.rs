//! The anchor scenes (`shared/anchors/scenes/*.json`) built in code, shared
//! by the criterion benches, the xtask and the CLI's measurements.
//!
//! All three: a UV sphere of radius 1 at the origin (the anchors' fitted
//! sphere), eye (0, 0, 3) looking at the origin, 45° vertical field of view,
//! near 0.1, far 100, two point lights (a white one up right, a blue one low
//! left), material ka 0.1, kd (0.7, 0.5, 0.3), ks 0.5, shininess 64 on the
//! low-poly sphere and 32 on the others; 1920 × 1080, linear output.

use glam::Vec3;
use lucerna_mesh::shapes;
use lucerna_reflection::{Attenuation, Light, LightKind, Material};

use crate::{Camera, Encoding, Method, Object, RenderOptions, Scene};

/// One of the three anchor spheres.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AnchorSphere {
    /// 24 slices × 12 stacks = 528 triangles (`sphere_lo.json`).
    LowPoly,
    /// 200 × 201 = 80,000 triangles (`sphere_80k.json`).
    Mid80k,
    /// 1000 × 501 = 1,000,000 triangles (`sphere_1m.json`).
    High1m,
}

impl AnchorSphere {
    /// All three, smallest first.
    pub const ALL: [AnchorSphere; 3] = [
        AnchorSphere::LowPoly,
        AnchorSphere::Mid80k,
        AnchorSphere::High1m,
    ];

    /// A short name: `lo`, `80k`, `1m`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            AnchorSphere::LowPoly => "lo",
            AnchorSphere::Mid80k => "80k",
            AnchorSphere::High1m => "1m",
        }
    }

    /// (slices, stacks) of the UV sphere.
    #[must_use]
    pub fn resolution(self) -> (u32, u32) {
        match self {
            AnchorSphere::LowPoly => (24, 12),
            AnchorSphere::Mid80k => (200, 201),
            AnchorSphere::High1m => (1000, 501),
        }
    }

    /// The material's shininess (64 on the low-poly sphere, else 32).
    #[must_use]
    pub fn shininess(self) -> f32 {
        if self == AnchorSphere::LowPoly {
            64.0
        } else {
            32.0
        }
    }

    /// The scene (sphere with exact normals, lights, camera).
    #[must_use]
    pub fn scene(self) -> Scene {
        let (slices, stacks) = self.resolution();
        let mesh = shapes::uv_sphere(1.0, slices, stacks);
        let material = Material::new(
            Vec3::splat(0.1),
            Vec3::new(0.7, 0.5, 0.3),
            Vec3::splat(0.5),
            self.shininess(),
            Vec3::ZERO,
        )
        .expect("the anchor material is valid");
        Scene {
            objects: vec![Object {
                name: format!("anchor sphere {}", self.name()),
                mesh,
                material,
                world_from_object: glam::Mat4::IDENTITY,
            }],
            lights: anchor_lights(),
            camera: Some(Camera::default()),
        }
    }

    /// 1920 × 1080, linear 8-bit output, the given method, everything else
    /// default (no culling, one-sided, `r·v` specular).
    #[must_use]
    pub fn options(self, method: Method) -> RenderOptions {
        RenderOptions {
            width: 1920,
            height: 1080,
            method,
            encoding: Encoding::Linear,
            ..RenderOptions::default()
        }
    }
}

/// The anchors' two point lights.
#[must_use]
pub fn anchor_lights() -> Vec<Light> {
    let white = Light::new(
        LightKind::Point {
            position: Vec3::new(2.0, 2.0, 3.0),
            attenuation: Attenuation::new(1.0, 0.05, 0.01).expect("valid attenuation"),
        },
        Vec3::splat(0.2),
        Vec3::ONE,
        Vec3::ONE,
    )
    .expect("valid light");
    let blue = Light::new(
        LightKind::Point {
            position: Vec3::new(-3.0, -1.0, 2.0),
            attenuation: Attenuation::new(1.0, 0.1, 0.02).expect("valid attenuation"),
        },
        Vec3::new(0.0, 0.0, 0.05),
        Vec3::new(0.2, 0.3, 0.8),
        Vec3::new(0.3, 0.4, 0.9),
    )
    .expect("valid light");
    vec![white, blue]
}
