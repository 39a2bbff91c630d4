//! Normal computation, crease splitting and welding on 100k and 1M
//! triangles (deterministic jittered height fields, one thread).
//!
//! `cargo bench -p lucerna-mesh --bench normals`

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use lucerna_mesh::{Mesh, NormalOptions, Weighting};

/// xorshift64* in [-1, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40;
        bits as f32 / (1u64 << 23) as f32 - 1.0
    }
}

/// A jittered, randomly-diagonalised height field of `2 n²` triangles.
fn height_field(n: usize) -> Mesh {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let side = n + 1;
    let mut positions = Vec::with_capacity(side * side);
    for j in 0..side {
        for i in 0..side {
            let x = (i as f32 + 0.3 * rng.next()) / n as f32 * 2.0 - 1.0;
            let y = (j as f32 + 0.3 * rng.next()) / n as f32 * 2.0 - 1.0;
            let z = 0.3 * (2.0 * x).sin() * (3.0 * y).cos() + 0.002 * rng.next();
            positions.push(Vec3::new(x, y, z));
        }
    }
    let mut indices = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            let a = (j * side + i) as u32;
            let (b, c, d) = (a + 1, a + side as u32 + 1, a + side as u32);
            if rng.next() < 0.0 {
                indices.extend([[a, b, c], [a, c, d]]);
            } else {
                indices.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    Mesh::new(positions, indices).expect("valid grid")
}

fn soup(mesh: &Mesh) -> Mesh {
    let positions: Vec<Vec3> = mesh
        .indices()
        .iter()
        .flat_map(|t| t.map(|v| mesh.positions()[v as usize]))
        .collect();
    let count = positions.len() as u32;
    Mesh::new(
        positions,
        (0..count / 3)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect(),
    )
    .expect("valid soup")
}

fn benches(c: &mut Criterion) {
    for (label, n) in [("100k", 224), ("1M", 708)] {
        let mesh = height_field(n);
        let triangles = mesh.triangle_count() as u64;
        let mut group = c.benchmark_group(format!("normals_{label}"));
        group.throughput(Throughput::Elements(triangles));
        group.sample_size(10);
        group.bench_function("face_normals", |b| {
            b.iter(|| black_box(&mesh).face_normals())
        });
        for weighting in Weighting::ALL {
            group.bench_with_input(
                BenchmarkId::new("vertex_normals", weighting.name()),
                &weighting,
                |b, &w| b.iter(|| black_box(&mesh).vertex_normals(w)),
            );
        }
        let crease = NormalOptions {
            crease_angle_deg: 30.0,
            weld_tolerance: None,
            ..NormalOptions::default()
        };
        group.bench_function("crease_30deg_no_weld", |b| {
            b.iter(|| black_box(mesh.clone()).with_computed_normals(&crease))
        });
        let soup = soup(&mesh);
        group.bench_function("welded_soup", |b| b.iter(|| black_box(&soup).welded(1e-5)));
        group.bench_function("computed_normals_soup_default", |b| {
            b.iter(|| black_box(soup.clone()).with_computed_normals(&NormalOptions::default()))
        });
        group.finish();
    }
}

criterion_group!(normals, benches);
criterion_main!(normals);
