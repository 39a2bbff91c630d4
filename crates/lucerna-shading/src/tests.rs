//! Golden-free tests of the strategies: each checks a property the method
//! must have, and each has a variant that shows the check can fail.

use std::collections::{HashMap, HashSet};

use glam::{Mat4, Vec3};
use lucerna_mesh::{Mesh, shapes};
use lucerna_raster::{Buffer2d, RasterConfig, Rasterizer, Visible};
use lucerna_reflection::{Light, Material, Specular, shade};

use crate::bench_scenes::{AnchorSphere, anchor_lights};
use crate::render::{NormalInterpolation, render_impl, resolve_box};
use crate::{
    Camera, Encoding, Frame, Method, Object, RenderOptions, Scene, render, render_into,
    render_linear, render_linear_into,
};

fn material() -> Material {
    Material::new(
        Vec3::splat(0.05),
        Vec3::new(0.7, 0.5, 0.3),
        Vec3::splat(0.6),
        20.0,
        Vec3::ZERO,
    )
    .unwrap()
}

/// An object of the test material.
fn object(name: &str, mesh: Mesh, world_from_object: Mat4) -> Object {
    Object {
        name: name.into(),
        mesh,
        material: material(),
        world_from_object,
    }
}

fn scene_of(mesh: Mesh, camera: Option<Camera>, lights: Vec<Light>) -> Scene {
    Scene {
        objects: vec![object("test", mesh, Mat4::IDENTITY)],
        lights,
        camera,
    }
}

/// Below the y = 0 plane, looking up at the origin (the tests that see a
/// plane's back).
fn camera_below() -> Camera {
    Camera {
        eye: Vec3::new(0.0, -3.0, 0.5),
        target: Vec3::ZERO,
        up: Vec3::Z,
        ..Camera::default()
    }
}

fn options(width: u32, height: u32, method: Method) -> RenderOptions {
    RenderOptions {
        width,
        height,
        method,
        encoding: Encoding::Linear,
        ..RenderOptions::default()
    }
}

/// The visibility buffer of the scene's merged geometry, as the renderer
/// submits it (one object, identity transform).
fn visibility(scene: &Scene, width: u32, height: u32) -> Buffer2d<Option<Visible>> {
    let camera = crate::scene_camera(scene, width as f32 / height as f32);
    let m = camera.clip_from_world(width as f32 / height as f32);
    let mesh = &scene.objects[0].mesh;
    let clip: Vec<_> = mesh.positions().iter().map(|p| m * p.extend(1.0)).collect();
    Rasterizer::new(RasterConfig::default()).visibility(&clip, mesh.indices(), width, height)
}

/// Number of triangles whose pixels carry more than one colour.
fn multicoloured_triangles(frame: &Frame, vis: &Buffer2d<Option<Visible>>) -> (usize, usize) {
    let mut colours: HashMap<u32, HashSet<[u8; 4]>> = HashMap::new();
    for y in 0..frame.height {
        for x in 0..frame.width {
            if let Some(v) = vis.get(x, y) {
                colours
                    .entry(v.triangle)
                    .or_default()
                    .insert(frame.pixel(x, y));
            }
        }
    }
    (
        colours.values().filter(|c| c.len() > 1).count(),
        colours.len(),
    )
}

#[test]
fn flat_paints_one_colour_per_face() {
    let scene = scene_of(shapes::icosphere(1.0, 2), None, anchor_lights());
    let vis = visibility(&scene, 200, 150);
    let flat = render(&scene, &options(200, 150, Method::Flat));
    let (multi, seen) = multicoloured_triangles(&flat, &vis);
    assert!(seen > 50, "{seen} faces visible");
    assert_eq!(multi, 0);
    let distinct: HashSet<_> = flat.pixels.iter().collect();
    assert!(distinct.len() > 20, "faces are not all one colour");
    // The same check fails on Gouraud, whose faces carry gradients.
    let gouraud = render(&scene, &options(200, 150, Method::Gouraud));
    let (multi, _) = multicoloured_triangles(&gouraud, &vis);
    assert!(multi > seen / 2, "{multi} of {seen}");
}

#[test]
fn flat_geometric_normal_differs_from_vertex_mean_only_slightly() {
    let scene = scene_of(shapes::icosphere(1.0, 1), None, anchor_lights());
    let mean = render(&scene, &options(120, 120, Method::Flat));
    let geometric = render(
        &scene,
        &RenderOptions {
            flat_normal: crate::FlatNormal::Geometric,
            ..options(120, 120, Method::Flat)
        },
    );
    assert_ne!(mean.pixels, geometric.pixels);
    let vis = visibility(&scene, 120, 120);
    assert_eq!(multicoloured_triangles(&geometric, &vis).0, 0);
}

