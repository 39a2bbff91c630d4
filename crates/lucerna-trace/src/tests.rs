//! Crate tests: the truth protocol's sanity checks, the torus solver's
//! residual, watertightness, conventions and determinism.

use glam::{DVec3, Mat4, Quat, Vec3};
use lucerna_mesh::shapes;
use lucerna_raster::CullMode;
use lucerna_shading::{Camera, Method, RenderOptions, render_linear};

use crate::mesh::{Shear, watertight};
use crate::{
    Difference, PrimaryRays, Ray, SamplePattern, Shape, Surface, TraceError, TraceImage,
    TraceOptions, Tracer, difference, interior_in_both, protocol, torus_residual,
};

fn options(size: u32, k: u32) -> TraceOptions {
    TraceOptions {
        width: size,
        height: size,
        samples_per_axis: k,
        ..TraceOptions::default()
    }
}

fn compare(a: &TraceImage, b: &TraceImage) -> Difference {
    let mask = interior_in_both(a, b).unwrap();
    difference(&a.linear, &b.linear, &mask).unwrap()
}

/// XorShift64* (fixed seeds in tests).
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn unit_vector(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(
                2.0 * self.next_f64() - 1.0,
                2.0 * self.next_f64() - 1.0,
                2.0 * self.next_f64() - 1.0,
            );
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }
}

#[test]
fn truth_at_16_and_64_spp_differs_only_at_the_silhouette() {
    let tracer = protocol::analytic_sphere();
    let four = tracer.render(&options(protocol::SIZE, 4)).unwrap();
    let eight = tracer.render(&options(protocol::SIZE, 8)).unwrap();
    let d = compare(&four, &eight);
    println!("4x4 vs 8x8 spp: {d:?}");
    assert!(d.interior_pixels > 20_000, "{d:?}");
    assert!(d.interior_linear_max <= 1e-3, "{d:?}");
    // An RMSE form of "mean FLIP ≤ 0.001" (the FLIP form itself is the xtask
    // test `truth_at_16_and_64_spp_is_within_mean_flip_0_001`; the notes measure 0.55
    // codes all-pixel RMSE, all of it at the silhouette).
    assert!(d.code_rmse < 1.0, "{d:?}");
    assert!(d.interior_code_max <= 1, "{d:?}");
    // The silhouette does differ: the interior mask is what hides it.
    let all = difference(&four.linear, &eight.linear, &vec![true; d.pixels]).unwrap();
    assert!(all.interior_linear_max > 1e-2, "{all:?}");
}

#[test]
fn a_half_pixel_shift_fails_the_sampling_check() {
    // Negative test: the check above catches a half-pixel convention error
    // (e.g. pixel corners instead of centres), here a sphere moved by half
    // a pixel's width.
    let pixel = 2.0 * 3.5 * 17.5f32.to_radians().tan() / protocol::SIZE as f32;
    let shifted = Surface::new(
        Shape::Sphere {
            center: Vec3::new(0.5 * pixel, 0.0, 0.0),
            radius: 1.0,
        },
        protocol::material(),
        Mat4::IDENTITY,
    )
    .unwrap();
    let tracer = Tracer::new(vec![shifted], vec![protocol::light()], protocol::camera());
    let reference = protocol::analytic_sphere()
        .render(&options(protocol::SIZE, 4))
        .unwrap();
    let moved = tracer.render(&options(protocol::SIZE, 4)).unwrap();
    let d = compare(&reference, &moved);
    assert!(d.interior_linear_max > 1e-3, "{d:?}");
}

#[test]
fn mesh_truth_converges_to_the_analytic_truth() {
    let size = 128;
    let truth = protocol::analytic_sphere()
        .render(&options(size, 2))
        .unwrap();
    let mut errors = Vec::new();
    for (slices, stacks) in [(32, 16), (64, 32), (128, 64)] {
        let scene = protocol::mesh_scene(shapes::uv_sphere(1.0, slices, stacks));
        let tracer = Tracer::from_scene(&scene, 1.0).unwrap();
        let image = tracer.render(&options(size, 2)).unwrap();
        let d = compare(&truth, &image);
        println!("uv sphere {slices}x{stacks}: {d:?}");
        errors.push(d.interior_linear_rmse);
    }
    // Phong-like interpolation error is O(h²): halving h divides it by
    // about 4. Require clear convergence at each step.
    assert!(errors[1] < 0.5 * errors[0], "{errors:?}");
    assert!(errors[2] < 0.5 * errors[1], "{errors:?}");
    assert!(errors[2] < 1e-3, "{errors:?}");
}

