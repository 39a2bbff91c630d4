//! [`shade()`], [`shade_x4`] and [`shade_x8`]: the reflection model evaluated
//! at one surface point, at four or at eight. This file (`evaluate`) is the only place the equation is
//! written; [`crate::lanes`] holds the lane types it is generic over.

use glam::{Vec3, Vec4};

use crate::lanes::{Lanes, Lanes8, Mask, V3, Vec3x4, unit_and_length};
use crate::light::Light;
use crate::material::Material;

/// Which specular lobe to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Specular {
    /// Phong's reflection vector, as the seed writes it: `max(r·v, 0)^α`
    /// with `r = 2(n·l)n − l`, the reflection of the direction to the light
    /// about the normal.
    #[default]
    Reflect,
    /// Blinn's half vector, as OpenGL's fixed pipeline uses it:
    /// `max(n·h, 0)^α` with `h = normalize(l + v)`. For the same α its lobe is
    /// wider than [`Specular::Reflect`]'s (in the plane of incidence the angle
    /// between n and h is half the angle between r and v).
    Halfway,
}

/// The reflection model's result split into its parts, summed over all
/// lights. [`shade()`] is exactly [`ShadeTerms::total`] of [`shade_terms`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadeTerms {
    /// The material's emission (added once).
    pub emission: Vec3,
    /// `Σ ka·La` (not attenuated).
    pub ambient: Vec3,
    /// `Σ f(d)·spot·kd·Ld·max(n·l, 0)`.
    pub diffuse: Vec3,
    /// `Σ f(d)·spot·ks·Ls·max(r·v, 0)^α` (or `max(n·h, 0)^α`), zero where n·l ≤ 0.
    pub specular: Vec3,
}

impl ShadeTerms {
    /// `emission + ambient + diffuse + specular`: what [`shade()`] returns.
    #[must_use]
    #[inline]
    pub fn total(&self) -> Vec3 {
        self.emission + self.ambient + self.diffuse + self.specular
    }
}

/// Evaluates the reflection model at one surface point and returns unclamped
/// linear RGB:
///
/// `I = emission + Σ_lights [ ka·La + f(d)·spot·( kd·Ld·max(n·l, 0) + ks·Ls·max(r·v, 0)^α ) ]`
///
/// * `position`: the surface point, world space;
/// * `normal`: the shading normal, expected unit length and used as given
///   (not renormalised, so the caller decides; a zero normal gives ambient and
///   emission only);
/// * `eye`: the eye position, world space.
///
/// See the [crate documentation](crate) for the conventions and every
/// degenerate case. Never allocates; never NaN for finite arguments.
#[must_use]
#[inline]
pub fn shade(
    material: &Material,
    lights: &[Light],
    specular: Specular,
    position: Vec3,
    normal: Vec3,
    eye: Vec3,
) -> Vec3 {
    shade_terms(material, lights, specular, position, normal, eye).total()
}

/// [`shade()`], with the emission, ambient, diffuse and specular sums kept
/// apart (e.g. for a separate specular colour added after interpolation, or
/// for inspecting one term). Same arguments and guarantees as [`shade()`].
#[must_use]
#[inline]
pub fn shade_terms(
    material: &Material,
    lights: &[Light],
    specular: Specular,
    position: Vec3,
    normal: Vec3,
    eye: Vec3,
) -> ShadeTerms {
    let terms = evaluate::<f32>(
        material,
        lights,
        specular,
        position.into(),
        normal.into(),
        eye,
    );
    ShadeTerms {
        emission: terms.emission,
        ambient: terms.ambient,
        diffuse: terms.diffuse.into(),
        specular: terms.specular.into(),
    }
}

