//! Where the reflection model and the shading methods fail, measured and
//! pinned (docs/failure-modes.md): Gouraud losing a highlight inside a face
//! and adaptive keeping it (item 1), flat shading's facet steps and
//! Gouraud's slope breaks (Mach bands) against triangle count (2), averaged
//! normals smearing a cube (3), Phong without renormalisation (4), grazing
//! light and n·v < 0, lit back faces (7), a light on or inside the surface,
//! steep attenuation, shininess 0 and 10⁴, colours above 1 (8), and huge
//! triangles through the near plane lit per vertex (10). Every frame is
//! rendered through the public API at a small size; the item 7 and 8 frames
//! must be finite, non-negative, within [0, 1] and identical when rendered
//! again. Numbers: `cargo test -p lucerna-shading --test failure_modes --
//! --nocapture`; the pictures of items 4, 5 and 8: the same with
//! `LUCERNA_DOCS_PICTURES=$PWD/docs` and the filter `picture`.

use glam::{Mat4, Vec3};
use lucerna_mesh::shapes;
use lucerna_reflection::{Attenuation, Light, LightKind, Material, Specular, shade};
use lucerna_shading::{
    Camera, Method, Object, RenderOptions, Scene, Variant, render, render_linear, render_variant,
};

const W: u32 = 64;
const H: u32 = 48;

/// A point light with its attenuation and ambient, diffuse and specular colours.
fn point_light(
    position: Vec3,
    attenuation: Attenuation,
    ambient: Vec3,
    diffuse: Vec3,
    specular: Vec3,
) -> Light {
    Light::new(
        LightKind::Point {
            position,
            attenuation,
        },
        ambient,
        diffuse,
        specular,
    )
    .unwrap()
}

fn material(ka: f32, kd: f32, ks: f32, shininess: f32) -> Material {
    Material::new(
        Vec3::splat(ka),
        Vec3::splat(kd),
        Vec3::splat(ks),
        shininess,
        Vec3::ZERO,
    )
    .unwrap()
}

fn scene(mesh: lucerna_mesh::Mesh, material: Material, lights: Vec<Light>, eye: Vec3) -> Scene {
    Scene {
        objects: vec![Object {
            name: "subject".into(),
            mesh,
            material,
            world_from_object: Mat4::IDENTITY,
        }],
        lights,
        camera: Some(Camera {
            eye,
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_degrees: 45.0,
            near: 0.05,
            far: 50.0,
        }),
    }
}

/// Renders with every method; checks each frame is finite, in [0, 1] and
/// identical when rendered again; returns the linear pixels per method
/// (flat, Gouraud, Phong).
fn render_all(scene: &Scene, two_sided: bool) -> Vec<Vec<Vec3>> {
    Method::ALL
        .into_iter()
        .map(|method| {
            let options = RenderOptions {
                width: W,
                height: H,
                method,
                two_sided,
                ..RenderOptions::default()
            };
            let a = render_linear(scene, &options);
            let b = render_linear(scene, &options);
            let pixels = a.linear.expect("linear frame").into_vec();
            assert_eq!(
                pixels,
                b.linear.unwrap().into_vec(),
                "{method:?}: deterministic"
            );
            assert_eq!(a.pixels, b.pixels);
            for p in &pixels {
                assert!(p.is_finite(), "{method:?}: {p}");
                assert!(
                    p.min_element() >= 0.0 && p.max_element() <= 1.0,
                    "{method:?}: {p}"
                );
            }
            pixels
        })
        .collect()
}

fn max_red(pixels: &[Vec3]) -> f32 {
    pixels.iter().map(|p| p.x).fold(0.0, f32::max)
}

fn centre(pixels: &[Vec3]) -> Vec3 {
    pixels[(H / 2 * W + W / 2) as usize]
}

// ------------------------------------------------------------- item 7

#[test]
fn specular_on_a_normal_facing_away_from_the_viewer() {
    // n·v < 0 but n·l > 0: the light grazes the front, the eye sees the back.
    let m = material(0.0, 0.0, 1.0, 8.0);
    let light = Light::directional(Vec3::new(-1.0, 0.0, -0.1), Vec3::ONE).unwrap();
    let n = Vec3::Z;
    let eye = Vec3::new(-10.0, 0.0, -0.5); // slightly behind the surface
    let reflect = shade(&m, &[light], Specular::Reflect, Vec3::ZERO, n, eye);
    let halfway = shade(&m, &[light], Specular::Halfway, Vec3::ZERO, n, eye);
    println!(
        "n·v < 0, n·l = 0.0995: r·v specular {:.3}, Blinn n·h {:.3e}",
        reflect.x, halfway.x
    );
    // What we do: the model does not test n·v, so both specular terms give
    // a near-full highlight on a normal the viewer cannot see (light and eye
    // nearly opposite: r ≈ v and h ≈ n). Interpolated Phong normals reach
    // this case at silhouettes of back-lit objects.
    assert!(
        reflect.is_finite() && (reflect.x - 0.914).abs() < 1e-3,
        "{reflect}"
    );
    assert!(
        halfway.is_finite() && (halfway.x - 0.978).abs() < 1e-3,
        "{halfway}"
    );
}

#[test]
fn grazing_light_at_the_terminator_stays_finite_and_in_range() {
    // A coarse sphere lit from exactly the side: the terminator crosses the
    // view, where interpolated normals face the light and faces do not.
    let lights = vec![Light::directional(Vec3::new(-1.0, 0.0, 0.0), Vec3::ONE).unwrap()];
    let s = scene(
        shapes::uv_sphere(1.0, 8, 4),
        material(0.0, 0.8, 0.5, 32.0),
        lights,
        Vec3::new(0.0, 0.0, 3.5),
    );
    let frames = render_all(&s, false);
    let lit = |threshold: f32| -> Vec<usize> {
        frames
            .iter()
            .map(|f| f.iter().filter(|p| p.x > threshold).count())
            .collect()
    };
    let (any, visible) = (lit(0.0), lit(1e-3));
    let covered = frames[2].len();
    println!(
        "side-lit 8x4 sphere, pixels flat/gouraud/phong above 0: {any:?}, above 1e-3: {visible:?} of {covered}"
    );
    assert!(visible.iter().all(|&n| n > 100), "{visible:?}");
    // What Gouraud adds beyond the terminator is invisible: the vertices on
    // the terminator meridian have n·l ≈ 1e-17 (cos 90° in floating point),
    // not 0, and interpolate that into the dark triangles. Above 1e-3 all
    // three methods light the same pixels.
    assert!(any[1] > any[2] + 100, "{any:?}");
    assert_eq!(visible[1], visible[2], "{visible:?}");
}

#[test]
fn a_back_face_seen_one_sided_is_lit_with_its_front_normal() {
    // A plane facing +y, lit from straight above, seen from below.
    let lights = vec![
        Light::new(
            LightKind::Directional {
                direction: Vec3::NEG_Y,
            },
            Vec3::splat(0.1),
            Vec3::splat(0.8),
            Vec3::ZERO,
        )
        .unwrap(),
    ];
    let s = scene(
        shapes::plane(8.0, 2),
        material(1.0, 1.0, 0.0, 1.0),
        lights,
        Vec3::new(0.0, -3.0, 0.5),
    );
    let one = render_all(&s, false);
    let two = render_all(&s, true);
    println!(
        "underside of a plane lit from above, centre pixel per method: one-sided {:?}, two-sided {:?}",
        one.iter().map(|f| centre(f).x).collect::<Vec<_>>(),
        two.iter().map(|f| centre(f).x).collect::<Vec<_>>()
    );
    for m in 0..3 {
        // One-sided: ka·La + kd·Ld·(n·l = 1) = 0.9, as if seen from above.
        assert!(
            (centre(&one[m]).x - 0.9).abs() < 1e-3,
            "{}",
            centre(&one[m])
        );
        // Two-sided: the flipped normal faces away from the light: ka·La.
        assert!(
            (centre(&two[m]).x - 0.1).abs() < 1e-3,
            "{}",
            centre(&two[m])
        );
    }
}

// ------------------------------------------------------------- item 8

