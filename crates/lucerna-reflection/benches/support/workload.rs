//! The shading workload shared by `benches/shade.rs` and
//! `examples/shade_loop.rs`: one copy, so both measure the same points,
//! lights and material.

use glam::Vec3;
use lucerna_reflection::{Attenuation, Light, LightKind, Material, Vec3x4};

/// Points per pass.
pub const POINTS: usize = 1024;

/// The eye, on +z outside the unit sphere.
pub const EYE: Vec3 = Vec3::new(0.0, 0.0, 3.5);

/// `count` lights around the sphere on a golden-angle spiral: point, spot
/// and directional in turn.
pub fn lights(count: usize) -> Vec<Light> {
    let attenuation = Attenuation::new(1.0, 0.09, 0.032).expect("valid");
    (0..count)
        .map(|i| {
            let angle = i as f32 * 2.399_963; // golden angle
            let position = Vec3::new(3.0 * angle.cos(), 2.0 + i as f32 * 0.25, 3.0 * angle.sin());
            let kind = match i % 3 {
                0 => LightKind::Point {
                    position,
                    attenuation,
                },
                1 => LightKind::Spot {
                    position,
                    direction: -position,
                    attenuation,
                    inner_angle: 0.4,
                    outer_angle: 0.7,
                },
                _ => LightKind::Directional {
                    direction: -position,
                },
            };
            Light::new(kind, Vec3::splat(0.05), Vec3::splat(0.8), Vec3::ONE).expect("valid")
        })
        .collect()
}

/// The material every point is shaded with.
pub fn material() -> Material {
    Material::new(
        Vec3::splat(0.1),
        Vec3::new(0.8, 0.5, 0.3),
        Vec3::splat(0.5),
        60.0,
        Vec3::ZERO,
    )
    .expect("valid")
}

/// Points on a unit sphere with their exact normals: a 32 × 32 latitude–
/// longitude grid, listed in 2 × 2 blocks of neighbours, as a rasterizer's
/// pixel quads would arrive (so both paths see the same points in the same
/// order, and `shade_x4`'s lanes are coherent the way a quad's pixels are).
pub fn surface() -> Vec<(Vec3, Vec3)> {
    (0..POINTS)
        .map(|i| {
            let block = i / 4;
            let column = (block % 16) * 2 + i % 2;
            let row = (block / 16) * 2 + (i / 2) % 2;
            let theta = (row as f32 + 0.5) / 32.0 * core::f32::consts::PI;
            let phi = (column as f32 + 0.5) / 32.0 * core::f32::consts::TAU;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            (n, n)
        })
        .collect()
}

/// [`surface`] four points per entry (each 2 × 2 block of the grid).
pub fn quads(points: &[(Vec3, Vec3)]) -> Vec<(Vec3x4, Vec3x4)> {
    points
        .chunks_exact(4)
        .map(|quad| {
            let position = Vec3x4::from_array([0, 1, 2, 3].map(|i| quad[i].0));
            let normal = Vec3x4::from_array([0, 1, 2, 3].map(|i| quad[i].1));
            (position, normal)
        })
        .collect()
}
