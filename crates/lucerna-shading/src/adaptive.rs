//! [`Method::Adaptive`]: per triangle the cheapest of flat, Gouraud and
//! Phong that stays within [`RenderOptions::tolerance_codes`] of Phong.
//!
//! One frame, in two steps:
//! 1. [`ReachingLights`]: a point or spot light whose diffuse and specular
//!    contribution cannot reach [`SKIP_SHARE`] of the tolerance anywhere in
//!    the scene's bounds is dropped (its ambient term is kept); everything
//!    below shades with the lights that remain.
//! 2. One deferred pass: the first visible pixel of a triangle decides it
//!    ([`ShadeContext::decide`], cached per triangle in a `OnceLock`; its
//!    vertices are lit once each, by the first decision that needs them), so
//!    back-facing, off-screen and hidden triangles cost nothing; every pixel
//!    then takes its triangle's flat colour, interpolated vertex colours or
//!    per-pixel lighting. A decision is a pure function of the triangle, so
//!    the frame is bit-identical for any thread count.
//!
//! [`Method::Adaptive`]: crate::Method::Adaptive
//! [`RenderOptions::tolerance_codes`]: crate::RenderOptions::tolerance_codes

use std::sync::{LazyLock, OnceLock};
use std::time::Instant;

use glam::Vec3;
use lucerna_raster::{Buffer2d, Rasterizer, Resolve, Visible};
use lucerna_reflection::{Light, LightKind, Material, Specular, Vec3x4, shade_x4};
use rayon::prelude::*;

use crate::render::{PixelSink, ShadeContext, ms_since};
use crate::{Encoding, StageTimings};

/// The share of [`RenderOptions::tolerance_codes`] the seven samples of a
/// triangle may use: the rest covers the error between the samples and the
/// rounding to whole codes (a continuous error below 1 code can round to
/// 1, never to 2). Set by measurement (`adaptive_budget_sweep` in the
/// tests, 39 scenes, tolerances 1 and 2 codes): the worst pixel first
/// exceeds the tolerance at 0.7 (tolerance 2, with a lobe fraction of 1) and
/// at 0.8 (tolerance 1); 0.6 keeps one step of margin and gives Phong 10 %
/// fewer triangles than the earlier hand-set 0.5.
///
/// [`RenderOptions::tolerance_codes`]: crate::RenderOptions::tolerance_codes
pub(crate) const SAMPLED_SHARE: f32 = 0.6;

/// The largest normal spread, as a share of the specular lobe's half width
/// in normal angle, that the seven samples still resolve. Set by the same
/// sweep: it matters little (Phong triangles fall 3 % from 0.25 to 2);
/// 0.5 keeps one step of margin in both parameters at once (share 0.7 with
/// fraction 0.75 still holds, share 0.7 with fraction 1 fails at tolerance 2).
pub(crate) const LOBE_FRACTION: f32 = 0.5;

/// The two hand-free parameters of the decision: [`SAMPLED_SHARE`] and
/// [`LOBE_FRACTION`], as one value so that the tests can sweep them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Tuning {
    /// Share of the tolerance the samples may use.
    pub(crate) sampled_share: f32,
    /// Resolved normal spread, as a share of the lobe's half width.
    pub(crate) lobe_fraction: f32,
}

impl Tuning {
    /// The constants.
    pub(crate) const DEFAULT: Tuning = Tuning {
        sampled_share: SAMPLED_SHARE,
        lobe_fraction: LOBE_FRACTION,
    };
}

/// The tuning the test build's `adaptive_budget_sweep` sets (only that
/// ignored test changes it; every other test sees [`Tuning::DEFAULT`]).
#[cfg(test)]
pub(crate) static TUNING: std::sync::Mutex<Tuning> = std::sync::Mutex::new(Tuning::DEFAULT);