#[test]
fn torus_and_ellipsoid_mesh_truth_converges_to_their_analytic_truth() {
    // Also checks that the analytic shapes use lucerna-mesh's conventions
    // (torus around y, ellipsoid semi-axes along x, y, z).
    let camera = Camera {
        eye: Vec3::new(0.4, 1.6, 2.8),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_degrees: 50.0,
        near: 0.1,
        far: 20.0,
    };
    let size = 96;
    type MeshOf = fn(u32) -> lucerna_mesh::Mesh;
    let cases: [(Shape, MeshOf); 2] = [
        (
            Shape::Torus {
                major_radius: 1.0,
                minor_radius: 0.4,
            },
            |n| shapes::torus(1.0, 0.4, 2 * n, n),
        ),
        (
            Shape::Ellipsoid {
                center: Vec3::ZERO,
                semi_axes: Vec3::new(1.0, 0.7, 0.4),
            },
            |n| shapes::ellipsoid(Vec3::new(1.0, 0.7, 0.4), 2 * n, n),
        ),
    ];
    for (shape, mesh_of) in cases {
        let analytic = Surface::new(shape.clone(), protocol::material(), Mat4::IDENTITY).unwrap();
        let truth = Tracer::new(vec![analytic], vec![protocol::light()], camera)
            .render(&options(size, 2))
            .unwrap();
        let mut errors = Vec::new();
        for n in [12, 24, 48] {
            let mesh = Surface::new(
                Shape::Mesh(mesh_of(n)),
                protocol::material(),
                Mat4::IDENTITY,
            )
            .unwrap();
            let image = Tracer::new(vec![mesh], vec![protocol::light()], camera)
                .render(&options(size, 2))
                .unwrap();
            let d = compare(&truth, &image);
            assert!(d.interior_pixels > 1_000, "{d:?}");
            errors.push(d.interior_linear_rmse);
        }
        println!("{shape:?}: interior linear RMSE {errors:?}");
        assert!(errors[1] < 0.5 * errors[0], "{shape:?} {errors:?}");
        assert!(errors[2] < 0.5 * errors[1], "{shape:?} {errors:?}");
    }
}

/// Pixels whose whole 3 × 3 neighbourhood is covered (1 spp coverage):
/// away from the silhouette, where rasterizer and ray caster may round a
/// boundary sample differently.
fn eroded_interior(image: &TraceImage) -> Vec<bool> {
    let (w, h) = (image.linear.width(), image.linear.height());
    let mut mask = vec![false; (w * h) as usize];
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            mask[(y * w + x) as usize] =
                (0..9).all(|i| image.is_interior(x + i % 3 - 1, y + i / 3 - 1));
        }
    }
    mask
}

#[test]
fn ray_cast_mesh_truth_matches_rasterized_phong_pixel_for_pixel() {
    let (width, height) = (160, 120);
    let mut scene = protocol::mesh_scene(shapes::uv_sphere(1.0, 48, 24));
    // Off-centre and turned, so that a mirrored or shifted convention shows.
    scene.objects[0].world_from_object =
        Mat4::from_rotation_translation(Quat::from_rotation_y(0.4), Vec3::new(0.3, 0.2, 0.0));
    let tracer = Tracer::from_scene(&scene, width as f32 / height as f32).unwrap();
    let truth = tracer
        .render(&TraceOptions {
            width,
            height,
            samples_per_axis: 1,
            ..TraceOptions::default()
        })
        .unwrap();
    let frame = render_linear(
        &scene,
        &RenderOptions {
            width,
            height,
            method: Method::Phong,
            ssaa: 1,
            ..RenderOptions::default()
        },
    );
    let raster = frame.linear.expect("render_linear keeps the linear frame");
    let mask = eroded_interior(&truth);
    let d = difference(&truth.linear, &raster, &mask).unwrap();
    println!("ray-cast mesh truth vs rasterized Phong: {d:?}");
    assert!(d.interior_pixels > 3_000, "{d:?}");
    assert!(d.interior_linear_max < 2e-4, "{d:?}");
    assert!(d.interior_code_max <= 1, "{d:?}");

    // Negative test: with y = 0 at the bottom instead (a flipped image) the
    // same check fails by far.
    let mut flipped = raster.clone();
    for y in 0..height {
        for x in 0..width {
            flipped.set(x, y, raster.get(x, height - 1 - y));
        }
    }
    let wrong = difference(&truth.linear, &flipped, &mask).unwrap();
    assert!(wrong.interior_linear_max > 0.05, "{wrong:?}");
}

