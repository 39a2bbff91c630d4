//! Property tests of the reflection model, with fixed seeds.

use glam::{Quat, Vec3};
use lucerna_reflection::{
    Attenuation, Light, LightKind, Material, Specular, Vec3x4, shade, shade_terms, shade_terms_x4,
    shade_x4, shade_x8,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0x006c_7563_6572_6e61),
        failure_persistence: None,
        ..Config::default()
    }
}

fn color(max: f32) -> impl Strategy<Value = Vec3> {
    (0.0..=max, 0.0..=max, 0.0..=max).prop_map(|(r, g, b)| Vec3::new(r, g, b))
}

fn point(extent: f32) -> impl Strategy<Value = Vec3> {
    (-extent..extent, -extent..extent, -extent..extent).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn unit() -> impl Strategy<Value = Vec3> {
    point(1.0)
        .prop_filter("needs a direction", |v| v.length() > 0.1)
        .prop_map(Vec3::normalize)
}

fn attenuation() -> impl Strategy<Value = Attenuation> {
    (1e-3f32..4.0, 0.0f32..2.0, 0.0f32..2.0)
        .prop_map(|(a, b, c)| Attenuation::new(a, b, c).expect("valid coefficients"))
}

/// Half without a range, half cut off somewhere between 0.5 and 12 (the
/// lights sit within ~10 of the points, so some points lie beyond it).
fn light_attenuation() -> impl Strategy<Value = Attenuation> {
    (attenuation(), prop::option::of(0.5f32..12.0)).prop_map(|(a, range)| match range {
        Some(range) => a.with_range(range).expect("valid range"),
        None => a,
    })
}

fn material() -> impl Strategy<Value = Material> {
    (
        color(1.0),
        color(1.0),
        color(1.0),
        prop_oneof![Just(0.0f32), Just(1e4f32), 0.0f32..1e4],
        color(0.2),
    )
        .prop_map(|(ka, kd, ks, alpha, emission)| {
            Material::new(ka, kd, ks, alpha, emission).expect("valid material")
        })
}

fn kind() -> impl Strategy<Value = LightKind> {
    prop_oneof![
        (point(5.0), light_attenuation()).prop_map(|(position, attenuation)| LightKind::Point {
            position,
            attenuation
        }),
        unit().prop_map(|direction| LightKind::Directional { direction }),
        (
            point(5.0),
            unit(),
            light_attenuation(),
            0.0f32..=1.0,
            0.01f32..=core::f32::consts::FRAC_PI_2
        )
            .prop_map(
                |(position, direction, attenuation, inner_share, outer_angle)| LightKind::Spot {
                    position,
                    direction,
                    attenuation,
                    inner_angle: inner_share * outer_angle,
                    outer_angle,
                }
            ),
    ]
}

fn light() -> impl Strategy<Value = Light> {
    (kind(), color(1.0), color(2.0), color(2.0))
        .prop_map(|(kind, la, ld, ls)| Light::new(kind, la, ld, ls).expect("valid light"))
}

fn mode() -> impl Strategy<Value = Specular> {
    prop_oneof![Just(Specular::Reflect), Just(Specular::Halfway)]
}

/// Moves a light to the surface point (d = 0) or onto its tangent plane
/// (grazing incidence), so the edge cases are drawn often.
fn placed(light: Light, position: Vec3, normal: Vec3, placement: u8) -> Light {
    let tangent = normal.any_orthonormal_vector();
    let moved = |kind: LightKind, to: Vec3| match kind {
        LightKind::Point { attenuation, .. } => LightKind::Point {
            position: to,
            attenuation,
        },
        LightKind::Spot {
            direction,
            attenuation,
            inner_angle,
            outer_angle,
            ..
        } => LightKind::Spot {
            position: to,
            direction,
            attenuation,
            inner_angle,
            outer_angle,
        },
        LightKind::Directional { .. } => LightKind::Directional {
            direction: -tangent,
        },
    };
    let kind = match placement {
        0 => moved(*light.kind(), position),
        1 => moved(*light.kind(), position + tangent * 2.0),
        _ => return light,
    };
    Light::new(kind, light.ambient(), light.diffuse(), light.specular()).expect("still valid")
}

fn scaled(light: &Light, k: f32) -> Light {
    Light::new(
        *light.kind(),
        light.ambient() * k,
        light.diffuse() * k,
        light.specular() * k,
    )
    .expect("scaled colours stay valid")
}

fn rotated(light: &Light, rotation: Quat) -> Light {
    let kind = match *light.kind() {
        LightKind::Point {
            position,
            attenuation,
        } => LightKind::Point {
            position: rotation * position,
            attenuation,
        },
        LightKind::Directional { direction } => LightKind::Directional {
            direction: rotation * direction,
        },
        LightKind::Spot {
            position,
            direction,
            attenuation,
            inner_angle,
            outer_angle,
        } => LightKind::Spot {
            position: rotation * position,
            direction: rotation * direction,
            attenuation,
            inner_angle,
            outer_angle,
        },
    };
    Light::new(kind, light.ambient(), light.diffuse(), light.specular())
        .expect("rotation keeps it valid")
}

fn close(a: Vec3, b: Vec3, relative: f32) -> bool {
    (a - b)
        .abs()
        .cmple((a.abs().max(b.abs()) * relative).max(Vec3::splat(1e-5)))
        .all()
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn attenuation_is_one_at_none_and_never_increases(
        a in attenuation(),
        d0 in 0.0f32..1e3,
        step in 0.0f32..1e3,
    ) {
        prop_assert_eq!(Attenuation::NONE.factor(d0), 1.0);
        prop_assert_eq!(Attenuation::new(1.0, 0.0, 0.0).unwrap().factor(d0 + step), 1.0);
        prop_assert!(a.factor(d0) >= a.factor(d0 + step));
        prop_assert!(a.factor(d0) > 0.0 && a.factor(d0) <= 1.0 / a.constant());
        prop_assert_eq!(a.factor(0.0), 1.0 / a.constant());
    }

    #[test]
    fn a_range_only_ever_lowers_the_factor(
        a in attenuation(),
        range in 1e-3f32..1e3,
        d0 in 0.0f32..2e3,
        step in 0.0f32..1e3,
    ) {
        let ranged = a.with_range(range).unwrap();
        prop_assert_eq!(ranged.factor(0.0), a.factor(0.0));
        prop_assert!(ranged.factor(d0) >= ranged.factor(d0 + step));
        prop_assert!(ranged.factor(d0) <= a.factor(d0));
        if d0 >= range {
            prop_assert_eq!(ranged.factor(d0), 0.0);
        } else if d0 < range * 0.99 {
            prop_assert!(ranged.factor(d0) > 0.0);
        }
    }

    #[test]
    fn output_is_finite_and_non_negative(
        m in material(),
        lights in prop::collection::vec(light(), 0..4),
        mode in mode(),
        position in point(3.0),
        normal in unit(),
        eye in point(6.0),
        placement in 0u8..4,
        eye_on_point in prop::bool::weighted(0.1),
    ) {
        let lights: Vec<Light> = lights.into_iter().map(|l| placed(l, position, normal, placement)).collect();
        let eye = if eye_on_point { position } else { eye };
        for n in [normal, Vec3::ZERO] {
            let terms = shade_terms(&m, &lights, mode, position, n, eye);
            for part in [terms.emission, terms.ambient, terms.diffuse, terms.specular] {
                prop_assert!(part.is_finite() && part.cmpge(Vec3::ZERO).all(), "{:?}", terms);
            }
            prop_assert_eq!(terms.total(), shade(&m, &lights, mode, position, n, eye));
        }
    }

    #[test]
    fn each_light_contributes_linearly_in_its_colours(
        m in material(),
        light in light(),
        other in light(),
        mode in mode(),
        position in point(3.0),
        normal in unit(),
        eye in point(6.0),
        k in 0.0f32..8.0,
    ) {
        let contribution = |lights: &[Light]| shade(&m, lights, mode, position, normal, eye) - m.emission();
        let one = contribution(&[light]);
        prop_assert!(close(contribution(&[scaled(&light, k)]), one * k, 1e-5));
        prop_assert!(close(contribution(&[light, other]), one + contribution(&[other]), 1e-5));
    }

    #[test]
    fn rotating_the_whole_scene_changes_nothing(
        ka in color(1.0), kd in color(1.0), ks in color(1.0), alpha in 0.0f32..200.0,
        lights in prop::collection::vec(light(), 1..3),
        mode in mode(),
        position in point(3.0),
        normal in unit(),
        eye in point(6.0),
        axis in unit(),
        angle in -core::f32::consts::PI..core::f32::consts::PI,
    ) {
        let m = Material::new(ka, kd, ks, alpha, Vec3::ZERO).unwrap();
        let rotation = Quat::from_axis_angle(axis, angle);
        let turned: Vec<Light> = lights.iter().map(|l| rotated(l, rotation)).collect();
        let before = shade(&m, &lights, mode, position, normal, eye);
        let after = shade(&m, &turned, mode, rotation * position, rotation * normal, rotation * eye);
        // f32 rounding of the rotated inputs, amplified near the spot edge and by α.
        prop_assert!(close(before, after, 2e-3), "{} vs {}", before, after);
    }

    /// With α = 1 the specular term is the cosine itself. In the plane of n
    /// and l the half-vector angle is exactly half the mirror angle,
    /// cos 2θ_h = r·v; out of that plane it is larger (the Gram determinant of
    /// n, l, v is ≥ 0), so 2(n·h)² − 1 ≤ r·v always.
    #[test]
    fn halfway_angle_is_half_the_mirror_angle_in_plane(
        l in unit(),
        v in unit(),
        in_plane in prop::bool::ANY,
    ) {
        let n = Vec3::Y;
        let l = if l.y < 0.0 { -l } else { l };
        prop_assume!(n.dot(l) > 0.05);
        let v = if in_plane {
            // Project v into the plane spanned by n and l.
            let across = n.cross(l).normalize();
            (v - across * v.dot(across)).normalize()
        } else {
            v
        };
        prop_assume!(v.is_finite() && (l + v).length() > 0.05);
        let m = Material::new(Vec3::ZERO, Vec3::ZERO, Vec3::ONE, 1.0, Vec3::ZERO).unwrap();
        let sun = Light::new(LightKind::Directional { direction: -l }, Vec3::ZERO, Vec3::ZERO, Vec3::ONE).unwrap();
        let lobe = |mode| shade_terms(&m, &[sun], mode, Vec3::ZERO, n, v).specular.x;
        let (reflect, halfway) = (lobe(Specular::Reflect), lobe(Specular::Halfway));
        let double_angle = 2.0 * halfway * halfway - 1.0;
        prop_assert!(double_angle <= reflect + 1e-5, "{} > {}", double_angle, reflect);
        if in_plane && reflect > 0.0 && halfway > 0.0 {
            prop_assert!((double_angle - reflect).abs() < 1e-4, "{} vs {}", double_angle, reflect);
        }
    }

    /// The 4-lane model is the scalar one, bit for bit, lane by lane: four
    /// different points and normals (zero, NaN and facing-away normals, a light
    /// on one of the points, the eye on one of them) against 1–8 mixed lights.
    #[test]
    fn shade_x4_equals_shade_bit_for_bit_in_every_lane(
        ka in color(1.0), kd in color(1.0), ks in color(1.0), emission in color(0.2),
        alpha in prop::sample::select(vec![0.0f32, 1.0, 7.5, 64.0, 1e4]),
        no_specular in prop::bool::weighted(0.15),
        lights in prop::collection::vec(light(), 1..=8),
        mode in mode(),
        points in prop::array::uniform4(point(3.0)),
        normals in prop::array::uniform4((unit(), 0u8..8)),
        eye in point(6.0),
        placements in prop::collection::vec(0u8..12, 8),
        eye_on in 0usize..6,
    ) {
        let ks = if no_specular { Vec3::ZERO } else { ks };
        let m = Material::new(ka, kd, ks, alpha, emission).unwrap();
        let normals = [0, 1, 2, 3].map(|i| match normals[i] {
            (_, 0) => Vec3::ZERO,
            (_, 1) => Vec3::NAN,
            (n, 2) => -n,
            (n, _) => n,
        });
        // Lights moved onto a point (d = 0) or onto its tangent plane.
        let lights: Vec<Light> = lights
            .into_iter()
            .zip(&placements)
            .map(|(l, &p)| {
                let i = usize::from(p % 4);
                placed(l, points[i], normals[i].normalize_or(Vec3::Y), p / 4)
            })
            .collect();
        let eye = if eye_on < 4 { points[eye_on] } else { eye };
        let position = Vec3x4::from_array(points);
        let normal = Vec3x4::from_array(normals);
        let four = shade_x4(&m, &lights, mode, position, normal, eye).to_array();
        let four_terms = shade_terms_x4(&m, &lights, mode, position, normal, eye);
        for i in 0..4 {
            let one = shade(&m, &lights, mode, points[i], normals[i], eye);
            let bits = |v: Vec3| v.to_array().map(f32::to_bits);
            prop_assert_eq!(bits(four[i]), bits(one), "lane {}: {} vs {}", i, four[i], one);
            prop_assert!(one.is_finite());
            let terms = shade_terms(&m, &lights, mode, points[i], normals[i], eye);
            for (a, b) in [
                (four_terms[i].emission, terms.emission),
                (four_terms[i].ambient, terms.ambient),
                (four_terms[i].diffuse, terms.diffuse),
                (four_terms[i].specular, terms.specular),
            ] {
                prop_assert_eq!(bits(a), bits(b), "lane {}: {:?} vs {:?}", i, four_terms[i], terms);
            }
        }
    }
    /// The 8-lane model is the scalar one, bit for bit, lane by lane: eight
    /// different points and normals (zero, NaN and facing-away normals, a
    /// light on one of the points, the eye on one of them) against 1–8 mixed
    /// lights, so that lanes of the two halves take different branches.
    #[test]
    fn shade_x8_equals_shade_bit_for_bit_in_every_lane(
        ka in color(1.0), kd in color(1.0), ks in color(1.0), emission in color(0.2),
        alpha in prop::sample::select(vec![0.0f32, 1.0, 7.5, 64.0, 1e4]),
        no_specular in prop::bool::weighted(0.15),
        lights in prop::collection::vec(light(), 1..=8),
        mode in mode(),
        points in prop::array::uniform8(point(3.0)),
        normals in prop::array::uniform8((unit(), 0u8..8)),
        eye in point(6.0),
        placements in prop::collection::vec(0u8..24, 8),
        eye_on in 0usize..10,
    ) {
        let ks = if no_specular { Vec3::ZERO } else { ks };
        let m = Material::new(ka, kd, ks, alpha, emission).unwrap();
        let normals: [Vec3; 8] = std::array::from_fn(|i| match normals[i] {
            (_, 0) => Vec3::ZERO,
            (_, 1) => Vec3::NAN,
            (n, 2) => -n,
            (n, _) => n,
        });
        let lights: Vec<Light> = lights
            .into_iter()
            .zip(&placements)
            .map(|(l, &p)| {
                let i = usize::from(p % 8);
                placed(l, points[i], normals[i].normalize_or(Vec3::Y), p / 8)
            })
            .collect();
        let eye = if eye_on < 8 { points[eye_on] } else { eye };
        let halves = |v: [Vec3; 8]| [
            Vec3x4::from_array([v[0], v[1], v[2], v[3]]),
            Vec3x4::from_array([v[4], v[5], v[6], v[7]]),
        ];
        let eight = shade_x8(&m, &lights, mode, halves(points), halves(normals), eye);
        for i in 0..8 {
            let one = shade(&m, &lights, mode, points[i], normals[i], eye);
            let lane = eight[i / 4].lane(i % 4);
            let bits = |v: Vec3| v.to_array().map(f32::to_bits);
            prop_assert_eq!(bits(lane), bits(one), "lane {}: {} vs {}", i, lane, one);
        }
    }
}

#[test]
fn vec3x4_lanes_round_trip() {
    let v = [
        Vec3::X,
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::NEG_Z,
        Vec3::splat(-0.5),
    ];
    let four = Vec3x4::from_array(v);
    assert_eq!(four.to_array(), v);
    assert_eq!(four.lane(1), Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(four.x.to_array(), [1.0, 1.0, 0.0, -0.5]);
    assert_eq!(Vec3x4::splat(Vec3::Y).to_array(), [Vec3::Y; 4]);
    assert_eq!(Vec3x4::default().to_array(), [Vec3::ZERO; 4]);
}

#[test]
#[should_panic(expected = "index out of bounds")]
fn vec3x4_lane_panics_past_the_fourth() {
    let _ = Vec3x4::splat(Vec3::ONE).lane(4);
}