#[test]
fn a_light_on_or_inside_the_surface() {
    let m = material(0.0, 0.8, 0.5, 16.0);
    let on = point_light(
        Vec3::ZERO,
        Attenuation::new(1.0, 0.0, 1.0).unwrap(),
        Vec3::ZERO,
        Vec3::ONE,
        Vec3::ONE,
    );
    // d = 0 exactly at the shaded point: the direction to the light is zero.
    let eye = Vec3::new(0.0, 3.0, 0.5);
    let at = shade(&m, &[on], Specular::Reflect, Vec3::ZERO, Vec3::Y, eye);
    println!("point light at the shaded point (d = 0): {at}");
    // Finite and bounded: kd·Ld + ks·Ls at most, with f(0) = 1.
    assert!(at.is_finite() && at.min_element() >= 0.0 && at.max_element() <= 1.3 + 1e-4);
    // A plane with the light lying on it, seen from above.
    let plane = scene(shapes::plane(4.0, 16), m, vec![on], eye);
    let frames = render_all(&plane, false);
    let maxes: Vec<f32> = frames.iter().map(|f| max_red(f)).collect();
    println!("light lying on a plane: max pixel flat/gouraud/phong {maxes:?}");
    // Light in the plane: n·l = 0 at every face centre and pixel, so flat
    // and Phong are dark; the plane's vertex AT the light has d = 0 and is
    // lit by the fallback direction, and Gouraud spreads that over the
    // triangles around it: a bright spot that is an artefact.
    assert_eq!(maxes[0], 0.0);
    assert_eq!(maxes[2], 0.0);
    assert!(maxes[1] > 0.5, "{maxes:?}");
    // Inside a closed sphere, seen from outside: every outer normal faces
    // away from the light, only ambient is left (zero here).
    let inside = Light::point(Vec3::ZERO, Vec3::ONE).unwrap();
    let s = scene(
        shapes::uv_sphere(1.0, 24, 12),
        m,
        vec![inside],
        Vec3::new(0.0, 0.0, 3.5),
    );
    for two_sided in [false, true] {
        // Two-sided changes nothing: from outside every face is a front face.
        let frames = render_all(&s, two_sided);
        let maxes: Vec<f32> = frames.iter().map(|f| max_red(f)).collect();
        println!("light inside a sphere (two_sided {two_sided}): max pixel {maxes:?}");
        assert!(maxes.iter().all(|&v| v == 0.0), "{maxes:?}");
    }
}

#[test]
fn steep_attenuation_shininess_extremes_and_colours_above_one() {
    let point = |attenuation: Attenuation, color: f32| {
        point_light(
            Vec3::new(1.0, 1.0, 2.0),
            attenuation,
            Vec3::ZERO,
            Vec3::splat(color),
            Vec3::splat(color),
        )
    };
    let eye = Vec3::new(0.0, 0.0, 3.5);
    let sphere =
        |m: Material, light: Light| scene(shapes::uv_sphere(1.0, 24, 12), m, vec![light], eye);
    // Steep attenuation: 1 / (1 + 10⁶ d²) at d ≈ 1.5: effectively dark.
    let steep = sphere(
        material(0.0, 0.8, 0.5, 16.0),
        point(Attenuation::new(1.0, 0.0, 1e6).unwrap(), 1.0),
    );
    let steep_max = render_all(&steep, false)
        .iter()
        .map(|f| max_red(f))
        .fold(0.0, f32::max);
    // Shininess 0: max(r·v, 0)^0 = 1 wherever n·l > 0: a flat ks·Ls wash.
    let f0 = render_all(
        &sphere(material(0.0, 0.0, 0.5, 0.0), point(Attenuation::NONE, 1.0)),
        false,
    );
    let washed = f0[2].iter().filter(|p| (p.x - 0.5).abs() < 1e-3).count();
    // Negative control: shininess 1 falls off instead of a plateau.
    let f1 = render_all(
        &sphere(material(0.0, 0.0, 0.5, 1.0), point(Attenuation::NONE, 1.0)),
        false,
    );
    let plateau = f1[2].iter().filter(|p| (p.x - 0.5).abs() < 1e-3).count();
    // Shininess 10⁴: a highlight of a few pixels at most.
    let f4 = render_all(
        &sphere(material(0.0, 0.0, 1.0, 1e4), point(Attenuation::NONE, 1.0)),
        false,
    );
    let highlight: Vec<usize> = f4
        .iter()
        .map(|f| f.iter().filter(|p| p.x > 0.01).count())
        .collect();
    // Colours above 1: Ld = 10 saturates, clamped per channel to 1.
    let fh = render_all(
        &sphere(material(0.0, 0.8, 0.0, 1.0), point(Attenuation::NONE, 10.0)),
        false,
    );
    let lit = fh[2].iter().filter(|p| p.x > 0.0).count();
    let saturated = fh[2].iter().filter(|p| p.x == 1.0).count();
    println!(
        "steep attenuation: max {steep_max:.2e}; shininess 0: {washed} px at exactly ks·Ls = 0.5 \
         (shininess 1: {plateau}); shininess 1e4: px > 0.01 flat/gouraud/phong {highlight:?}; \
         Ld = 10: {saturated} of {lit} lit px clamped to 1"
    );
    assert!(steep_max < 1e-5, "{steep_max}");
    assert!(washed > 200, "{washed}");
    assert!(plateau * 10 < washed, "{plateau} vs {washed}");
    assert!(highlight[2] <= 12, "{highlight:?}");
    assert!(saturated * 2 > lit, "{saturated} of {lit}");
}

// ------------------------------------------------------------- item 1

/// Projects a world point to pixel coordinates (x right, y down).
fn to_pixel(camera: &Camera, p: Vec3, width: u32, height: u32) -> (f32, f32) {
    let clip = camera.clip_from_world(width as f32 / height as f32) * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    (
        (ndc.x + 1.0) * 0.5 * width as f32,
        (1.0 - ndc.y) * 0.5 * height as f32,
    )
}

/// The largest green code within `radius` pixels of `(x, y)`.
fn peak_green_near(frame: &lucerna_shading::Frame, (x, y): (f32, f32), radius: f32) -> u8 {
    let mut peak = 0;
    for py in 0..frame.height {
        for px in 0..frame.width {
            let (dx, dy) = (px as f32 + 0.5 - x, py as f32 + 0.5 - y);
            if dx * dx + dy * dy <= radius * radius {
                peak = peak.max(frame.pixels[(py * frame.width + px) as usize][1]);
            }
        }
    }
    peak
}

/// The direction a directional light must travel so that its mirror
/// reflection about `normal` at `point` reaches `eye`.
fn light_direction_for_highlight(point: Vec3, normal: Vec3, eye: Vec3) -> Vec3 {
    let to_eye = (eye - point).normalize();
    let to_light = 2.0 * normal.dot(to_eye) * normal - to_eye;
    -to_light
}

/// Item 1's scene (`assets/scenes/gouraud-highlights.toml` is the same
/// scene): a 10 × 5 UV sphere (80 triangles) under two directional lights
/// aimed so that one mirror highlight sits exactly on vertex 14 and the
/// other at the centroid of face 35, away from every vertex.
fn gouraud_highlight_scene() -> (Scene, [Vec3; 2]) {
    let mesh = shapes::uv_sphere(1.0, 10, 5);
    let on_vertex = mesh.positions()[14];
    let face = mesh.indices()[35];
    let in_face = face
        .iter()
        .map(|&k| mesh.positions()[k as usize])
        .sum::<Vec3>()
        / 3.0;
    let light = |direction: Vec3, ambient: f32| {
        Light::new(
            LightKind::Directional { direction },
            Vec3::splat(ambient),
            Vec3::splat(0.8),
            Vec3::ONE,
        )
        .unwrap()
    };
    let material = Material::new(
        Vec3::new(0.05, 0.05, 0.06),
        Vec3::new(0.62, 0.22, 0.18),
        Vec3::splat(0.9),
        60.0,
        Vec3::ZERO,
    )
    .unwrap();
    let mut s = scene(
        mesh,
        material,
        vec![
            // light_direction_for_highlight(vertex 14), rounded as in the TOML.
            light(Vec3::new(0.5957, -0.6264, -0.5028), 0.1),
            // light_direction_for_highlight(centroid of face 35), rounded.
            light(Vec3::new(-0.2469, 0.2597, -0.9336), 0.0),
        ],
        Vec3::new(0.0, 0.0, 3.5),
    );
    if let Some(c) = s.camera.as_mut() {
        c.fov_y_degrees = 40.0;
        c.near = 0.1;
        c.far = 20.0;
    }
    (s, [on_vertex, in_face])
}

const HIGHLIGHT_SIZE: u32 = 288;