#[test]
fn primary_rays_follow_the_rasterizer_pixel_convention() {
    let camera = Camera {
        eye: Vec3::new(1.0, 2.0, 5.0),
        target: Vec3::new(0.2, -0.1, 0.0),
        up: Vec3::Y,
        fov_y_degrees: 50.0,
        near: 0.5,
        far: 20.0,
    };
    let (w, h) = (64u32, 40u32);
    let rays = PrimaryRays::new(&camera, w, h);
    let clip_from_world = camera.clip_from_world(w as f32 / h as f32).as_dmat4();
    for (x, y) in [(0u32, 0u32), (63, 0), (0, 39), (31, 20), (50, 7)] {
        let ray = rays.through(f64::from(x) + 0.5, f64::from(y) + 0.5);
        for (t, z) in [(0.0, -1.0), (ray.t_max, 1.0), (0.5 * ray.t_max, f64::NAN)] {
            let clip = clip_from_world * ray.at(t).extend(1.0);
            let ndc = clip.truncate() / clip.w;
            // Pixel centre (x + 0.5, y + 0.5), y = 0 at the top (NDC y = +1).
            let px = (ndc.x + 1.0) * 0.5 * f64::from(w);
            let py = (1.0 - ndc.y) * 0.5 * f64::from(h);
            assert!((px - (f64::from(x) + 0.5)).abs() < 1e-4, "{x} {y}: {px}");
            assert!((py - (f64::from(y) + 0.5)).abs() < 1e-4, "{x} {y}: {py}");
            if !z.is_nan() {
                assert!((ndc.z - z).abs() < 1e-4, "{ndc}");
            }
        }
        assert!((ray.direction.length() - 1.0).abs() < 1e-12);
    }
    // The top row looks up: towards +y in view space.
    let top = rays.through(32.0, 0.5).direction;
    let bottom = rays.through(32.0, 39.5).direction;
    assert!(top.y > bottom.y);
}

#[test]
fn torus_hits_have_a_residual_below_1e_9_of_the_radius() {
    let (major, minor) = (1.0f32, 0.4f32);
    let torus = Surface::new(
        Shape::Torus {
            major_radius: major,
            minor_radius: minor,
        },
        protocol::material(),
        Mat4::IDENTITY,
    )
    .unwrap();
    // Seen from above at an angle, so rays pass through the hole, graze the
    // tube and hit the far side of the ring.
    let camera = Camera {
        eye: Vec3::new(0.3, 2.2, 2.6),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_degrees: 45.0,
        near: 0.1,
        far: 50.0,
    };
    let tracer = Tracer::new(vec![torus], vec![protocol::light()], camera);
    let (w, h) = (96u32, 96u32);
    let rays = PrimaryRays::new(&camera, w, h);
    let mut worst = 0.0f64;
    let mut hits = 0;
    let mut through_hole = 0;
    for y in 0..h {
        for x in 0..w {
            let ray = rays.through(f64::from(x) + 0.5, f64::from(y) + 0.5);
            if let Some(hit) = tracer.intersect(&ray, CullMode::None) {
                hits += 1;
                let residual = torus_residual(hit.position, f64::from(major), f64::from(minor));
                worst = worst.max(residual);
                assert!(hit.normal.is_finite() && (hit.normal.length() - 1.0).abs() < 1e-12);
            } else {
                // Rays through the middle of the hole miss.
                let p = ray.at(-ray.origin.y / ray.direction.y);
                if p.x.hypot(p.z) < 0.5 {
                    through_hole += 1;
                }
            }
        }
    }
    println!("torus: {hits} hits, worst residual {worst:e} (R = {major})");
    assert!(hits > 2_000, "{hits}");
    assert!(through_hole > 50, "{through_hole}");
    assert!(worst < 1e-9 * f64::from(major), "{worst:e}");
}

