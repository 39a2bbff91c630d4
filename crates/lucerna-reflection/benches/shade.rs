//! `shade` (one point per call), `shade_x4` (four) and `shade_x8` (eight): 1, 2 and 8
//! lights (a mix of point, spot and directional), reflection-vector vs
//! half-vector specular, over a fixed set of 1024 surface points (a whole
//! sphere, so some face each light and some do not). Criterion's time is per 1024 points in both
//! groups: divide by 1024 for ns per point, by 256 for ns per `shade_x4` call,
//! by 128 per `shade_x8` call.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use lucerna_reflection::{Specular, Vec3x4, shade, shade_x4, shade_x8};

#[path = "support/workload.rs"]
mod workload;
use workload::{EYE as eye, POINTS, lights, material, quads, surface};

fn bench_shade(c: &mut Criterion) {
    let material = material();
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
    let quads = quads(&points);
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

    // The same quads, two per call (eight points).
    let mut group = c.benchmark_group("shade_x8");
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
                    for pair in quads.chunks_exact(2) {
                        let position = [pair[0].0, pair[1].0];
                        let normal = [pair[0].1, pair[1].1];
                        let c = shade_x8(&material, black_box(lights), mode, position, normal, eye);
                        for half in c {
                            sum.x += half.x;
                            sum.y += half.y;
                            sum.z += half.z;
                        }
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