#[test]
fn gouraud_loses_a_highlight_inside_a_face_and_adaptive_keeps_it() {
    let (s, [on_vertex, in_face]) = gouraud_highlight_scene();
    // The aiming is right: the mirror directions computed from the mesh
    // match the rounded ones within 1e-3.
    let camera = s.camera.unwrap();
    let normals = s.objects[0].mesh.normals().unwrap();
    let face = s.objects[0].mesh.indices()[35];
    let face_normal = face
        .iter()
        .map(|&k| normals[k as usize])
        .sum::<Vec3>()
        .normalize();
    let aimed = [
        light_direction_for_highlight(on_vertex, normals[14], camera.eye),
        light_direction_for_highlight(in_face, face_normal, camera.eye),
    ];
    for (light, want) in s.lights.iter().zip(aimed) {
        let LightKind::Directional { direction } = light.kind() else {
            unreachable!()
        };
        assert!(
            direction.distance(want.normalize()) < 1e-3,
            "{direction} vs {want}"
        );
    }
    let size = HIGHLIGHT_SIZE;
    let spots = [on_vertex, in_face].map(|p| to_pixel(&camera, p, size, size));
    let frame = |method: Method, tolerance_codes: f32| {
        let options = RenderOptions {
            width: size,
            height: size,
            method,
            tolerance_codes,
            ..RenderOptions::default()
        };
        render(&s, &options)
    };
    let phong = frame(Method::Phong, 1.0);
    let peaks = |f: &lucerna_shading::Frame| spots.map(|spot| peak_green_near(f, spot, 12.0));
    let max_difference = |f: &lucerna_shading::Frame| {
        f.pixels
            .iter()
            .zip(&phong.pixels)
            .flat_map(|(a, b)| (0..3).map(move |c| a[c].abs_diff(b[c])))
            .max()
            .unwrap()
    };
    let mut rows = Vec::new();
    for (name, f) in [
        ("flat", frame(Method::Flat, 1.0)),
        ("gouraud", frame(Method::Gouraud, 1.0)),
        ("phong", frame(Method::Phong, 1.0)),
        ("adaptive (1 code)", frame(Method::Adaptive, 1.0)),
        ("adaptive (64 codes)", frame(Method::Adaptive, 64.0)),
    ] {
        let p = peaks(&f);
        let d = max_difference(&f);
        println!(
            "item 1, {size}x{size}: {name:>20}: peak green code at the vertex highlight {}, \
             inside the face {}; max |difference| to Phong {d} codes; adaptive counts {:?}",
            p[0], p[1], f.adaptive_counts
        );
        rows.push((p, d));
    }
    let [_, gouraud, phong_row, adaptive, loose] = rows.try_into().unwrap();
    // Phong shows both highlights near full strength.
    assert!(phong_row.0.iter().all(|&p| p >= 240), "{phong_row:?}");
    // Gouraud keeps the highlight on the vertex (within 16 codes) but loses
    // most of the one inside the face.
    assert!(phong_row.0[0] - gouraud.0[0] <= 16, "{gouraud:?}");
    assert!(phong_row.0[1] - gouraud.0[1] >= 60, "{gouraud:?}");
    // Adaptive at its default 1-code budget: within 1 code of Phong at every
    // pixel, both highlights kept.
    assert!(adaptive.1 <= 1, "{adaptive:?}");
    // Negative control: a 64-code budget lets adaptive choose cheaper
    // methods and it leaves Phong's image by more than 1 code.
    assert!(loose.1 > 1, "{loose:?}");
}

// ------------------------------------------------------------- item 2

/// Item 2's sphere: a grey diffuse UV sphere with `slices` × `slices / 2`
/// segments (`2·slices·(slices/2 − 1)` triangles) under one directional
/// light, on a blue background (so coverage is known from the pixel: the
/// sphere is grey, r = g = b).
fn facet_scene(slices: u32) -> Scene {
    let light = Light::new(
        LightKind::Directional {
            direction: Vec3::new(-1.0, -0.6, -0.8),
        },
        Vec3::ZERO,
        Vec3::ONE,
        Vec3::ZERO,
    )
    .unwrap();
    let mut s = scene(
        shapes::uv_sphere(1.0, slices, slices / 2),
        material(0.05, 0.8, 0.0, 1.0),
        vec![light],
        Vec3::new(0.0, 0.4, 3.5),
    );
    if let Some(c) = s.camera.as_mut() {
        c.fov_y_degrees = 40.0;
    }
    s
}

const FACET_SIZE: u32 = 160;

/// Adjacent-pixel luminance steps (8-bit sRGB codes of the grey channel),
/// horizontal and vertical, between pairs whose 3 × 3 neighbourhoods are
/// all inside the sphere (silhouettes excluded). Returns (largest, mean of
/// the steps of at least 1 code).
fn interior_steps(frame: &lucerna_shading::Frame) -> (u8, f64) {
    let (w, h) = (frame.width as i64, frame.height as i64);
    let at = |x: i64, y: i64| frame.pixels[(y * w + x) as usize];
    let inside = |x: i64, y: i64| {
        (-1..=1).all(|dy| {
            (-1..=1).all(|dx| {
                let (x, y) = (x + dx, y + dy);
                x >= 0 && y >= 0 && x < w && y < h && {
                    let p = at(x, y);
                    p[0] == p[2]
                }
            })
        })
    };
    let (mut largest, mut sum, mut count) = (0u8, 0u64, 0u64);
    for y in 0..h - 1 {
        for x in 0..w - 1 {
            if !inside(x, y) {
                continue;
            }
            for (nx, ny) in [(x + 1, y), (x, y + 1)] {
                if inside(nx, ny) {
                    let step = at(x, y)[1].abs_diff(at(nx, ny)[1]);
                    largest = largest.max(step);
                    if step >= 1 {
                        sum += u64::from(step);
                        count += 1;
                    }
                }
            }
        }
    }
    (largest, sum as f64 / count.max(1) as f64)
}