#[test]
fn torus_culling_finds_the_inner_roots() {
    let torus = Surface::new(
        Shape::Torus {
            major_radius: 1.0,
            minor_radius: 0.25,
        },
        protocol::material(),
        Mat4::IDENTITY,
    )
    .unwrap();
    let tracer = Tracer::new(vec![torus], vec![], Camera::default());
    // Along the x axis from outside: four roots at x = 1.25, 0.75, -0.75, -1.25.
    let ray = Ray {
        origin: DVec3::new(3.0, 0.0, 0.0),
        direction: DVec3::NEG_X,
        t_min: 0.0,
        t_max: 10.0,
    };
    let front = tracer.intersect(&ray, CullMode::None).unwrap();
    assert!((front.t - 1.75).abs() < 1e-12 && front.front_facing);
    let back = tracer.intersect(&ray, CullMode::Front).unwrap();
    assert!((back.t - 2.25).abs() < 1e-12 && !back.front_facing);
    let later = Ray { t_min: 2.5, ..ray };
    let third = tracer.intersect(&later, CullMode::Back).unwrap();
    assert!((third.t - 3.75).abs() < 1e-12);
    assert!((third.normal - DVec3::X).length() < 1e-12);
}

#[test]
fn ellipsoid_normals_are_exact_under_a_transform() {
    let semi_axes = Vec3::new(1.0, 0.7, 0.4);
    let world_from_object = Mat4::from_scale_rotation_translation(
        Vec3::splat(1.5),
        Quat::from_rotation_z(0.3) * Quat::from_rotation_x(-0.5),
        Vec3::new(0.2, -0.1, 0.3),
    );
    let surface = Surface::new(
        Shape::Ellipsoid {
            center: Vec3::ZERO,
            semi_axes,
        },
        protocol::material(),
        world_from_object,
    )
    .unwrap();
    let tracer = Tracer::new(vec![surface], vec![], Camera::default());
    let object_from_world = world_from_object.as_dmat4().inverse();
    let a = semi_axes.as_dvec3();
    let mut rng = Rng(7);
    let mut hits = 0;
    for _ in 0..500 {
        let origin = rng.unit_vector() * 6.0;
        let aim = rng.unit_vector() * 0.5;
        let ray = Ray {
            origin,
            direction: (aim - origin).normalize(),
            t_min: 0.0,
            t_max: 100.0,
        };
        let Some(hit) = tracer.intersect(&ray, CullMode::None) else {
            continue;
        };
        hits += 1;
        let p = object_from_world.transform_point3(hit.position);
        assert!(((p / a).length() - 1.0).abs() < 1e-12, "{p}");
        let expected = world_from_object
            .as_dmat4()
            .inverse()
            .transpose()
            .transform_vector3(p / (a * a))
            .normalize();
        assert!((hit.normal - expected).length() < 1e-12);
        assert!(hit.front_facing);
    }
    assert!(hits > 100, "{hits}");
}

/// Rays from random points inside and outside a closed mesh (around the
/// origin) aimed exactly at its vertices and edge midpoints, as in pbrt-v4's
/// `TEST(Triangle, Watertight)`; returns how many missed the mesh before
/// the target (they must all hit it, at the latest at the target).
fn watertight_misses(
    positions: &[Vec3],
    indices: &[[u32; 3]],
    hits: impl Fn(&Ray, &[DVec3; 3]) -> Option<f64>,
) -> usize {
    let mut targets: Vec<DVec3> = positions.iter().map(|p| p.as_dvec3()).collect();
    for &[a, b, _] in indices {
        targets.push(0.5 * (positions[a as usize].as_dvec3() + positions[b as usize].as_dvec3()));
    }
    let mut rng = Rng(0x5EED);
    let mut misses = 0;
    for target in targets {
        let mut outside = 0;
        for attempt in 0..64 {
            if attempt >= 4 && outside >= 2 {
                break;
            }
            // Two rays from inside (the fan is seen from behind, the ray
            // leaves through the target) and two from outside that see the
            // target's fan from the front. Grazing rays through a
            // silhouette vertex touch a convex mesh in one point only and
            // are not a fair test, so outside origins must look at the
            // surface at least 20° away from tangent.
            let origin = if attempt < 2 {
                rng.unit_vector() * (0.3 * rng.next_f64())
            } else {
                rng.unit_vector() * 4.0
            };
            if attempt >= 2 {
                let facing = target.normalize().dot((target - origin).normalize());
                if facing > -0.35 {
                    continue;
                }
                outside += 1;
            }
            let to_target = target - origin;
            let distance = to_target.length();
            let ray = Ray {
                origin,
                direction: to_target / distance,
                t_min: 0.0,
                t_max: f64::INFINITY,
            };
            let hit = indices.iter().any(|&[a, b, c]| {
                let tri = [a, b, c].map(|i| positions[i as usize].as_dvec3());
                hits(&ray, &tri).is_some_and(|t| t <= distance * (1.0 + 1e-9))
            });
            if !hit {
                misses += 1;
            }
        }
    }
    misses
}

