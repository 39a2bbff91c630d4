//! ns per `shade` call: 1, 2 and 8 lights (a mix of point, spot and
//! directional), reflection-vector vs half-vector specular, over a fixed set
//! of 1024 surface points so branches are not perfectly predicted.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use lucerna_reflection::{Attenuation, Light, LightKind, Material, Specular, shade};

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

/// Points on a unit sphere (Fibonacci lattice) with their exact normals.
fn surface() -> Vec<(Vec3, Vec3)> {
    (0..POINTS)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f32 + 0.5) / POINTS as f32;
            let r = (1.0 - y * y).sqrt();
            let phi = i as f32 * 2.399_963;
            let n = Vec3::new(r * phi.cos(), y, r * phi.sin());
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
}

criterion_group!(benches, bench_shade);
criterion_main!(benches);