/// The least-squares slope of log(value) against log(n).
fn log_log_slope(points: &[(f64, f64)]) -> f64 {
    let logs: Vec<(f64, f64)> = points.iter().map(|&(n, v)| (n.ln(), v.ln())).collect();
    let k = logs.len() as f64;
    let (mx, my) = (
        logs.iter().map(|p| p.0).sum::<f64>() / k,
        logs.iter().map(|p| p.1).sum::<f64>() / k,
    );
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

#[test]
fn flat_shading_steps_shrink_as_one_over_the_segment_count() {
    let counts = [8u32, 16, 32, 64];
    let mut flat = Vec::new();
    let mut phong = Vec::new();
    for &n in &counts {
        let s = facet_scene(n);
        let frame = |method| {
            let options = RenderOptions {
                width: FACET_SIZE,
                height: FACET_SIZE,
                method,
                background: Vec3::new(0.0, 0.0, 1.0),
                ..RenderOptions::default()
            };
            render(&s, &options)
        };
        let f = interior_steps(&frame(Method::Flat));
        let g = interior_steps(&frame(Method::Gouraud));
        let p = interior_steps(&frame(Method::Phong));
        println!(
            "item 2, {FACET_SIZE}x{FACET_SIZE}, uv sphere {n} x {} ({} triangles): \
             largest / mean step across an edge, sRGB codes: flat {} / {:.2}, \
             gouraud {} / {:.2}, phong {} / {:.2}",
            n / 2,
            s.triangle_count(),
            f.0,
            f.1,
            g.0,
            g.1,
            p.0,
            p.1
        );
        flat.push((f64::from(n), f.1));
        phong.push((f64::from(n), p.1));
    }
    let flat_rate = log_log_slope(&flat);
    let phong_rate = log_log_slope(&phong);
    println!(
        "item 2: mean flat step ∝ N^{flat_rate:.2}; Phong's mean adjacent difference ∝ N^{phong_rate:.2}"
    );
    // Facets: visible steps at every N (the mean over all steps of at least
    // one code), shrinking steadily, about as 1/N (the angle between
    // neighbouring face normals is 2π/N). The largest step is not the
    // measure: it sits at the terminator and the poles, where the sRGB curve
    // is steep, and shrinks much more slowly.
    assert!(flat.windows(2).all(|w| w[1].1 < w[0].1), "{flat:?}");
    assert!((-1.3..=-0.7).contains(&flat_rate), "{flat_rate}");
    assert!(flat.iter().all(|&(_, step)| step > 5.0), "{flat:?}");
    // Negative control: Phong has no facets; its mean adjacent-pixel
    // difference is the smooth gradient, nearly independent of N, so the
    // same rate check fails on it.
    assert!(!(-1.3..=-0.7).contains(&phong_rate), "{phong_rate}");
}

// ------------------------------------------------------------- item 4

/// `assets/scenes/sphere-lowpoly.toml` (a 12 × 6 UV sphere turned 15° about
/// y, one point light) with `material` instead of the file's and `slices` ×
/// `slices / 2` segments.
fn lowpoly_sphere_scene(material: Material, slices: u32) -> Scene {
    let light = point_light(
        Vec3::new(1.6, 2.1, 3.0),
        Attenuation::NONE,
        Vec3::splat(0.2),
        Vec3::ONE,
        Vec3::ONE,
    );
    let mut s = scene(
        shapes::uv_sphere(1.0, slices, slices / 2),
        material,
        vec![light],
        Vec3::new(0.0, 0.4, 3.4),
    );
    s.objects[0].world_from_object = Mat4::from_rotation_y(15f32.to_radians());
    if let Some(c) = s.camera.as_mut() {
        c.fov_y_degrees = 42.0;
        c.near = 0.1;
        c.far = 20.0;
    }
    s
}

#[test]
fn phong_without_renormalisation_dims_and_shrinks_the_highlight() {
    // Specular only (ka = kd = 0, ks = 0.9, shininess 60), linear 8-bit
    // codes: a pixel's code is 255 · ks·Ls·max(r·v, 0)^60.
    let options = RenderOptions {
        width: 384,
        height: 288,
        method: Method::Phong,
        encoding: lucerna_shading::Encoding::Linear,
        ..RenderOptions::default()
    };
    let mut rows = Vec::new();
    for slices in [12, 24, 48] {
        let s = lowpoly_sphere_scene(material(0.0, 0.0, 0.9, 60.0), slices);
        let measure = |variant: Variant| {
            let f = render_variant(&s, &options, variant);
            let codes: Vec<u8> = f.pixels.iter().map(|p| p[1]).collect();
            let peak = *codes.iter().max().unwrap();
            let area = |threshold: u8| codes.iter().filter(|&&c| c >= threshold).count();
            (peak, area(26), area(128))
        };
        let phong = measure(Variant::Standard);
        let raw = measure(Variant::PhongUnnormalized);
        println!(
            "item 4, sphere-lowpoly at {slices} x {} ({} triangles), 384x288, specular only: \
             peak code / pixels >= 10 % / >= 50 % of full: Phong {phong:?}, unnormalised {raw:?}",
            slices / 2,
            s.triangle_count()
        );
        // The standard variant is render's output exactly.
        assert_eq!(
            render_variant(&s, &options, Variant::Standard).pixels,
            render(&s, &options).pixels
        );
        rows.push((phong, raw));
    }
    for (phong, raw) in &rows {
        // Phong reaches nearly the full ks·Ls = 0.9 (code 230) at every N.
        assert!(phong.0 >= 225, "{phong:?}");
        // Without renormalisation |n| < 1 inside every triangle: r·v < 1,
        // and raised to the 60th power that dims the peak and shrinks the
        // spot: the part above half strength at most half of Phong's.
        assert!(raw.0 + 20 <= phong.0, "{raw:?} vs {phong:?}");
        assert!(
            raw.1 < phong.1 && raw.2 * 2 <= phong.2,
            "{raw:?} vs {phong:?}"
        );
    }
    // The loss shrinks as the mesh gets finer (|n| → 1 inside triangles).
    assert!(rows.windows(2).all(|w| w[1].1.0 > w[0].1.0), "{rows:?}");
}

/// With `LUCERNA_DOCS_PICTURES=<dir>` set, writes
/// `<dir>/compare-phong-unnormalized.png`: sphere-lowpoly with its own
/// material, Phong | Phong without renormalisation | |difference| × 4, each
/// 320 × 240. Without the variable it only checks the three panels differ
/// as described.
#[test]
fn phong_unnormalized_picture() {
    let material = Material::new(
        Vec3::new(0.05, 0.05, 0.06),
        Vec3::new(0.62, 0.22, 0.18),
        Vec3::splat(0.9),
        60.0,
        Vec3::ZERO,
    )
    .unwrap();
    let s = lowpoly_sphere_scene(material, 12);
    let (w, h) = (320u32, 240u32);
    let options = RenderOptions {
        width: w,
        height: h,
        background: Vec3::new(0.02, 0.02, 0.03),
        ..RenderOptions::default()
    };
    let phong = render_variant(&s, &options, Variant::Standard);
    let raw = render_variant(&s, &options, Variant::PhongUnnormalized);
    let difference: Vec<[u8; 4]> = phong
        .pixels
        .iter()
        .zip(&raw.pixels)
        .map(|(a, b)| {
            let d = |c: usize| (a[c].abs_diff(b[c]) as u32 * 4).min(255) as u8;
            [d(0), d(1), d(2), 255]
        })
        .collect();
    let largest = difference.iter().map(|p| p[1]).max().unwrap();
    println!("item 4 picture: largest green difference × 4: {largest}");
    assert!(largest > 100, "{largest}");
    let Some(dir) = std::env::var_os("LUCERNA_DOCS_PICTURES") else {
        return;
    };
    let mut sheet = image::RgbImage::new(3 * w, h);
    for (panel, pixels) in [&phong.pixels, &raw.pixels, &difference]
        .into_iter()
        .enumerate()
    {
        for (i, p) in pixels.iter().enumerate() {
            let (x, y) = (i as u32 % w, i as u32 / w);
            sheet.put_pixel(panel as u32 * w + x, y, image::Rgb([p[0], p[1], p[2]]));
        }
    }
    let path = std::path::Path::new(&dir).join("compare-phong-unnormalized.png");
    sheet.save(&path).unwrap();
    println!("wrote {}", path.display());
}

// ------------------------------------------------------------- item 3

/// `assets/scenes/cube-smooth.toml` / `cube-crease.toml`'s cube and view
/// (normals computed with the crease angle given, welded), lit by one
/// directional light from the scenes' point light's side, diffuse only, so
/// a face with one constant normal has one colour.
fn crease_cube_scene(crease_angle_deg: f32) -> Scene {
    let mesh = shapes::cube(2.0).with_computed_normals(&lucerna_mesh::NormalOptions {
        crease_angle_deg,
        ..lucerna_mesh::NormalOptions::default()
    });
    let light = Light::directional(Vec3::new(-3.0, -4.0, -2.0), Vec3::ONE).unwrap();
    let mut s = scene(
        mesh,
        material(0.05, 0.8, 0.0, 1.0),
        vec![light],
        Vec3::new(2.6, 2.2, 3.4),
    );
    if let Some(c) = s.camera.as_mut() {
        c.fov_y_degrees = 40.0;
    }
    s
}

#[test]
fn averaged_normals_smear_a_cube_and_crease_aware_normals_keep_its_faces() {
    let (w, h) = (160u32, 160u32);
    let options = |method| RenderOptions {
        width: w,
        height: h,
        method,
        background: Vec3::new(0.0, 0.0, 1.0),
        ..RenderOptions::default()
    };
    let crease = crease_cube_scene(30.0);
    let smooth = crease_cube_scene(180.0);
    // The three visible faces, told apart by their flat colour under the
    // crease-aware normals; interior pixels only (3 × 3 of one face).
    let faces = render(&crease, &options(Method::Flat)).pixels;
    let at = |x: u32, y: u32| faces[(y * w + x) as usize];
    let mut labels: Vec<[u8; 4]> = Vec::new();
    let mut interior: Vec<(usize, usize)> = Vec::new();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let p = at(x, y);
            let same = (0..3).all(|dy| (0..3).all(|dx| at(x + dx - 1, y + dy - 1) == p));
            if p[0] != p[2] || !same {
                continue; // background (blue) or an edge
            }
            let label = labels.iter().position(|&l| l == p).unwrap_or_else(|| {
                labels.push(p);
                labels.len() - 1
            });
            interior.push(((y * w + x) as usize, label));
        }
    }
    assert_eq!(labels.len(), 3, "three visible faces: {labels:?}");
    // The luminance range (largest − smallest grey code) inside each face.
    let ranges = |s: &Scene, method| {
        let pixels = render(s, &options(method)).pixels;
        let mut range = vec![(255u8, 0u8); labels.len()];
        for &(i, label) in &interior {
            let v = pixels[i][1];
            range[label] = (range[label].0.min(v), range[label].1.max(v));
        }
        range.iter().map(|(lo, hi)| hi - lo).collect::<Vec<u8>>()
    };
    let mut rows = Vec::new();
    for (name, s) in [("crease 30°", &crease), ("smooth 180°", &smooth)] {
        for method in [Method::Gouraud, Method::Phong] {
            let r = ranges(s, method);
            println!(
                "item 3, cube {w}x{h}, {name}, {method}: luminance range inside each visible face \
                 {r:?} sRGB codes ({} interior px)",
                interior.len()
            );
            rows.push(r);
        }
    }
    // Crease-aware normals: every face one colour (at most 1 code of
    // rounding). Averaged normals: each face shades like part of a sphere.
    assert!(rows[0].iter().chain(&rows[1]).all(|&r| r <= 1), "{rows:?}");
    assert!(rows[2].iter().chain(&rows[3]).all(|&r| r >= 20), "{rows:?}");
}

// ------------------------------------------------------ item 2 (Mach bands)

/// Item 2's sphere lit by a point light at the eye, so that every visible
/// point has n·l > 0 and no terminator (a true kink of the clamped cosine)
/// crosses the view: the only slope breaks left are the method's own.
fn mach_scene(slices: u32) -> Scene {
    let mut s = facet_scene(slices);
    let eye = s.camera.unwrap().eye;
    s.lights = vec![point_light(
        eye,
        Attenuation::NONE,
        Vec3::ZERO,
        Vec3::ONE,
        Vec3::ZERO,
    )];
    s
}

/// Second differences of the linear grey value (linear codes, 255 · value,
/// unquantised f32) along rows and columns, at pixels whose 5 × 5
/// neighbourhood is all inside the sphere, sorted ascending. Inside a
/// Gouraud triangle the colour is (nearly) affine and |Δ²| ≈ 0; where an
/// edge crosses, |Δ²| is the change of slope across it, codes per pixel.
fn second_differences(s: &Scene, method: Method) -> Vec<f32> {
    let options = RenderOptions {
        width: FACET_SIZE,
        height: FACET_SIZE,
        method,
        background: Vec3::new(0.0, 0.0, 1.0),
        ..RenderOptions::default()
    };
    let frame = render_linear(s, &options);
    let linear = frame.linear.expect("linear frame").into_vec();
    let (w, h) = (i64::from(FACET_SIZE), i64::from(FACET_SIZE));
    let covered = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && {
            let p = frame.pixels[(y * w + x) as usize];
            p[0] == p[2]
        }
    };
    let inside = |x: i64, y: i64| (-2..=2).all(|dy| (-2..=2).all(|dx| covered(x + dx, y + dy)));
    let value = |x: i64, y: i64| 255.0 * linear[(y * w + x) as usize].y;
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if inside(x, y) {
                let v = 2.0 * value(x, y);
                out.push((value(x - 1, y) - v + value(x + 1, y)).abs());
                out.push((value(x, y - 1) - v + value(x, y + 1)).abs());
            }
        }
    }
    out.sort_by(f32::total_cmp);
    out
}

