//! Numeric stability (issue #7, docs/failure-modes.md "Numeric
//! stability"): a small perturbation of one vertex or of the light changes
//! the image only a little away from silhouettes, and the output is
//! bit-identical for 1, 2 and 4 threads and from run to run.
//!
//! Every perturbed frame is compared with the unperturbed one on the
//! interior only: pixels covered in both frames and not within 1 pixel of a
//! silhouette of either (coverage is read off two renders with different
//! backgrounds: a pixel is covered when it does not change with the
//! background). Gouraud and Phong are continuous in the vertex positions
//! and the light, so their interior change is bounded in size; flat shading
//! jumps by a whole facet step where a moved edge crosses a pixel centre,
//! so its bound is on the number of pixels that change; adaptive may switch
//! a triangle's method, so its bound is the size bound plus its 1-code
//! budget. A discontinuous "perturbation" (the moved vertex's normal
//! flipped sideways by the sign of the step) is the negative control: it
//! must break the same bound. Numbers:
//! `cargo test -p lucerna-shading --test stability -- --nocapture`.

use std::sync::OnceLock;

use glam::{Mat4, Vec3};
use lucerna_mesh::{Mesh, shapes};
use lucerna_reflection::{Attenuation, Light, LightKind, Material};
use lucerna_shading::{Camera, Method, Object, RenderOptions, Scene, render, render_linear};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};

/// Side of the square test frames, in pixels.
const SIZE: u32 = 64;

/// The scene's size (the sphere's diameter); perturbations are `EPSILON`
/// of it.
const SCENE_SIZE: f32 = 2.0;
const EPSILON: f32 = 1e-4;

/// Largest interior change, per channel in linear [0, 1], that Gouraud and
/// Phong may show for an ε-perturbation (measured: see the docs page).
const CONTINUOUS_BOUND: f32 = 1e-3;
/// Adaptive: the continuous bound plus twice its default budget of 1
/// output code (a switch of method can take a pixel from 1 code above Phong
/// to 1 code below); one sRGB code is at most 2.28/255 ≈ 0.009 in linear
/// light (the slope of the curve at 1), so 2 codes ≤ 0.018 < 0.02.
const ADAPTIVE_BOUND: f32 = CONTINUOUS_BOUND + 0.02;
/// Flat: at most this many interior pixels may change by more than
/// `CONTINUOUS_BOUND` (each a pixel centre that a moved edge crossed).
const FLAT_FLIPS: usize = 6;

fn config(seed: u64, cases: u32) -> Config {
    Config {
        cases,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

fn light_at(position: Vec3) -> Light {
    Light::new(
        LightKind::Point {
            position,
            attenuation: Attenuation::new(1.0, 0.05, 0.01).unwrap(),
        },
        Vec3::splat(0.1),
        Vec3::new(1.0, 0.95, 0.9),
        Vec3::ONE,
    )
    .unwrap()
}

const LIGHT: Vec3 = Vec3::new(2.0, 2.5, 3.0);

/// The sphere's placement: turned so no edge is axis-aligned.
fn world_from_object() -> Mat4 {
    Mat4::from_rotation_y(0.3) * Mat4::from_rotation_x(0.2)
}

/// `mesh` (a 16 × 8 UV sphere, 224 triangles, exact normals, unless
/// perturbed) placed by [`world_from_object`], lit by one attenuated point
/// light, seen from +z.
fn scene(mesh: Mesh, light: Light) -> Scene {
    Scene {
        objects: vec![Object {
            name: "sphere".into(),
            mesh,
            material: Material::new(
                Vec3::splat(0.05),
                Vec3::new(0.7, 0.5, 0.3),
                Vec3::splat(0.6),
                24.0,
                Vec3::ZERO,
            )
            .unwrap(),
            world_from_object: world_from_object(),
        }],
        lights: vec![light],
        camera: Some(Camera {
            eye: Vec3::new(0.0, 0.0, 3.2),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_degrees: 45.0,
            near: 0.1,
            far: 20.0,
        }),
    }
}

fn base_mesh() -> Mesh {
    shapes::uv_sphere(0.5 * SCENE_SIZE, 16, 8)
}

/// The linear frame and its coverage mask.
struct Shot {
    linear: Vec<Vec3>,
    covered: Vec<bool>,
}

fn shoot(scene: &Scene, method: Method) -> Shot {
    let frame = |background: Vec3| {
        let options = RenderOptions {
            width: SIZE,
            height: SIZE,
            method,
            background,
            ..RenderOptions::default()
        };
        render_linear(scene, &options)
            .linear
            .expect("render_linear returns the linear frame")
            .into_vec()
    };
    let dark = frame(Vec3::ZERO);
    let bright = frame(Vec3::ONE);
    let covered = dark.iter().zip(&bright).map(|(a, b)| a == b).collect();
    Shot {
        linear: dark,
        covered,
    }
}

/// Pixels covered in both shots and at least 2 pixels (a 3 × 3
/// neighbourhood) from any uncovered pixel of either.
fn interior(a: &Shot, b: &Shot) -> Vec<usize> {
    let s = SIZE as i64;
    let covered = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < s && y < s && {
            let i = (y * s + x) as usize;
            a.covered[i] && b.covered[i]
        }
    };
    (0..s * s)
        .filter(|&i| {
            let (x, y) = (i % s, i / s);
            (-1..=1).all(|dy| (-1..=1).all(|dx| covered(x + dx, y + dy)))
        })
        .map(|i| i as usize)
        .collect()
}

/// (largest interior change per channel, interior pixels changed by more
/// than `CONTINUOUS_BOUND`, interior pixel count).
fn change(a: &Shot, b: &Shot) -> (f32, usize, usize) {
    let pixels = interior(a, b);
    let deltas: Vec<f32> = pixels
        .iter()
        .map(|&i| (a.linear[i] - b.linear[i]).abs().max_element())
        .collect();
    let largest = deltas.iter().copied().fold(0.0, f32::max);
    let flips = deltas.iter().filter(|&&d| d > CONTINUOUS_BOUND).count();
    (largest, flips, pixels.len())
}

/// The unperturbed shots, one per method in `Method::EVERY` order.
fn base_shots() -> &'static [Shot] {
    static SHOTS: OnceLock<Vec<Shot>> = OnceLock::new();
    SHOTS.get_or_init(|| {
        let s = scene(base_mesh(), light_at(LIGHT));
        Method::EVERY.iter().map(|&m| shoot(&s, m)).collect()
    })
}