/// The tuning in force: the constants outside the tests.
fn tuning() -> Tuning {
    #[cfg(test)]
    {
        *TUNING
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
    #[cfg(not(test))]
    {
        Tuning::DEFAULT
    }
}

/// The share of the tolerance that dropped lights may take (out of the
/// samples' [`SAMPLED_SHARE`], so the bound holds with and without them).
pub(crate) const SKIP_SHARE: f32 = 0.125;

/// Triangles per parallel work item when the decision cells are made.
const TRIANGLE_CHUNK: usize = 4096;

/// Buckets of the code-slope table over linear levels [0, 1].
const SLOPE_STEPS: usize = 1024;

/// Codes per unit of linear light of the 8-bit sRGB curve at the start of
/// each of [`SLOPE_STEPS`] buckets: the curve's slope only falls with the
/// level, so a bucket's entry bounds the slope anywhere inside it.
static SRGB_SLOPE: LazyLock<Vec<f32>> = LazyLock::new(|| {
    (0..SLOPE_STEPS)
        .map(|i| {
            let level = i as f64 / SLOPE_STEPS as f64;
            // The linear segment is steeper (12.92) than the power segment
            // at its start (12.70): the curve is not C¹ there.
            let slope = if level < 0.003_130_8 {
                12.92
            } else {
                1.055 / 2.4 * level.powf(1.0 / 2.4 - 1.0)
            };
            (255.0 * slope) as f32
        })
        .collect()
});

/// Codes per unit of linear light of `encoding` at every level at or above
/// `level` (an upper bound; `level` clamped to [0, 1]).
#[inline]
fn code_slope(encoding: Encoding, level: f32) -> f32 {
    match encoding {
        Encoding::Linear => 255.0,
        Encoding::Srgb => {
            // `as` saturates: NaN and negatives to 0, > 1 to the last bucket.
            let bucket = ((level * SLOPE_STEPS as f32) as usize).min(SLOPE_STEPS - 1);
            SRGB_SLOPE[bucket]
        }
    }
}

/// [`code_slope`] per channel.
#[inline]
fn code_slope3(encoding: Encoding, level: Vec3) -> Vec3 {
    Vec3::new(
        code_slope(encoding, level.x),
        code_slope(encoding, level.y),
        code_slope(encoding, level.z),
    )
}

/// The lights [`Method::Adaptive`] shades with: the scene's lights less those
/// whose diffuse and specular contribution, bounded over the scene
/// (attenuation at the nearest possible distance, the spot cone against the
/// bounds' sphere, `kd·Ld + ks·Ls` of the brightest material), stays below
/// [`SKIP_SHARE`] of the tolerance together, at the steepest slope of the
/// encoding the scene can reach (its darkest possible level: emission plus
/// ambient). The dropped lights' ambient terms stay, summed into one
/// ambient-only light.
///
/// [`Method::Adaptive`]: crate::Method::Adaptive
#[derive(Clone, Debug)]
pub(crate) struct ReachingLights {
    /// The lights to shade with.
    pub(crate) lights: Vec<Light>,
    /// How many of the scene's lights were dropped (the tests read it).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) skipped: usize,
    /// Upper bound, per channel in linear light, of what the dropped lights
    /// would have added anywhere in the scene.
    pub(crate) skipped_linear: f32,
}

impl ReachingLights {
    /// Splits `lights` for `materials` inside `bounds` (min, max; `None`:
    /// no geometry, nothing dropped) at `tolerance_codes` of `encoding`.
    pub(crate) fn new(
        lights: &[Light],
        materials: &[Material],
        bounds: Option<(Vec3, Vec3)>,
        encoding: Encoding,
        tolerance_codes: f32,
    ) -> ReachingLights {
        let keep_all = ReachingLights {
            lights: lights.to_vec(),
            skipped: 0,
            skipped_linear: 0.0,
        };
        let Some((min, max)) = bounds else {
            return keep_all;
        };
        // The darkest level any lit point can have: emission plus ambient.
        let ambient: Vec3 = lights.iter().map(Light::ambient).sum();
        let darkest = materials
            .iter()
            .map(|m| (m.emission() + m.ka() * ambient).min_element())
            .fold(f32::INFINITY, f32::min);
        let budget = SKIP_SHARE * tolerance_codes / code_slope(encoding, darkest);
        let mut kept = Vec::with_capacity(lights.len());
        let mut skipped = 0;
        let mut skipped_linear = 0.0f32;
        let mut skipped_ambient = Vec3::ZERO;
        for light in lights {
            let reach = light_reach(light, materials, min, max);
            if skipped_linear + reach <= budget {
                skipped += 1;
                skipped_linear += reach;
                skipped_ambient += light.ambient();
            } else {
                kept.push(*light);
            }
        }
        if skipped == 0 {
            return keep_all;
        }
        if skipped_ambient != Vec3::ZERO {
            let ambient_only = Light::new(
                LightKind::Directional {
                    direction: Vec3::NEG_Z,
                },
                skipped_ambient,
                Vec3::ZERO,
                Vec3::ZERO,
            );
            match ambient_only {
                Ok(light) => kept.push(light),
                Err(_) => return keep_all,
            }
            // Summing the ambient terms in another order moves the last bits.
            skipped_linear += 1e-6;
        }
        ReachingLights {
            lights: kept,
            skipped,
            skipped_linear,
        }
    }
}

/// The most a light's diffuse plus specular term can add to one channel of
/// any point in the box `min`..`max`, for the brightest of `materials`.
fn light_reach(light: &Light, materials: &[Material], min: Vec3, max: Vec3) -> f32 {
    let brightest = materials
        .iter()
        .map(|m| (m.kd() * light.diffuse() + m.ks() * light.specular()).max_element())
        .fold(0.0f32, f32::max);
    let factor = match *light.kind() {
        LightKind::Directional { .. } => 1.0,
        LightKind::Point {
            position,
            attenuation,
        } => attenuation.factor(position.distance(position.clamp(min, max))),
        LightKind::Spot {
            position,
            direction,
            attenuation,
            outer_angle,
            ..
        } => {
            // The cone misses the box when it misses the box's sphere.
            let (centre, radius) = ((min + max) * 0.5, (max - min).length() * 0.5);
            let to_centre = centre - position;
            let distance = to_centre.length();
            let misses = distance > radius && {
                let axis_angle = (to_centre.dot(direction) / distance)
                    .clamp(-1.0, 1.0)
                    .acos();
                axis_angle - (radius / distance).asin() > outer_angle
            };
            if misses {
                0.0
            } else {
                attenuation.factor(position.distance(position.clamp(min, max)))
            }
        }
    };
    (brightest * factor).min(f32::MAX)
}

/// A material's specular lobe, as the decisions need it.
#[derive(Clone, Copy, Debug)]
struct Lobe {
    /// Whether the material has any specular (`ks` not zero).
    has_specular: bool,
    /// The exponent α (at least 1e-3).
    alpha: f32,
    /// The cosine of [`LOBE_FRACTION`] of the lobe's half width in normal
    /// angle: a triangle whose normals all lie closer than that to their
    /// mean resolves the highlight.
    cos_resolved: f32,
    /// How fast the specular cosine's angle grows with the normal's angle
    /// to the half vector (2 for `r·v`, 1 for `n·h`).
    rate: f32,
}

impl Lobe {
    fn new(material: &Material, specular: Specular, lobe_fraction: f32) -> Lobe {
        let alpha = material.shininess().max(1e-3);
        // Half width of the lobe at half height, in the lobe's own angle.
        let lobe = 0.5f32.powf(1.0 / alpha).clamp(-1.0, 1.0).acos();
        // The specular peaks where n = h for both r·v and n·h; r·v falls
        // twice as fast with the normal's angle to h.
        let (normal_lobe, rate) = match specular {
            Specular::Reflect => (0.5 * lobe, 2.0),
            Specular::Halfway => (lobe, 1.0),
        };
        Lobe {
            has_specular: material.has_specular(),
            alpha,
            cos_resolved: (lobe_fraction * normal_lobe).cos(),
            rate,
        }
    }
}

/// What every decision of one frame shares.
struct FrameBudget<'v> {
    /// The lit vertices (front side, reaching lights), each lit by the
    /// first decision that needs it.
    vertex_colors: &'v [OnceLock<Vec3>],
    /// Per material of the geometry.
    lobes: Vec<Lobe>,
    /// [`SAMPLED_SHARE`] of the tolerance, in codes.
    sampled_codes: f32,
    /// [`ReachingLights::skipped_linear`].
    skipped_linear: f32,
}