#[test]
fn rays_aimed_at_vertices_and_edges_never_slip_through() {
    for mesh in [shapes::uv_sphere(1.0, 24, 12), shapes::icosphere(1.0, 2)] {
        let misses = watertight_misses(mesh.positions(), mesh.indices(), |ray, [p0, p1, p2]| {
            watertight(ray, &Shear::new(ray.direction), *p0, *p1, *p2, ray.t_max).map(|h| h.0)
        });
        assert_eq!(misses, 0);
        // And through the BVH, as the tracer uses it.
        let tracer = Tracer::from_scene(&protocol::mesh_scene(mesh.clone()), 1.0).unwrap();
        let bvh_misses = watertight_misses(mesh.positions(), &[[0, 0, 0]], |ray, _| {
            tracer.intersect(ray, CullMode::None).map(|h| h.t)
        });
        assert_eq!(bvh_misses, 0);
    }
}

#[test]
fn a_non_watertight_triangle_test_is_caught() {
    // Negative test: the same check with a strict edge test in f32
    // (a classic Möller–Trumbore that rejects u, v or w exactly 0 and
    // rounds the ray to f32) lets rays through.
    let mesh = shapes::uv_sphere(1.0, 24, 12);
    let misses = watertight_misses(mesh.positions(), mesh.indices(), |ray, [p0, p1, p2]| {
        let (o, d) = (ray.origin.as_vec3(), ray.direction.as_vec3());
        let (v0, v1, v2) = (p0.as_vec3(), p1.as_vec3(), p2.as_vec3());
        let (e1, e2) = (v1 - v0, v2 - v0);
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det == 0.0 {
            return None;
        }
        let s = o - v0;
        let u = s.dot(p) / det;
        let q = s.cross(e1);
        let v = d.dot(q) / det;
        if u <= 0.0 || v <= 0.0 || u + v >= 1.0 {
            return None;
        }
        let t = e2.dot(q) / det;
        // Report the exact distance of the f32 hit's triangle, so that only
        // gaps count as misses, not f32 rounding of t.
        (t > 0.0).then(|| {
            watertight(
                ray,
                &Shear::new(ray.direction),
                *p0,
                *p1,
                *p2,
                f64::INFINITY,
            )
            .map_or(0.0, |h| h.0)
        })
    });
    println!("non-watertight test: {misses} misses");
    assert!(misses > 0, "the broken test found no gap");
}

#[test]
fn rendering_is_bit_identical_for_any_thread_count() {
    let sphere = Surface::new(
        Shape::Sphere {
            center: Vec3::new(-0.6, 0.0, 0.0),
            radius: 0.5,
        },
        protocol::material(),
        Mat4::IDENTITY,
    )
    .unwrap();
    let torus = Surface::new(
        Shape::Torus {
            major_radius: 0.4,
            minor_radius: 0.15,
        },
        protocol::material(),
        Mat4::from_rotation_translation(Quat::from_rotation_x(1.0), Vec3::new(0.6, 0.0, 0.0)),
    )
    .unwrap();
    let mesh = Surface::new(
        Shape::Mesh(shapes::icosphere(0.4, 2)),
        protocol::material(),
        Mat4::from_translation(Vec3::new(0.0, 0.6, -0.3)),
    )
    .unwrap();
    let tracer = Tracer::new(
        vec![sphere, torus, mesh],
        vec![protocol::light()],
        protocol::camera(),
    );
    let options = TraceOptions {
        width: 61,
        height: 47,
        samples_per_axis: 3,
        pattern: SamplePattern::Jittered { seed: 42 },
        two_sided: true,
        ..TraceOptions::default()
    };
    let render_with = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| tracer.render(&options).unwrap())
    };
    let one = render_with(1);
    let three = render_with(3);
    assert!(
        one.linear
            .as_slice()
            .iter()
            .zip(three.linear.as_slice())
            .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits))
    );
    assert_eq!(one.coverage, three.coverage);
    // All three surfaces show up.
    let mut seen = [false; 3];
    let rays = PrimaryRays::new(tracer.camera(), 61, 47);
    for y in 0..47 {
        for x in 0..61 {
            if let Some(hit) = tracer.intersect(
                &rays.through(f64::from(x) + 0.5, f64::from(y) + 0.5),
                CullMode::None,
            ) {
                seen[hit.surface as usize] = true;
            }
        }
    }
    assert_eq!(seen, [true; 3]);
    // A different seed gives a different (but equally deterministic) image.
    let other = tracer
        .render(&TraceOptions {
            pattern: SamplePattern::Jittered { seed: 43 },
            ..options
        })
        .unwrap();
    assert_ne!(other.linear, one.linear);
}

