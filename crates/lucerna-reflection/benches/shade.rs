//! `shade` (one point per call) and `shade_x4` (four per call): 1, 2 and 8
//! lights (a mix of point, spot and directional), reflection-vector vs
//! half-vector specular, over a fixed set of 1024 surface points (a whole
//! sphere, so some face each light and some do not). Criterion's time is per 1024 points in both
//! groups: divide by 1024 for ns per point, by 256 for ns per `shade_x4` call.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use lucerna_reflection::{
    Attenuation, Light, LightKind, Material, Specular, Vec3x4, shade, shade_x4,
};

const POINTS: usize = 1024;

fn lights(count: usize) -> Vec<Light> {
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

/// Points on a unit sphere with their exact normals: a 32 × 32 latitude–
/// longitude grid, listed in 2 × 2 blocks of neighbours, as a rasterizer's
/// pixel quads would arrive (so both groups see the same points in the same
/// order, and `shade_x4`'s lanes are coherent the way a quad's pixels are).
fn surface() -> Vec<(Vec3, Vec3)> {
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

fn bench_shade(c: &mut Criterion) {
    let material = Material::new(
        Vec3::splat(0.1),
        Vec3::new(0.8, 0.5, 0.3),
        Vec3::splat(0.5),
        60.0,
        Vec3::ZERO,
    )
    .expect("valid");
    let eye = Vec3::new(0.0, 0.0, 3.5);
    let points = surface();
    let mut group = c.benchmark_group("shade");
    group.throughput(Throughput::Elements(POINTS as u64));
    for count in [1, 2, 8] {
        let lights = lights(count);
        for (name, mode) in [
            ("reflect", Specular::Reflect),
            ("halfway", Specular::Halfway),
        ] {
            group.bench_with_input(BenchmarkId::new(name, count), &lights, |b, lights| {
                b.iter(|| {
                    let mut sum = Vec3::ZERO;
                    for &(position, normal) in &points {
                        sum += shade(&material, black_box(lights), mode, position, normal, eye);
                    }
                    black_box(sum)
                });
            });
        }
    }
    group.finish();

    // The same points, four per call (each 2 × 2 block of the grid).
    let quads: Vec<(Vec3x4, Vec3x4)> = points
        .chunks_exact(4)
        .map(|quad| {
            let position = Vec3x4::from_array([0, 1, 2, 3].map(|i| quad[i].0));
            let normal = Vec3x4::from_array([0, 1, 2, 3].map(|i| quad[i].1));
            (position, normal)
        })
        .collect();
    let mut group = c.benchmark_group("shade_x4");
    group.throughput(Throughput::Elements(POINTS as u64));
    for count in [1, 2, 8] {
        let lights = lights(count);
        for (name, mode) in [
            ("reflect", Specular::Reflect),
            ("halfway", Specular::Halfway),
        ] {
            group.bench_with_input(BenchmarkId::new(name, count), &lights, |b, lights| {
                b.iter(|| {
                    let mut sum = Vec3x4::default();
                    for &(position, normal) in &quads {
                        let c = shade_x4(&material, black_box(lights), mode, position, normal, eye);
                        sum.x += c.x;
                        sum.y += c.y;
                        sum.z += c.z;
                    }
                    black_box(sum)
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_shade);
criterion_main!(benches);