/// A plane in y = 0 seen from straight above, its centre vertex at the
/// centre of the middle pixel of an odd-sized image.
fn plane_from_above() -> (Scene, Vec3) {
    let mesh = shapes::plane(2.0, 4);
    let centre = mesh
        .positions()
        .iter()
        .copied()
        .find(|p| p.length() < 1e-6)
        .expect("an even plane grid has a vertex at the origin");
    let camera = Camera {
        eye: Vec3::new(0.0, 3.0, 0.0),
        target: Vec3::ZERO,
        up: Vec3::NEG_Z,
        fov_y_degrees: 45.0,
        near: 0.1,
        far: 10.0,
    };
    let light = Light::point(Vec3::new(0.6, 0.8, 0.3), Vec3::ONE).unwrap();
    (scene_of(mesh, Some(camera), vec![light]), centre)
}

#[test]
fn gouraud_at_a_vertex_pixel_is_the_lit_vertex_colour() {
    let (scene, vertex) = plane_from_above();
    let frame = render(&scene, &options(65, 65, Method::Gouraud));
    let camera = scene.camera.unwrap();
    let expected = shade(
        &material(),
        &scene.lights,
        Specular::Reflect,
        vertex,
        Vec3::Y,
        camera.eye,
    )
    .clamp(Vec3::ZERO, Vec3::ONE);
    let expected = Encoding::Linear.encode_rgba8(expected);
    let got = frame.pixel(32, 32);
    for c in 0..3 {
        assert!(got[c].abs_diff(expected[c]) <= 1, "{got:?} vs {expected:?}");
    }
    // A pixel far from every vertex is not that colour (the light is close,
    // so the plane is far from uniform).
    assert_ne!(frame.pixel(5, 40), got);
}

/// Intersects the ray through pixel (x, y)'s centre with the plane through
/// `a, b, c` and returns the point and its barycentrics.
fn hit(
    camera: &Camera,
    width: u32,
    height: u32,
    x: u32,
    y: u32,
    [a, b, c]: [Vec3; 3],
) -> (Vec3, Vec3) {
    let aspect = width as f32 / height as f32;
    let inverse = camera.clip_from_world(aspect).inverse();
    let ndc_x = (x as f32 + 0.5) / width as f32 * 2.0 - 1.0;
    let ndc_y = 1.0 - (y as f32 + 0.5) / height as f32 * 2.0;
    let far = inverse.project_point3(Vec3::new(ndc_x, ndc_y, 1.0));
    let dir = (far - camera.eye).normalize();
    let n = (b - a).cross(c - a);
    let t = n.dot(a - camera.eye) / n.dot(dir);
    let p = camera.eye + dir * t;
    let area = n.length();
    let wa = (b - p).cross(c - p).dot(n) / (area * area);
    let wb = (c - p).cross(a - p).dot(n) / (area * area);
    (p, Vec3::new(wa, wb, 1.0 - wa - wb))
}