#[test]
fn gouraud_slope_breaks_across_edges_shrink_as_one_over_the_segment_count() {
    let mut gouraud = Vec::new();
    let mut phong_median = Vec::new();
    for n in [8u32, 16, 32, 64] {
        let s = mach_scene(n);
        let g = second_differences(&s, Method::Gouraud);
        let p = second_differences(&s, Method::Phong);
        let (g_max, g_median) = (g[g.len() - 1], g[g.len() / 2]);
        let (p_max, p_median) = (p[p.len() - 1], p[p.len() / 2]);
        println!(
            "item 2 (Mach bands), {FACET_SIZE}x{FACET_SIZE}, uv sphere {n} x {} ({} triangles), \
             point light at the eye, |second difference| of linear codes: gouraud max {g_max:.2} \
             p99 {:.2} median {g_median:.4}; phong max {p_max:.2} p99 {:.2} median {p_median:.4}",
            n / 2,
            s.triangle_count(),
            g[g.len() * 99 / 100],
            p[p.len() * 99 / 100],
        );
        gouraud.push((f64::from(n), f64::from(g_max)));
        phong_median.push((f64::from(n), f64::from(p_median)));
        // Inside Gouraud's triangles the colour is nearly affine: the
        // typical |Δ²| is well below the smooth image's curvature (Phong).
        assert!(g_median * 2.0 < p_median, "{g_median} vs {p_median}");
    }
    let rate = log_log_slope(&gouraud);
    let control = log_log_slope(&phong_median);
    println!(
        "item 2 (Mach bands): Gouraud's largest slope break ∝ N^{rate:.2}; \
         Phong's median |Δ²| (the smooth shading's curvature) ∝ N^{control:.2}"
    );
    // The slope break across Gouraud's edges: falling at every N, about as
    // 1/N (edge length × curvature of the shading), above 3 codes/px even at
    // N = 64.
    assert!(gouraud.windows(2).all(|w| w[1].1 < w[0].1), "{gouraud:?}");
    assert!((-1.3..=-0.6).contains(&rate), "{rate}");
    assert!(gouraud.iter().all(|&(_, k)| k > 3.0), "{gouraud:?}");
    // Negative control: the curvature of the smooth image does not depend
    // on N, so the same rate check fails on it.
    assert!(!(-1.3..=-0.6).contains(&control), "{control}");
}

// ------------------------------------------------- pictures (items 5, 8)

/// Lays out panels of `w × h` RGBA pixels in a grid (`rows[r][c]`) and, with
/// `LUCERNA_DOCS_PICTURES=<dir>` set, writes it to `<dir>/<name>`.
fn write_sheet(name: &str, w: u32, h: u32, rows: &[Vec<Vec<[u8; 4]>>]) {
    let Some(dir) = std::env::var_os("LUCERNA_DOCS_PICTURES") else {
        return;
    };
    let columns = rows.iter().map(Vec::len).max().unwrap_or(0) as u32;
    let mut sheet = image::RgbImage::new(columns * w, rows.len() as u32 * h);
    for (r, row) in rows.iter().enumerate() {
        for (c, pixels) in row.iter().enumerate() {
            for (i, p) in pixels.iter().enumerate() {
                let (x, y) = (i as u32 % w, i as u32 / w);
                sheet.put_pixel(
                    c as u32 * w + x,
                    r as u32 * h + y,
                    image::Rgb([p[0], p[1], p[2]]),
                );
            }
        }
    }
    let path = std::path::Path::new(&dir).join(name);
    sheet.save(&path).unwrap();
    println!("wrote {}", path.display());
}

/// |a − b| × 4 per channel, opaque.
fn difference_x4(a: &[[u8; 4]], b: &[[u8; 4]]) -> Vec<[u8; 4]> {
    a.iter()
        .zip(b)
        .map(|(a, b)| {
            let d = |c: usize| (u32::from(a[c].abs_diff(b[c])) * 4).min(255) as u8;
            [d(0), d(1), d(2), 255]
        })
        .collect()
}

/// Item 5's picture (`compare-affine-interpolation.png`): a long floor of
/// 2 × 8 × 8 triangles (5-unit cells) under a point light near it, Gouraud
/// with perspective-correct | affine interpolation of the vertex colours |
/// |difference| × 4, 256 × 192 each. The floor also reaches behind the eye
/// (item 10: it is clipped at the near plane, not mirrored). Without the
/// variable it checks that affine interpolation moves the colours visibly
/// and that the two agree on a fronto-parallel plane (where w is constant).
#[test]
fn affine_interpolation_picture() {
    let (w, h) = (256u32, 192u32);
    let light = point_light(
        Vec3::new(0.0, 0.8, 8.0),
        Attenuation::new(1.0, 0.0, 0.05).unwrap(),
        Vec3::splat(0.05),
        Vec3::new(1.0, 0.85, 0.6),
        Vec3::ONE,
    );
    let mut s = scene(
        shapes::plane(40.0, 8),
        Material::new(
            Vec3::splat(0.05),
            Vec3::new(0.3, 0.5, 0.8),
            Vec3::splat(0.6),
            20.0,
            Vec3::ZERO,
        )
        .unwrap(),
        vec![light],
        Vec3::new(0.0, 1.5, 16.0),
    );
    if let Some(c) = s.camera.as_mut() {
        c.target = Vec3::new(0.0, 0.0, 6.0);
        c.fov_y_degrees = 60.0;
        c.near = 0.1;
        c.far = 100.0;
    }
    let options = RenderOptions {
        width: w,
        height: h,
        method: Method::Gouraud,
        background: Vec3::new(0.02, 0.02, 0.03),
        ..RenderOptions::default()
    };
    let perspective = render_variant(&s, &options, Variant::Standard).pixels;
    let affine = render_variant(&s, &options, Variant::AffineInterpolation).pixels;
    let difference = difference_x4(&perspective, &affine);
    let largest = difference.iter().map(|p| p[2] / 4).max().unwrap();
    let moved = difference.iter().filter(|p| p[2] >= 16).count();
    println!(
        "item 5 picture, receding floor {w}x{h}, Gouraud: affine vs perspective-correct, \
         largest blue difference {largest} codes, {moved} px differ by >= 4 codes"
    );
    assert!(largest >= 20 && moved > 1000, "{largest} {moved}");
    // Control: seen straight on (constant w) the two interpolations agree.
    if let Some(c) = s.camera.as_mut() {
        c.eye = Vec3::new(0.0, 30.0, 0.0);
        c.up = Vec3::NEG_Z;
    }
    let straight = difference_x4(
        &render_variant(&s, &options, Variant::Standard).pixels,
        &render_variant(&s, &options, Variant::AffineInterpolation).pixels,
    );
    let straight_largest = straight.iter().map(|p| p[2] / 4).max().unwrap();
    println!(
        "item 5 picture, control, floor seen straight on: largest difference {straight_largest}"
    );
    assert!(straight_largest <= 1, "{straight_largest}");
    write_sheet(
        "compare-affine-interpolation.png",
        w,
        h,
        &[vec![perspective, affine, difference]],
    );
}

/// Item 8's picture (`compare-extreme-parameters.png`): one row per case of
/// the item 8 tests, columns flat | Gouraud | Phong, 128 × 96 each: a point
/// light lying on a plane (Gouraud's bright spot), shininess 0 (a flat
/// wash), shininess 10⁴ (the highlight missed), Ld = 10 (clamped to white).
#[test]
fn extreme_parameters_picture() {
    let (w, h) = (128u32, 96u32);
    let on = point_light(
        Vec3::ZERO,
        Attenuation::new(1.0, 0.0, 1.0).unwrap(),
        Vec3::ZERO,
        Vec3::ONE,
        Vec3::ONE,
    );
    let point = |color: f32| {
        point_light(
            Vec3::new(1.0, 1.0, 2.0),
            Attenuation::NONE,
            Vec3::ZERO,
            Vec3::splat(color),
            Vec3::splat(color),
        )
    };
    let eye = Vec3::new(0.0, 0.0, 3.5);
    let sphere =
        |m: Material, light: Light| scene(shapes::uv_sphere(1.0, 24, 12), m, vec![light], eye);
    let cases = [
        scene(
            shapes::plane(4.0, 16),
            material(0.0, 0.8, 0.5, 16.0),
            vec![on],
            Vec3::new(0.0, 3.0, 0.5),
        ),
        sphere(material(0.0, 0.0, 0.5, 0.0), point(1.0)),
        sphere(material(0.0, 0.0, 1.0, 1e4), point(1.0)),
        sphere(material(0.0, 0.8, 0.0, 1.0), point(10.0)),
    ];
    let rows: Vec<Vec<Vec<[u8; 4]>>> = cases
        .iter()
        .map(|s| {
            Method::ALL
                .into_iter()
                .map(|method| {
                    let options = RenderOptions {
                        width: w,
                        height: h,
                        method,
                        background: Vec3::new(0.02, 0.02, 0.03),
                        ..RenderOptions::default()
                    };
                    render(s, &options).pixels
                })
                .collect()
        })
        .collect();
    // The rows show what the tests measure: Gouraud alone lights the plane,
    // Ld = 10 saturates to 255.
    let brightest = |p: &[[u8; 4]]| p.iter().map(|p| p[0]).max().unwrap();
    let plane: Vec<u8> = rows[0].iter().map(|p| brightest(p)).collect();
    println!("item 8 picture: brightest code on the plane flat/gouraud/phong {plane:?}");
    assert!(
        plane[0] < 10 && plane[2] < 10 && plane[1] > 200,
        "{plane:?}"
    );
    assert!(rows[3].iter().all(|p| brightest(p) == 255));
    write_sheet("compare-extreme-parameters.png", w, h, &rows);
}

