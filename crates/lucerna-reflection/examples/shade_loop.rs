//! A fixed amount of shading work for CPU-time measurements that hold up on a
//! shared machine (criterion's wall clock does not):
//!
//! ```text
//! cargo build --release -p lucerna-reflection --example shade_loop
//! perf stat -e task-clock target/release/examples/shade_loop x4 8 reflect 1000
//! ```
//!
//! Arguments: `scalar` (`shade`, one point per call), `x4` (`shade_x4`) or
//! `x8` (`shade_x8`, two of the bench's quads per call),
//! the number of lights (1–8), `reflect` or `halfway`, and the repetitions
//! over the bench's 1024 points (the same sphere, lights and material as
//! `benches/shade.rs`). CPU time / (repetitions · 1024) is the cost per point.

use std::hint::black_box;

use glam::Vec3;
use lucerna_reflection::{Specular, shade, shade_x4, shade_x8};

#[path = "../benches/support/workload.rs"]
mod workload;
use workload::{EYE as eye, lights, material, quads, surface};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: shade_loop scalar|x4|x8 LIGHTS reflect|halfway REPETITIONS";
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
    let material = material();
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
            let quads = quads(&points);
            for _ in 0..repetitions {
                for &(position, normal) in &quads {
                    let c = shade_x4(&material, black_box(&lights), mode, position, normal, eye);
                    sum += c.lane(0) + c.lane(1) + c.lane(2) + c.lane(3);
                }
            }
        }
        "x8" => {
            let quads = quads(&points);
            for _ in 0..repetitions {
                for pair in quads.chunks_exact(2) {
                    let position = [pair[0].0, pair[1].0];
                    let normal = [pair[0].1, pair[1].1];
                    let c = shade_x8(&material, black_box(&lights), mode, position, normal, eye);
                    for half in c {
                        sum += half.lane(0) + half.lane(1) + half.lane(2) + half.lane(3);
                    }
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