#[test]
fn phong_equals_shade_at_a_pixel_centre() {
    let corners = [
        Vec3::new(-1.5, -1.0, 0.0),
        Vec3::new(1.5, -1.2, -0.5),
        Vec3::new(0.0, 1.4, 0.3),
    ];
    let normals = [
        Vec3::new(-0.4, -0.2, 1.0).normalize(),
        Vec3::new(0.5, -0.3, 1.0).normalize(),
        Vec3::new(0.0, 0.6, 1.0).normalize(),
    ];
    let mesh = Mesh::new(corners.to_vec(), vec![[0, 1, 2]])
        .unwrap()
        .with_normals(normals.to_vec())
        .unwrap();
    let camera = Camera {
        eye: Vec3::new(0.2, 0.1, 4.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_degrees: 50.0,
        near: 0.1,
        far: 20.0,
    };
    let lights = anchor_lights();
    let scene = scene_of(mesh, Some(camera), lights.clone());
    let (w, h) = (96, 80);
    let frame = render(&scene, &options(w, h, Method::Phong));
    let mut checked = 0;
    for (x, y) in [(48, 40), (30, 50), (60, 30), (45, 20)] {
        let (p, bary) = hit(&camera, w, h, x, y, corners);
        if bary.min_element() < 0.02 {
            continue;
        }
        let n = (normals[0] * bary.x + normals[1] * bary.y + normals[2] * bary.z).normalize();
        let expected = Encoding::Linear.encode_rgba8(
            shade(&material(), &lights, Specular::Reflect, p, n, camera.eye)
                .clamp(Vec3::ZERO, Vec3::ONE),
        );
        let got = frame.pixel(x, y);
        for c in 0..3 {
            assert!(
                got[c].abs_diff(expected[c]) <= 1,
                "({x},{y}) {got:?} vs {expected:?}"
            );
        }
        checked += 1;
    }
    assert!(checked >= 3);
}

#[test]
fn phong_without_renormalisation_is_darker() {
    // Negative test for the renormalisation: interpolated unit normals are
    // shorter than 1 inside the faces of a coarse sphere.
    let scene = AnchorSphere::LowPoly.scene();
    let o = options(240, 135, Method::Phong);
    let good = render_impl(&scene, &o, false, NormalInterpolation::Renormalize);
    let raw = render_impl(&scene, &o, false, NormalInterpolation::Raw);
    let sum = |f: &Frame| {
        f.pixels
            .iter()
            .map(|p| u64::from(p[0]) + u64::from(p[1]) + u64::from(p[2]))
            .sum::<u64>()
    };
    let (good, raw) = (sum(&good), sum(&raw));
    assert!(raw * 100 < good * 99, "raw {raw} vs renormalised {good}");
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn every_method_is_deterministic_across_thread_counts() {
    let scene = AnchorSphere::Mid80k.scene();
    for method in Method::ALL {
        for (ssaa, two_sided) in [(1, false), (2, true)] {
            let o = RenderOptions {
                ssaa,
                two_sided,
                encoding: Encoding::Srgb,
                ..options(320, 180, method)
            };
            let one = in_pool(1, || render(&scene, &o));
            let two = in_pool(2, || render(&scene, &o));
            let again = in_pool(2, || render(&scene, &o));
            assert_eq!(one.pixels, two.pixels, "{method} ssaa {ssaa}");
            assert_eq!(two.pixels, again.pixels, "{method} ssaa {ssaa}");
        }
    }
}

#[test]
fn linear_path_agrees_with_direct_path() {
    let scene = AnchorSphere::LowPoly.scene();
    for method in Method::ALL {
        let o = options(160, 90, method);
        let direct = render(&scene, &o);
        let linear = render_linear(&scene, &o);
        assert!(direct.linear.is_none());
        assert_eq!(direct.pixels, linear.pixels, "{method}");
        assert!(linear.linear.is_some());
    }
}

#[test]
fn ssaa_of_a_constant_image_is_constant() {
    // Exact code centres, so interpolation rounding cannot tip a channel.
    let c = Vec3::new(50.0, 120.0, 200.0) / 255.0;
    for k in 2..=4 {
        let big = Buffer2d::new(7 * k, 5 * k, c);
        let small = resolve_box(&big, k);
        assert_eq!((small.width(), small.height()), (7, 5));
        assert!(
            small
                .as_slice()
                .iter()
                .all(|&p| (p - c).abs().max_element() < 1e-6)
        );
    }
    // A full-screen emissive square renders one colour with and without SSAA.
    let emissive = Material::new(Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, 1.0, c).unwrap();
    let mut scene = scene_of(
        shapes::plane(100.0, 3),
        Some(Camera {
            eye: Vec3::new(0.0, 1.0, 0.0),
            target: Vec3::ZERO,
            up: Vec3::Z,
            ..Camera::default()
        }),
        vec![],
    );
    scene.objects[0].material = emissive;
    for ssaa in 1..=4 {
        for method in Method::ALL {
            let frame = render(
                &scene,
                &RenderOptions {
                    ssaa,
                    ..options(33, 17, method)
                },
            );
            let expected = Encoding::Linear.encode_rgba8(c);
            assert!(
                frame.pixels.iter().all(|&p| p == expected),
                "{method} ssaa {ssaa}"
            );
        }
    }
    // Negative: a sphere's silhouette is not constant after the resolve.
    let sphere = AnchorSphere::LowPoly.scene();
    let frame = render(
        &sphere,
        &RenderOptions {
            ssaa: 2,
            ..options(64, 36, Method::Phong)
        },
    );
    assert!(frame.pixels.iter().collect::<HashSet<_>>().len() > 10);
}

#[test]
fn ssaa_smooths_the_silhouette() {
    let scene = AnchorSphere::LowPoly.scene();
    let hard = render(&scene, &options(128, 72, Method::Flat));
    let soft = render(
        &scene,
        &RenderOptions {
            ssaa: 4,
            ..options(128, 72, Method::Flat)
        },
    );
    let distinct = |f: &Frame| f.pixels.iter().collect::<HashSet<_>>().len();
    assert!(distinct(&soft) > distinct(&hard));
    assert!(soft.timings.resolve_ms > 0.0);
}

#[test]
fn fitted_camera_sees_every_vertex() {
    let mesh = shapes::torus(2.0, 0.5, 32, 12);
    let world_from_object = Mat4::from_scale_rotation_translation(
        Vec3::new(3.0, 1.0, 0.5),
        glam::Quat::from_rotation_x(0.7),
        Vec3::new(10.0, -4.0, 2.0),
    );
    let mut scene = scene_of(mesh, None, anchor_lights());
    scene.objects[0].world_from_object = world_from_object;
    for aspect in [0.5f32, 1.0, 2.5] {
        let camera = crate::scene_camera(&scene, aspect);
        let m = camera.clip_from_world(aspect) * world_from_object;
        for &p in scene.objects[0].mesh.positions() {
            let c = m * p.extend(1.0);
            assert!(
                c.w > 0.0 && c.x.abs() <= c.w && c.y.abs() <= c.w && c.z.abs() <= c.w,
                "{p} -> {c}"
            );
        }
    }
}

#[test]
fn two_sided_lighting_changes_only_back_faces() {
    // A sphere (front faces) in front of a plane seen from below (back faces),
    // lit from below.
    let sphere = shapes::uv_sphere(0.4, 16, 8);
    let plane = shapes::plane(4.0, 2);
    let camera = camera_below();
    let light = Light::point(Vec3::new(0.5, -2.0, 1.0), Vec3::ONE).unwrap();
    let scene = Scene {
        objects: vec![
            object("plane", plane, Mat4::IDENTITY),
            object(
                "sphere",
                sphere,
                Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)),
            ),
        ],
        lights: vec![light],
        camera: Some(camera),
    };
    let (w, h) = (120, 90);
    // Front-facing per pixel from the same merged geometry.
    let aspect = w as f32 / h as f32;
    let m = camera.clip_from_world(aspect);
    let mut clip = Vec::new();
    let mut tris = Vec::new();
    for o in &scene.objects {
        let base = clip.len() as u32;
        clip.extend(
            o.mesh
                .positions()
                .iter()
                .map(|&p| m * o.world_from_object.transform_point3(p).extend(1.0)),
        );
        tris.extend(o.mesh.indices().iter().map(|t| t.map(|i| i + base)));
    }
    let vis = Rasterizer::new(RasterConfig::default()).visibility(&clip, &tris, w, h);
    for method in Method::ALL {
        let one = render(&scene, &options(w, h, method));
        let two = render(
            &scene,
            &RenderOptions {
                two_sided: true,
                ..options(w, h, method)
            },
        );
        let (mut front, mut back_changed) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                match vis.get(x, y) {
                    Some(v) if v.front_facing => {
                        front += 1;
                        assert_eq!(one.pixel(x, y), two.pixel(x, y), "{method} ({x},{y})");
                    }
                    Some(_) => back_changed += usize::from(one.pixel(x, y) != two.pixel(x, y)),
                    None => assert_eq!(one.pixel(x, y), two.pixel(x, y)),
                }
            }
        }
        assert!(front > 100, "{method}: {front}");
        assert!(back_changed > 1000, "{method}: {back_changed}");
    }
}