/// Whether the change `(largest, flips, _)` is within `method`'s bound.
fn within_bound(method: Method, (largest, flips, _): (f32, usize, usize)) -> bool {
    match method {
        Method::Flat => flips <= FLAT_FLIPS,
        Method::Gouraud | Method::Phong => largest <= CONTINUOUS_BOUND,
        Method::Adaptive => largest <= ADAPTIVE_BOUND,
    }
}

/// Vertices on the camera's side of the sphere (the perturbed vertex must
/// be visible for the test to mean something).
fn front_vertices() -> &'static [usize] {
    static FRONT: OnceLock<Vec<usize>> = OnceLock::new();
    FRONT.get_or_init(|| {
        base_mesh()
            .positions()
            .iter()
            .enumerate()
            .filter(|(_, p)| world_from_object().transform_point3(**p).z > 0.3)
            .map(|(i, _)| i)
            .collect()
    })
}

/// The base mesh with vertex `index` moved by `step` (and, for the negative
/// control, its normal tipped sideways by the sign of `step.x`: a
/// discontinuous response to a small input change).
fn perturbed_mesh(index: usize, step: Vec3, discontinuous: bool) -> Mesh {
    let base = base_mesh();
    let mut positions = base.positions().to_vec();
    let mut normals = base.normals().unwrap().to_vec();
    positions[index] += step;
    if discontinuous {
        let side = normals[index].cross(Vec3::Y).normalize_or(Vec3::X);
        normals[index] = (normals[index] + side * step.x.signum() * 0.5).normalize();
    }
    Mesh::new(positions, base.indices().to_vec())
        .unwrap()
        .with_normals(normals)
        .unwrap()
}

fn unit_vector() -> impl Strategy<Value = Vec3> {
    (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
        .prop_filter("not near zero", |(x, y, z)| x * x + y * y + z * z > 0.01)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z).normalize())
}

proptest! {
    #![proptest_config(config(0x7374_6162_6c65_0001, 24))]

    #[test]
    fn moving_one_vertex_by_a_tiny_step_changes_the_interior_only_a_little(
        pick in 0usize..1000,
        direction in unit_vector(),
    ) {
        let front = front_vertices();
        let index = front[pick % front.len()];
        let step = direction * (EPSILON * SCENE_SIZE);
        let s = scene(perturbed_mesh(index, step, false), light_at(LIGHT));
        for (m, base) in Method::EVERY.into_iter().zip(base_shots()) {
            let c = change(base, &shoot(&s, m));
            prop_assert!(
                within_bound(m, c),
                "{m}: vertex {index} moved by {step}: largest {:.2e}, {} flips of {} interior px",
                c.0, c.1, c.2
            );
        }
    }

    #[test]
    fn moving_the_light_by_a_tiny_step_changes_the_interior_only_a_little(
        direction in unit_vector(),
    ) {
        let step = direction * (EPSILON * LIGHT.length());
        let s = scene(base_mesh(), light_at(LIGHT + step));
        for (m, base) in Method::EVERY.into_iter().zip(base_shots()) {
            let c = change(base, &shoot(&s, m));
            // A light move changes no coverage and no face: every method is
            // continuous here, flat included.
            prop_assert!(
                c.0 <= CONTINUOUS_BOUND,
                "{m}: light moved by {step}: largest {:.2e}, {} interior px",
                c.0, c.2
            );
        }
    }
}