/// [`shade()`] for four surface points at once: lane `i` of the result equals
/// `shade(material, lights, specular, position.lane(i), normal.lane(i), eye)`
/// bit for bit, for every input (NaN normals included).
///
/// The four lanes are evaluated together in [`glam::Vec4`]s (SSE2 on
/// x86-64); a branch of the scalar model is taken only when no lane needs
/// the other side, so four points that all face away from a light skip it as
/// one point would. The equation is the one [`shade()`] evaluates, not a copy:
/// both are the same generic code. Never allocates; never NaN for finite
/// arguments.
#[must_use]
#[inline]
pub fn shade_x4(
    material: &Material,
    lights: &[Light],
    specular: Specular,
    position: Vec3x4,
    normal: Vec3x4,
    eye: Vec3,
) -> Vec3x4 {
    evaluate::<Vec4>(
        material,
        lights,
        specular,
        position.into(),
        normal.into(),
        eye,
    )
    .total()
    .into()
}

/// [`shade()`] for eight surface points at once, as two [`Vec3x4`]s: lane
/// `j` of half `h` of the result equals
/// `shade(material, lights, specular, position[h].lane(j), normal[h].lane(j), eye)`
/// bit for bit, for every input (NaN normals included).
///
/// The same generic evaluation as [`shade_x4`] on eight lanes (two
/// [`glam::Vec4`]s per value): a branch is skipped only when none of the
/// eight lanes needs it, and the per-light set-up is shared by all eight.
/// The two halves are independent chains of operations, which a processor
/// overlaps better than two calls of [`shade_x4`] one after the other.
/// Never allocates; never NaN for finite arguments.
#[must_use]
#[inline]
pub fn shade_x8(
    material: &Material,
    lights: &[Light],
    specular: Specular,
    position: [Vec3x4; 2],
    normal: [Vec3x4; 2],
    eye: Vec3,
) -> [Vec3x4; 2] {
    evaluate::<Lanes8>(
        material,
        lights,
        specular,
        position.into(),
        normal.into(),
        eye,
    )
    .total()
    .into()
}

/// [`shade_terms`] for four surface points at once: element `i` equals
/// `shade_terms(material, lights, specular, position.lane(i), normal.lane(i), eye)`
/// bit for bit. Same evaluation as [`shade_x4`].
#[must_use]
#[inline]
pub fn shade_terms_x4(
    material: &Material,
    lights: &[Light],
    specular: Specular,
    position: Vec3x4,
    normal: Vec3x4,
    eye: Vec3,
) -> [ShadeTerms; 4] {
    let terms = evaluate::<Vec4>(
        material,
        lights,
        specular,
        position.into(),
        normal.into(),
        eye,
    );
    let diffuse = Vec3x4::from(terms.diffuse);
    let specular = Vec3x4::from(terms.specular);
    [0, 1, 2, 3].map(|i| ShadeTerms {
        emission: terms.emission,
        ambient: terms.ambient,
        diffuse: diffuse.lane(i),
        specular: specular.lane(i),
    })
}

/// [`ShadeTerms`] per lane. Emission and ambient do not depend on the point,
/// so they are one [`Vec3`] for all lanes.
struct LaneTerms<L> {
    emission: Vec3,
    ambient: Vec3,
    diffuse: V3<L>,
    specular: V3<L>,
}

impl<L: Lanes> LaneTerms<L> {
    /// [`ShadeTerms::total`] per lane, summed in the same order.
    #[inline]
    fn total(&self) -> V3<L> {
        V3::splat(self.emission + self.ambient) + self.diffuse + self.specular
    }
}

/// `sum + color · weight` per channel, for a weight that is zero wherever
/// the scalar model would skip the term: `color` is finite and non-negative,
/// so that adds `±0`, and `sum` is never `-0` (it starts at `+0` and only
/// grows), so it is left bit for bit as skipping would leave it.
#[inline]
fn add_weighted<L: Lanes>(sum: V3<L>, color: Vec3, weight: L) -> V3<L> {
    V3 {
        x: sum.x + L::splat(color.x) * weight,
        y: sum.y + L::splat(color.y) * weight,
        z: sum.z + L::splat(color.z) * weight,
    }
}