#[test]
fn back_face_culling_removes_the_plane_seen_from_below() {
    let plane = shapes::plane(4.0, 2);
    let scene = scene_of(
        plane,
        Some(camera_below()),
        // Ambient, so the unlit back side is not background-black.
        vec![
            Light::new(
                lucerna_reflection::LightKind::Point {
                    position: Vec3::new(0.0, -2.0, 0.0),
                    attenuation: lucerna_reflection::Attenuation::NONE,
                },
                Vec3::splat(0.5),
                Vec3::ONE,
                Vec3::ONE,
            )
            .unwrap(),
        ],
    );
    let background = Encoding::Linear.encode_rgba8(Vec3::ZERO);
    let none = render(&scene, &options(64, 48, Method::Flat));
    assert!(none.pixels.iter().any(|&p| p != background));
    let back = render(
        &scene,
        &RenderOptions {
            cull: lucerna_raster::CullMode::Back,
            ..options(64, 48, Method::Flat)
        },
    );
    assert!(back.pixels.iter().all(|&p| p == background));
    let front = render(
        &scene,
        &RenderOptions {
            cull: lucerna_raster::CullMode::Front,
            ..options(64, 48, Method::Flat)
        },
    );
    assert_eq!(front.pixels, none.pixels);
}

#[test]
fn mirrored_transform_keeps_faces_outward() {
    // A negative-determinant transform flips the winding back so that
    // back-face culling still removes the far side, not the near side.
    let mut scene = AnchorSphere::LowPoly.scene();
    let o = RenderOptions {
        cull: lucerna_raster::CullMode::Back,
        ..options(96, 54, Method::Phong)
    };
    let plain = render(&scene, &o);
    scene.objects[0].world_from_object = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    let mirrored = render(&scene, &o);
    let lit = |f: &Frame| f.pixels.iter().filter(|p| p[0] > 0).count();
    let (a, b) = (lit(&plain), lit(&mirrored));
    assert!(a.abs_diff(b) * 50 < a, "{a} vs {b}");
}

