//! Test meshes, a seeded RNG and a coverage counter built on the public API.

use std::sync::atomic::{AtomicU32, Ordering};

use glam::{DMat3, DVec3, Vec4};

use crate::raster::EdgeRule;
use crate::{Buffer2d, ClipVertex, DepthTest, Fragment, RasterConfig, Rasterizer};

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

/// Lat-long sphere with pole fans: `slices` around, `stacks` bands.
pub fn uv_sphere(slices: u32, stacks: u32) -> TestMesh {
    let mut positions = vec![DVec3::Z];
    for s in 1..stacks {
        let theta = std::f64::consts::PI * s as f64 / stacks as f64;
        for k in 0..slices {
            let phi = std::f64::consts::TAU * k as f64 / slices as f64;
            positions.push(DVec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            ));
        }
    }
    positions.push(-DVec3::Z);
    let south = positions.len() as u32 - 1;
    let ring = |s: u32, k: u32| 1 + (s - 1) * slices + k % slices;
    let mut triangles = Vec::new();
    for k in 0..slices {
        triangles.push([0, ring(1, k), ring(1, k + 1)]);
    }
    for s in 1..stacks - 1 {
        for k in 0..slices {
            let (a, b, c, d) = (
                ring(s, k),
                ring(s, k + 1),
                ring(s + 1, k),
                ring(s + 1, k + 1),
            );
            triangles.push([a, c, d]);
            triangles.push([a, d, b]);
        }
    }
    for k in 0..slices {
        triangles.push([south, ring(stacks - 1, k + 1), ring(stacks - 1, k)]);
    }
    TestMesh {
        positions,
        triangles,
    }
}

/// Icosphere: subdivided icosahedron, vertices on the unit sphere.
pub fn icosphere(level: u32) -> TestMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut cache = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<DVec3>| {
            *cache.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                positions.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    TestMesh {
        positions,
        triangles,
    }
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
