//! Where the reflection model and the shading methods meet bad geometry or
//! extreme parameters, measured and pinned (docs/failure-modes.md, items 7
//! and 8): grazing light and n·v < 0, lit back faces, a light on or inside
//! the surface, steep attenuation, shininess 0 and 10⁴, colours above 1.
//! Every frame is rendered through the public `render_linear` at a small
//! size and must be finite, non-negative, within [0, 1] and identical when
//! rendered again. Numbers: `cargo test -p lucerna-shading --test
//! failure_modes -- --nocapture`.

use glam::{Mat4, Vec3};
use lucerna_mesh::shapes;
use lucerna_reflection::{Attenuation, Light, LightKind, Material, Specular, shade};
use lucerna_shading::{Camera, Method, Object, RenderOptions, Scene, render_linear};

const W: u32 = 64;
const H: u32 = 48;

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
    let lit: Vec<usize> = frames
        .iter()
        .map(|f| f.iter().filter(|p| p.x > 0.0).count())
        .collect();
    let covered = frames[2].len();
    println!("side-lit 8x4 sphere, lit pixels flat/gouraud/phong: {lit:?} of {covered}");
    assert!(lit.iter().all(|&n| n > 100), "{lit:?}");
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
    let on = Light::new(
        LightKind::Point {
            position: Vec3::ZERO,
            attenuation: Attenuation::new(1.0, 0.0, 1.0).unwrap(),
        },
        Vec3::ZERO,
        Vec3::ONE,
        Vec3::ONE,
    )
    .unwrap();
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
        Light::new(
            LightKind::Point {
                position: Vec3::new(1.0, 1.0, 2.0),
                attenuation,
            },
            Vec3::ZERO,
            Vec3::splat(color),
            Vec3::splat(color),
        )
        .unwrap()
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