#[test]
fn srgb_and_linear_encodings_differ_as_the_curve_says() {
    let scene = AnchorSphere::LowPoly.scene();
    let linear = render_linear(&scene, &options(64, 36, Method::Phong));
    let srgb = render(
        &scene,
        &RenderOptions {
            encoding: Encoding::Srgb,
            ..options(64, 36, Method::Phong)
        },
    );
    let values = linear.linear.as_ref().unwrap().as_slice();
    for (i, v) in values.iter().enumerate() {
        let expected = Encoding::Srgb.encode_rgba8(*v);
        assert_eq!(srgb.pixels[i], expected);
    }
}

#[test]
fn empty_scene_is_background() {
    let scene = Scene::default();
    let o = RenderOptions {
        background: Vec3::new(0.5, 0.25, 1.0),
        ..options(10, 10, Method::Phong)
    };
    let frame = render(&scene, &o);
    assert!(frame.pixels.iter().all(|&p| p == [128, 64, 255, 255]));
}

/// A frame full of values no render produces (alpha 4, linear 7), of the
/// given size: what `render_into` must overwrite completely.
fn garbage_frame(width: u32, height: u32) -> Frame {
    let n = width as usize * height as usize;
    Frame {
        width,
        height,
        pixels: vec![[1, 2, 3, 4]; n],
        linear: Some(Buffer2d::new(width, height, Vec3::splat(7.0))),
        ..Frame::default()
    }
}

#[test]
fn rendering_into_a_used_frame_gives_a_fresh_frame() {
    let scene = AnchorSphere::LowPoly.scene();
    let (width, height) = (67, 37);
    for method in Method::ALL {
        for ssaa in [1, 2] {
            let o = RenderOptions {
                ssaa,
                background: Vec3::new(0.1, 0.2, 0.3),
                ..options(width, height, method)
            };
            for linear in [false, true] {
                let fresh = if linear {
                    render_linear(&scene, &o)
                } else {
                    render(&scene, &o)
                };
                // A frame of the right size full of garbage, one of another
                // size, and an empty one: all give the fresh frame's bytes.
                for mut reused in [
                    garbage_frame(width, height),
                    garbage_frame(5, 3),
                    Frame::default(),
                ] {
                    // The check can fail: the garbage is not a rendered frame.
                    assert_ne!(reused.pixels, fresh.pixels);
                    for _ in 0..2 {
                        if linear {
                            render_linear_into(&scene, &o, &mut reused);
                        } else {
                            render_into(&scene, &o, &mut reused);
                        }
                        let what = format!("{method} ssaa {ssaa} linear {linear}");
                        assert_eq!(reused.pixels, fresh.pixels, "{what}");
                        assert_eq!((reused.width, reused.height), (width, height), "{what}");
                        let bits = |f: &Frame| {
                            f.linear.as_ref().map(|l| {
                                l.as_slice()
                                    .iter()
                                    .map(|c| c.to_array().map(f32::to_bits))
                                    .collect::<Vec<_>>()
                            })
                        };
                        assert_eq!(bits(&reused), bits(&fresh), "{what}");
                    }
                }
            }
        }
    }
    // No triangles: the reused target is filled with the background.
    let mut reused = garbage_frame(10, 10);
    render_into(
        &Scene::default(),
        &options(10, 10, Method::Flat),
        &mut reused,
    );
    assert_eq!(
        reused.pixels,
        render(&Scene::default(), &options(10, 10, Method::Flat)).pixels
    );
}

#[test]
fn uncovered_pixels_get_the_background_for_every_method() {
    let scene = AnchorSphere::LowPoly.scene();
    let background = Vec3::new(0.2, 0.4, 0.6);
    let expected = Encoding::Linear.encode_rgba8(background);
    for method in Method::ALL {
        for ssaa in [1, 2] {
            let o = RenderOptions {
                background,
                ssaa,
                ..options(64, 36, method)
            };
            let frame = render(&scene, &o);
            for (x, y) in [(0, 0), (63, 0), (0, 35), (63, 35)] {
                assert_eq!(frame.pixel(x, y), expected, "{method} ssaa {ssaa}");
            }
            assert_ne!(frame.pixel(32, 18), expected);
        }
    }
}

