//! A fixed amount of shading work for CPU-time measurements that hold up on a
//! shared machine (criterion's wall clock does not):
//!
//! ```text
//! cargo build --release -p lucerna-reflection --example shade_loop
//! perf stat -e task-clock target/release/examples/shade_loop x4 8 reflect 1000
//! ```
//!
//! Arguments: `scalar` (`shade`, one point per call) or `x4` (`shade_x4`),
//! the number of lights (1–8), `reflect` or `halfway`, and the repetitions
//! over the bench's 1024 points (the same sphere, lights and material as
//! `benches/shade.rs`). CPU time / (repetitions · 1024) is the cost per point.

use std::hint::black_box;

use glam::Vec3;
use lucerna_reflection::{
    Attenuation, Light, LightKind, Material, Specular, Vec3x4, shade, shade_x4,
};

fn lights(count: usize) -> Vec<Light> {
    let attenuation = Attenuation::new(1.0, 0.09, 0.032).expect("valid");
    (0..count)
        .map(|i| {
            let angle = i as f32 * 2.399_963;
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

/// The bench's points: a 32 × 32 latitude–longitude grid in 2 × 2 blocks.
fn surface() -> Vec<(Vec3, Vec3)> {
    (0..1024)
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

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: shade_loop scalar|x4 LIGHTS reflect|halfway REPETITIONS";
    let [_, path, count, mode, repetitions] = args.as_slice() else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let (Ok(count), Ok(repetitions)) = (count.parse::<usize>(), repetitions.parse::<usize>())
    else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let mode = match mode.as_str() {
        "reflect" => Specular::Reflect,
        "halfway" => Specular::Halfway,
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    };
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
    let lights = lights(count);
    let mut sum = Vec3::ZERO;
    match path.as_str() {
        "scalar" => {
            for _ in 0..repetitions {
                for &(position, normal) in &points {
                    sum += shade(&material, black_box(&lights), mode, position, normal, eye);
                }
            }
        }
        "x4" => {
            let quads: Vec<(Vec3x4, Vec3x4)> = points
                .chunks_exact(4)
                .map(|q| {
                    let position = Vec3x4::from_array([q[0].0, q[1].0, q[2].0, q[3].0]);
                    let normal = Vec3x4::from_array([q[0].1, q[1].1, q[2].1, q[3].1]);
                    (position, normal)
                })
                .collect();
            for _ in 0..repetitions {
                for &(position, normal) in &quads {
                    let c = shade_x4(&material, black_box(&lights), mode, position, normal, eye);
                    sum += c.lane(0) + c.lane(1) + c.lane(2) + c.lane(3);
                }
            }
        }
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    }
    println!("checksum {}", black_box(sum).x);
}