#[test]
fn culling_and_two_sided_lighting_from_inside_a_sphere() {
    let camera = Camera {
        eye: Vec3::ZERO,
        target: Vec3::NEG_Z,
        ..protocol::camera()
    };
    let sphere = Surface::new(
        Shape::Sphere {
            center: Vec3::ZERO,
            radius: 2.0,
        },
        protocol::material(),
        Mat4::IDENTITY,
    )
    .unwrap();
    let light = lucerna_reflection::Light::point(Vec3::new(0.0, 0.0, 1.0), Vec3::ONE).unwrap();
    let tracer = Tracer::new(vec![sphere], vec![light], camera);
    let base = options(8, 1);
    let culled = tracer
        .render(&TraceOptions {
            cull: CullMode::Back,
            ..base
        })
        .unwrap();
    assert!(culled.coverage.as_slice().iter().all(|&c| c == 0));
    let one_sided = tracer.render(&base).unwrap();
    assert!(one_sided.coverage.as_slice().iter().all(|&c| c == 1));
    let two_sided = tracer
        .render(&TraceOptions {
            two_sided: true,
            ..base
        })
        .unwrap();
    // Lit from inside: only the two-sided image receives diffuse light.
    let centre = |image: &TraceImage| image.linear.get(4, 4);
    assert!(centre(&two_sided).x > centre(&one_sided).x + 0.05);
}

#[test]
fn invalid_input_is_rejected_with_a_reason() {
    let m = protocol::material();
    let bad = |shape| Surface::new(shape, m, Mat4::IDENTITY).unwrap_err();
    assert!(matches!(
        bad(Shape::Sphere {
            center: Vec3::ZERO,
            radius: 0.0
        }),
        TraceError::InvalidShape {
            field: "radius",
            ..
        }
    ));
    assert!(matches!(
        bad(Shape::Torus {
            major_radius: 1.0,
            minor_radius: 1.0
        }),
        TraceError::InvalidShape {
            field: "minor_radius",
            ..
        }
    ));
    assert!(matches!(
        bad(Shape::Ellipsoid {
            center: Vec3::ZERO,
            semi_axes: Vec3::new(1.0, f32::NAN, 1.0)
        }),
        TraceError::InvalidShape {
            field: "semi_axes.y",
            ..
        }
    ));
    let sphere = Shape::Sphere {
        center: Vec3::ZERO,
        radius: 1.0,
    };
    assert_eq!(
        Surface::new(sphere, m, Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0))).unwrap_err(),
        TraceError::SingularTransform
    );
    let tracer = protocol::analytic_sphere();
    for (k, size) in [(0, 8), (17, 8), (4, 0)] {
        let err = tracer.render(&options(size, k)).unwrap_err();
        assert!(!err.to_string().is_empty());
    }
    let err = tracer
        .render(&TraceOptions {
            background: Vec3::splat(f32::INFINITY),
            ..options(8, 1)
        })
        .unwrap_err();
    assert_eq!(err, TraceError::InvalidBackground);
    let a = tracer.render(&options(8, 1)).unwrap();
    let b = tracer.render(&options(9, 1)).unwrap();
    assert!(matches!(
        interior_in_both(&a, &b),
        Err(TraceError::SizeMismatch { .. })
    ));
}