/// The sphere scenes of the adaptive tests: the anchors' lights and camera,
/// a uv sphere of `slices` × `stacks`, the anchor material with `ks` and
/// `shininess`.
fn adaptive_sphere(slices: u32, stacks: u32, ks: f32, shininess: f32) -> Scene {
    let mut scene = AnchorSphere::LowPoly.scene();
    scene.objects[0].mesh = shapes::uv_sphere(1.0, slices, stacks);
    scene.objects[0].material = Material::new(
        Vec3::splat(0.1),
        Vec3::new(0.7, 0.5, 0.3),
        Vec3::splat(ks),
        shininess,
        Vec3::ZERO,
    )
    .unwrap();
    scene
}

fn srgb_options(method: Method, tolerance_codes: f32) -> RenderOptions {
    RenderOptions {
        width: 320,
        height: 180,
        method,
        encoding: Encoding::Srgb,
        tolerance_codes,
        ..RenderOptions::default()
    }
}

/// The largest channel difference between two frames over the pixels the
/// mesh covers (both frames see the same triangle there: same geometry).
fn max_covered_difference(a: &Frame, b: &Frame, vis: &Buffer2d<Option<Visible>>) -> u8 {
    let mut worst = 0;
    for y in 0..a.height {
        for x in 0..a.width {
            if vis.get(x, y).is_some() {
                let (p, q) = (a.pixel(x, y), b.pixel(x, y));
                for c in 0..3 {
                    worst = worst.max(p[c].abs_diff(q[c]));
                }
            }
        }
    }
    worst
}

/// How many triangles own at least one pixel of the visibility buffer.
fn visible_triangles(vis: &Buffer2d<Option<Visible>>) -> u64 {
    let owners: HashSet<u32> = vis
        .as_slice()
        .iter()
        .flatten()
        .map(|v| v.triangle)
        .collect();
    owners.len() as u64
}

/// Adaptive at `tolerance` against Phong: (max covered difference, counts).
fn adaptive_against_phong(scene: &Scene, tolerance: f32) -> (u8, [u64; 3]) {
    adaptive_against_phong_at(scene, tolerance, (320, 180))
}

/// [`adaptive_against_phong`] at `width × height`: large enough that the
/// triangles under test cover more than adaptive's small-triangle size
/// (smaller ones are lit per pixel without a decision).
fn adaptive_against_phong_at(
    scene: &Scene,
    tolerance: f32,
    (width, height): (u32, u32),
) -> (u8, [u64; 3]) {
    let at = |method| RenderOptions {
        width,
        height,
        ..srgb_options(method, tolerance)
    };
    let adaptive = render(scene, &at(Method::Adaptive));
    let phong = render(scene, &at(Method::Phong));
    assert_eq!(phong.adaptive_counts, None);
    let vis = visibility(scene, width, height);
    let counts = adaptive
        .adaptive_counts
        .expect("adaptive reports its counts");
    // Counted: the triangles with a visible pixel (decided on first sight).
    assert_eq!(
        counts.iter().sum::<u64>(),
        visible_triangles(&vis),
        "{counts:?}"
    );
    (max_covered_difference(&adaptive, &phong, &vis), counts)
}

#[test]
fn adaptive_stays_within_one_code_of_phong() {
    let scenes = [
        ("low-poly anchor", AnchorSphere::LowPoly.scene()),
        ("fine sphere", adaptive_sphere(96, 48, 0.5, 30.0)),
        ("coarse sharp", adaptive_sphere(12, 6, 0.8, 200.0)),
    ];
    for (name, scene) in &scenes {
        // 1280 × 720: the fine sphere's triangles are decided, not all
        // small (at 320 × 180 the whole frame is lit per pixel).
        let (worst, counts) = adaptive_against_phong_at(scene, 1.0, (1280, 720));
        assert!(worst <= 1, "{name}: {worst} codes off Phong, {counts:?}");
    }
}

#[test]
fn adaptive_gives_fine_meshes_cheap_methods_and_sharp_highlights_phong() {
    let (_, fine) =
        adaptive_against_phong_at(&adaptive_sphere(96, 48, 0.5, 30.0), 1.0, (1280, 720));
    let total: u64 = fine.iter().sum();
    assert!(
        (fine[0] + fine[1]) * 2 > total,
        "fine sphere: most triangles should be flat or Gouraud, got {fine:?}"
    );
    let (_, coarse) = adaptive_against_phong(&adaptive_sphere(12, 6, 0.8, 200.0), 1.0);
    assert!(coarse[2] > 0, "coarse sphere, sharp highlight: {coarse:?}");
}

