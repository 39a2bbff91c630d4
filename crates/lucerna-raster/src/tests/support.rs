//! Test meshes, a seeded RNG and a coverage counter built on the public API.

use std::sync::atomic::{AtomicU32, Ordering};

use glam::{DMat3, DVec3, Vec3, Vec4};

use crate::raster::EdgeRule;
use crate::{Buffer2d, ClipVertex, DepthTest, Fragment, RasterConfig, Rasterizer};

/// The centre of a random test triangle in front of the eye (x, y in
/// [−1.2, 1.2], z in [−6, −0.5]), for [`random_vertex`].
pub fn random_centre(rng: &mut Rng) -> Vec3 {
    Vec3::new(
        rng.range(-1.2, 1.2) as f32,
        rng.range(-1.2, 1.2) as f32,
        rng.range(-6.0, -0.5) as f32,
    )
}

/// A random vertex within `size` of `centre` per axis, in clip space of a
/// perspective with near 0.1 and far 20: clip = (x, 1.7 y, a z + b, −z)
/// (vertices behind the near plane give clipped pieces).
pub fn random_vertex(rng: &mut Rng, centre: Vec3, size: f32) -> Vec4 {
    let p = centre
        + size
            * Vec3::new(
                rng.range(-1.0, 1.0) as f32,
                rng.range(-1.0, 1.0) as f32,
                rng.range(-1.0, 1.0) as f32,
            );
    let (n, f) = (0.1f32, 20.0f32);
    Vec4::new(
        p.x,
        p.y * 1.7,
        -(f + n) / (f - n) * p.z - 2.0 * f * n / (f - n),
        -p.z,
    )
}

/// A random four-component varying of triangle `t` (the last component is
/// `t`, so a pixel tells which triangle it came from).
pub fn random_varying(rng: &mut Rng, t: usize) -> Vec4 {
    Vec4::new(
        rng.range(0.0, 1.0) as f32,
        rng.range(-2.0, 2.0) as f32,
        rng.range(0.0, 100.0) as f32,
        t as f32,
    )
}

/// xorshift64* (the protocol's generator).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.max(1))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// A uniformly random rotation (random axis and angle).
    pub fn rotation(&mut self) -> DMat3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f64::consts::TAU);
        let r = (1.0 - z * z).sqrt();
        let axis = DVec3::new(r * phi.cos(), r * phi.sin(), z);
        DMat3::from_axis_angle(axis, self.range(0.0, std::f64::consts::TAU))
    }
}

/// A closed triangle mesh, counter-clockwise = outward.
pub struct TestMesh {
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl TestMesh {
    fn from_mesh(mesh: &lucerna_mesh::Mesh) -> TestMesh {
        TestMesh {
            positions: mesh.positions().iter().map(|p| p.as_dvec3()).collect(),
            triangles: mesh.indices().to_vec(),
        }
    }
}

/// Lat-long unit sphere with pole fans (`lucerna_mesh::shapes::uv_sphere`,
/// closed by index): `slices` around, `stacks` bands.
pub fn uv_sphere(slices: u32, stacks: u32) -> TestMesh {
    TestMesh::from_mesh(&lucerna_mesh::shapes::uv_sphere(1.0, slices, stacks))
}

/// Icosphere (`lucerna_mesh::shapes::icosphere`): subdivided icosahedron,
/// vertices on the unit sphere.
pub fn icosphere(level: u32) -> TestMesh {
    TestMesh::from_mesh(&lucerna_mesh::shapes::icosphere(1.0, level))
}

/// Per-sample fragment counts of one draw, split by facing.
pub struct Coverage {
    pub width: u32,
    pub front: Vec<u32>,
    pub back: Vec<u32>,
}

impl Coverage {
    pub fn total(&self, x: u32, y: u32) -> u32 {
        let i = (y * self.width + x) as usize;
        self.front[i] + self.back[i]
    }
}

/// Draws with the production pipeline (no depth test) and counts every
/// fragment per sample: additive coverage.
pub fn coverage(
    rule: EdgeRule,
    width: u32,
    height: u32,
    clip: &[Vec4],
    triangles: &[[u32; 3]],
) -> Coverage {
    let config = RasterConfig {
        depth_test: DepthTest::Always,
        depth_write: false,
        ..RasterConfig::default()
    };
    let raster = Rasterizer::new(config).with_rule(rule);
    let n = (width * height) as usize;
    let front: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
    let back: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
    let vertices: Vec<ClipVertex<()>> = clip
        .iter()
        .map(|&position| ClipVertex {
            position,
            varying: (),
        })
        .collect();
    let shader = |f: &Fragment<()>| -> Option<u8> {
        let i = (f.y * width + f.x) as usize;
        if f.front_facing { &front[i] } else { &back[i] }.fetch_add(1, Ordering::Relaxed);
        None
    };
    let mut target = Buffer2d::new(width, height, 0u8);
    raster.draw(&vertices, triangles, &shader, 0, &mut target);
    Coverage {
        width,
        front: front.into_iter().map(AtomicU32::into_inner).collect(),
        back: back.into_iter().map(AtomicU32::into_inner).collect(),
    }
}

/// Clip position (w = 1) of a window-space point on a `width` × `height` target.
pub fn clip_from_window(x: f64, y: f64, width: u32, height: u32) -> Vec4 {
    Vec4::new(
        (2.0 * x / width as f64 - 1.0) as f32,
        (1.0 - 2.0 * y / height as f64) as f32,
        0.0,
        1.0,
    )
}

/// Clip positions of a mesh rotated by `rotation`, scaled to 0.9 NDC,
/// orthographic.
pub fn orthographic(mesh: &TestMesh, rotation: DMat3) -> Vec<Vec4> {
    mesh.positions
        .iter()
        .map(|&p| {
            let q = rotation * p * 0.9;
            Vec4::new(q.x as f32, q.y as f32, (q.z * 0.5) as f32, 1.0)
        })
        .collect()
}