#[test]
fn jittered_samples_stay_in_their_cells() {
    for seed in [0u64, 1, 0xDEAD_BEEF] {
        let pattern = SamplePattern::Jittered { seed };
        for (x, y, i, j) in [(0, 0, 0, 0), (5, 9, 3, 15), (16383, 16383, 15, 15)] {
            let (u, v) = pattern.offset(x, y, i, j);
            assert!((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v));
            assert_eq!((u, v), pattern.offset(x, y, i, j));
        }
        assert_ne!(pattern.offset(1, 2, 0, 0), pattern.offset(2, 1, 0, 0));
    }
    assert_eq!(SamplePattern::Centered.offset(3, 4, 1, 2), (0.5, 0.5));
}

/// The rasterizer's Phong image (256², 4 × 4 samples, the protocol) of the
/// lat-long unit sphere with `n` stacks and `2n` slices (poles on x, as in
/// the chart), and its interior linear RMSE and maximum against `truth` on
/// `mask`. `variant` picks the correct Phong or a broken one.
fn rasterized_phong_error(
    truth: &TraceImage,
    mask: &[bool],
    n: u32,
    variant: lucerna_shading::Variant,
) -> (f64, f64) {
    let mesh = shapes::uv_sphere(1.0, 2 * n, n)
        .transformed(Mat4::from_rotation_z(std::f32::consts::FRAC_PI_2));
    let scene = protocol::mesh_scene(mesh);
    let frame = lucerna_shading::render_variant(
        &scene,
        &RenderOptions {
            width: protocol::SIZE,
            height: protocol::SIZE,
            method: Method::Phong,
            ssaa: protocol::SAMPLES_PER_AXIS,
            ..RenderOptions::default()
        },
        variant,
    );
    let raster = frame
        .linear
        .expect("supersampled frames keep their linear image");
    let d = difference(&truth.linear, &raster, mask).unwrap();
    assert!(d.interior_pixels > 40_000, "{d:?}");
    println!(
        "lat-long N = {n} ({} triangles), {variant:?}: interior linear RMSE {:.3e}, max {:.3e}",
        4 * n * (n - 1),
        d.interior_linear_rmse,
        d.interior_linear_max
    );
    (d.interior_linear_rmse, d.interior_linear_max)
}

#[test]
fn rasterized_phong_of_a_1m_triangle_sphere_converges_to_the_analytic_truth() {
    use lucerna_shading::Variant;
    // The sanity check, on the protocol itself: the analytic truth
    // at 256², 4 × 4 samples, against the rasterizer's supersampled Phong
    // on lat-long spheres up to N = 512 (1024 × 512: 1,046,528 triangles),
    // on pixels whose 3 × 3 neighbourhood the sphere covers.
    let truth = protocol::analytic_sphere()
        .render(&options(protocol::SIZE, protocol::SAMPLES_PER_AXIS))
        .unwrap();
    let mask = eroded_interior(&truth);
    let errors: Vec<(f64, f64)> = [64, 128, 256, 512]
        .into_iter()
        .map(|n| rasterized_phong_error(&truth, &mask, n, Variant::Standard))
        .collect();
    // Measured (2026-12-15): RMSE 1.26e-4, 3.11e-5, 7.61e-6, 2.00e-6 (each
    // halving of h divides it by 3.8–4.1: O(h²), no floor reached); max
    // 1.92e-3 … 3.42e-5.
    for pair in errors.windows(2) {
        assert!(pair[1].0 < pair[0].0 / 3.0, "not O(h²): {errors:?}");
    }
    let (coarse, fine) = (errors[0], errors[3]);
    // 128 × 64 → 1024 × 512 is 8× finer: 64× for O(h²), 63× measured.
    assert!(fine.0 < coarse.0 / 40.0, "{errors:?}");
    // Bounds with 1.5× margin over the measurement. 3e-6 linear is at most
    // 0.01 of an sRGB code anywhere (the curve's slope is ≤ 255 · 12.92).
    const FINE_RMSE: f64 = 3e-6;
    const FINE_MAX: f64 = 5e-5;
    assert!(fine.0 <= FINE_RMSE, "{errors:?}");
    assert!(fine.1 <= FINE_MAX, "{errors:?}");

    // Negative control: Phong without renormalising the interpolated normal
    // on the same million triangles also converges (O(h²) too), but misses
    // the bound: the check tells correct interpolation from a plausible
    // broken one, not only a fine mesh from a coarse one.
    let broken = rasterized_phong_error(&truth, &mask, 512, Variant::PhongUnnormalized);
    assert!(broken.0 > 2.0 * FINE_RMSE, "{broken:?}");
}