#[test]
fn adaptive_is_deterministic_across_thread_counts() {
    let scene = adaptive_sphere(16, 8, 0.0, 20.0);
    let frames: Vec<Frame> = [1, 2, 3]
        .into_iter()
        .map(|threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| render(&scene, &srgb_options(Method::Adaptive, 1.0)))
        })
        .collect();
    let counts = frames[0].adaptive_counts.unwrap();
    let vis = visibility(&scene, 320, 180);
    assert_eq!(counts.iter().sum::<u64>(), visible_triangles(&vis));
    for f in &frames[1..] {
        assert_eq!(f.adaptive_counts, Some(counts));
        assert_eq!(f.pixels, frames[0].pixels);
    }
}

/// The negative test: a tolerance so large that every triangle goes flat
/// (a deliberately wrong decision) breaks the one-code bound.
#[test]
fn forcing_every_triangle_flat_breaks_the_bound() {
    let scene = AnchorSphere::LowPoly.scene();
    // At 1280 × 720 the triangles are large enough to be decided (smaller
    // ones would be lit per pixel without a decision).
    let (worst, counts) = adaptive_against_phong_at(&scene, 1e30, (1280, 720));
    assert!(
        counts[0] > 0 && counts[1] == 0 && counts[2] * 10 < counts[0],
        "{counts:?}"
    );
    assert!(
        worst > 1,
        "all-flat should be visibly off Phong, got {worst}"
    );
}

