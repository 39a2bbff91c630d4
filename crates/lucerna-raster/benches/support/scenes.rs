//! The deterministic benchmark scenes at 1920×1080, shared by the criterion
//! bench (`benches/raster.rs`) and the profiling example
//! (`examples/frame.rs`).

use glam::{Mat4, Vec3, Vec4};
use lucerna_raster::ClipVertex;

/// Target width.
pub const WIDTH: u32 = 1920;
/// Target height.
pub const HEIGHT: u32 = 1080;

/// One deterministic scene: clip-space positions and triangles.
pub struct Scene {
    pub name: &'static str,
    pub positions: Vec<Vec4>,
    pub triangles: Vec<[u32; 3]>,
}

impl Scene {
    /// The positions as vertices without varyings (the forward draws).
    pub fn vertices(&self) -> Vec<ClipVertex<()>> {
        self.positions
            .iter()
            .map(|&position| ClipVertex {
                position,
                varying: (),
            })
            .collect()
    }
}

/// The benchmark camera: OpenGL perspective, looking down −z.
pub fn camera() -> Mat4 {
    let proj = glam::camera::rh::proj::opengl::perspective(
        45f32.to_radians(),
        WIDTH as f32 / HEIGHT as f32,
        0.1,
        100.0,
    );
    let view = glam::camera::rh::view::look_at_mat4(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, Vec3::Y);
    proj * view
}

/// The anchors' UV sphere (radius 1 after fitting, `lucerna_mesh`'s
/// lat-long layout), seen from (0, 0, 3).
pub fn sphere(name: &'static str, slices: u32, stacks: u32) -> Scene {
    let clip_from_world = camera();
    let mesh = lucerna_mesh::shapes::uv_sphere(1.0, slices, stacks);
    Scene {
        name,
        positions: mesh
            .positions()
            .iter()
            .map(|p| clip_from_world * p.extend(1.0))
            .collect(),
        triangles: mesh.indices().to_vec(),
    }
}

/// A full-screen grid of `nx` × `ny` quads (2 triangles each), z = 0.
pub fn grid(name: &'static str, nx: u32, ny: u32) -> Scene {
    let mut positions = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let x = 2.0 * i as f32 / nx as f32 - 1.0;
            let y = 2.0 * j as f32 / ny as f32 - 1.0;
            positions.push(Vec4::new(x, y, 0.0, 1.0));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let a = j * (nx + 1) + i;
            triangles.extend([[a, a + 1, a + nx + 2], [a, a + nx + 2, a + nx + 1]]);
        }
    }
    Scene {
        name,
        positions,
        triangles,
    }
}

/// `count` large random triangles (about 0.3–1.2 of the screen height across).
pub fn large(name: &'static str, count: usize) -> Scene {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut positions = Vec::new();
    for _ in 0..count {
        let (cx, cy, z) = (next() * 2.0 - 1.0, next() * 2.0 - 1.0, next() * 1.8 - 0.9);
        let r = 0.15 + next() * 0.45;
        let a0 = next() * std::f32::consts::TAU;
        for k in 0..3 {
            let a = a0 + k as f32 * 2.1;
            positions.push(Vec4::new(
                cx + r * a.cos() * 0.5625,
                cy + r * a.sin(),
                z,
                1.0,
            ));
        }
    }
    let triangles = lucerna_raster::sequential_triangles(positions.len());
    Scene {
        name,
        positions,
        triangles,
    }
}

/// `layers` full-screen quads, back to front (every layer passes the test).
pub fn fullscreen(name: &'static str, layers: u32) -> Scene {
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for l in 0..layers {
        let z = 0.9 - 1.8 * l as f32 / layers as f32;
        let base = positions.len() as u32;
        positions.extend(
            [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                .map(|(x, y)| Vec4::new(x, y, z, 1.0)),
        );
        triangles.extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    }
    Scene {
        name,
        positions,
        triangles,
    }
}