impl ShadeContext<'_, '_> {
    /// The adaptive draw call (see the module documentation).
    pub(crate) fn draw_adaptive<S: PixelSink>(
        &self,
        rasterizer: &Rasterizer,
        sink: &S,
        clear: S::Pixel,
        target: &mut Buffer2d<S::Pixel>,
        timings: &mut StageTimings,
        adaptive_counts: &mut Option<[u64; 3]>,
    ) {
        let g = self.geometry;
        let start = Instant::now();
        let reaching = self.reaching_lights();
        let context = ShadeContext {
            geometry: g,
            lights: &reaching.lights,
            specular: self.specular,
            eye: self.eye,
            two_sided: self.two_sided,
            flat_normal: self.flat_normal,
            normals: self.normals,
            tolerance_codes: self.tolerance_codes,
            encoding: self.encoding,
        };
        let vertex_colors: Vec<OnceLock<Vec3>> = (0..g.world_position.len())
            .into_par_iter()
            .with_min_len(TRIANGLE_CHUNK)
            .map(|_| OnceLock::new())
            .collect();
        let tuning = tuning();
        let budget = FrameBudget {
            vertex_colors: &vertex_colors,
            lobes: g
                .materials
                .iter()
                .map(|m| Lobe::new(m, self.specular, tuning.lobe_fraction))
                .collect(),
            sampled_codes: tuning.sampled_share * self.tolerance_codes,
            skipped_linear: reaching.skipped_linear,
        };
        let decisions: Vec<OnceLock<Decision>> = (0..g.triangles.len())
            .into_par_iter()
            .with_min_len(TRIANGLE_CHUNK)
            .map(|_| OnceLock::new())
            .collect();
        timings.shade_ms += ms_since(start);
        let start = Instant::now();
        let resolve = AdaptiveResolve {
            context: &context,
            sink,
            decisions: &decisions,
            budget: &budget,
        };
        rasterizer.draw_deferred_x4(&g.clip, &g.triangles, &resolve, clear, target);
        let mut counts = [0u64; 3];
        for decision in decisions.iter().filter_map(OnceLock::get) {
            counts[decision.index()] += 1;
        }
        *adaptive_counts = Some(counts);
        timings.raster_ms += ms_since(start);
    }