/// The measured worst cases over a fixed set of perturbations (printed for
/// the docs page), and the negative control.
#[test]
fn measured_bounds_and_the_discontinuous_control() {
    let front = front_vertices();
    let directions = [
        Vec3::X,
        Vec3::NEG_X,
        Vec3::Y,
        Vec3::Z,
        Vec3::new(1.0, -1.0, 1.0).normalize(),
        Vec3::new(-1.0, 1.0, 1.0).normalize(),
    ];
    let mut worst = [(0.0f32, 0usize); 4];
    for (k, &index) in front.iter().enumerate().step_by(3) {
        let step = directions[k % directions.len()] * (EPSILON * SCENE_SIZE);
        let s = scene(perturbed_mesh(index, step, false), light_at(LIGHT));
        for (m, (base, w)) in Method::EVERY
            .into_iter()
            .zip(base_shots().iter().zip(&mut worst))
        {
            let c = change(base, &shoot(&s, m));
            assert!(within_bound(m, c), "{m}: vertex {index}: {c:?}");
            *w = (w.0.max(c.0), w.1.max(c.1));
        }
    }
    let mut light_worst = [0.0f32; 4];
    for d in directions {
        let s = scene(
            base_mesh(),
            light_at(LIGHT + d * (EPSILON * LIGHT.length())),
        );
        for (m, (base, w)) in Method::EVERY
            .into_iter()
            .zip(base_shots().iter().zip(&mut light_worst))
        {
            *w = w.max(change(base, &shoot(&s, m)).0);
        }
    }
    for (i, m) in Method::EVERY.into_iter().enumerate() {
        println!(
            "stability, {SIZE}x{SIZE}, ε = {EPSILON:e} of the size: {m:>8}: vertex moves: largest interior \
             change {:.2e}, most pixels over {CONTINUOUS_BOUND:e}: {}; light moves: largest {:.2e}",
            worst[i].0, worst[i].1, light_worst[i]
        );
    }
    // Negative control: the discontinuous perturbation breaks every
    // method's bound, for the vertex nearest the middle of the view (flat
    // too: its faces are lit with the mean of their vertex normals).
    let positions = base_mesh().positions().to_vec();
    let z = |i: usize| world_from_object().transform_point3(positions[i]).z;
    let centre = *front
        .iter()
        .max_by(|&&a, &&b| z(a).total_cmp(&z(b)))
        .unwrap();
    let step = Vec3::X * (EPSILON * SCENE_SIZE);
    let s = scene(perturbed_mesh(centre, step, true), light_at(LIGHT));
    for (m, base) in Method::EVERY.into_iter().zip(base_shots()) {
        let c = change(base, &shoot(&s, m));
        println!(
            "stability, negative control (normal of vertex {centre} tipped by the sign of the step): {m}: {c:?}"
        );
        assert!(!within_bound(m, c), "{m}: {c:?}");
    }
}

#[test]
fn identical_bytes_for_1_2_and_4_threads_and_from_run_to_run() {
    // Larger than the stability frames, so the rasterizer splits the work
    // into many tiles and chunks: 256 × 192, a 48 × 24 sphere (2208
    // triangles), every method, with and without 2 × 2 supersampling.
    let s = scene(shapes::uv_sphere(1.0, 48, 24), light_at(LIGHT));
    for method in Method::EVERY {
        for ssaa in [1, 2] {
            let options = RenderOptions {
                width: 256,
                height: 192,
                method,
                ssaa,
                ..RenderOptions::default()
            };
            let frames: Vec<(Vec<[u8; 4]>, Vec<u32>)> = [1, 2, 4, 4]
                .into_iter()
                .map(|threads| {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .unwrap();
                    pool.install(|| {
                        let bytes = render(&s, &options).pixels;
                        let linear = render_linear(&s, &options)
                            .linear
                            .unwrap()
                            .into_vec()
                            .iter()
                            .flat_map(|p| p.to_array().map(f32::to_bits))
                            .collect();
                        (bytes, linear)
                    })
                })
                .collect();
            for (i, f) in frames.iter().enumerate().skip(1) {
                assert!(
                    f.0 == frames[0].0,
                    "{method} ssaa {ssaa}: 8-bit frame {i} differs"
                );
                assert!(
                    f.1 == frames[0].1,
                    "{method} ssaa {ssaa}: linear frame {i} differs"
                );
            }
            assert!(frames[0].0.iter().any(|p| p[0] > 0), "{method}: blank");
        }
    }
}