/// The reflection model, written once for one lane (`f32`) or four
/// ([`Vec4`]). Each `if` of the scalar model is a lane mask here, and the
/// work behind it is skipped when no lane needs it.
#[inline]
fn evaluate<L: Lanes>(
    material: &Material,
    lights: &[Light],
    specular: Specular,
    position: V3<L>,
    normal: V3<L>,
    eye: Vec3,
) -> LaneTerms<L> {
    let zero = L::splat(0.0);
    let mut terms = LaneTerms {
        emission: material.emission(),
        ambient: Vec3::ZERO,
        diffuse: V3::zero(),
        specular: V3::zero(),
    };
    // The eye direction is needed only for the specular term; where the eye
    // sits on the point it is undefined and there is no specular at all.
    let (to_eye, sees_eye) = if material.has_specular() {
        let v = unit_and_length(V3::splat(eye) - position);
        (v.unit, v.defined)
    } else {
        (V3::zero(), L::Mask::splat(false))
    };
    let alpha = material.shininess();

    for light in lights {
        terms.ambient += material.ka() * light.ambient();

        let to_light = light.toward_light_lanes(position);
        // A light sitting on the point lights it head-on along its normal.
        let l = V3::select(to_light.defined, to_light.unit, normal);
        let n_dot_l = normal.dot(l);
        // A NaN (from a non-finite normal) counts as facing away.
        let mut lit = n_dot_l.gt(zero);
        if !lit.any() {
            continue;
        }
        let factor = light.falloff_lanes(&to_light);
        lit = lit & factor.gt(zero);
        if !lit.any() {
            continue;
        }

        // The weights are finite and non-negative, so a colour product that
        // overflowed to +inf is never multiplied by 0 (no NaN).
        let diffuse_weight = L::select(lit, (n_dot_l * factor).min(L::splat(f32::MAX)), zero);
        terms.diffuse = add_weighted(
            terms.diffuse,
            material.kd() * light.diffuse(),
            diffuse_weight,
        );

        if !light.has_specular() {
            continue;
        }
        let shiny = lit & sees_eye;
        if !shiny.any() {
            continue;
        }
        let cosine = match specular {
            Specular::Reflect => (normal.scale(L::splat(2.0) * n_dot_l) - l).dot(to_eye),
            Specular::Halfway => normal.dot((l + to_eye).normalize_or_zero()),
        };
        // Clamped to [0, 1] (NaN to 0), so the power is at most 1 for any
        // α. Outside the lobe the power is skipped: 0^α = 0, but 0^0 = 1;
        // so it is where the cosine is at most the material's lobe cutoff
        // (there `pow` is exactly 0, so skipping it gives the same bits).
        let lobe = if alpha == 0.0 {
            L::splat(1.0)
        } else {
            let inside = cosine.gt(L::splat(material.lobe_cutoff()));
            if inside.any() {
                L::select(inside, cosine.min(L::splat(1.0)).lobe_pow(alpha), zero)
            } else {
                zero
            }
        };
        let specular_weight = L::select(shiny, lobe * factor, zero);
        terms.specular = add_weighted(
            terms.specular,
            material.ks() * light.specular(),
            specular_weight,
        );
    }
    terms
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Attenuation, LightKind, Vec3x4};

    fn material(shininess: f32) -> Material {
        Material::new(
            Vec3::new(0.1, 0.2, 0.3),
            Vec3::new(0.8, 0.4, 0.2),
            Vec3::splat(0.5),
            shininess,
            Vec3::new(0.01, 0.0, 0.0),
        )
        .unwrap()
    }

    fn lamp(position: Vec3, attenuation: Attenuation) -> Light {
        Light::new(
            LightKind::Point {
                position,
                attenuation,
            },
            Vec3::splat(0.2),
            Vec3::ONE,
            Vec3::new(1.0, 0.5, 0.25),
        )
        .unwrap()
    }

    fn assert_close(actual: Vec3, expected: [f64; 3]) {
        for i in 0..3 {
            let error = (f64::from(actual[i]) - expected[i]).abs();
            assert!(
                error <= 1e-6 * expected[i].abs().max(1.0),
                "channel {i}: {actual} vs {expected:?}"
            );
        }
    }

    /// A point light straight above a horizontal surface at d = 2 with the
    /// attenuation (1, 0.09, 0.032): f = 1/1.308. The eye at 45° sees
    /// r·v = cos 45°, so with α = 2 the Phong lobe is exactly 1/2, and Blinn's
    /// n·h = cos 22.5° gives (1 + cos 45°)/2.
    #[test]
    fn known_answer_point_light_above_a_plane() {
        let m = material(2.0);
        let light = lamp(
            Vec3::new(0.0, 2.0, 0.0),
            Attenuation::new(1.0, 0.09, 0.032).unwrap(),
        );
        let eye = Vec3::new(3.0, 3.0, 0.0);
        let f = 1.0 / (1.0 + 0.09 * 2.0 + 0.032 * 4.0);
        let reflect_lobe = 0.5;
        let halfway_lobe = (1.0 + 0.5f64.sqrt()) / 2.0;
        let ka = [0.1, 0.2, 0.3];
        let kd = [0.8, 0.4, 0.2];
        let ls = [1.0, 0.5, 0.25];
        let expected = |lobe: f64| {
            [0, 1, 2].map(|i| {
                let emission = if i == 0 { 0.01 } else { 0.0 };
                emission + ka[i] * 0.2 + f * (kd[i] * 1.0 + 0.5 * ls[i] * lobe)
            })
        };
        let reflect = shade(&m, &[light], Specular::Reflect, Vec3::ZERO, Vec3::Y, eye);
        assert_close(reflect, expected(reflect_lobe));
        let halfway = shade(&m, &[light], Specular::Halfway, Vec3::ZERO, Vec3::Y, eye);
        assert_close(halfway, expected(halfway_lobe));
        // The diffuse-only part: kd·Ld·f at normal incidence.
        let terms = shade_terms(&m, &[light], Specular::Reflect, Vec3::ZERO, Vec3::Y, eye);
        assert_close(terms.diffuse, kd.map(|k| k * f));
        assert_eq!(terms.total(), reflect);
    }

    /// The back-light check: a light behind the surface must leave exactly
    /// emission + ambient.
    fn is_exactly_ambient(result: Vec3, m: &Material, light: &Light) -> bool {
        result == m.emission() + m.ka() * light.ambient()
    }

    #[test]
    fn a_light_behind_the_surface_gives_exactly_ambient() {
        let m = material(8.0);
        let light = lamp(Vec3::new(1.0, -0.5, 0.0), Attenuation::NONE);
        let eye = Vec3::new(-10.0, 1.0, 0.0);
        for mode in [Specular::Reflect, Specular::Halfway] {
            let result = shade(&m, &[light], mode, Vec3::ZERO, Vec3::Y, eye);
            assert!(is_exactly_ambient(result, &m, &light), "{mode:?}: {result}");
        }

        // Negative test: the check catches a model that forgets the n·l ≤ 0
        // rule. Here r·v > 0 for the back light, so a variant computing the
        // specular regardless would add a visible highlight.
        let l = Vec3::new(1.0, -0.5, 0.0).normalize();
        let v = eye.normalize();
        let r = 2.0 * Vec3::Y.dot(l) * Vec3::Y - l;
        assert!(Vec3::Y.dot(l) < 0.0 && r.dot(v) > 0.5);
        let forgot_the_rule = m.emission()
            + m.ka() * light.ambient()
            + m.ks() * light.specular() * r.dot(v).powf(m.shininess());
        assert!(!is_exactly_ambient(forgot_the_rule, &m, &light));
    }

    #[test]
    fn a_light_on_the_surface_lights_it_head_on() {
        let m = material(16.0);
        let attenuation = Attenuation::new(2.0, 1.0, 1.0).unwrap();
        let light = lamp(Vec3::new(1.0, 0.0, 1.0), attenuation);
        let eye = Vec3::new(1.0, 4.0, 1.0);
        let terms = shade_terms(
            &m,
            &[light],
            Specular::Reflect,
            light_position(&light),
            Vec3::Y,
            eye,
        );
        // l = n, f(0) = 1/a = 0.5; r = n = v so the lobe is 1.
        assert_eq!(terms.diffuse, m.kd() * 0.5);
        assert_eq!(terms.specular, m.ks() * light.specular() * 0.5);
        // A zero normal at d = 0 still gives ambient only.
        let zero = shade(
            &m,
            &[light],
            Specular::Reflect,
            light_position(&light),
            Vec3::ZERO,
            eye,
        );
        assert!(is_exactly_ambient(zero, &m, &light));
    }

    #[test]
    fn a_light_just_above_the_surface_is_finite_and_continuous() {
        let m = material(16.0);
        let attenuation = Attenuation::new(2.0, 1.0, 1.0).unwrap();
        let eye = Vec3::new(0.0, 4.0, 0.0);
        let at_zero = {
            let light = lamp(Vec3::ZERO, attenuation);
            shade(&m, &[light], Specular::Reflect, Vec3::ZERO, Vec3::Y, eye)
        };
        for height in [1e-6, 1e-12, 1e-19, 1e-30] {
            let light = lamp(Vec3::new(0.0, height, 0.0), attenuation);
            let result = shade(&m, &[light], Specular::Reflect, Vec3::ZERO, Vec3::Y, eye);
            assert!(result.is_finite());
            assert!(
                (result - at_zero).abs().max_element() < 1e-5,
                "{height}: {result} vs {at_zero}"
            );
        }
    }

    /// A light inside a closed convex surface with outward normals reaches no
    /// front face: every point gets exactly its ambient term.
    #[test]
    fn a_light_inside_a_closed_surface_gives_only_ambient() {
        let m = material(8.0);
        let light = lamp(
            Vec3::new(0.1, -0.2, 0.05),
            Attenuation::new(1.0, 0.09, 0.032).unwrap(),
        );
        let eye = Vec3::new(0.0, 0.0, 3.5);
        for i in 0..500 {
            let y = 1.0 - 2.0 * (i as f32 + 0.5) / 500.0;
            let r = (1.0 - y * y).sqrt();
            let phi = i as f32 * 2.399_963;
            let n = Vec3::new(r * phi.cos(), y, r * phi.sin());
            for mode in [Specular::Reflect, Specular::Halfway] {
                let result = shade(&m, &[light], mode, n, n, eye);
                assert!(is_exactly_ambient(result, &m, &light), "{n}");
            }
        }
    }

    fn light_position(light: &Light) -> Vec3 {
        match *light.kind() {
            LightKind::Point { position, .. } | LightKind::Spot { position, .. } => position,
            LightKind::Directional { .. } => unreachable!("point lights only"),
        }
    }

    #[test]
    fn degenerate_normal_eye_and_exponents() {
        let light = lamp(Vec3::new(0.0, 2.0, 0.0), Attenuation::NONE);
        let m = material(30.0);
        let eye = Vec3::new(0.0, 3.0, 0.0);
        // Zero normal: ambient + emission only.
        let zero = shade(&m, &[light], Specular::Reflect, Vec3::ZERO, Vec3::ZERO, eye);
        assert!(is_exactly_ambient(zero, &m, &light));
        // NaN normal: still ambient + emission, not NaN.
        let nan = shade(&m, &[light], Specular::Halfway, Vec3::ZERO, Vec3::NAN, eye);
        assert!(is_exactly_ambient(nan, &m, &light));
        // Eye on the point: diffuse but no specular.
        let terms = shade_terms(
            &m,
            &[light],
            Specular::Reflect,
            Vec3::ZERO,
            Vec3::Y,
            Vec3::ZERO,
        );
        assert_eq!(terms.specular, Vec3::ZERO);
        assert_eq!(terms.diffuse, m.kd());
        // α = 0: the lobe is 1 wherever n·l > 0, even with r·v < 0.
        let flat = material(0.0);
        let below = Vec3::new(5.0, 0.1, 0.0);
        let lit_from_side = lamp(Vec3::new(-5.0, 0.1, 0.0), Attenuation::NONE);
        let terms = shade_terms(
            &flat,
            &[lit_from_side],
            Specular::Reflect,
            Vec3::ZERO,
            Vec3::Y,
            below,
        );
        assert_eq!(terms.specular, flat.ks() * lit_from_side.specular());
        // α = 1e4 (and the largest finite α) stay finite and in range.
        for alpha in [1e4, f32::MAX] {
            let m = material(alpha);
            let t = shade_terms(&m, &[light], Specular::Reflect, Vec3::ZERO, Vec3::Y, eye);
            assert!(t.specular.is_finite() && t.specular.cmple(m.ks() * light.specular()).all());
        }
    }

    #[test]
    fn directional_lights_are_not_attenuated() {
        let m = material(4.0);
        let sun = Light::new(
            LightKind::Directional {
                direction: Vec3::new(0.0, -1.0, -1.0),
            },
            Vec3::ZERO,
            Vec3::ONE,
            Vec3::ZERO,
        )
        .unwrap();
        for position in [Vec3::ZERO, Vec3::new(1e6, 0.0, -1e6)] {
            let terms = shade_terms(
                &m,
                &[sun],
                Specular::Reflect,
                position,
                Vec3::Y,
                position + Vec3::Y,
            );
            assert!((terms.diffuse - m.kd() * 0.5f32.sqrt()).abs().max_element() < 1e-6);
            assert_eq!(terms.specular, Vec3::ZERO, "Ls = 0: no specular");
        }
    }

    #[test]
    fn a_point_outside_the_spot_cone_gets_ambient_only() {
        let m = material(4.0);
        let spot = Light::new(
            LightKind::Spot {
                position: Vec3::new(0.0, 2.0, 0.0),
                direction: Vec3::NEG_Y,
                attenuation: Attenuation::NONE,
                inner_angle: 0.2,
                outer_angle: 0.4,
            },
            Vec3::splat(0.3),
            Vec3::ONE,
            Vec3::ONE,
        )
        .unwrap();
        let eye = Vec3::new(0.0, 5.0, 0.0);
        let outside = Vec3::new(2.0, 0.0, 0.0); // 45° off the axis
        let result = shade(&m, &[spot], Specular::Reflect, outside, Vec3::Y, eye);
        assert!(is_exactly_ambient(result, &m, &spot));
        let inside = shade_terms(&m, &[spot], Specular::Reflect, Vec3::ZERO, Vec3::Y, eye);
        assert_eq!(inside.diffuse, m.kd());
    }

    #[test]
    fn the_mirror_direction_is_the_peak_of_both_lobes() {
        let m = material(50.0);
        let light = lamp(Vec3::new(-2.0, 2.0, 0.0), Attenuation::NONE);
        let mirror_eye = Vec3::new(3.0, 3.0, 0.0);
        let peak = m.ks() * light.specular();
        for mode in [Specular::Reflect, Specular::Halfway] {
            let t = shade_terms(&m, &[light], mode, Vec3::ZERO, Vec3::Y, mirror_eye);
            assert!((t.specular - peak).abs().max_element() < 1e-5, "{mode:?}");
            let off = shade_terms(
                &m,
                &[light],
                mode,
                Vec3::ZERO,
                Vec3::Y,
                Vec3::new(3.0, 2.5, 0.5),
            );
            assert!(off.specular.x < t.specular.x, "{mode:?}");
        }
    }

    #[test]
    fn emission_is_added_once_and_no_lights_give_emission() {
        let m = material(1.0);
        assert_eq!(
            shade(&m, &[], Specular::Reflect, Vec3::ZERO, Vec3::Y, Vec3::Y),
            m.emission()
        );
        let light = lamp(Vec3::new(0.0, -1.0, 0.0), Attenuation::NONE);
        let two = shade(
            &m,
            &[light, light],
            Specular::Reflect,
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Y,
        );
        assert_eq!(two, m.emission() + m.ka() * light.ambient() * 2.0);
    }

    /// Four different points in one call give what four calls give, bit for
    /// bit; and that comparison is sharp enough to see a 1e-5 change of one
    /// input in one lane only (the negative control for the property test
    /// that checks this over random scenes).
    #[test]
    fn shade_x4_matches_four_calls_and_the_check_is_sharp() {
        let m = material(40.0);
        let lights = [
            lamp(
                Vec3::new(0.5, 2.0, 0.3),
                Attenuation::new(1.0, 0.09, 0.032).unwrap(),
            ),
            lamp(Vec3::new(-3.0, 1.0, 0.0), Attenuation::NONE),
        ];
        let eye = Vec3::new(0.2, 3.0, 1.0);
        let points = [
            Vec3::ZERO,
            Vec3::new(0.1, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 0.1),
            Vec3::X,
        ];
        let normals = [Vec3::Y, Vec3::new(0.6, 0.8, 0.0), Vec3::NEG_Y, Vec3::ZERO];
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        for mode in [Specular::Reflect, Specular::Halfway] {
            let lanes = |normals: [Vec3; 4]| {
                shade_x4(
                    &m,
                    &lights,
                    mode,
                    Vec3x4::from_array(points),
                    Vec3x4::from_array(normals),
                    eye,
                )
            };
            let four = lanes(normals);
            for i in 0..4 {
                let one = shade(&m, &lights, mode, points[i], normals[i], eye);
                assert_eq!(bits(four.lane(i)), bits(one), "{mode:?} lane {i}");
            }
            // Lane 1's normal 1e-5 off in x changes its colour bits.
            let mut nudged = normals;
            nudged[1].x += 1e-5;
            let moved = lanes(nudged);
            assert_ne!(bits(moved.lane(1)), bits(four.lane(1)), "{mode:?}");
            assert_eq!(
                bits(moved.lane(0)),
                bits(four.lane(0)),
                "lanes are independent"
            );
        }
    }
    /// Eight points in one [`shade_x8`] give what eight [`shade()`] calls
    /// give, bit for bit, for points that take different branches (facing
    /// away, zero normal, outside and inside the lobe); and the comparison
    /// sees a broken variant that hands the halves back swapped, and a 1e-5
    /// change of one lane's normal (in that lane only).
    #[test]
    fn shade_x8_matches_eight_calls_and_the_check_is_sharp() {
        let m = material(40.0);
        let lights = [
            lamp(
                Vec3::new(0.5, 2.0, 0.3),
                Attenuation::new(1.0, 0.09, 0.032).unwrap(),
            ),
            lamp(Vec3::new(-3.0, 1.0, 0.0), Attenuation::NONE),
        ];
        let eye = Vec3::new(0.2, 3.0, 1.0);
        let points = [
            Vec3::ZERO,
            Vec3::new(0.1, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 0.1),
            Vec3::X,
            Vec3::new(0.3, 0.1, -0.2),
            Vec3::new(-0.5, 0.0, 0.4),
            Vec3::new(0.2, 0.2, 0.2),
            Vec3::new(-1.0, 0.5, 0.0),
        ];
        let normals = [
            Vec3::Y,
            Vec3::new(0.6, 0.8, 0.0),
            Vec3::NEG_Y,
            Vec3::ZERO,
            Vec3::new(0.0, 0.8, 0.6),
            Vec3::new(-0.6, 0.0, 0.8),
            Vec3::new(0.0, 0.6, -0.8),
            Vec3::X,
        ];
        let halves = |v: [Vec3; 8]| {
            [
                Vec3x4::from_array([v[0], v[1], v[2], v[3]]),
                Vec3x4::from_array([v[4], v[5], v[6], v[7]]),
            ]
        };
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        for mode in [Specular::Reflect, Specular::Halfway] {
            let lanes = |normals: [Vec3; 8]| {
                shade_x8(&m, &lights, mode, halves(points), halves(normals), eye)
            };
            let eight = lanes(normals);
            let expected: Vec<_> = (0..8)
                .map(|i| bits(shade(&m, &lights, mode, points[i], normals[i], eye)))
                .collect();
            let got =
                |v: [Vec3x4; 2]| -> Vec<_> { (0..8).map(|i| bits(v[i / 4].lane(i % 4))).collect() };
            assert_eq!(got(eight), expected, "{mode:?}");
            // The broken variant: halves swapped.
            assert_ne!(got([eight[1], eight[0]]), expected, "{mode:?}");
            // Lane 4's normal 1e-5 off in z changes its bits only.
            let mut nudged = normals;
            nudged[4].z += 1e-5;
            let moved = got(lanes(nudged));
            assert_ne!(moved[4], expected[4], "{mode:?}");
            for i in (0..8).filter(|&i| i != 4) {
                assert_eq!(moved[i], expected[i], "{mode:?}: lanes are independent");
            }
        }
    }
}