// ------------------------------------------------------------- item 10

/// `assets/scenes/near-plane.toml`'s floor without the sphere: one square
/// of `size` units split into `subdivisions²` cells, seen from 1 unit above.
fn near_plane_scene(size: f32, subdivisions: u32) -> Scene {
    let light = point_light(
        Vec3::new(1.5, 2.5, 2.0),
        Attenuation::new(1.0, 0.0, 0.05).unwrap(),
        Vec3::splat(0.2),
        Vec3::ONE,
        Vec3::ONE,
    );
    let material = Material::new(
        Vec3::splat(0.05),
        Vec3::new(0.45, 0.5, 0.55),
        Vec3::splat(0.5),
        40.0,
        Vec3::ZERO,
    )
    .unwrap();
    let mut s = scene(
        shapes::plane(size, subdivisions),
        material,
        vec![light],
        Vec3::new(0.0, 1.0, 4.0),
    );
    if let Some(c) = s.camera.as_mut() {
        c.target = Vec3::new(0.0, 0.4, 0.0);
        c.fov_y_degrees = 60.0;
        c.near = 0.05;
        c.far = 1e5;
    }
    s
}

#[test]
fn huge_triangles_are_drawn_whole_but_lit_only_per_pixel() {
    let (w, h) = (256u32, 192u32);
    // The floor point under the bottom-centre pixel, ~2.5 units from the
    // light, in both floors.
    let probe = (h - 12) * w + w / 2;
    let mut rows = Vec::new();
    for (size, subdivisions) in [(2e6f32, 1u32), (40.0, 40)] {
        let s = near_plane_scene(size, subdivisions);
        let codes: Vec<(u8, usize)> = Method::ALL
            .into_iter()
            .map(|method| {
                let options = RenderOptions {
                    width: w,
                    height: h,
                    method,
                    background: Vec3::new(0.0, 0.0, 1.0),
                    ..RenderOptions::default()
                };
                let f = render(&s, &options);
                // Floor pixels: not the blue background.
                let covered = f.pixels.iter().filter(|p| p[..3] != [0, 0, 255]).count();
                (f.pixels[probe as usize][1], covered)
            })
            .collect();
        println!(
            "item 10, floor {size} units in {subdivisions}² cells, {w}x{h}, eye 1 unit above: \
             green code at the bottom-centre pixel and covered pixels, flat/gouraud/phong {codes:?}"
        );
        rows.push(codes);
    }
    let (huge, fine) = (&rows[0], &rows[1]);
    // Drawn whole: the huge floor covers the same pixels with every method,
    // more than the fine floor (which ends 20 units away, below the
    // horizon).
    assert!(
        huge.iter().all(|&(_, c)| c == huge[0].1 && c > fine[0].1),
        "{rows:?}"
    );
    // Lit only per pixel: flat lights the face centroid and Gouraud the
    // vertices, ~10⁶ units from the light (attenuated to nothing), so the
    // near floor is ambient-dark; Phong lights each pixel and matches the
    // fine floor within a few codes.
    assert!(
        huge[2].0 >= 100 && huge[2].0.abs_diff(fine[2].0) <= 4,
        "{rows:?}"
    );
    assert!(huge[0].0 < 40 && huge[1].0 < 40, "{rows:?}");
    // Negative control: on the fine floor flat and Gouraud light it too.
    assert!(fine[0].0 >= 80 && fine[1].0 >= 80, "{rows:?}");
}

// ------------------------------------------------------------- item 6

/// The seed of `xtask normals` (its jittered meshes are these meshes).
const NORMALS_SEED: u64 = 0x6c75_6365_726e_6131;

/// Mean and max angular error (degrees, f64) of `normals` against the exact
/// normals at the interior vertices, and the vertex of the max.
fn normal_error(sample: &shapes::SampledSurface, normals: &[Vec3]) -> (f64, f64, usize) {
    let (mut sum, mut max, mut worst, mut count) = (0.0f64, 0.0f64, 0usize, 0usize);
    for (v, (n, exact)) in normals.iter().zip(&sample.exact_normals).enumerate() {
        if !sample.interior[v] {
            continue;
        }
        let cos = n.as_dvec3().normalize_or_zero().dot(exact.as_dvec3());
        let degrees = cos.clamp(-1.0, 1.0).acos().to_degrees();
        sum += degrees;
        count += 1;
        if degrees > max {
            (max, worst) = (degrees, v);
        }
    }
    (sum / count.max(1) as f64, max, worst)
}

/// The jittered surface of `xtask normals` lit by a point light beside the
/// eye, seen along the exact normal at `focus` (so the vertex where the
/// failing weightings are worst is in view, lit and in the highlight).
fn sliver_scene(sample: &shapes::SampledSurface, normals: Vec<Vec3>, focus: usize) -> Scene {
    let target = sample.mesh.positions()[focus];
    let axis = sample.exact_normals[focus];
    let side = axis.any_orthonormal_vector();
    let eye = target + axis * 2.2;
    let light = point_light(
        eye + side * 0.9 + axis.cross(side) * 0.5,
        Attenuation::NONE,
        Vec3::splat(0.15),
        Vec3::ONE,
        Vec3::ONE,
    );
    let material = Material::new(
        Vec3::new(0.08, 0.08, 0.1),
        Vec3::new(0.25, 0.45, 0.7),
        Vec3::splat(0.6),
        40.0,
        Vec3::ZERO,
    )
    .unwrap();
    let mesh = sample.mesh.clone().with_normals(normals).unwrap();
    let mut s = scene(mesh, material, vec![light], eye);
    if let Some(c) = s.camera.as_mut() {
        c.target = target;
        c.up = side;
        c.fov_y_degrees = 38.0;
        c.near = 0.1;
        c.far = 10.0;
    }
    s
}