    /// This frame's [`ReachingLights`] (the bounds of every vertex).
    pub(crate) fn reaching_lights(&self) -> ReachingLights {
        let g = self.geometry;
        let attenuated = self
            .lights
            .iter()
            .any(|l| !matches!(l.kind(), LightKind::Directional { .. }));
        let bounds = if attenuated && !g.world_position.is_empty() {
            Some(
                g.world_position
                    .par_iter()
                    .with_min_len(TRIANGLE_CHUNK)
                    .fold(
                        || (Vec3::INFINITY, Vec3::NEG_INFINITY),
                        |(lo, hi), &p| (lo.min(p), hi.max(p)),
                    )
                    .reduce(
                        || (Vec3::INFINITY, Vec3::NEG_INFINITY),
                        |(a, b), (c, d)| (a.min(c), b.max(d)),
                    ),
            )
        } else if g.world_position.is_empty() {
            None
        } else {
            // Directional lights only: the bounds do not matter.
            Some((Vec3::ZERO, Vec3::ZERO))
        };
        ReachingLights::new(
            self.lights,
            &g.materials,
            bounds,
            self.encoding,
            self.tolerance_codes,
        )
    }

    /// Four surface points lit in one [`shade_x4`] call, clamped like
    /// [`ShadeContext::lit`] (and bit-identical to it, lane by lane).
    #[inline]
    fn lit4(&self, material: &Material, position: [Vec3; 4], normal: [Vec3; 4]) -> [Vec3; 4] {
        shade_x4(
            material,
            self.lights,
            self.specular,
            Vec3x4::from_array(position),
            Vec3x4::from_array(normal),
            self.eye,
        )
        .to_array()
        .map(|c| c.clamp(Vec3::ZERO, Vec3::ONE))
    }