#[test]
fn adaptive_linear_and_supersampled_paths_agree_with_phong() {
    let scene = adaptive_sphere(48, 24, 0.5, 30.0);
    let options = RenderOptions {
        ssaa: 2,
        ..srgb_options(Method::Adaptive, 1.0)
    };
    let adaptive = render(&scene, &options);
    let phong = render(
        &scene,
        &RenderOptions {
            method: Method::Phong,
            ..options
        },
    );
    let vis = visibility(&scene, 320, 180);
    // Supersampled pixels at the silhouette mix coverage; interior ones
    // average four within-one-code samples.
    let mut worst = 0;
    for y in 1..179 {
        for x in 1..319 {
            let interior = [(0i32, 0i32), (1, 0), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .all(|&(dx, dy)| vis.get((x + dx) as u32, (y + dy) as u32).is_some());
            if interior {
                let (p, q) = (
                    adaptive.pixel(x as u32, y as u32),
                    phong.pixel(x as u32, y as u32),
                );
                for c in 0..3 {
                    worst = worst.max(p[c].abs_diff(q[c]));
                }
            }
        }
    }
    assert!(worst <= 1, "{worst}");
    assert!(adaptive.adaptive_counts.is_some());
}

/// A point light far from the scene and weak, with `ambient`.
fn far_weak_light(diffuse: f32, ambient: f32) -> Light {
    Light::new(
        lucerna_reflection::LightKind::Point {
            position: Vec3::new(0.0, 0.0, 60.0),
            attenuation: lucerna_reflection::Attenuation::new(1.0, 0.09, 0.032).unwrap(),
        },
        Vec3::splat(ambient),
        Vec3::splat(diffuse),
        Vec3::splat(diffuse),
    )
    .unwrap()
}

/// [`crate::adaptive::ReachingLights`] of `scene` at 1 sRGB code.
fn reaching(scene: &Scene) -> crate::adaptive::ReachingLights {
    let materials: Vec<Material> = scene.objects.iter().map(|o| o.material).collect();
    crate::adaptive::ReachingLights::new(
        &scene.lights,
        &materials,
        scene.bounds(),
        Encoding::Srgb,
        1.0,
    )
}

#[test]
fn adaptive_drops_a_far_weak_light_and_stays_within_one_code() {
    for ambient in [0.0, 0.05] {
        let mut scene = adaptive_sphere(96, 48, 0.5, 30.0);
        scene.lights.push(far_weak_light(0.005, ambient));
        let split = reaching(&scene);
        assert_eq!(split.skipped, 1, "ambient {ambient}");
        assert!(split.skipped_linear > 0.0 && split.skipped_linear < 1e-4);
        // The dropped light's ambient term stays, as one ambient-only light.
        let expected = if ambient > 0.0 { 3 } else { 2 };
        assert_eq!(split.lights.len(), expected);
        let (worst, counts) = adaptive_against_phong(&scene, 1.0);
        assert!(worst <= 1, "ambient {ambient}: {worst} codes, {counts:?}");
    }
}

/// The negative variants: a light that does reach a code is kept, and the
/// same far light dropped by hand (its ambient lost too) shows up.
#[test]
fn adaptive_keeps_lights_that_reach_a_code() {
    let mut scene = adaptive_sphere(96, 48, 0.5, 30.0);
    scene.lights.push(far_weak_light(0.5, 0.0));
    assert_eq!(reaching(&scene).skipped, 0);
    let mut bright_ambient = adaptive_sphere(24, 12, 0.5, 30.0);
    bright_ambient.lights.push(far_weak_light(0.005, 0.5));
    let without = Scene {
        lights: bright_ambient.lights[..2].to_vec(),
        ..bright_ambient.clone()
    };
    let a = render(&bright_ambient, &srgb_options(Method::Phong, 1.0));
    let b = render(&without, &srgb_options(Method::Phong, 1.0));
    let vis = visibility(&bright_ambient, 320, 180);
    assert!(max_covered_difference(&a, &b, &vis) > 1);
}

#[test]
fn adaptive_drops_a_spot_aimed_away_from_the_scene() {
    let mut scene = adaptive_sphere(48, 24, 0.5, 30.0);
    let spot = |direction: Vec3| {
        Light::new(
            lucerna_reflection::LightKind::Spot {
                position: Vec3::new(0.0, 3.0, 0.0),
                direction,
                attenuation: lucerna_reflection::Attenuation::NONE,
                inner_angle: 0.2,
                outer_angle: 0.3,
            },
            Vec3::ZERO,
            Vec3::ONE,
            Vec3::ONE,
        )
        .unwrap()
    };
    scene.lights.push(spot(Vec3::Y));
    assert_eq!(reaching(&scene).skipped, 1);
    let (worst, _) = adaptive_against_phong(&scene, 1.0);
    assert!(worst <= 1, "{worst}");
    scene.lights[2] = spot(Vec3::NEG_Y);
    assert_eq!(reaching(&scene).skipped, 0);
}

/// How [`crate::adaptive::SAMPLED_SHARE`] and
/// [`crate::adaptive::LOBE_FRACTION`] were set: for each pair, the worst
/// covered-pixel difference to Phong (at tolerances 1 and 2 codes) and the
/// triangles given to Phong, over the adaptive test scenes and lat-long
/// spheres N = 6 … 128 with sharp and broad highlights. The constants are
/// the cheapest pair whose worst difference stays within the tolerance with
/// one step of margin in both parameters. Run by hand:
/// `cargo test -p lucerna-shading --release --lib adaptive_budget_sweep -- --ignored --nocapture`
#[test]
#[ignore = "a measurement, run by hand (see the doc comment)"]
fn adaptive_budget_sweep() {
    use crate::adaptive::{TUNING, Tuning};
    let mut scenes = vec![
        AnchorSphere::LowPoly.scene(),
        adaptive_sphere(96, 48, 0.5, 30.0),
        adaptive_sphere(12, 6, 0.8, 200.0),
    ];
    for n in [6u32, 12, 24, 48, 96, 128] {
        for (ks, shininess) in [(0.5, 60.0), (0.8, 400.0), (0.3, 8.0)] {
            scenes.push(adaptive_sphere(2 * n, n, ks, shininess));
        }
    }
    let phong: Vec<Frame> = scenes
        .iter()
        .map(|s| render(s, &srgb_options(Method::Phong, 1.0)))
        .collect();
    let vis: Vec<_> = scenes.iter().map(|s| visibility(s, 320, 180)).collect();
    for sampled_share in [0.3f32, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9] {
        for lobe_fraction in [0.25f32, 0.5, 0.75, 1.0, 1.5, 2.0] {
            *TUNING.lock().unwrap() = Tuning {
                sampled_share,
                lobe_fraction,
            };
            let mut line = format!("share {sampled_share:.2} lobe {lobe_fraction:.2}:");
            for tolerance in [1.0f32, 2.0] {
                let (mut worst, mut phong_triangles, mut decided) = (0u8, 0u64, 0u64);
                for ((scene, p), v) in scenes.iter().zip(&phong).zip(&vis) {
                    let a = render(scene, &srgb_options(Method::Adaptive, tolerance));
                    worst = worst.max(max_covered_difference(&a, p, v));
                    let counts = a.adaptive_counts.unwrap();
                    phong_triangles += counts[2];
                    decided += counts.iter().sum::<u64>();
                }
                line.push_str(&format!(
                    "  tol {tolerance}: worst {worst}, phong {phong_triangles}/{decided}"
                ));
            }
            println!("{line}");
        }
    }
    *TUNING.lock().unwrap() = Tuning::DEFAULT;
}