/// Item 6: slivers. The jittered sphere and torus of `xtask normals`
/// (accuracy.md §1's failing case: ±0.35-cell jitter makes slivers), N = 16,
/// with the vertex normals of every weighting: their angular error against
/// the analytic normal, and what it does to a Phong image against the same
/// mesh with the exact normals (160 × 160, sRGB codes, every covered pixel).
/// With `LUCERNA_DOCS_PICTURES=<dir>` writes `compare-slivers.png`: per
/// surface a row uniform | area | angle | max | exact normals and a row of
/// |difference to exact| × 4.
#[test]
fn sliver_normals_weightings_picture() {
    use lucerna_mesh::Weighting;
    let (w, h) = (160u32, 160u32);
    let options = RenderOptions {
        width: w,
        height: h,
        method: Method::Phong,
        background: Vec3::new(0.02, 0.02, 0.03),
        ..RenderOptions::default()
    };
    let surfaces = [
        ("sphere", shapes::Surface::Sphere),
        (
            "torus",
            shapes::Surface::Torus {
                major_radius: 1.0,
                minor_radius: 0.4,
            },
        ),
    ];
    let mut rows = Vec::new();
    // (surface, weighting) → (mean°, max°, image max codes, pixels ≥ 8 codes).
    let mut measured = Vec::new();
    for (name, surface) in surfaces {
        let sample = shapes::grid(surface, 16, 0.35, NORMALS_SEED);
        let corners = sample.mesh.largest_corner_angles();
        let slivers = sample.mesh.diagnostics().sliver_triangles;
        let widest = corners.iter().copied().fold(0.0, f32::max);
        println!(
            "item 6, jittered {name} N=16: {} triangles, {slivers} with a corner >= 150°, widest corner {widest:.1}°",
            sample.mesh.triangle_count()
        );
        // Look where angle weighting is worst.
        let angle_normals = sample.mesh.vertex_normals(Weighting::Angle);
        let focus = normal_error(&sample, &angle_normals).2;
        let exact = render(
            &sliver_scene(&sample, sample.exact_normals.clone(), focus),
            &options,
        );
        let covered: Vec<bool> = exact.pixels.iter().map(|p| p != &exact.pixels[0]).collect();
        let mut renders = Vec::new();
        let mut differences = Vec::new();
        for weighting in Weighting::ALL {
            let normals = sample.mesh.vertex_normals(weighting);
            let (mean, max, _) = normal_error(&sample, &normals);
            let frame = render(&sliver_scene(&sample, normals, focus), &options);
            let codes =
                |a: &[u8; 4], b: &[u8; 4]| (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap();
            let (mut image_max, mut over) = (0u8, 0usize);
            for ((a, b), &inside) in frame.pixels.iter().zip(&exact.pixels).zip(&covered) {
                if inside {
                    let d = codes(a, b);
                    image_max = image_max.max(d);
                    over += usize::from(d >= 8);
                }
            }
            println!(
                "item 6, jittered {name} N=16, {:>7}: normal error mean {mean:.3}° max {max:.2}°; \
                 Phong image vs exact normals: max {image_max} codes, {over} of {} px >= 8 codes",
                weighting.name(),
                covered.iter().filter(|&&c| c).count()
            );
            measured.push((name, weighting, mean, max, image_max, over));
            differences.push(difference_x4(&frame.pixels, &exact.pixels));
            renders.push(frame.pixels);
        }
        renders.push(exact.pixels.clone());
        differences.push(difference_x4(&exact.pixels, &exact.pixels));
        rows.push(renders);
        rows.push(differences);
    }
    let get = |name: &str, weighting: Weighting| {
        *measured
            .iter()
            .find(|m| m.0 == name && m.1 == weighting)
            .unwrap()
    };
    // The default is bounded on the slivers: exact on the sphere (f32
    // positions), within a few degrees on the torus, and its image within a
    // few codes of the exact normals' everywhere.
    let (_, _, sphere_mean, sphere_max, sphere_image, _) = get("sphere", Weighting::Max);
    assert!(
        sphere_mean < 0.02 && sphere_max < 0.1,
        "{sphere_mean} {sphere_max}"
    );
    assert!(sphere_image <= 1, "{sphere_image}");
    // Off the sphere (the torus) no weighting is exact at N = 16; the
    // default is the best of the four on the mean, the max and the image,
    // and stays within 10° (the 3° bound of `xtask normals` is for N ≥ 64).
    let torus_default = get("torus", Weighting::Max);
    assert!(torus_default.3 < 10.0, "{torus_default:?}");
    for weighting in [Weighting::Uniform, Weighting::Area, Weighting::Angle] {
        let other = get("torus", weighting);
        assert!(
            torus_default.2 < other.2 && torus_default.3 < other.3 && torus_default.5 < other.5,
            "{torus_default:?} vs {other:?}"
        );
    }
    // The negative control: the bound fails for angle weighting, whose
    // sliver apex corners (near 180°) dominate the fans they belong to, and
    // its image is visibly wrong there; uniform and area weighting fail it
    // too.
    for name in ["sphere", "torus"] {
        let (_, _, _, angle_max, angle_image, _) = get(name, Weighting::Angle);
        assert!(angle_max > 30.0, "{name}: angle {angle_max}");
        assert!(angle_image >= 40, "{name}: {angle_image}");
        for weighting in [Weighting::Uniform, Weighting::Area] {
            let max = get(name, weighting).3;
            assert!(max > 3.0, "{name} {weighting:?}: {max}");
        }
    }
    write_sheet("compare-slivers.png", w, h, &rows);
}

// ------------------------------------------------------------- item 9

/// A depth configuration of item 9: the near plane, and the far plane or
/// reversed-Z.
#[derive(Clone, Copy, Debug)]
struct DepthSetup {
    label: &'static str,
    near: f32,
    /// `None`: reversed-Z with the far plane at infinity.
    far: Option<f32>,
}

const DEPTH_SETUPS: [DepthSetup; 4] = [
    DepthSetup {
        label: "near 0.01, far 1000",
        near: 0.01,
        far: Some(1000.0),
    },
    DepthSetup {
        label: "near 0.1, far 1000",
        near: 0.1,
        far: Some(1000.0),
    },
    DepthSetup {
        label: "near 1, far 1000",
        near: 1.0,
        far: Some(1000.0),
    },
    DepthSetup {
        label: "reversed-Z, near 0.01, far inf",
        near: 0.01,
        far: None,
    },
];

impl DepthSetup {
    /// `clip_from_world` for the camera at `eye` looking at (0, 0, −6) and
    /// the rasterizer settings that go with it.
    fn clip_from_world(self, eye: Vec3, aspect: f32) -> (Mat4, lucerna_raster::RasterConfig) {
        let camera = Camera {
            eye,
            target: Vec3::new(0.0, 0.0, -6.0),
            up: Vec3::Y,
            fov_y_degrees: 50.0,
            near: self.near,
            far: self.far.unwrap_or(1000.0),
        };
        let mut clip_from_view = camera.clip_from_view(aspect);
        let config = match self.far {
            Some(_) => lucerna_raster::RasterConfig::default(),
            None => {
                // Reversed-Z, far plane at infinity: z_clip = near, w = −z,
                // depth near / −z in (0, 1] (glam's
                // `perspective_infinite_reverse_rh`), compared with `>`.
                clip_from_view.z_axis = glam::Vec4::new(0.0, 0.0, 0.0, -1.0);
                clip_from_view.w_axis = glam::Vec4::new(0.0, 0.0, self.near, 0.0);
                lucerna_raster::RasterConfig {
                    clip_depth: lucerna_raster::ClipDepth::ZeroToOne,
                    depth_test: lucerna_raster::DepthTest::Greater,
                    clear_depth: 0.0,
                    ..lucerna_raster::RasterConfig::default()
                }
            }
        };
        (clip_from_view * camera.view_from_world(), config)
    }
}

/// Points and triangles of one floor.
type Floor = (Vec<Vec3>, Vec<[u32; 3]>);

/// A floor y = `lift` (x in ±40, z from 0.5 to −400, 8 × 32 cells; each
/// cell split along one diagonal, or the other with `other_diagonal`), every
/// point then moved towards `eye` by `towards_eye` of its distance (so it
/// projects to the same pixels).
fn fight_floor(eye: Vec3, lift: f32, towards_eye: f32, other_diagonal: bool) -> Floor {
    let (nx, nz) = (8u32, 32u32);
    let mut points = Vec::new();
    for j in 0..=nz {
        for i in 0..=nx {
            let x = -40.0 + 80.0 * i as f32 / nx as f32;
            let z = 0.5 - 400.5 * j as f32 / nz as f32;
            let p = Vec3::new(x, lift, z);
            points.push(eye + (p - eye) * (1.0 - towards_eye));
        }
    }
    let index = |i: u32, j: u32| j * (nx + 1) + i;
    let mut triangles = Vec::new();
    for j in 0..nz {
        for i in 0..nx {
            let (a, b) = (index(i, j), index(i + 1, j));
            let (c, d) = (index(i + 1, j + 1), index(i, j + 1));
            if other_diagonal {
                triangles.extend([[a, b, d], [b, c, d]]);
            } else {
                triangles.extend([[a, b, c], [a, c, d]]);
            }
        }
    }
    (points, triangles)
}

/// Which of `floors` shows at each pixel (0: none, k + 1: `floors[k]`),
/// drawn in one call in the given order with `setup`.
fn visible_floor(setup: DepthSetup, floors: [&Floor; 2], eye: Vec3, (w, h): (u32, u32)) -> Vec<u8> {
    let (clip_from_world, config) = setup.clip_from_world(eye, w as f32 / h as f32);
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut ends = Vec::new();
    for (points, floor_triangles) in floors {
        let offset = positions.len() as u32;
        positions.extend(points.iter().map(|p| clip_from_world * p.extend(1.0)));
        triangles.extend(floor_triangles.iter().map(|t| t.map(|i| i + offset)));
        ends.push(triangles.len() as u32);
    }
    let vis = lucerna_raster::Rasterizer::new(config).visibility(&positions, &triangles, w, h);
    vis.as_slice()
        .iter()
        .map(|v| v.map_or(0, |v| if v.triangle < ends[0] { 1 } else { 2 }))
        .collect()
}

/// One item 9 case: `hidden` must not show where `shown` covers the same
/// pixels. Returns (pixels both cover, pixels where `hidden` shows when it
/// is drawn first, when it is drawn second, pixels whose result depends on
/// the order: they flicker when the order changes) and the picture panel,
/// `hidden` drawn first if `hidden_first`, else second.
fn depth_case(
    setup: DepthSetup,
    hidden: &Floor,
    shown: &Floor,
    eye: Vec3,
    size: (u32, u32),
    hidden_first: bool,
) -> ([usize; 4], Vec<[u8; 4]>) {
    let empty: Floor = (Vec::new(), Vec::new());
    let alone_hidden = visible_floor(setup, [hidden, &empty], eye, size);
    let alone_shown = visible_floor(setup, [shown, &empty], eye, size);
    // As "which one shows": 1 hidden, 2 shown.
    let first = visible_floor(setup, [hidden, shown], eye, size);
    let second: Vec<u8> = visible_floor(setup, [shown, hidden], eye, size)
        .into_iter()
        .map(|f| [0, 2, 1][usize::from(f)])
        .collect();
    let mut counts = [0usize; 4];
    for k in 0..first.len() {
        if alone_hidden[k] != 0 && alone_shown[k] != 0 {
            counts[0] += 1;
            counts[1] += usize::from(first[k] == 1);
            counts[2] += usize::from(second[k] == 1);
            counts[3] += usize::from(first[k] != second[k]);
        }
    }
    let (w, _) = size;
    let panel = if hidden_first { first } else { second }
        .into_iter()
        .enumerate()
        .map(|(k, f)| match f {
            // A dark line between the panels of a sheet.
            _ if k as u32 % w == w - 1 => [0, 0, 0, 255],
            0 => [16, 20, 36, 255],
            1 => [220, 40, 30, 255],
            _ => [200, 200, 190, 255],
        })
        .collect();
    (counts, panel)
}

/// The relative error of the distance a pixel's stored depth stands for,
/// |Z(depth) − Z| / Z, against the exact view distance Z of the floor
/// y = 0 through each pixel centre (f64 ray cast), over the floor's
/// pixels: (median, 99th percentile, pixels over 1e-4, pixels over 1e-5).
/// A second surface nearer by less than this fraction of its distance
/// cannot be told apart from the floor at that pixel.
fn depth_resolution(
    setup: DepthSetup,
    floor: &Floor,
    eye: Vec3,
    (w, h): (u32, u32),
) -> (f64, f64, usize, usize) {
    let (clip_from_world, config) = setup.clip_from_world(eye, w as f32 / h as f32);
    let positions: Vec<glam::Vec4> = floor
        .0
        .iter()
        .map(|p| clip_from_world * p.extend(1.0))
        .collect();
    let vis = lucerna_raster::Rasterizer::new(config).visibility(&positions, &floor.1, w, h);
    let world_from_clip = clip_from_world.as_dmat4().inverse();
    let (near, far) = (f64::from(setup.near), setup.far.map(f64::from));
    let mut errors = Vec::new();
    for (k, v) in vis.as_slice().iter().enumerate() {
        let Some(v) = v else { continue };
        let (x, y) = (f64::from(k as u32 % w) + 0.5, f64::from(k as u32 / w) + 0.5);
        let ndc = glam::DVec4::new(
            2.0 * x / f64::from(w) - 1.0,
            1.0 - 2.0 * y / f64::from(h),
            0.5,
            1.0,
        );
        let p = world_from_clip * ndc;
        let direction = p.truncate() / p.w - eye.as_dvec3();
        let hit = eye.as_dvec3() + direction * (-f64::from(eye.y) / direction.y);
        // The view distance along the camera axis (w of the hit).
        let exact = (clip_from_world.as_dmat4() * hit.extend(1.0)).w;
        let depth = f64::from(v.depth);
        let stored = match far {
            // Window depth d = (ndc + 1) / 2 of OpenGL's projection.
            Some(far) => 2.0 * far * near / ((far + near) - (2.0 * depth - 1.0) * (far - near)),
            None => near / depth,
        };
        errors.push((stored - exact).abs() / exact);
    }
    errors.sort_by(f64::total_cmp);
    let quantile = |q: f64| errors[((errors.len() - 1) as f64 * q) as usize];
    let over = |t: f64| errors.iter().filter(|&&e| e > t).count();
    (quantile(0.5), quantile(0.99), over(1e-4), over(1e-5))
}

/// Item 9: z-fighting, through the rasterizer directly (the shading options
/// do not expose reversed-Z). A floor 400 units deep seen from 1.5 units
/// above it (256 × 160, 50° fov) and a second surface that should hide it,
/// with four depth setups (standard OpenGL depth with near 0.01, 0.1 and 1
/// and far 1000, and reversed-Z f32 with an infinite far plane). Red marks
/// the surface that should be hidden where it shows. Rows: (1) the same
/// floor drawn again, coplanar, each cell split along the other diagonal
/// (the Cornell box's duplicated faces, retriangulated), drawn second;
/// (2) a copy lifted by 1e-4 units (a decal), the floor drawn first;
/// (3) a copy moved towards the eye by 1e-5 of its distance (same pixels,
/// depth only), the floor drawn first. With `LUCERNA_DOCS_PICTURES=<dir>`
/// writes `compare-z-fighting.png`.
#[test]
fn z_fighting_picture() {
    let size = (256u32, 160u32);
    let eye = Vec3::new(0.0, 1.5, 0.0);
    let floor = fight_floor(eye, 0.0, 0.0, false);
    let cases = [
        (
            "coplanar, other diagonal",
            fight_floor(eye, 0.0, 0.0, true),
            false,
        ),
        ("lifted 1e-4", fight_floor(eye, 1e-4, 0.0, false), true),
        ("1e-5 nearer", fight_floor(eye, 0.0, 1e-5, false), true),
    ];
    let mut rows = Vec::new();
    let mut measured = Vec::new();
    for (what, other, separated) in &cases {
        let mut row = Vec::new();
        for setup in DEPTH_SETUPS {
            // Separated: the floor is hidden and drawn first (the worse
            // order). Coplanar: the copy is the one that must stay hidden
            // under `Less`, drawn second.
            let (hidden, shown) = if *separated {
                (&floor, other)
            } else {
                (other, &floor)
            };
            let (counts, panel) = depth_case(setup, hidden, shown, eye, size, *separated);
            println!(
                "item 9, {what}, {}: of {} px the hidden surface shows on {} (drawn first) / {} (drawn second); {} px depend on the order",
                setup.label, counts[0], counts[1], counts[2], counts[3]
            );
            measured.push(counts);
            row.push(panel);
        }
        rows.push(row);
    }
    let mut resolution = Vec::new();
    for setup in DEPTH_SETUPS {
        let (median, p99, over4, over5) = depth_resolution(setup, &floor, eye, size);
        resolution.push((median, p99));
        println!(
            "item 9, depth resolution of the floor, {}: relative distance error median {median:.2e}, 99th pct {p99:.2e}; px over 1e-4: {over4}, over 1e-5: {over5}",
            setup.label
        );
    }
    // (pixels, drawn first, drawn second, order-dependent) per case × setup.
    let at = |case: usize, setup: usize| measured[case * DEPTH_SETUPS.len() + setup];
    let wrong = |case: usize, setup: usize| {
        let c = at(case, setup);
        if cases[case].2 { c[1] } else { c[2] }
    };
    for case in 0..cases.len() {
        assert!(at(case, 0)[0] > 20_000, "{:?}", at(case, 0));
    }
    // Coplanar duplicates with another triangulation: a tie that only
    // rounding decides. The two triangulations' snapped vertices are not
    // coplanar (each moves up to 1/512 px), so their depth planes differ by
    // up to ~1e-5 of the distance near the horizon. At near 0.1 and 1 the
    // f32 depths round that away at every pixel, an exact tie that the
    // first-drawn copy wins (clean, order-dependent by definition); at near
    // 0.01 the duplicate speckles through, and reversed-Z, whose finer depths
    // resolve the difference, shows it on about a third of the pixels.
    assert_eq!((wrong(0, 1), wrong(0, 2)), (0, 0), "{measured:?}");
    assert!(
        wrong(0, 0) > 100 && wrong(0, 3) > 10 * wrong(0, 0),
        "{measured:?}"
    );
    // The decal 1e-4 above the floor: every standard setup loses it somewhere
    // (near the horizon), near 0.01 on by far the most pixels; reversed-Z
    // keeps it everywhere.
    assert!((0..3).all(|setup| wrong(1, setup) > 0), "{measured:?}");
    assert!(
        (1..4).all(|setup| 2 * wrong(1, setup) < wrong(1, 0)),
        "{measured:?}"
    );
    assert_eq!(wrong(1, 3), 0, "{measured:?}");
    // 1e-5 nearer, the same pixels: near 0.01 loses most of the floor, near 1
    // and reversed-Z nothing. (Until session 4 reversed-Z lost 20 014 px
    // here: the rasterizer evaluated each depth plane from vertex 0, which
    // for the near-clipped pieces of the floor's first row is a vertex at
    // depth 1 far off-screen, so the error was relative to 1, not to the
    // pixels' depth of ~1e-3.)
    assert!(wrong(2, 0) > at(2, 0)[0] / 2, "{:?}", at(2, 0));
    assert!(wrong(2, 1) < wrong(2, 0) / 5, "{measured:?}");
    assert_eq!(wrong(2, 2), 0, "{measured:?}");
    assert_eq!(wrong(2, 3), 0, "{measured:?}");
    // The flicker of separated surfaces: where the result depends on the
    // draw order, standard depth at near 0.01 flickers on the most pixels.
    for case in 1..cases.len() {
        assert!(
            (1..4).all(|setup| at(case, setup)[3] <= at(case, 0)[3]),
            "{measured:?}"
        );
    }
    // Depth resolution against the unsnapped floor: reversed-Z has the
    // smallest median error, near 0.01 the largest; every setup's 99th
    // percentile is over 1e-4 (the grazing pixels near the horizon, where
    // the 16.8 snapping of the vertices, not the depth format, sets the
    // error: lucerna-raster's `depth_error_is_relative_to_the_pixels_depth`
    // splits it by stage).
    assert!(
        resolution[3].0 < resolution[2].0 && resolution[2].0 < resolution[0].0,
        "{resolution:?}"
    );
    assert!(resolution.iter().all(|r| r.1 > 1e-4), "{resolution:?}");
    write_sheet("compare-z-fighting.png", size.0, size.1, &rows);
}