    /// [`Method::Adaptive`]'s choice for one triangle (front side): flat if
    /// its seven samples (vertices, edge midpoints, centroid, each lit with
    /// the normal Phong would use there) encode within the budget of each
    /// other, else Gouraud if the interpolated vertex colours predict the
    /// midpoints and centroid within the budget, else Phong; flat and
    /// Gouraud only where no specular highlight can hide between the
    /// samples ([`ShadeContext::highlight_resolved`]). The budget is
    /// [`SAMPLED_SHARE`] of the tolerance less what dropped lights may add.
    ///
    /// [`Method::Adaptive`]: crate::Method::Adaptive
    fn decide(&self, triangle: u32, budget: &FrameBudget<'_>) -> Decision {
        /// Barycentric weights of the edge midpoints and the centroid.
        const INTERIOR: [Vec3; 4] = [
            Vec3::new(0.5, 0.5, 0.0),
            Vec3::new(0.0, 0.5, 0.5),
            Vec3::new(0.5, 0.0, 0.5),
            Vec3::splat(1.0 / 3.0),
        ];
        let g = self.geometry;
        let [a, b, c] = g.triangles[triangle as usize].map(|i| i as usize);
        let material = g.material_of_triangle(triangle);
        let position = [
            g.world_position[a],
            g.world_position[b],
            g.world_position[c],
        ];
        let normal = [g.world_normal[a], g.world_normal[b], g.world_normal[c]];
        // Gouraud's vertex colours, bit for bit: a triangle's material is
        // its vertices' object's material.
        let vertex = [a, b, c].map(|i| {
            *budget.vertex_colors[i]
                .get_or_init(|| self.lit(material, g.world_position[i], g.world_normal[i]))
        });
        let blend = |v: [Vec3; 3], w: Vec3| v[0] * w.x + v[1] * w.y + v[2] * w.z;
        let phong = self.lit4(
            material,
            INTERIOR.map(|w| blend(position, w)),
            INTERIOR.map(|w| blend(normal, w).normalize_or_zero()),
        );
        let mut low = vertex[0].min(vertex[1]).min(vertex[2]);
        let mut high = vertex[0].max(vertex[1]).max(vertex[2]);
        let mut gouraud_gap = Vec3::ZERO;
        for (sample, w) in phong.iter().zip(INTERIOR) {
            let predicted = blend(vertex, w);
            gouraud_gap = gouraud_gap.max((predicted - *sample).abs());
            low = low.min(*sample).min(predicted);
            high = high.max(*sample);
        }
        // Code differences from linear ones: by the mean value theorem a
        // linear gap between two values at or above `low` is at most the gap
        // times the encoding's slope at `low` (the slope only falls).
        let slope = code_slope3(self.encoding, low);
        let within = |gap: Vec3| {
            ((gap + Vec3::splat(budget.skipped_linear)) * slope).max_element()
                <= budget.sampled_codes
        };
        let candidate = if within(high - low) {
            Decision::Flat(phong[3])
        } else if within(gouraud_gap) {
            Decision::Gouraud(vertex)
        } else {
            return Decision::Phong;
        };
        let lobe = budget.lobes[material_index(g.materials.as_slice(), material)];
        if self.highlight_resolved(&lobe, material, position, normal, low.min_element(), budget) {
            candidate
        } else {
            Decision::Phong
        }
    }

    /// Whether the triangle's seven samples are dense enough for the
    /// specular lobe: true when the material has no specular, when the
    /// normals' spread is small against the lobe width (within
    /// [`LOBE_FRACTION`] of it), or when no light's highlight can come within
    /// the budget of a code anywhere on the triangle (its half vector is too
    /// far from every normal the triangle interpolates). Cosines throughout,
    /// no inverse trigonometry.
    fn highlight_resolved(
        &self,
        lobe: &Lobe,
        material: &Material,
        position: [Vec3; 3],
        normal: [Vec3; 3],
        darkest: f32,
        budget: &FrameBudget<'_>,
    ) -> bool {
        if !lobe.has_specular {
            return true;
        }
        let centroid_normal = (normal[0] + normal[1] + normal[2]).normalize_or_zero();
        if centroid_normal == Vec3::ZERO {
            return false;
        }
        let cos_spread = normal
            .iter()
            .map(|&n| centroid_normal.dot(n.normalize_or_zero()))
            .fold(1.0f32, f32::min)
            .clamp(-1.0, 1.0);
        if cos_spread >= lobe.cos_resolved {
            return true;
        }
        let sin_spread = (1.0 - cos_spread * cos_spread).max(0.0).sqrt();
        // Codes per unit of linear light at the triangle's darkest level
        // (the encoding is steepest in the dark).
        let slope = code_slope(self.encoding, darkest);
        let centroid = (position[0] + position[1] + position[2]) / 3.0;
        for light in self.lights.iter().filter(|l| l.has_specular()) {
            let mut nearest = f32::INFINITY;
            // The largest cosine between the mean normal and a half vector.
            let mut cos_half = -1.0f32;
            for p in [centroid, position[0], position[1], position[2]] {
                let (to_light, distance) = light.to_light(p);
                let to_eye = (self.eye - p).normalize_or_zero();
                let half = (to_light + to_eye).normalize_or_zero();
                cos_half = cos_half.max(centroid_normal.dot(half));
                nearest = nearest.min(distance);
            }
            let reach = match *light.kind() {
                LightKind::Directional { .. } => 1.0,
                LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } => {
                    attenuation.factor(nearest)
                }
            };
            let peak = (material.ks() * light.specular()).max_element() * reach * slope;
            if peak < budget.sampled_codes {
                continue;
            }
            // The cosine of the smallest angle a normal inside the spread can
            // make with the half vector: cos(max(θ_h − spread, 0)), then that
            // angle times the rate, clamped to a right angle.
            let cos_half = cos_half.clamp(-1.0, 1.0);
            let cos_nearest = if cos_half >= cos_spread {
                1.0
            } else {
                let sin_half = (1.0 - cos_half * cos_half).max(0.0).sqrt();
                let c = cos_half * cos_spread + sin_half * sin_spread;
                if lobe.rate == 2.0 {
                    2.0 * c * c - 1.0
                } else {
                    c
                }
            };
            if cos_nearest <= 0.0 {
                continue;
            }
            if peak * cos_nearest.min(1.0).powf(lobe.alpha) >= budget.sampled_codes {
                return false;
            }
        }
        true
    }
}

