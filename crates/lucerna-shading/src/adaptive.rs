//! [`Method::Adaptive`]: per triangle the cheapest of flat, Gouraud and
//! Phong that stays within [`RenderOptions::tolerance_codes`] of Phong.
//!
//! [`Method::Adaptive`]: crate::Method::Adaptive
//! [`RenderOptions::tolerance_codes`]: crate::RenderOptions::tolerance_codes

use std::f32::consts::FRAC_PI_2;
use std::time::Instant;

use glam::Vec3;
use lucerna_raster::{Buffer2d, Rasterizer, Visible};
use lucerna_reflection::{Material, Specular};
use rayon::prelude::*;

use crate::render::{PixelSink, ShadeContext, ms_since};
use crate::{Encoding, StageTimings};

impl ShadeContext<'_, '_> {
    /// The adaptive draw call: decide every triangle, then one deferred pass.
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
        let vertex_colors = self.vertex_colors(false);
        let decisions: Vec<Decision> = (0..g.triangles.len() as u32)
            .into_par_iter()
            .with_min_len(TRIANGLE_CHUNK)
            .map(|t| self.decide(t, &vertex_colors))
            .collect();
        let mut counts = [0u64; 3];
        for d in &decisions {
            counts[d.index()] += 1;
        }
        *adaptive_counts = Some(counts);
        timings.shade_ms += ms_since(start);
        let start = Instant::now();
        rasterizer.draw_deferred(
            &g.clip,
            &g.triangles,
            &|_x: u32, _y: u32, visible: &Visible| {
                if self.two_sided && !visible.front_facing {
                    // Decisions are made for the front side.
                    return sink.pixel(self.pixel_color(visible));
                }
                match decisions[visible.triangle as usize] {
                    Decision::Flat(color) => sink.pixel(color),
                    Decision::Gouraud([a, b, c]) => {
                        let w = visible.barycentric;
                        sink.pixel(a * w.x + b * w.y + c * w.z)
                    }
                    Decision::Phong => sink.pixel(self.pixel_color(visible)),
                }
            },
            clear,
            target,
        );
        timings.raster_ms += ms_since(start);
    }

    /// [`Method::Adaptive`]'s choice for one triangle (front side): flat if
    /// its seven samples (vertices, edge midpoints, centroid, each lit with
    /// the normal Phong would use there) encode within the tolerance of
    /// each other, else Gouraud if the interpolated vertex colours predict
    /// the midpoints and centroid within the tolerance, else Phong; flat and
    /// Gouraud only where no specular highlight can hide between the
    /// samples ([`ShadeContext::highlight_resolved`]).
    fn decide(&self, triangle: u32, vertex_colors: &[Vec3]) -> Decision {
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
        let vertex = [vertex_colors[a], vertex_colors[b], vertex_colors[c]];
        let blend = |v: [Vec3; 3], w: Vec3| v[0] * w.x + v[1] * w.y + v[2] * w.z;
        let tolerance = SAMPLED_SHARE * self.tolerance_codes;
        let mut low = vertex[0].min(vertex[1]).min(vertex[2]);
        let mut high = vertex[0].max(vertex[1]).max(vertex[2]);
        let mut phong = [Vec3::ZERO; 4];
        let mut gouraud_gap = Vec3::ZERO;
        for (sample, w) in phong.iter_mut().zip(INTERIOR) {
            *sample = self.lit(
                material,
                blend(position, w),
                blend(normal, w).normalize_or_zero(),
            );
            let predicted = blend(vertex, w);
            gouraud_gap = gouraud_gap.max((predicted - *sample).abs());
            low = low.min(*sample).min(predicted);
            high = high.max(*sample);
        }
        // Code differences from linear ones: by the mean value theorem a
        // linear gap between two values at or above `low` is at most the gap
        // times the encoding's slope at `low` (the slope only falls).
        let slope = self.code_slope(low);
        let darkest = low.min_element();
        if !self.highlight_resolved(material, position, normal, darkest) {
            Decision::Phong
        } else if ((high - low) * slope).max_element() <= tolerance {
            Decision::Flat(phong[3])
        } else if (gouraud_gap * slope).max_element() <= tolerance {
            Decision::Gouraud(vertex)
        } else {
            Decision::Phong
        }
    }

    /// Codes per unit of linear light of the output encoding at `level`
    /// (per channel, clamped colours): an upper bound of the slope at every
    /// level at or above it.
    #[inline]
    fn code_slope(&self, level: Vec3) -> Vec3 {
        match self.encoding {
            Encoding::Linear => Vec3::splat(255.0),
            Encoding::Srgb => {
                let x = level.max(Vec3::splat(0.003_130_8));
                255.0 * (1.055 / 2.4) * x.powf(1.0 / 2.4 - 1.0)
            }
        }
    }

    /// Whether the triangle's seven samples are dense enough for the
    /// specular lobe: true when the material has no specular, when no
    /// light's highlight can come within the tolerance of a code anywhere
    /// on the triangle (its half vector is too far from every normal the
    /// triangle interpolates), or when the normals' spread is small against
    /// the lobe width `acos(0.5^(1/α))`.
    fn highlight_resolved(
        &self,
        material: &Material,
        position: [Vec3; 3],
        normal: [Vec3; 3],
        darkest: f32,
    ) -> bool {
        /// The largest normal spread, as a share of the lobe's half width
        /// in normal angle, that the samples still resolve.
        const LOBE_FRACTION: f32 = 0.5;
        if !material.has_specular() {
            return true;
        }
        let centroid_normal = (normal[0] + normal[1] + normal[2]).normalize_or_zero();
        if centroid_normal == Vec3::ZERO {
            return false;
        }
        let angle = |u: Vec3, v: Vec3| u.dot(v).clamp(-1.0, 1.0).acos();
        let spread = normal
            .iter()
            .map(|&n| angle(centroid_normal, n.normalize_or_zero()))
            .fold(0.0f32, f32::max);
        let alpha = material.shininess().max(1e-3);
        let lobe = 0.5f32.powf(1.0 / alpha).clamp(-1.0, 1.0).acos();
        // The specular peaks where n = h for both r·v and n·h; r·v falls
        // twice as fast with the normal's angle to h.
        let (normal_lobe, rate) = match self.specular {
            Specular::Reflect => (0.5 * lobe, 2.0),
            Specular::Halfway => (lobe, 1.0),
        };
        // Codes per unit of linear light at the triangle's darkest level
        // (the encoding is steepest in the dark).
        let slope = self.code_slope(Vec3::splat(darkest)).x;
        let centroid = (position[0] + position[1] + position[2]) / 3.0;
        for light in self.lights.iter().filter(|l| l.has_specular()) {
            let mut nearest = f32::INFINITY;
            let mut closest_angle = f32::INFINITY;
            for p in [centroid, position[0], position[1], position[2]] {
                let (to_light, distance) = light.to_light(p);
                let to_eye = (self.eye - p).normalize_or_zero();
                let half = (to_light + to_eye).normalize_or_zero();
                closest_angle = closest_angle.min(angle(centroid_normal, half));
                nearest = nearest.min(distance);
            }
            let reach = match *light.kind() {
                lucerna_reflection::LightKind::Directional { .. } => 1.0,
                lucerna_reflection::LightKind::Point { attenuation, .. }
                | lucerna_reflection::LightKind::Spot { attenuation, .. } => {
                    attenuation.factor(nearest)
                }
            };
            let peak = (material.ks() * light.specular()).max_element() * reach;
            let nearest_angle = ((closest_angle - spread) * rate).clamp(0.0, FRAC_PI_2);
            let possible = peak * nearest_angle.cos().powf(alpha) * slope;
            if possible >= SAMPLED_SHARE * self.tolerance_codes
                && spread > LOBE_FRACTION * normal_lobe
            {
                return false;
            }
        }
        true
    }
}

/// The share of [`RenderOptions::tolerance_codes`] the seven samples of a
/// triangle may use: the rest covers the error between the samples and the
/// rounding to whole codes (a continuous error below 1 code can round to
/// 1, never to 2).
const SAMPLED_SHARE: f32 = 0.5;

/// Triangles per parallel work item in [`Method::Adaptive`]'s decision pass.
const TRIANGLE_CHUNK: usize = 1024;

/// [`Method::Adaptive`]'s choice for one triangle.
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