/// The adaptive resolve stage: each pixel's triangle decided on first sight,
/// flat and Gouraud pixels from the decision, the Phong ones (and, two-sided,
/// every back-facing one) lit per pixel, four lanes per `shade_x4` call.
struct AdaptiveResolve<'a, 'g, 'x, 'v, S> {
    context: &'a ShadeContext<'g, 'x>,
    sink: &'a S,
    /// One cell per triangle, filled by its first visible pixel.
    decisions: &'a [OnceLock<Decision>],
    budget: &'a FrameBudget<'v>,
}

impl<S: PixelSink> AdaptiveResolve<'_, '_, '_, '_, S> {
    /// The pixel's colour from its triangle's decision, or `None` where it
    /// is lit per pixel.
    #[inline(always)]
    fn decided_color(&self, visible: &Visible) -> Option<Vec3> {
        if self.context.two_sided && !visible.front_facing {
            // Decisions are made for the front side.
            return None;
        }
        let triangle = visible.triangle;
        let decision = self.decisions[triangle as usize]
            .get_or_init(|| self.context.decide(triangle, self.budget));
        match *decision {
            Decision::Flat(color) => Some(color),
            Decision::Gouraud([a, b, c]) => {
                let w = visible.barycentric;
                Some(a * w.x + b * w.y + c * w.z)
            }
            Decision::Phong => None,
        }
    }
}

impl<S: PixelSink> Resolve<S::Pixel> for AdaptiveResolve<'_, '_, '_, '_, S> {
    #[inline(always)]
    fn resolve(&self, _x: u32, _y: u32, visible: &Visible) -> S::Pixel {
        let color = self
            .decided_color(visible)
            .unwrap_or_else(|| self.context.pixel_color(visible));
        self.sink.pixel(color)
    }

    #[inline(always)]
    fn resolve_x4(&self, _x: u32, _y: u32, visible: &[Option<Visible>; 4], out: &mut [S::Pixel]) {
        let mut per_pixel: [Option<Visible>; 4] = [None; 4];
        let mut any = false;
        for (k, slot) in out.iter_mut().enumerate().take(4) {
            if let Some(v) = &visible[k] {
                match self.decided_color(v) {
                    Some(color) => *slot = self.sink.pixel(color),
                    None => {
                        per_pixel[k] = Some(*v);
                        any = true;
                    }
                }
            }
        }
        if any {
            // Bit-identical to `pixel_color` lane by lane.
            let colors = self.context.pixel_colors_x4(&per_pixel);
            for (k, slot) in out.iter_mut().enumerate().take(4) {
                if per_pixel[k].is_some() {
                    *slot = self.sink.pixel(colors[k]);
                }
            }
        }
    }
}

/// The index of `material` in `materials`, which it borrows from (as
/// `Geometry::material_of_triangle` returns it): its offset in the slice.
#[inline]
fn material_index(materials: &[Material], material: &Material) -> usize {
    let offset = std::ptr::from_ref(material)
        .addr()
        .wrapping_sub(materials.as_ptr().addr());
    let index = offset / size_of::<Material>();
    debug_assert!(std::ptr::eq(&materials[index], material));
    index.min(materials.len().saturating_sub(1))
}

/// [`Method::Adaptive`]'s choice for one triangle.
///
/// [`Method::Adaptive`]: crate::Method::Adaptive
#[derive(Clone, Copy, Debug)]
enum Decision {
    /// One colour: the centroid's Phong value.
    Flat(Vec3),
    /// The (clamped) vertex colours, interpolated.
    Gouraud([Vec3; 3]),
    /// Lit per pixel.
    Phong,
}

impl Decision {
    /// 0 flat, 1 Gouraud, 2 Phong (the index into `Frame::adaptive_counts`).
    fn index(self) -> usize {
        match self {
            Decision::Flat(_) => 0,
            Decision::Gouraud(_) => 1,
            Decision::Phong => 2,
        }
    }
}
